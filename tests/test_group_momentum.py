"""The momentum balance of a free group of jointed bodies (stepper.solve.spatial_step_kernel's
_balance_momenta, the groups of stepper.solve.spatial_integrator.balanced_groups): two rigid
bodies on a spherical joint with a spring-damper between them, tumbling free, no gravity. With
the balance the total linear and angular momentum (about the origin) keep their initial values to
round-off, and with a force on one body and a torque on the other they change by exactly the
loads' trapezoidal impulse; without it (solver.conserve_momenta = false) Newmark's rule moves them
by O(dt^2), so the tests fail if the group's correction is wrong or missing. Independent of the
momenta's own series: the centre of mass's velocity, from the bodies' recorded velocities at their
centres of mass, stays constant, its position moves uniformly more closely than without, and the
correction, a rigid velocity of the whole group, leaves the joint's velocity rows (the two bodies'
velocities at the joint's point) as Newmark leaves them. SI units."""
import copy

import numpy as np
import pytest

from stepper.scene.parse import build, parse_scene
from stepper.simulate import simulate
from stepper.solve.spatial_integrator import balanced_groups

MASSES, CENTRES = {"a": 3.0, "b": 2.0}, {"a": [0.3, 0.05, 0.0], "b": [0.4, 0.0, -0.05]}  # kg, body frame m
JOINT = {"a": [0.6, 0.0, 0.0], "b": [0.0, 0.0, 0.0]}  # m: the spherical joint's point on each body


FORCE, TORQUE = np.array([1.0, -2.0, 0.5]), np.array([0.0, 0.3, -0.2])  # N on a at LOADED, N m on b (inertial)
LOADED = [0.2, 0.1, 0.0]  # m, body a's frame


def scene(conserve=True, dt=2e-3, duration=2.0, ground=False, loaded=False):
    bodies = [{"name": "a", "kind": "rigid", "mass": MASSES["a"], "inertia": [0.1, 0.2, 0.25],
               "centre": CENTRES["a"], "velocity": [0.1, -0.2, 0.05], "angular_velocity": [0.5, 1.0, -2.0]},
              {"name": "b", "kind": "rigid", "mass": MASSES["b"], "inertia": [0.05, 0.08, 0.1],
               "centre": CENTRES["b"], "position": [0.6, 0.0, 0.0], "angular_velocity": [-1.0, 2.0, 0.5]}]
    joints = [{"name": "ball", "kind": "spherical", "i": {"body": "a", "point": JOINT["a"]},
               "j": {"body": "b", "point": JOINT["b"]}}]
    spring = {"name": "spring", "kind": "translational", "i": {"body": "a", "point": [0.0, 0.3, 0.0]},
              "j": {"body": "b", "point": [0.5, 0.2, 0.0]}, "stiffness": 200.0, "damping": 0.5, "length": 0.5}
    if ground:
        spring["i"] = {"point": [0.0, 0.3, 0.0]}
    sensors = [{"name": f"{k}_{what}", "body": k, "point": point}
               for k in "ab" for what, point in (("joint", JOINT[k]), ("centre", CENTRES[k]))]
    loads = [{"name": "push", "kind": "force", "body": "a", "point": LOADED, "direction": FORCE.tolist(),
              "magnitude": {"kind": "constant", "value": 1.0}},
             {"name": "twist", "kind": "torque", "body": "b", "point": [0.0, 0.0, 0.0], "axis": TORQUE.tolist(),
              "magnitude": {"kind": "constant", "value": 1.0}}] if loaded else []
    sensors.append({"name": "loaded", "body": "a", "point": LOADED})
    return {"units": "SI", "loads": loads, "effects": ["floating_frame", "centrifugal", "coriolis"],
            "solver": {"method": "ffr", "dt": dt, "duration": duration, "conserve_momenta": conserve},
            "bodies": bodies, "joints": joints, "elements": [spring], "sensors": sensors}


def run(raw):
    s = parse_scene(copy.deepcopy(raw), "tumbling.toml")
    problem, sensors = build(s)
    return simulate(problem, s.newmark, s.solver["duration"], sensors, show_progress=False), problem


@pytest.fixture(scope="module")
def runs():
    return {conserve: run(scene(conserve))[0] for conserve in (True, False)}


def drift(series):
    return np.abs(series - series[0]).max() / np.linalg.norm(series[0])


def test_the_two_bodies_are_one_balanced_group_unless_one_is_grounded():
    assert balanced_groups(run(scene(duration=0.01))[1]) == [[0, 1]]
    assert balanced_groups(run(scene(duration=0.01, ground=True))[1]) == []


def test_the_group_keeps_its_momenta(runs):
    """Total H about the origin and p: to round-off with the balance, O(dt^2) without it."""
    kept, free = (runs[c].recorder.arrays() for c in (True, False))
    assert drift(kept["angular"]) <= 1e-12 and drift(kept["linear"]) <= 1e-12
    assert drift(free["angular"]) >= 1e-6  # Newmark alone


def test_the_group_s_momenta_follow_the_applied_loads():
    """A force on one body and a torque on the other: p - p0 = F t and H - H0 the trapezoidal sum
    of r x F + T over the steps (r the force's point, recorded), to round-off with the balance (the
    loads' rates of both bodies summed); off by O(dt^2) without it."""
    error = {}
    for conserve in (True, False):
        a = (out := run(scene(conserve, loaded=True))[0]).recorder.arrays()
        t, r = a["time"], out.recorder.point("loaded")["position"]
        rate = np.cross(r, FORCE) + TORQUE
        impulse = np.concatenate([np.zeros((1, 3)), np.cumsum((rate[1:] + rate[:-1]) / 2 * np.diff(t)[:, None], axis=0)])
        error[conserve] = (np.abs(a["linear"] - a["linear"][0] - np.outer(t, FORCE)).max() / np.abs(a["linear"]).max(),
                           np.abs(a["angular"] - a["angular"][0] - impulse).max() / np.abs(a["angular"]).max())
    assert max(error[True]) <= 1e-12 and min(error[False]) >= 1e-6, error  # measured 3.8e-14 and 1.1e-2


def centre_of_mass(out, what):
    return sum(MASSES[k] * out.recorder.point(f"{k}_centre")[what] for k in "ab") / sum(MASSES.values())


def test_the_centre_of_mass_moves_uniformly(runs):
    """The centre of mass's velocity from the bodies' recorded velocities at their centres of mass
    (independent of the momenta's series): constant with the balance, not without. Its position,
    against uniform motion at that velocity: closer with the balance (the positions take Newmark's
    O(dt^2) from the accelerations either way)."""
    velocity = {c: centre_of_mass(runs[c], "velocity") for c in runs}
    assert drift(velocity[True]) <= 1e-12 and drift(velocity[False]) >= 1e-3
    off = {}
    for c, out in runs.items():
        t, x = out.recorder.arrays()["time"], centre_of_mass(out, "position")
        off[c] = np.abs(x - x[0] - np.outer(t, velocity[c][0])).max()
    assert off[True] <= 0.5 * off[False], off  # measured 6.0e-4 and 2.1e-3 m at dt 2 ms, 3.9e-5 and 3.1e-4 at 1 ms


def test_the_correction_keeps_the_joint_s_velocity_rows():
    """One step from the same state with and without the balance (the same positions: the
    correction changes the velocities only): the bodies' velocities at the spherical joint's point
    change, their difference (the joint's velocity rows) not, the correction being a rigid velocity
    of the whole group."""
    points = {}
    for c in (True, False):
        out = run(scene(c, duration=2e-3))[0]
        points[c] = [out.recorder.point(f"{k}_joint")["velocity"][-1] for k in "ab"]
    change = np.abs(points[True][0] - points[False][0]).max()
    assert change >= 1e-6, change
    assert np.abs((points[True][0] - points[True][1]) - (points[False][0] - points[False][1])).max() <= 1e-9 * change  # measured 2e-16 m/s of 1.8e-5


def test_point_masses_joined_to_a_free_body_are_in_its_group_s_balance():
    """A rigid block tumbling free with a point mass on a spherical joint at a body point (a force
    on the mass) and one on a spring-damper (a torque on the block): one group of the three, whose
    p and H about the origin (the masses' m R' and R x m R' included) follow the loads' trapezoidal
    impulse to round-off; without the balance off by O(dt^2). A group that left the masses out
    would not balance at all (a point mass is not floating), as before they were in it."""
    w0, v0, r = np.array([1.0, 2.0, -4.0]), np.array([0.1, -0.2, 0.05]), np.array([0.3, 0.2, -0.1])
    bodies = [{"name": "block", "kind": "rigid", "mass": 4.0, "inertia": [0.1, 0.2, 0.25], "velocity": v0.tolist(),
               "angular_velocity": w0.tolist()},
              {"name": "ball", "kind": "point_mass", "mass": 0.7, "position": r.tolist(),
               "velocity": (v0 + np.cross(w0, r)).tolist()},
              {"name": "bob", "kind": "point_mass", "mass": 0.4, "position": [-0.5, 0.1, 0.2],
               "velocity": [0.0, 0.3, -0.2]}]
    joints = [{"name": "socket", "kind": "spherical", "i": {"body": "block", "point": r.tolist()}, "j": {"body": "ball"}}]
    tether = {"name": "tether", "kind": "translational", "i": {"body": "block", "point": [-0.2, 0.0, 0.0]},
              "j": {"body": "bob"}, "stiffness": 80.0, "damping": 0.3, "length": 0.3}
    loads = [{"name": "push", "kind": "force", "body": "ball", "direction": FORCE.tolist(),
              "magnitude": {"kind": "constant", "value": 1.0}},
             {"name": "twist", "kind": "torque", "body": "block", "point": [0.0, 0.0, 0.0], "axis": TORQUE.tolist(),
              "magnitude": {"kind": "constant", "value": 1.0}}]
    error = {}
    for conserve in (True, False):
        raw = {"units": "SI", "loads": loads, "effects": ["floating_frame", "centrifugal", "coriolis"],
               "solver": {"method": "ffr", "dt": 2e-3, "duration": 1.0, "conserve_momenta": conserve},
               "bodies": bodies, "joints": joints, "elements": [tether], "sensors": [{"name": "at", "body": "ball"}]}
        out, problem = run(raw)
        assert balanced_groups(problem) == ([[0, 1, 2]] if conserve else [])
        a = out.recorder.arrays()
        t, rate = a["time"], np.cross(out.recorder.point("at")["position"], FORCE) + TORQUE
        impulse = np.concatenate([np.zeros((1, 3)), np.cumsum((rate[1:] + rate[:-1]) / 2 * np.diff(t)[:, None], axis=0)])
        error[conserve] = (np.abs(a["linear"] - a["linear"][0] - np.outer(t, FORCE)).max() / np.abs(a["linear"]).max(),
                           np.abs(a["angular"] - a["angular"][0] - impulse).max() / np.abs(a["angular"]).max())
    assert max(error[True]) <= 1e-12 and error[False][1] >= 1e-6, error  # measured 1.1e-15 and 1.5e-5
