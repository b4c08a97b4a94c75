"""The partitioned FFT history sum equals the literal Eq. 18 sum."""
import numpy as np
import pytest

from stepper.solve.history import DirectHistory, PartitionedHistory, RecursiveHistory
from stepper.solve.realization import newmark_realization


@pytest.mark.parametrize("keep_bytes", [2**28, 2**12])  # all spectra kept; long segments transformed at use
@pytest.mark.parametrize("n_out,n_in,n_t,block", [(3, 3, 200, 4), (4, 2, 1000, 16), (2, 5, 37, 16), (1, 1, 5, 2),
                                                  (2, 3, 10, 16),  # shorter than the near field (3-16 steps)
                                                  (3, 3, 200, None), (4, 2, 1000, None)])  # the size's own block
def test_partitioned_equals_direct(n_out, n_in, n_t, block, keep_bytes):
    rng = np.random.default_rng(n_t)
    H = rng.standard_normal((n_out, n_in, n_t))
    direct, fast = DirectHistory(H, n_t - 1), PartitionedHistory(H, n_t - 1, block, keep_bytes)
    worst = 0.0
    for _ in range(n_t - 1):
        a, b = direct.history(), fast.history()
        worst = max(worst, np.abs(a - b).max() / (1 + np.abs(a).max()))
        mu = rng.standard_normal(n_in)
        direct.push(mu)
        fast.push(mu)
    assert worst < 1e-12


def test_history_after_the_last_input():
    """The integrator asks for the next history after its final step: lags past the IRF's
    end contribute nothing."""
    rng = np.random.default_rng(5)
    H = rng.standard_normal((2, 2, 21))
    direct, fast = DirectHistory(H, 20), PartitionedHistory(H, 20, 4)
    for _ in range(20):
        mu = rng.standard_normal(2)
        direct.push(mu)
        fast.push(mu)
    expected = sum(H[:, :, 21 - i] @ direct.mu[i] for i in range(1, 20))  # lags 2..20
    assert np.allclose(direct.history(), expected) and np.allclose(fast.history(), expected)


def test_history_is_the_lagged_convolution():
    """history after k inputs = sum_i H_{k+1-i} mu_i (lags >= 2), checked on unit inputs."""
    H = np.arange(1.0, 11.0).reshape(1, 1, 10)  # H_j = j + 1
    h = PartitionedHistory(H, 9, block=2)
    h.push(np.array([1.0]))  # mu_0
    h.push(np.array([0.0]))  # mu_1
    # output 3: H_3 mu_0 + H_2 mu_1 = 4
    assert h.history()[0] == pytest.approx(4.0)


@pytest.mark.parametrize("damped", [False, True])
def test_newmark_realization_reproduces_newmark_irf(damped):
    """H_j = C A^(j-1) B equals the IRF integrated step by step (irf_gen.irf.newmark_irf), and
    the recursive history equals the literal Eq. 18 sum over it."""
    from irf_gen.irf import newmark_irf

    rng = np.random.default_rng(3)
    X = rng.standard_normal((4, 4))
    M, K = X @ X.T + 4 * np.eye(4), 1e4 * (np.diag([1.0, 3.0, 7.0, 20.0]) + 0.1 * np.ones((4, 4)))
    C = 1e-3 * K + 0.5 * M if damped else None
    dt, n = 1e-3, 400
    H = newmark_irf(M, K, dt, n, C=C)
    realization = newmark_realization(M, K, dt, C)
    assert realization.order == 8
    _assert_reproduces(realization, H, rng)


def _assert_reproduces(realization, H, rng):
    """The realization's samples are the IRF H to round-off, and its recursive history the
    literal Eq. 18 sum over H for random inputs."""
    n = H.shape[2]
    # n powers of A: n ulps times the condition number of A's eigenvectors (the [q, q'] state is unbalanced)
    roundoff = n * np.finfo(float).eps * np.linalg.cond(np.linalg.eig(realization.A)[1]) * np.abs(H).max()
    assert np.abs(realization.samples(n) - H).max() <= roundoff
    assert np.abs(realization.samples(8, n - 8) - H[:, :, n - 8:]).max() <= roundoff  # through A^(n-9)
    direct, recursive = DirectHistory(H, n - 1), RecursiveHistory(realization)
    for _ in range(n - 1):
        assert np.abs(direct.history() - recursive.history()).max() <= 1e-12 * (1 + np.abs(direct.history()).max())
        mu = rng.standard_normal(H.shape[1])
        direct.push(mu)
        recursive.push(mu)


@pytest.mark.parametrize("damped", [False, True])
def test_modal_form_is_the_realization_and_its_history_the_literal_sum(damped):
    """In all the modes the Newmark realization reproduces the Newmark IRF (a change of
    coordinates), its decoupled form (Realization.modal) is its A, B and C, and the recursive
    history advanced through that form equals the literal Eq. 18 sum."""
    from irf_gen.irf import newmark_irf

    rng = np.random.default_rng(5)
    X = rng.standard_normal((5, 5))
    M, K = X @ X.T + 5 * np.eye(5), 1e4 * (np.diag([1.0, 2.0, 6.0, 15.0, 30.0]) + 0.2 * np.ones((5, 5)))
    C = 2e-4 * K + 0.3 * M if damped else None  # Rayleigh: decoupled by the undamped modes
    dt, n = 1e-3, 300
    H = newmark_irf(M, K, dt, n, C=C)
    realization = newmark_realization(M, K, dt, C, modes=5)
    form = realization.modal
    assert form is not None and realization.order == 10
    q, v = slice(0, 5), slice(5, 10)
    for block, diagonal in zip(((q, q), (q, v), (v, q), (v, v)), form.transition):
        np.testing.assert_array_equal(realization.A[block], np.diag(diagonal))
    np.testing.assert_allclose(realization.B, np.vstack([form.gains[0][:, None] * form.input_shapes.T,
                                                         form.gains[1][:, None] * form.input_shapes.T]), rtol=1e-13)
    np.testing.assert_array_equal(realization.C, np.hstack([form.output_shapes, np.zeros((5, 5))]))
    _assert_reproduces(realization, H, rng)


def test_a_modally_coupled_damping_keeps_the_dense_realization():
    """Damping that the undamped modes do not decouple leaves A's blocks full: no modal form,
    and the dense realization still reproduces the Newmark IRF."""
    from irf_gen.irf import newmark_irf

    M, K = np.eye(3), 1e4 * np.diag([1.0, 4.0, 9.0])
    C = np.array([[1.0, 0.5, 0.0], [0.5, 2.0, 0.3], [0.0, 0.3, 1.5]])  # not alpha M + beta K
    realization = newmark_realization(M, K, 1e-3, C, modes=3)
    assert realization.modal is None
    H = newmark_irf(M, K, 1e-3, 200, C=C)
    assert np.abs(realization.samples(200) - H).max() <= 1e-10 * np.abs(H).max()


def test_truncated_modal_realizations_converge_to_the_full_one():
    """In the lowest m modes the realization's IRFs approach the full ones as m grows, and with
    all modes they are the full ones (a change of coordinates)."""
    rng = np.random.default_rng(11)
    X = rng.standard_normal((6, 6))
    M, K = X @ X.T + 6 * np.eye(6), 1e4 * np.diag([1.0, 2.0, 5.0, 9.0, 20.0, 40.0])
    dt, n = 1e-3, 300
    full = newmark_realization(M, K, dt).samples(n)
    errors = [np.abs(newmark_realization(M, K, dt, modes=m).samples(n) - full).max() / np.abs(full).max()
              for m in range(1, 7)]
    assert all(b < a for a, b in zip(errors, errors[1:])), errors
    assert errors[-1] < 1e-10 and errors[0] > 1e-2


def test_newmark_rates_of_a_non_newmark_displacement_grow_at_nyquist():
    """Why exact modal IRFs cannot be convolved directly (issue 10): IBS recovers the elastic
    rates from the convolved q by Newmark's recursion (Eq. 19), whose amplification given q is a
    Jordan block at -1. For Newmark's own q the recovered acceleration is exact; for the exact
    continuous free vibration of the same oscillator its error grows linearly with the step
    count, at the Nyquist frequency, far beyond the acceleration itself."""
    from stepper.solve.newmark import Newmark

    w, dt, n = 2 * np.pi * 300.0, 1e-4, 4000  # rad/s, s
    nm = Newmark(dt)

    def recovered_acceleration_error(q):
        v, a, err = 1.0, 0.0, [0.0]  # the exact rates of sin(w t) / w at t = 0
        for j in range(n):
            a_int, v_int = nm.history_terms(q[j], v, a)
            a, v = nm.new_rates(q[j + 1], a_int, v_int)
            err.append(a + w**2 * q[j + 1])
        return np.array(err)

    q_newmark, v, a = np.zeros(n + 1), 1.0, 0.0
    for j in range(n):
        a_int, v_int = nm.history_terms(q_newmark[j], v, a)
        q_newmark[j + 1] = -a_int / (nm.c_a + w**2)  # a_new = -w^2 q_new
        a, v = nm.new_rates(q_newmark[j + 1], a_int, v_int)
    assert np.abs(recovered_acceleration_error(q_newmark)).max() <= 1e-6 * w
    err = recovered_acceleration_error(np.sin(w * dt * np.arange(n + 1)) / w)
    half, full = np.abs(err[n // 2 - 10:n // 2]).max(), np.abs(err[-10:]).max()
    assert full > 100 * w and 1.8 < full / half < 2.2  # linear growth
    assert np.all(err[-10:-1] * err[-9:] < 0)  # alternating sign: the Nyquist frequency
