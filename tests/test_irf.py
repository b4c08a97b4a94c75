"""Impulse response functions: Newmark IRFs converge to the modal (exact) ones at second
order, the discrete convolution with them reproduces Newmark exactly (the IBS consistency
property), modal damping, and the measured-style IRFs (SI units: m / (N s)).
"""
import numpy as np
import pytest
import scipy.integrate as si
import scipy.linalg as sl

from irf_gen.irf import IRF_BETA, IRF_GAMMA, measured_style_irf, modal_irf, newmark_irf, normal_modes
from irf_gen.reference_conditions import constrained_basis, reference_constraints
from stepper.solve.newmark import Newmark


def held(model, kind="pinned-roller"):
    B = constrained_basis(reference_constraints(model, kind)).toarray()
    return B.T @ model.M.toarray() @ B, B.T @ model.K.toarray() @ B


def chain(masses, springs):
    """A fixed-free spring-mass chain (kg, N/m): hand-made M and K."""
    n = len(masses)
    K = np.zeros((n, n))
    for i, k in enumerate(springs):  # spring i joins mass i-1 (or the wall) and mass i
        K[i, i] += k
        if i:
            K[i - 1, i - 1] += k
            K[i - 1, i] -= k
            K[i, i - 1] -= k
    return np.diag(np.asarray(masses, float)), K


# A 2-dof chain with modes near 50 Hz and 2 kHz, for the measured-style tests
TWO_DOF = chain([1.0, 0.01], [1.0e5, 1.5e6])


def test_irf_rule_is_newmarks_average_acceleration():
    assert (IRF_BETA, IRF_GAMMA) == (0.25, 0.5)


# --- (a) Newmark IRF -> exact IRF at second order -------------------------------------------

@pytest.mark.dolfinx
def test_newmark_irf_converges_to_modal_irf_at_second_order(small_coupler):
    """The coupler on 6 elements, seen through its lowest 3 modes (mass-normalised shapes as
    input patterns M phi and output rows phi^T M: Newmark keeps modes uncoupled, so the
    stiff modes drop out). Trapezoidal period error is O((w dt)^2): order 2."""
    M, K = held(small_coupler)
    w, phi = normal_modes(M, K)
    P = M @ phi[:, :3]
    duration, dt0 = 0.02, 2e-5  # w_3 dt0 = 0.18; about 2.7 periods of mode 1
    assert w[2] * dt0 < 0.2
    errors = []
    for r in (1, 2, 4):
        dt = dt0 / r
        n = int(round(duration / dt)) + 1
        Hn = newmark_irf(M, K, dt, n, outputs=P.T, inputs=P)
        Hm = modal_irf(M, K, dt, n, outputs=P.T, inputs=P)
        assert Hn.shape == Hm.shape == (3, 3, n)
        assert np.all(Hn[:, :, 0] == 0)
        # modal coordinates stay uncoupled in the Newmark IRF too
        off = Hn * (1 - np.eye(3))[:, :, None]
        assert np.abs(off).max() <= 1e-10 * np.abs(Hn).max()
        errors.append(np.abs(Hn - Hm).max() / np.abs(Hm).max())
    order = np.log2(np.array(errors[:-1]) / errors[1:])
    assert np.all(np.abs(order - 2) < 0.3), (errors, order)
    assert errors[-1] < 5e-3


@pytest.mark.dolfinx
def test_newmark_irf_samples_mid_interval(small_coupler):
    """Comparing with h at j dt instead of (j - 1/2) dt makes the error first order: the
    half-step shift of the sample times is what keeps the IRF second-order accurate."""
    M, K = held(small_coupler)
    w, phi = normal_modes(M, K)
    P = M @ phi[:, :1]
    errors_mid, errors_end = [], []
    for dt in (4e-5, 2e-5):
        n = int(round(0.02 / dt)) + 1
        Hn = newmark_irf(M, K, dt, n, outputs=P.T, inputs=P)[0, 0]
        t = np.arange(n) * dt
        g_mid = np.where(t > 0, np.sin(w[0] * (t - dt / 2)) / w[0], 0.0)
        g_end = np.sin(w[0] * t) / w[0]
        errors_mid.append(np.abs(Hn - g_mid).max())
        errors_end.append(np.abs(Hn - g_end).max())
    assert np.log2(errors_mid[0] / errors_mid[1]) == pytest.approx(2, abs=0.3)
    assert np.log2(errors_end[0] / errors_end[1]) == pytest.approx(1, abs=0.3)


# --- (b) the IBS consistency property ------------------------------------------------------

def newmark_direct(M, K, lam, dt):
    """M q'' + K q = lambda(t) from rest, Newmark (1/4, 1/2), lambda sampled at the steps."""
    nm = Newmark(dt, 0.25, 0.5)
    lhs = sl.cho_factor(nm.c_a * M + K)
    q, v = np.zeros(M.shape[0]), np.zeros(M.shape[0])
    a = np.linalg.solve(M, lam[0])
    out = [q]
    for n in range(1, lam.shape[0]):
        a_int, v_int = nm.history_terms(q, v, a)
        q = sl.cho_solve(lhs, lam[n] - M @ a_int)  # M (c_a q + a_int) + K q = lambda_{n+1}
        a, v = nm.new_rates(q, a_int, v_int)
        out.append(q)
    return np.array(out)


def convolution(H, lam, dt):
    """q_{n+1} = sum_{i=0}^{n} H_{n+1-i} (lambda_i + lambda_{i+1}) dt / 2, q_0 = 0."""
    mu = (lam[:-1] + lam[1:]) * dt / 2
    q = np.zeros((lam.shape[0], H.shape[0]))
    for n in range(mu.shape[0]):
        q[n + 1] = np.einsum("oil,li->o", H[:, :, n + 1:0:-1], mu[: n + 1])
    return q


def smooth_random_load(n_dofs, times, rng, scale):
    """Per dof: offset + two sinusoids with random amplitudes, frequencies and phases (N)."""
    a = rng.standard_normal((3, n_dofs))
    f = rng.uniform(50, 800, (2, n_dofs))
    ph = rng.uniform(0, 2 * np.pi, (2, n_dofs))
    t = times[:, None]
    return scale * (a[0] + a[1] * np.sin(2 * np.pi * f[0] * t + ph[0]) + a[2] * np.cos(2 * np.pi * f[1] * t + ph[1]))


@pytest.mark.dolfinx
def test_convolution_with_newmark_irf_reproduces_newmark(paper_coupler):
    """All 123 dofs of the paper's coupler, with its stiff modes far beyond 1/dt: the
    identity is algebraic, not an accuracy statement."""
    M, K = held(paper_coupler)
    dt, n_steps = 2e-5, 250
    lam = smooth_random_load(M.shape[0], np.arange(n_steps + 1) * dt, np.random.default_rng(7), 1.0)
    q_newmark = newmark_direct(M, K, lam, dt)
    H = newmark_irf(M, K, dt, n_steps + 1)
    q_ibs = convolution(H, lam, dt)
    scale = np.abs(q_newmark).max()
    assert scale > 0
    assert np.abs(q_ibs - q_newmark).max() <= 1e-10 * scale


def test_convolution_reproduces_newmark_with_patterns():
    """Same identity through input/output patterns (a hand-made 4-dof chain, unequal masses)."""
    M, K = chain([1.0, 2.0, 0.5, 1.5], [4e4, 1e4, 2e4, 3e4])
    dt, n_steps = 1e-3, 300
    lam = smooth_random_load(4, np.arange(n_steps + 1) * dt, np.random.default_rng(8), 1.0)
    inputs = np.random.default_rng(9).standard_normal((4, 2))  # load = inputs @ lambda2
    outputs = np.random.default_rng(10).standard_normal((3, 4))
    lam2 = lam[:, :2]
    q = newmark_direct(M, K, lam2 @ inputs.T, dt)
    H = newmark_irf(M, K, dt, n_steps + 1, outputs=outputs, inputs=inputs)
    assert H.shape == (3, 2, n_steps + 1)
    y = convolution(H, lam2, dt)
    assert np.abs(y - q @ outputs.T).max() <= 1e-10 * np.abs(q @ outputs.T).max()
    # dof-index inputs/outputs are unit patterns
    H_idx = newmark_irf(M, K, dt, 20, outputs=[0, 3], inputs=[2])
    H_full = newmark_irf(M, K, dt, 20)
    assert np.allclose(H_idx, H_full[[0, 3]][:, [2]], rtol=0, atol=1e-13 * np.abs(H_full).max())


# --- (c) modal IRFs with damping ------------------------------------------------------------

def test_damped_modal_irf_matches_time_integration():
    """Rayleigh damping C = alpha M + beta K has modal ratios zeta_i = alpha/(2 w_i) + beta w_i/2:
    modal_irf with those ratios must equal the impulse response integrated by an ODE solver."""
    M, K = chain([1.0, 2.0, 0.5], [4e4, 1e4, 2e4])
    alpha, beta = 4.0, 2e-4
    C = alpha * M + beta * K
    w, _ = normal_modes(M, K)
    zeta = alpha / (2 * w) + beta * w / 2
    assert np.all((zeta > 0.01) & (zeta < 0.5))
    dt, n = 2e-3, 400
    H = modal_irf(M, K, dt, n, damping_ratio=zeta)
    times = (np.arange(1, n) - 0.5) * dt
    Minv = np.linalg.inv(M)
    for j in range(3):  # unit impulse at dof j: q(0) = 0, qdot(0) = M^-1 e_j
        y0 = np.concatenate([np.zeros(3), Minv[:, j]])
        rhs = lambda t, y: np.concatenate([y[3:], -Minv @ (K @ y[:3] + C @ y[3:])])  # noqa: E731
        sol = si.solve_ivp(rhs, (0, times[-1]), y0, t_eval=times, rtol=1e-11, atol=1e-14, method="DOP853")
        ref = sol.y[:3]
        assert np.abs(H[:, j, 1:] - ref).max() <= 1e-7 * np.abs(ref).max()
        assert np.all(H[:, j, 0] == 0)


def test_damped_modal_irf_decays_like_exp_minus_zeta_w_t():
    """One mode seen through its modal coordinate: successive peaks fall by exp(-zeta w T_d)."""
    M, K = chain([1.0, 2.0, 0.5], [4e4, 1e4, 2e4])
    w, phi = normal_modes(M, K)
    zeta = 0.03
    P = M @ phi[:, :1]
    dt = 2 * np.pi / w[0] / 400
    n = 400 * 8
    g = modal_irf(M, K, dt, n, outputs=P.T, inputs=P, damping_ratio=zeta)[0, 0]
    peaks = np.flatnonzero((g[1:-1] > g[:-2]) & (g[1:-1] >= g[2:])) + 1
    assert len(peaks) >= 6
    t = (peaks - 0.5) * dt
    slope = np.polyfit(t, np.log(g[peaks]), 1)[0]
    assert slope == pytest.approx(-zeta * w[0], rel=1e-3)
    assert g[peaks[0]] * w[0] * np.sqrt(1 - zeta**2) == pytest.approx(np.exp(-zeta * w[0] * t[0]), rel=1e-3)


def test_undamped_modal_irf_is_the_sdof_formula():
    m, k = 2.0, 8e4
    w = np.sqrt(k / m)
    dt, n = 1e-3, 50
    H = modal_irf(np.array([[m]]), np.array([[k]]), dt, n)
    t = (np.arange(1, n) - 0.5) * dt
    assert H[0, 0, 0] == 0.0
    assert np.allclose(H[0, 0, 1:], np.sin(w * t) / (m * w), rtol=0, atol=1e-14 / (m * w))


def test_modal_irf_rejects_overdamping():
    with pytest.raises(ValueError, match="damping"):
        modal_irf(*TWO_DOF, 1e-3, 10, damping_ratio=1.0)


# --- (d) measured-style IRFs ----------------------------------------------------------------

def test_measured_style_irf_shape_record_and_samples():
    M, K = TWO_DOF
    rate, record = 8000.0, 0.05
    H, made = measured_style_irf(M, K, [1], [0, 1], rate, record, snr_db=None, seed=3)
    n_t = int(round(record * rate)) + 1
    assert H.shape == (1, 2, n_t)
    assert made == {"rate_hz": rate, "record_length_s": record, "lowpass_hz": 0.0, "snr_db": np.inf,
                    "seed": 3, "damping_ratio": 0.0, "oversample": 8}
    # noise-free and unfiltered: the exact h sampled at (j - 1/2) / rate, from the 2-dof modes
    w2, phi = sl.eigh(K, M)
    w = np.sqrt(w2)
    t = (np.arange(1, n_t) - 0.5) / rate
    for col, dof in enumerate([0, 1]):
        h = sum(phi[1, m] * phi[dof, m] * np.sin(w[m] * t) / w[m] for m in range(2))
        assert np.abs(H[0, col, 1:] - h).max() <= 1e-12 * np.abs(h).max()
    assert np.all(H[:, :, 0] == 0)


def test_measured_style_noise_matches_the_snr():
    M, K = TWO_DOF
    clean, _ = measured_style_irf(M, K, None, None, 8000.0, 0.5, snr_db=None, seed=5)
    for snr in (20.0, 40.0):
        noisy, made = measured_style_irf(M, K, None, None, 8000.0, 0.5, snr_db=snr, seed=5)
        assert made["snr_db"] == snr
        noise = noisy - clean
        ratio = np.sqrt(np.mean(noise**2, axis=-1) / np.mean(clean**2, axis=-1))  # per channel
        assert np.all(np.abs(ratio / 10 ** (-snr / 20) - 1) < 0.1), ratio
        # white: no correlation between neighbouring samples
        for o in range(2):
            for i in range(2):
                c = np.corrcoef(noise[o, i, 1:], noise[o, i, :-1])[0, 1]
                assert abs(c) < 0.1


def test_measured_style_seed_reproduces():
    M, K = TWO_DOF
    a, _ = measured_style_irf(M, K, None, None, 8000.0, 0.05, snr_db=30.0, seed=11)
    b, _ = measured_style_irf(M, K, None, None, 8000.0, 0.05, snr_db=30.0, seed=11)
    c, _ = measured_style_irf(M, K, None, None, 8000.0, 0.05, snr_db=30.0, seed=12)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)


def test_measured_style_lowpass_removes_the_high_mode():
    """Modes at ~50 Hz and ~2 kHz; a 500 Hz 4th-order Butterworth attenuates 2 kHz by
    (2000/500)^4 = 256, and passes 50 Hz nearly unchanged."""
    M, K = TWO_DOF
    w, _ = normal_modes(M, K)
    f_modes = w / (2 * np.pi)
    assert f_modes[0] < 60 and 1800 < f_modes[1] < 2500
    rate = 16000.0
    raw, _ = measured_style_irf(M, K, [1], [1], rate, 1.0, snr_db=None)
    lp, made = measured_style_irf(M, K, [1], [1], rate, 1.0, snr_db=None, lowpass_hz=500.0)
    assert made["lowpass_hz"] == 500.0
    freqs = np.fft.rfftfreq(raw.shape[-1], 1 / rate)
    window = np.hanning(raw.shape[-1])
    spec = lambda h: np.abs(np.fft.rfft(h[0, 0] * window))  # noqa: E731
    band = lambda f0: np.abs(freqs - f0) < 30  # noqa: E731
    high_raw, high_lp = spec(raw)[band(f_modes[1])].max(), spec(lp)[band(f_modes[1])].max()
    low_raw, low_lp = spec(raw)[band(f_modes[0])].max(), spec(lp)[band(f_modes[0])].max()
    assert high_lp < high_raw / 100
    assert low_lp == pytest.approx(low_raw, rel=0.05)
    # the filter is causal: nothing before the impulse
    assert lp[0, 0, 0] == 0.0


def test_measured_style_rejects_bad_rate():
    with pytest.raises(ValueError, match="rate"):
        measured_style_irf(*TWO_DOF, None, None, 0.0, 0.1)
    with pytest.raises(ValueError, match="record_length"):
        measured_style_irf(*TWO_DOF, None, None, 1000.0, -1.0)
