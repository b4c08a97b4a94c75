"""Paper example 4.1 with the stepper: IBS against FFR, physics, the rigid limit, hard cases.

Body files are generated once per module from the FE model (offline side, DOLFINx).
"""
import dataclasses

import h5py
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fibs.examples import paper_beam
from fibs.presets import PAPER_BEAM
import stepper.solve.integrator as integrator
from stepper.solve.integrator import NewtonFailure, NewtonSettings
from fibs.metrics import r_squared
from stepper.solve.newmark import Newmark
from stepper.simulate import simulate

pytestmark = pytest.mark.dolfinx



@pytest.fixture(scope="module")
def beam_full(make_body_file):
    """The paper's 41-element beam with its full 123-dof IRFs over 0.1 s."""
    return make_body_file("beam_full", PAPER_BEAM, 1e-4, 0.1)


@pytest.fixture(scope="module")
def beam_reduced(make_body_file):
    """The paper's beam with the k = 5 reduction's IRFs over 0.8 s (no full IRFs)."""
    return make_body_file("beam_k5", PAPER_BEAM, 1e-4, 0.8, reduce_k=5, irf_sets=("reduction",))


def _run(body, method, dt, duration, scale=1.0, conserve_momenta=True, history="partitioned", **kw):
    ex = paper_beam(body, method, dt, duration, scale, history)
    ex.problem.conserve_momenta = conserve_momenta
    out = simulate(ex.problem, Newmark(dt), duration, ex.sensors, method, show_progress=False,
                   configuration_times=(0.0, duration), **kw)
    return out


def _tip(out, key):
    return out.recorder.point("tip")[key][:, 1]


def test_ibs_reproduces_ffr(beam_full):
    """Design notes section 3: with Newmark-consistent IRFs floating IBS is FFR to round-off."""
    ffr, ibs = _run(beam_full, "ffr", 1e-4, 0.1), _run(beam_full, "ibs", 1e-4, 0.1)
    for key in ("velocity", "acceleration"):
        assert r_squared(_tip(ffr, key), _tip(ibs, key)) >= 0.999999
    assert np.allclose(ffr.recorder.arrays()["total"], ibs.recorder.arrays()["total"], rtol=1e-8)


def test_recursive_ibs_reproduces_ffr_beyond_the_stored_irf(beam_full):
    """The exact realization of the Newmark IRFs (stepper.solve.realization) couples like the IRFs
    themselves, and for any duration: twice the 0.1 s the body file's IRFs cover."""
    ffr, ibs = _run(beam_full, "ffr", 1e-4, 0.2), _run(beam_full, "ibs", 1e-4, 0.2, history="recursive")
    for key in ("velocity", "acceleration"):
        assert r_squared(_tip(ffr, key), _tip(ibs, key)) >= 0.999999
    with pytest.raises(ValueError, match=r'covers 0.1 s, the run 0.2 s.*solver.history = "recursive"'):
        _run(beam_full, "ibs", 1e-4, 0.2)  # the stored IRFs alone cannot, and the fix names the realization


def test_a_long_run_through_the_default_history_keeps_the_acceleration_of_ffr(make_body_file):
    """A hard case for Eq. 19's rate recursion, which recovers the elastic acceleration from the
    convolved q and carries any round-off of q forward at the Nyquist frequency: 16,000 steps of
    the beam clamped at its frame in 8 modes. Through the exact realization (the default history)
    ibs-reduced keeps the acceleration of ffr-reduced on the same model; convolving the stored
    IRFs, whose sum over all past steps cancels many terms, left R²(A) 0.72 here (0.978 for the
    same model's body file in the fronts, docs/accuracy.md): round-off, grown.

    R²(A) of two paths measures their round-off, amplified: Eq. 19 turns a difference dq of the
    coordinates (the Newton stops, the model's last digits) into 4 dq / dt^2 of acceleration and
    carries it undamped at the Nyquist frequency over the 16,000 steps. Measured 1 - 1.1e-6 (Intel
    Xeon), 1 - 2.6e-5 (AMD EPYC), 1 - 3.2e-5 (EPYC, the body generated with one BLAS thread),
    1 - 4e-7 (EPYC, Newton at 1e-14 m): the bound keeps a factor 6 over the worst of these and
    stays far from the FFT sum's 0.72."""
    spec = dataclasses.replace(PAPER_BEAM, reference_conditions="clamped", basis="modal")
    body = make_body_file("beam_clamped_modal8", spec, 5e-5, 0.8, reduce_k=8, irf_sets=("reduction",))
    ffr, ibs = _run(body, "ffr-reduced", 5e-5, 0.8), _run(body, "ibs-reduced", 5e-5, 0.8, history="auto")
    assert r_squared(_tip(ffr, "velocity"), _tip(ibs, "velocity")) >= 1 - 1e-10  # 1 - 2e-14 measured
    assert r_squared(_tip(ffr, "acceleration"), _tip(ibs, "acceleration")) >= 1 - 2e-4


def test_reduced_ibs_reproduces_reduced_ffr(beam_reduced):
    """The reduction is the only approximation: ibs-reduced equals ffr on the same coordinates."""
    a, b = _run(beam_reduced, "ffr-reduced", 1e-4, 0.8), _run(beam_reduced, "ibs-reduced", 1e-4, 0.8)
    for key in ("velocity", "acceleration"):
        assert r_squared(_tip(a, key), _tip(b, key)) >= 0.999999


@pytest.fixture(scope="module")
def ffr_paper(beam_reduced):
    """FFR over the paper's 0.8 s at dt = 2e-4 s (the physics checks below)."""
    return _run(beam_reduced, "ffr", 2e-4, 0.8)


def test_momenta_after_the_pulse(ffr_paper):
    """Linear momentum = Eq. 29's impulse (0.1 N s along Y); angular momentum about the origin
    = the angular impulse of the tip force, integrated here from the recorded tip path;
    both constant after the pulse."""
    a = ffr_paper.recorder.arrays()
    t, after = a["time"], a["time"] > 0.02 + 1e-9
    p = a["linear"][after]
    assert np.max(np.abs(p[:, 1] - 0.1)) < 1e-12 and np.max(np.abs(p[:, 0])) < 1e-12
    force = np.interp(t, [0.0, 0.01, 0.02], [0.0, 10.0, 0.0], right=0.0)
    torque = ffr_paper.recorder.point("tip")["position"][:, 0] * force  # r x (0, F)
    impulse = np.sum((torque[1:] + torque[:-1]) / 2 * np.diff(t))
    L = a["angular"][after]
    assert abs(L[0] - impulse) < 1e-10 * abs(impulse)
    assert np.ptp(L) / abs(L[0]) < 1e-12


def test_plain_newmark_momentum_error_is_second_order(beam_reduced):
    """Without the momentum projection, Newmark's rule conserves neither momentum on Eq. 12:
    the angular momentum's wobble shrinks as dt^2 (why the projection is on by default)."""
    wobble = []
    for dt in (4e-4, 2e-4):
        a = _run(beam_reduced, "ffr", dt, 0.3, conserve_momenta=False).recorder.arrays()
        L = a["angular"][a["time"] > 0.02 + 1e-9]
        wobble.append(np.ptp(L) / abs(L[0]))
    assert 3.2 < wobble[0] / wobble[1] < 4.8


def test_energy_and_length(ffr_paper, beam_reduced):
    a = ffr_paper.recorder.arrays()
    E = a["total"][a["time"] > 0.02 + 1e-9]
    assert np.ptp(E) / E[0] < 1e-6  # measured 1.5e-7 at dt = 2e-4 s (the issue asks for 1e-4)
    end = ffr_paper.recorder.configurations["beam"][1][-1]
    assert abs(np.hypot(*(end[-1] - end[0])) - 1.0) < 1e-3
    lin = _run(beam_reduced, "linear", 2e-4, 0.8).recorder.configurations["beam"][1][-1]
    assert np.hypot(*(lin[-1] - lin[0])) > 1.1  # the linear model "stretches" (paper Fig. 3)


def test_rigid_limit(make_body_file):
    """Stiffness x 1e4: the tip follows the rigid beam under the same pulse (solved independently)."""
    stiff = dataclasses.replace(PAPER_BEAM, E=PAPER_BEAM.E * 1e4, elements=11)
    body = make_body_file("stiff", stiff, 1e-4, 0.1, irf_sets=())
    out = _run(body, "ffr", 1e-4, 0.8)
    m, L = body.attrs["mass"], body.length
    I_cm = m * L**2 / 12 + stiff.rho * np.pi * stiff.radius**4 / 4 * L  # plus the sections' rotary inertia
    force = lambda t: 1000 * t if t <= 0.01 else (20 - 1000 * t if t <= 0.02 else 0.0)  # noqa: E731 - Eq. 29

    def rigid(t, y):  # y = [x_c, y_c, phi, vx, vy, omega]
        return [y[3], y[4], y[5], 0.0, force(t) / m, L / 2 * np.cos(y[2]) * force(t) / I_cm]

    t = out.recorder.arrays()["time"]
    sol = solve_ivp(rigid, (0, 0.8), [L / 2, 0, 0, 0, 0, 0], t_eval=t, rtol=1e-11, atol=1e-13, max_step=1e-3)
    tip = sol.y[:2] + L / 2 * np.array([np.cos(sol.y[2]), np.sin(sol.y[2])])
    assert np.max(np.abs(out.recorder.point("tip")["position"] - tip.T)) < 2e-5


@pytest.fixture(scope="module")
def beam_hard(make_body_file):
    """11 elements, dt = 4e-4 s (four times the paper's), IRFs over 4 s (five times)."""
    spec = dataclasses.replace(PAPER_BEAM, elements=11)
    return make_body_file("hard", spec, 4e-4, 4.0)


@pytest.mark.parametrize("method", ["ffr", "ibs"])
def test_hard_case_ten_times_pulse_long_run_large_step(beam_hard, method):
    out = _run(beam_hard, method, 4e-4, 4.0, scale=10.0)
    a = out.recorder.arrays()
    assert out.complete and np.all(np.isfinite(a["total"]))
    assert out.stats["mean_iterations"] < 4
    E = a["total"][a["time"] > 0.02 + 1e-9]
    assert np.ptp(E) / E[0] < 1e-2  # bounded: no growth over 4 s of spinning at ~27 rad/s
    assert np.max(np.abs(a["linear"][-1] - [0, 1.0])) < 1e-3  # ten times the impulse


def test_newton_failure_keeps_partial_result(beam_hard, tmp_path):
    path = tmp_path / "r.h5"
    with pytest.raises(NewtonFailure, match=r"step 1 \(t = 0.0004 s\).*residual norm"):
        _run(beam_hard, "ffr", 4e-4, 0.1, newton=NewtonSettings(max_iterations=1), out=path)
    with h5py.File(path) as f:
        assert not f.attrs["complete"] and "step 1" in f.attrs["error"]
        assert f["time"].shape == (1,)  # the initial state, nothing after the failed step


def test_linear_at_a_thousand_times_the_pulse_converges_with_the_default_tolerance(beam_hard):
    """The convergence threshold grows with the coordinates (round-off does): the linear model
    at 1000x the pulse (the beam moves ~40 m) runs, and its response is exactly 1000x."""
    small, large = (_run(beam_hard, "linear", 4e-4, 0.1, scale=s) for s in (1.0, 1000.0))
    assert large.complete and large.stats["mean_iterations"] <= 2.0
    tip_small, tip_large = (out.recorder.point("tip")["velocity"] for out in (small, large))
    assert np.abs(tip_large - 1000 * tip_small).max() <= 1e-9 * np.abs(tip_large).max()


def test_linear_steps_take_one_exact_newton_increment(beam_reduced):
    """The linear FE model's residual is affine in Q and Newton's frozen matrix c_a M + K is its
    exact Jacobian, so the stepper accepts each step's first increment: the equation of motion
    must then hold at every step to the solve's round-off, cond(c_a M + K) eps relative to its
    terms (measured 1.5e-9, and 2.0e-9 with a second, confirming iteration; cond 1.1e6)."""
    ex = paper_beam(beam_reduced, "linear", 1e-4, 0.05, 1.0, "partitioned")
    rows = []
    stats = integrator.run(ex.problem, Newmark(1e-4), 0.05, observe=lambda t, s: rows.append((t, s.copy())))
    assert stats["mean_iterations"] == 1.0
    body, n = ex.problem.bodies[0], ex.problem.n
    worst = 0.0
    for times, states in rows[1:]:
        for t, s in zip(times, states):
            Q, dQ, ddQ = s[:n], s[n:2 * n], s[2 * n:3 * n]
            scale = np.abs(body.M @ ddQ).max() + np.abs(body.K @ Q).max() + 1e-300
            worst = max(worst, np.abs(body.residual(t, Q, dQ, ddQ)).max() / scale)
    nm = Newmark(1e-4)
    assert worst < 50 * np.linalg.cond(nm.c_a * body.M + body.K) * np.finfo(float).eps, worst


def test_newton_failure_at_round_off_names_the_tolerance(beam_hard):
    """Increments that stall above an unreachable threshold point at the tolerance, not at dt."""
    with pytest.raises(NewtonFailure, match=r"stalled.*round-off.*newton_tolerance"):
        _run(beam_hard, "ffr", 4e-4, 0.1, newton=NewtonSettings(tolerance=0.0, relative=0.0))
