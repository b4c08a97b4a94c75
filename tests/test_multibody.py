"""Multibody scenes with the stepper: joints, rigid bodies, point masses, gravity, dead centres.

Every check is against an independent solution: the rigid slider-crank's one-DOF energy
equation (design notes section 4), hand mechanics of the dead centre, the classic double
pendulum's Lagrange equations, and momentum balance from recorded point accelerations.
Body files are generated once per module from the FE model (offline side, DOLFINx).
"""
import dataclasses

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fibs.examples import paper_slider_crank
from slider_crank_rigid import L_AB, M_COUPLER, M_CRANK, M_SLIDER, OMEGA0, R_OA  # data/reference
from slider_crank_rigid import exact_crank as _exact_crank
from slider_crank_rigid import inertia_J as _inertia_J
from slider_crank_rigid import slider_x as _slider_x
from fibs.presets import PAPER_COUPLER
from stepper.model.bodies import FloatingBody, PointMass, rigid_body
from stepper.solve.integrator import DirectCoordinates, Problem
from stepper.model.joints import AngleDriver, BodyPoint, PointOnLine, Revolute
from fibs.metrics import r_squared
from stepper.solve.newmark import Newmark
from stepper.io.results import PointSensor
from stepper.simulate import simulate

# Paper 4.2's geometry and the rigid mechanism's exact solution: data/reference/slider_crank_rigid.py
G = 9.81

# Extra sensors for independent constraint checks: both ends of each joint.
JOINT_SENSORS = [PointSensor("crank_O", "crank", (0.0, 0.0)), PointSensor("crank_A", "crank", (R_OA, 0.0)),
                 PointSensor("coupler_A", "coupler", (0.0, 0.0)), PointSensor("coupler_B", "coupler", (L_AB, 0.0))]


# --- independent references ---------------------------------------------------------------

def _double_pendulum(times, m1, l1, m2, l2, th1, th2):
    """Two uniform rods, absolute angles from +X, gravity -Y: Lagrange's equations."""
    I1, I2 = m1 * l1**2 / 12, m2 * l2**2 / 12
    k = m2 * l1 * l2 / 2

    def rhs(t, y):
        a, b, da, db = y
        M = np.array([[m1 * l1**2 / 4 + I1 + m2 * l1**2, k * np.cos(a - b)],
                      [k * np.cos(a - b), m2 * l2**2 / 4 + I2]])
        f = np.array([-k * np.sin(a - b) * db**2 - G * l1 * (m1 / 2 + m2) * np.cos(a),
                      k * np.sin(a - b) * da**2 - G * m2 * l2 / 2 * np.cos(b)])
        return [da, db, *np.linalg.solve(M, f)]

    sol = solve_ivp(rhs, (0.0, times[-1]), [th1, th2, 0.0, 0.0], t_eval=times, method="DOP853",
                    rtol=1e-12, atol=1e-12)
    return sol.y[0], sol.y[1]


# --- helpers ----------------------------------------------------------------------------------


def _run_crank(body, method, dt, duration, rigid=False):
    ex = paper_slider_crank(body, method, dt, duration, rigid_coupler=rigid)
    return simulate(ex.problem, Newmark(dt), duration, ex.sensors + JOINT_SENSORS, method, show_progress=False)


def _positions(out, name):
    return out.recorder.point(name)["position"]


def _joint_gaps(out):
    """Constraint residuals recomputed from recorded point positions (m), per step."""
    pos = {n: _positions(out, n) for n in ("crank_O", "crank_A", "coupler_A", "coupler_B", "slider")}
    return {"O": np.abs(pos["crank_O"]).max(axis=1),
            "A": np.abs(pos["crank_A"] - pos["coupler_A"]).max(axis=1),
            "B": np.abs(pos["coupler_B"] - pos["slider"]).max(axis=1),
            "guide": np.abs(pos["slider"][:, 1])}


# --- 1. rigid slider-crank against the exact one-DOF solution ---------------------------------

@pytest.fixture(scope="module")
def rigid_crank():
    """dt = 1e-4 s over 1 s: 2.7 revolutions (the exact period is 0.3654 s), five dead centres."""
    return _run_crank(None, "ffr", 1e-4, 1.0, rigid=True)


def test_rigid_crank_follows_the_energy_solution(rigid_crank):
    out = rigid_crank
    t = out.recorder.arrays()["time"]
    theta, rate = _exact_crank(t)
    crank = out.recorder.angle("crank")
    assert theta[-1] > 5 * np.pi  # passes theta = 0 and pi five times
    assert np.max(np.abs(crank["angle"] - theta)) < 1e-4
    assert np.max(np.abs(crank["angular_velocity"] - rate)) < 3e-3  # rad/s; 1.1e-3 measured
    # the initial energy is the hand value J(0) omega^2 / 2
    E = out.recorder.arrays()["total"]
    assert abs(E[0] - _inertia_J(0.0) * OMEGA0**2 / 2) < 1e-12 * E[0]


def test_rigid_crank_is_second_order(rigid_crank):
    """Halving dt divides the crank-angle error by about four (Newmark's O(dt^2))."""
    T = 0.3
    coarse = _run_crank(None, "ffr", 2e-4, T, rigid=True)
    errors = []
    for out in (coarse, rigid_crank):
        t = out.recorder.arrays()["time"]
        keep = t <= T + 1e-12
        theta, _ = _exact_crank(t[keep])
        errors.append(np.max(np.abs(out.recorder.angle("crank")["angle"][keep] - theta)))
    assert 3.5 < errors[0] / errors[1] < 4.5


def test_rigid_crank_constraints_and_slider(rigid_crank):
    out = rigid_crank
    assert out.stats["max_constraint_violation"] < 1e-10
    for name, gap in _joint_gaps(out).items():
        assert np.max(gap) < 1e-10, name
    A, B = _positions(out, "crank_A"), _positions(out, "slider")
    assert np.max(np.abs(np.hypot(*(B - A).T) - L_AB)) < 1e-10  # the rigid coupler's length
    assert np.max(np.abs(np.hypot(*A.T) - R_OA)) < 1e-10
    x = B[:, 0]
    assert np.all((x >= L_AB - R_OA - 1e-12) & (x <= L_AB + R_OA + 1e-12))
    theta = out.recorder.angle("crank")["angle"]
    assert np.max(np.abs(x - _slider_x(theta))) < 1e-9
    assert x.min() < L_AB - R_OA + 1e-6 and x.max() > L_AB + R_OA - 1e-9  # it reaches both ends


def test_rigid_crank_energy_over_a_revolution():
    """dt = 2.5e-5 s over one revolution (the exact period is 0.3654 s), through both dead centres
    theta = 0 and pi. J(theta) varies by a factor of 3.3 on the way; the energy stays to 1e-6."""
    out = _run_crank(None, "ffr", 2.5e-5, 0.37, rigid=True)
    E = out.recorder.arrays()["total"]
    assert out.recorder.angle("crank")["angle"][-1] > 2 * np.pi
    assert np.ptp(E) / E[0] < 1e-6


def test_rigid_crank_reactions_at_the_dead_centre(rigid_crank):
    """At t = 0: theta = 0, crank at omega, slider at rest. J'(0) = 0, so theta'' = phi'' = 0 and
    every acceleration is along X: a_crank_G = -w^2 r/2, a_A = -w^2 r, a_B = -w^2 (r + r^2/l),
    a_coupler_G = (a_A + a_B) / 2. Newton's second law body by body gives all joint forces."""
    w2, r, l = OMEGA0**2, R_OA, L_AB
    a_B = -w2 * (r + r**2 / l)
    a_couplerG = (-w2 * r + a_B) / 2
    F_B = -M_SLIDER * a_B  # on the coupler at B (the joint's first body), from the slider
    F_A = -(M_COUPLER * a_couplerG - F_B)  # on the crank at A, from the coupler
    R_O = M_CRANK * (-w2 * r / 2) - F_A  # on the crank at O, from the ground
    reaction = {k: v[0] for k, v in rigid_crank.recorder.reactions.items()}
    tol = 1e-9 * abs(R_O)
    assert np.allclose(reaction["O"], [R_O, 0.0], atol=tol, rtol=0)
    assert np.allclose(reaction["A"], [F_A, 0.0], atol=tol, rtol=0)
    assert np.allclose(reaction["B"], [F_B, 0.0], atol=tol, rtol=0)
    assert abs(reaction["slider_guide"][0]) < tol
    assert abs(R_O - (-14.08)) < 0.01  # the hand number: 0.02253 kg m * 625 / s^2


# --- 2. flexible slider-crank: floating IBS against FFR, and the dead-centre reactions --------

@pytest.fixture(scope="module")
def coupler_full(make_body_file):
    """The paper's coupler on 8 elements (24 elastic dofs), full IRFs at dt = 1e-4 s over 0.1 s."""
    spec = dataclasses.replace(PAPER_COUPLER, elements=8)
    return make_body_file("coupler8", spec, 1e-4, 0.1, irf_sets=("full",))


def _node_sensors(body):
    return [PointSensor(f"node{j}", "coupler", (x, 0.0)) for j, x in enumerate(np.sort(body.node_coords[:, 0]))]


@pytest.fixture(scope="module")
def flexible_cranks(coupler_full):
    dt, T = 1e-4, 0.1
    runs = {}
    for method, history in (("ffr", "partitioned"), ("ibs", "partitioned"), ("ibs", "recursive")):
        ex = paper_slider_crank(coupler_full, method, dt, T, history=history)
        sensors = ex.sensors + JOINT_SENSORS + [PointSensor("crank_G", "crank", (R_OA / 2, 0.0))]
        runs[method if history == "partitioned" else "ibs-recursive"] = simulate(
            ex.problem, Newmark(dt), T, sensors + _node_sensors(coupler_full), method, show_progress=False)
    return runs


@pytest.mark.dolfinx
@pytest.mark.parametrize("ibs_run", ["ibs", "ibs-recursive"])
def test_flexible_crank_ibs_equals_ffr(flexible_cranks, ibs_run):
    """Design notes section 3: full-DOF floating IBS is FFR to the Newton tolerance, in a mechanism
    too; through the IRFs or their exact realization (recursive history)."""
    ffr, ibs = flexible_cranks["ffr"], flexible_cranks[ibs_run]
    assert ffr.complete and ibs.complete
    w = [out.recorder.angle("crank")["angular_velocity"] for out in (ffr, ibs)]
    assert r_squared(*w) >= 0.999999
    d = [out.recorder.point("coupler_mid")["deflection"] for out in (ffr, ibs)]
    assert np.max(np.abs(d[0])) > 1e-5  # the coupler does bend (the check below is not vacuous)
    assert np.max(np.abs(d[0] - d[1])) < 1e-9
    R = [np.asarray(out.recorder.reactions["O"]) for out in (ffr, ibs)]
    assert np.max(np.abs(R[0] - R[1])) < 1e-7 * np.max(np.abs(R[0]))
    for out in (ffr, ibs):
        assert out.stats["max_constraint_violation"] < 1e-10
        for name, gap in _joint_gaps(out).items():
            assert np.max(gap) < 1e-10, name


@pytest.mark.dolfinx
def test_flexible_crank_reactions_balance_momentum(flexible_cranks, coupler_full):
    """At t = 0 (q_f = 0, crank at 25 rad/s, slider at rest): the external forces (ground at O,
    guide normal on the slider) equal sum m a_G. The coupler's is rho A times the trapezoid sum
    of its nodal accelerations: exact for linear elements with consistent mass."""
    out = flexible_cranks["ffr"]
    x = np.sort(coupler_full.node_coords[:, 0])
    weights = np.zeros_like(x)
    weights[:-1] += np.diff(x) / 2
    weights[1:] += np.diff(x) / 2
    rhoA = M_COUPLER / L_AB
    acc = lambda name: out.recorder.point(name)["acceleration"]  # noqa: E731
    coupler = rhoA * sum(w * acc(f"node{j}") for j, w in enumerate(weights))
    inertia = M_CRANK * acc("crank_G") + coupler + M_SLIDER * acc("slider")
    guide = np.asarray(out.recorder.reactions["slider_guide"])[:, 0]  # along the line's normal, +Y
    external = np.asarray(out.recorder.reactions["O"]) + np.outer(guide, [0.0, 1.0])
    scale = np.max(np.abs(external[0]))
    assert np.max(np.abs(external[0] - inertia[0])) < 1e-9 * scale
    assert scale > 1.0  # -1.79 N: far from the rigid coupler's -14.08 N, since the undeformed coupler
    # carries no force yet: its far end (and the slider) do not feel the crank at t = 0
    # Later the reactions are the Newton solve's multipliers while the recorded accelerations are
    # projected (step_kernel._project_rates): the balance then holds to O(dt), 0.22 % of the peak at dt = 1e-4 s.
    assert np.max(np.abs(external - inertia)) < 5e-3 * np.max(np.abs(external))


# --- 3. long run through many dead centres ----------------------------------------------------

LONG_DT, LONG_T = 2e-4, 3.0


@pytest.fixture(scope="module")
def coupler_reduced(make_body_file):
    """The coupler on 8 elements, k = 5 Lagrange reduction (7 dofs), its IRFs at 2e-4 s over 3 s."""
    spec = dataclasses.replace(PAPER_COUPLER, elements=8)
    return make_body_file("coupler8_k5", spec, LONG_DT, LONG_T, reduce_k=5, irf_sets=("reduction",))


@pytest.mark.dolfinx
def test_flexible_crank_long_run_through_dead_centres(coupler_reduced):
    out = _run_crank(coupler_reduced, "ibs-reduced", LONG_DT, LONG_T)
    assert out.complete and out.stats["steps"] == round(LONG_T / LONG_DT)
    assert out.stats["mean_iterations"] < 4
    assert out.stats["max_constraint_violation"] < 1e-10
    for name, gap in _joint_gaps(out).items():
        assert np.max(gap) < 1e-10, name
    a = out.recorder.arrays()
    assert np.all(np.isfinite(a["total"]))
    assert np.ptp(a["total"]) / a["total"][0] < 1e-3  # no work in or out: bounded, no growth
    crank = out.recorder.angle("crank")
    assert np.min(crank["angular_velocity"]) > 0  # never stalls at a dead centre
    assert crank["angle"][-1] > 15 * np.pi  # through theta = k pi at least 15 times
    # A stiff coupler (first frequency 134 Hz against a 2.7 Hz crank) stays close to the rigid
    # mechanism: 0.0096 rad apart after 3 s, against 51.5 rad turned.
    theta, _ = _exact_crank(a["time"])
    assert np.max(np.abs(crank["angle"] - theta)) < 0.03
    x = _positions(out, "slider")[:, 0]
    assert L_AB - R_OA - 1e-3 < x.min() and x.max() < L_AB + R_OA + 1e-3


# --- 4. double pendulum under gravity ---------------------------------------------------------

L_LINK = 0.3


def _pendulum(link2, dt, T):
    """link1: rigid rod pinned to the ground at its origin; link2 pinned to link1's end by its end a.
    Both start at rest along +X (theta = 0): potential energy 0, total energy 0."""
    link1 = rigid_body("link1", M_COUPLER, M_COUPLER * L_LINK**2 / 12, centre=(L_LINK / 2, 0.0), gravity=(0.0, -G))
    joints = [Revolute("O", BodyPoint("link1", (0.0, 0.0))),
              Revolute("J", BodyPoint("link1", (L_LINK, 0.0)), BodyPoint("link2", (0.0, 0.0)))]
    problem = Problem([link1, link2], [DirectCoordinates(link1), DirectCoordinates(link2)], joints)
    sensors = [PointSensor("link1_end", "link1", (L_LINK, 0.0)), PointSensor("link2_a", "link2", (0.0, 0.0)),
               PointSensor("link1_O", "link1", (0.0, 0.0))]
    return simulate(problem, Newmark(dt), T, sensors, "ffr", show_progress=False)


def _rigid_link2():
    return rigid_body("link2", M_COUPLER, M_COUPLER * L_LINK**2 / 12, centre=(L_LINK / 2, 0.0), R0=(L_LINK, 0.0),
                      gravity=(0.0, -G))


def _pendulum_gaps(out):
    p = {n: _positions(out, n) for n in ("link1_end", "link2_a", "link1_O")}
    return max(np.max(np.abs(p["link1_O"])), np.max(np.abs(p["link1_end"] - p["link2_a"])))


def test_rigid_double_pendulum_against_lagrange():
    out = _pendulum(_rigid_link2(), 5e-4, 1.0)
    t = out.recorder.arrays()["time"]
    th1, th2 = _double_pendulum(t, M_COUPLER, L_LINK, M_COUPLER, L_LINK, 0.0, 0.0)
    assert np.ptp(th1) > 1.0 and np.ptp(th2) > 1.0  # a large swing, not the linear regime
    assert np.max(np.abs(out.recorder.angle("link1")["angle"] - th1)) < 1e-4
    assert np.max(np.abs(out.recorder.angle("link2")["angle"] - th2)) < 1e-4
    assert out.stats["max_constraint_violation"] < 1e-10 and _pendulum_gaps(out) < 1e-10


@pytest.mark.dolfinx
def test_flexible_double_pendulum_energy(coupler_full):
    """Newmark's average acceleration rule conserves energy exactly only for linear systems; on this
    one the energy error is O(dt^2): 1.3e-5 of the peak kinetic energy at dt = 1e-3 s, 4x less at
    half the step. Gravity does work on both links; strain energy is part of the balance."""
    drift = []
    for dt in (1e-3, 5e-4):
        link2 = FloatingBody("link2", coupler_full, coupler_full.coordinates("full"), R0=(L_LINK, 0.0),
                             gravity=(0.0, -G))
        out = _pendulum(link2, dt, 1.0)
        assert out.complete and out.stats["max_constraint_violation"] < 1e-10 and _pendulum_gaps(out) < 1e-10
        a = out.recorder.arrays()
        assert abs(a["total"][0]) < 1e-15  # at rest along the X axis: no energy
        drift.append(np.max(np.abs(a["total"])) / np.max(a["kinetic"]))
    # a stiff link (first frequency 134 Hz) swings nearly like the rigid one: 0.4 and 0.7 mrad apart
    th1, th2 = _double_pendulum(a["time"], M_COUPLER, L_LINK, M_COUPLER, L_LINK, 0.0, 0.0)
    assert np.max(np.abs(out.recorder.angle("link1")["angle"] - th1)) < 5e-3
    assert np.max(np.abs(out.recorder.angle("link2")["angle"] - th2)) < 5e-3
    assert drift[0] < 5e-5
    assert 3.5 < drift[0] / drift[1] < 4.5


# --- a driven crank: zero degrees of freedom, so the kinematics are exact at any step ---------

def test_driven_crank_kinematics_are_exact():
    """theta = w t + a t^2 / 2 prescribed (AngleDriver): positions, velocities and accelerations
    of the slider follow from the constraints alone (index-3 positions, projected rates), so
    even dt = 1 ms reproduces them to round-off, through both dead centres."""
    w, alpha = OMEGA0, 60.0
    bodies, coords, joints = _crank_parts()
    joints.append(AngleDriver("drive", "crank", lambda t: w * t + alpha * t**2 / 2, lambda t: w + alpha * t,
                              lambda t: alpha))
    out = simulate(Problem(bodies, coords, joints), Newmark(1e-3), 0.4, [PointSensor("slider", "slider")],
                   show_progress=False)
    t = out.recorder.arrays()["time"]
    th, dth = w * t + alpha * t**2 / 2, w + alpha * t
    assert th[-1] > 2 * np.pi
    r, l = R_OA, L_AB
    s, c = np.sin(th), np.cos(th)
    root = np.sqrt(l**2 - r**2 * s**2)
    dx = -r * s - r**2 * s * c / root  # dx_B / dtheta
    ddx = -r * c - r**2 * (c**2 - s**2) / root - r**4 * s**2 * c**2 / root**3
    slider = out.recorder.point("slider")
    assert np.max(np.abs(out.recorder.angle("crank")["angle"] - th)) < 1e-12
    assert np.max(np.abs(slider["position"][:, 0] - _slider_x(th))) < 1e-12
    assert np.max(np.abs(slider["velocity"][:, 0] - dx * dth)) < 1e-9
    a_exact = ddx * dth**2 + dx * alpha  # up to 360 m/s^2; the projection's dC_Q/dt is a central
    # difference, good to ~1e-8 relative (2.3e-6 m/s^2 measured)
    assert np.max(np.abs(slider["acceleration"][:, 0] - a_exact)) < 1e-7 * np.max(np.abs(a_exact))
    assert np.max(np.abs(slider["position"][:, 1])) < 1e-12


# --- 5. bad input -----------------------------------------------------------------------------

def _crank_parts(slider_R0=(R_OA + L_AB, 0.0), slider_dR0=(0.0, 0.0)):
    crank = rigid_body("crank", M_CRANK, M_CRANK * R_OA**2 / 12, centre=(R_OA / 2, 0.0), dtheta0=OMEGA0)
    coupler = rigid_body("coupler", M_COUPLER, M_COUPLER * L_AB**2 / 12, centre=(L_AB / 2, 0.0), R0=(R_OA, 0.0))
    slider = PointMass("slider", M_SLIDER, R0=slider_R0, dR0=slider_dR0)
    joints = [Revolute("O", BodyPoint("crank", (0.0, 0.0)), ground=(0.0, 0.0)),
              Revolute("A", BodyPoint("crank", (R_OA, 0.0)), BodyPoint("coupler", (0.0, 0.0))),
              Revolute("B", BodyPoint("coupler", (L_AB, 0.0)), BodyPoint("slider")),
              PointOnLine("slider_guide", BodyPoint("slider"))]
    bodies = [crank, coupler, slider]
    return bodies, [DirectCoordinates(b) for b in bodies], joints


def test_joint_naming_an_unknown_body():
    bodies, coords, joints = _crank_parts()
    joints[2] = Revolute("B", BodyPoint("coupler", (L_AB, 0.0)), BodyPoint("slidr"))
    with pytest.raises(ValueError, match="'B'.*unknown body 'slidr'"):
        Problem(bodies, coords, joints)
    bodies, coords, joints = _crank_parts()
    problem = Problem(bodies, coords, joints, independent_velocities=(("crnk", 2),))
    with pytest.raises(ValueError, match="unknown body 'crnk' in independent velocities"):
        simulate(problem, Newmark(1e-4), 1e-3, show_progress=False)


def test_incompatible_initial_velocities():
    """At the dead centre the slider must be at rest: prescribing 1 m/s for it besides the crank's
    rate contradicts the joints."""
    bodies, coords, joints = _crank_parts(slider_dR0=(1.0, 0.0))
    problem = Problem(bodies, coords, joints, independent_velocities=(("crank", 2), ("slider", 0)))
    with pytest.raises(ValueError, match="incompatible with the joints"):
        simulate(problem, Newmark(1e-4), 1e-3, show_progress=False)
    # the same with the slider at rest is consistent
    bodies, coords, joints = _crank_parts()
    problem = Problem(bodies, coords, joints, independent_velocities=(("crank", 2), ("slider", 0)))
    assert simulate(problem, Newmark(1e-4), 1e-3, show_progress=False).complete


def test_inconsistent_initial_positions_are_projected():
    bodies, coords, joints = _crank_parts(slider_R0=(R_OA + L_AB + 2e-3, 1e-3))
    problem = Problem(bodies, coords, joints, independent_velocities=(("crank", 2),))
    sensors = [PointSensor("crank_O", "crank"), PointSensor("crank_A", "crank", (R_OA, 0.0)),
               PointSensor("coupler_A", "coupler"), PointSensor("coupler_B", "coupler", (L_AB, 0.0)),
               PointSensor("slider", "slider")]
    with pytest.warns(UserWarning, match=r"violated the joints by 2\.000e-03 m; projected"):
        out = simulate(problem, Newmark(1e-4), 0.01, sensors, show_progress=False)
    assert out.complete and out.stats["max_constraint_violation"] < 1e-10
    for name, gap in _joint_gaps(out).items():
        assert np.max(gap) < 1e-10, name
    A, B = _positions(out, "crank_A"), _positions(out, "slider")
    assert np.max(np.abs(np.hypot(*(B - A).T) - L_AB)) < 1e-10
    # the crank's rate is kept (independent); the dependent velocities follow the projected joints
    assert abs(out.recorder.angle("crank")["angular_velocity"][0] - OMEGA0) < 1e-12
    assert np.max(np.abs(out.recorder.point("slider")["velocity"][:, 1])) < 1e-9


def test_a_mean_axis_coupler_moves_the_slider_crank_as_the_pinned_roller_one(tmp_path, monkeypatch):
    """The mean-axis frame holds no point of the coupler, so its joints act on elastic
    displacements too: the same mechanism in two floating frames gives the same motion
    (crank angle, mid-span deflection) to the frames' second-order difference."""
    import json
    import tomllib
    from pathlib import Path

    from fibs.body_sources import scene_generator
    from stepper.scene.parse import build, parse_scene

    monkeypatch.setenv("FIBS_CACHE", str(tmp_path / "cache"))
    path = Path(__file__).parent.parent / "data" / "scenes" / "paper-slider-crank.toml"
    raw = tomllib.loads(path.read_text())
    raw["solver"].update({"method": "ffr", "duration": 0.25})
    coupler = next(b for b in raw["bodies"] if b["name"] == "coupler")
    runs = {}
    for kind in ("pinned-roller", "mean-axis"):
        coupler["generate"]["reference_conditions"] = kind
        scene = parse_scene(json.loads(json.dumps(raw)), path, scene_generator)
        problem, sensors = build(scene)
        runs[kind] = simulate(problem, scene.newmark, 0.25, sensors, show_progress=False).recorder
    angle = [r.angle("crank")["angle"] for r in runs.values()]
    deflection = [r.point("coupler_mid")["deflection"] for r in runs.values()]
    assert abs(angle[1][-1] - angle[0][-1]) < 1e-4 and np.ptp(angle[0]) > 1.0
    assert r_squared(deflection[1], deflection[0]) >= 0.9999


@pytest.mark.dolfinx
def test_constraint_acceleration_rhs_is_the_jacobian_rate(coupler_full):
    """tau = -C_tt - (dC_Q/dt) Qdot (Eq. 26), evaluated analytically from the points'
    accelerations at Qdd = 0, equals the central difference of C_Q along Qdot at a random state
    of the flexible slider-crank: revolutes to ground and between bodies, the slider's
    point-on-line, the driver; a flexible coupler (rotation and deformation terms) and a rigid crank."""
    problem = paper_slider_crank(coupler_full, "ffr", 1e-4, 0.01).problem
    rng = np.random.default_rng(7)
    Q, dQ = rng.standard_normal(problem.n), 20 * rng.standard_normal(problem.n)
    h, t = 1e-5, 0.003
    rate = (problem.constraint_jacobian(t, Q + h * dQ) - problem.constraint_jacobian(t, Q - h * dQ)) / (2 * h)
    expected = -problem.constraint_time_derivatives(t)[1] - rate @ dQ
    tau = problem.constraint_acceleration_rhs(t, Q, dQ)
    err = np.max(np.abs(tau - expected)) / np.max(np.abs(expected))
    assert err <= 1e-7, err  # central difference: 8e-9 measured (its truncation, (h |dQ|)^2)
    assert np.max(np.abs(rate @ dQ)) > 1.0  # the rate terms are there to be checked (m/s^2)
