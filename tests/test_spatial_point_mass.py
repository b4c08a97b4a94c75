"""Point masses in the spatial step loop (issue 23 item 5), against independent answers: a mass on
a translational spring oscillating along a line under gravity (the trapezoidal rule's exact
discrete solution x_n = x_eq + A cos(n theta), v_n = -A omega sin(n theta), tan(theta / 2) =
omega dt / 2, omega = sqrt(k / m)), a mass in a 3D orbit on a spring (scipy's ODE solution,
converging as dt^2; energy and angular momentum about the anchor), a constant force with gravity
(Newmark is exact for a constant acceleration), a mass on a spherical joint riding a free spinning
rigid body (Euler's equations of the composite body), a mass sprung to a free rigid body and to a
free flexible beam (the bundled spatial body file; the total momenta kept to round-off, the mass
being in the body's balanced group, energy less the damper's work), and the scene checks' one-line errors for what a point
mass does not have (an orientation). No DOLFINx. SI units."""
import copy
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from stepper.scene.parse import build, parse_scene
from stepper.scene.schema import SceneError
from stepper.simulate import simulate

K, M, L0 = 400.0, 2.0, 0.5  # N/m, kg, m
BODIES = Path(__file__).resolve().parent.parent / "data" / "bodies"


def ball(name="ball", mass=M, position=(0.0, 0.0, 0.0), velocity=(0.0, 0.0, 0.0)):
    return {"name": name, "kind": "point_mass", "mass": mass, "position": list(position), "velocity": list(velocity)}


def spring(i, j, stiffness=K, length=L0, damping=0.0):
    return {"name": "spring", "kind": "translational", "i": i, "j": j, "stiffness": stiffness, "length": length,
            "damping": damping}


def scene(bodies, elements=(), joints=(), loads=(), dt=1e-3, duration=1.0, gravity=(0.0, 0.0, 0.0)):
    return {"units": "SI", "gravity": list(gravity), "solver": {"method": "ffr", "dt": dt, "duration": duration},
            "bodies": bodies, "elements": list(elements), "joints": list(joints), "loads": list(loads),
            "sensors": [{"name": "at", "body": "ball"}]}


def run(raw):
    s = parse_scene(copy.deepcopy(raw), "point-mass.toml")
    problem, sensors = build(s)
    return simulate(problem, s.newmark, s.solver["duration"], sensors, show_progress=False).recorder


def refused(raw, key, *phrases):
    with pytest.raises(SceneError) as caught:
        s = parse_scene(copy.deepcopy(raw), "point-mass.toml")
        build(s)
    text = str(caught.value)
    assert f"key '{key}'" in text and "\n" not in text, text
    for phrase in phrases:
        assert phrase in text, text


def test_a_sprung_mass_under_gravity_oscillates_at_sqrt_k_over_m():
    """Anchor at the origin, the mass along a skew line d below it, gravity along d: the motion stays
    on d, about x_eq = L0 + m g / k, at the trapezoidal rule's frequency (exact to round-off)."""
    d, g, A, dt = np.array([1.0, 2.0, -2.0]) / 3.0, 9.81, 0.05, 1e-3
    x_eq = L0 + M * g / K
    rec = run(scene([ball(position=(x_eq + A) * d)], [spring({"point": [0.0, 0.0, 0.0]}, {"body": "ball"})],
                    dt=dt, gravity=g * d))
    t, at = rec.arrays()["time"], rec.point("at")
    omega = np.sqrt(K / M)
    theta = 2 * np.arctan(omega * dt / 2)
    along = at["position"] @ d
    assert np.abs(at["position"] - along[:, None] * d).max() < 1e-12  # on the line
    assert np.abs(along - (x_eq + A * np.cos(theta * t / dt))).max() < 1e-9 * A
    assert np.abs(at["velocity"] @ d + A * omega * np.sin(theta * t / dt)).max() < 1e-9 * A * omega
    assert np.abs(at["acceleration"] @ d + K / M * (along - x_eq)).max() < 1e-8 * A * omega**2  # m a = -k (x - x_eq)
    # and at the continuous sqrt(k/m) as dt^2: the discrete frequency is 1 - (omega dt)^2 / 12 of it
    assert abs(theta / dt / omega - 1) < (omega * dt) ** 2 / 12 * 1.01


def orbit(dt, duration=1.0):
    """A mass started across the spring, out of every coordinate plane: a 3D orbit about the anchor."""
    r0, v0 = np.array([0.6, 0.1, -0.2]), np.array([0.3, 1.5, 1.0])
    rec = run(scene([ball(position=r0, velocity=v0)], [spring({"point": [0.0, 0.0, 0.0]}, {"body": "ball"})],
                    dt=dt, duration=duration))
    return r0, v0, rec


def test_an_orbit_on_a_spring_converges_to_the_ode_and_keeps_its_invariants():
    r0, v0, coarse = orbit(1e-3)
    fine = orbit(5e-4)[2]

    def rhs(t, y):
        r = y[:3]
        return np.concatenate([y[3:], -K / M * (np.linalg.norm(r) - L0) * r / np.linalg.norm(r)])

    errors = []
    for rec in (coarse, fine):
        t = rec.arrays()["time"]
        exact = solve_ivp(rhs, (0, t[-1]), np.concatenate([r0, v0]), t_eval=t, rtol=1e-12, atol=1e-13).y[:3].T
        errors.append(np.abs(rec.point("at")["position"] - exact).max())
    assert errors[1] < 2e-4 and 3.8 < errors[0] / errors[1] < 4.2, errors  # second order
    a = coarse.arrays()
    energy = a["kinetic"] + a["potential"] + a["energy/elements_potential"]
    h0 = M * np.cross(r0, v0)
    assert np.abs(energy / energy[0] - 1).max() < 1e-4  # 2.3e-5 measured at dt 1 ms
    assert np.abs(a["angular"] - h0).max() < 5e-5 * np.linalg.norm(h0)  # 1.3e-5  # central force: H about the anchor
    assert np.abs(a["linear"] - M * coarse.point("at")["velocity"]).max() < 1e-12


def test_a_constant_force_with_gravity_is_integrated_exactly():
    F, g, v0 = np.array([3.0, -1.0, 2.0]), np.array([0.0, 0.0, -9.81]), np.array([0.5, 0.2, 4.0])
    load = {"name": "push", "kind": "force", "body": "ball", "direction": list(F),
            "magnitude": {"kind": "constant", "value": 1.0}}
    rec = run(scene([ball(velocity=v0)], loads=[load], dt=1e-2, duration=0.5, gravity=g))
    t = rec.arrays()["time"][:, None]
    a = F / M + g
    assert np.abs(rec.point("at")["position"] - (v0 * t + a * t**2 / 2)).max() < 1e-12
    assert np.abs(rec.point("at")["acceleration"] - a).max() < 1e-11 * np.linalg.norm(a)


def composite(masses, points):
    """Inertia (about the centre of mass) and centre of a rigid body of point masses (body frame)."""
    m, c = sum(masses), sum(mk * np.asarray(p) for mk, p in zip(masses, points)) / sum(masses)
    J = sum(mk * ((np.asarray(p) - c) @ (np.asarray(p) - c) * np.eye(3) - np.outer(np.asarray(p) - c,
                                                                                     np.asarray(p) - c))
            for mk, p in zip(masses, points))
    return J, c


def test_a_mass_on_a_spherical_joint_turns_with_a_free_body_as_one_rigid_body():
    """A free block spinning about a skew axis with a mass held at a body point by a spherical joint:
    the pair is one rigid body (the block's inertia plus the mass's, about their centre of mass) whose
    angular velocity follows Euler's equations J w' + w x J w = 0; the total momenta stay."""
    mb, Jb, m, r = 5.0, np.diag([0.2, 0.3, 0.4]), 1.5, np.array([0.3, 0.1, -0.2])
    J_pair, c = composite([mb, m], [np.zeros(3), r])
    J_pair = J_pair + Jb  # the block's own, about its centre (the origin)
    w0 = np.array([1.0, 2.0, 0.5])  # rad/s (inertial = body frame at t = 0)
    v_origin = -np.cross(w0, c)  # the pair's centre of mass at rest
    block = {"name": "block", "kind": "rigid", "mass": mb, "inertia": Jb.tolist(), "velocity": list(v_origin),
             "angular_velocity": list(w0)}
    joint = {"name": "ball joint", "kind": "spherical", "i": {"body": "block", "point": list(r)}, "j": {"body": "ball"}}
    raw = scene([block, ball(mass=m, position=r, velocity=v_origin + np.cross(w0, r))], joints=[joint], dt=1e-3,
                duration=2.0)
    rec = run(raw)
    a = rec.arrays()
    t = a["time"]
    euler = solve_ivp(lambda _, w: np.linalg.solve(J_pair, -np.cross(w, J_pair @ w)), (0, t[-1]), w0, t_eval=t,
                      rtol=1e-12, atol=1e-12).y.T
    omega = rec.angle("block")["angular_velocity"]  # body frame
    assert np.abs(omega - euler).max() < 2e-6 * np.linalg.norm(w0)  # 4.8e-7 measured, 1.2e-7 at dt / 2
    assert np.abs(a["linear"]).max() < 1e-12 * mb * np.linalg.norm(v_origin)  # 5.1e-16
    H0 = J_pair @ w0  # about the centre of mass, at rest at c
    assert np.abs(a["angular"] - H0).max() < 1e-12 * np.linalg.norm(H0)  # 6.8e-16: the group's balance
    assert a["constraints/violation"].max() < 1e-9


def test_a_mass_sprung_to_a_free_body_keeps_the_total_momenta():
    block = {"name": "block", "kind": "rigid", "mass": 4.0, "inertia": [0.1, 0.2, 0.25], "velocity": [0.1, 0.0, 0.0],
             "angular_velocity": [0.0, 0.5, 1.0]}
    raw = scene([block, ball(position=(0.9, 0.2, 0.0), velocity=(0.0, 1.0, -0.5))],
                [spring({"body": "block", "point": [0.2, 0.0, 0.0]}, {"body": "ball"}, damping=2.0)], duration=1.0)
    a = run(raw).arrays()
    p0 = 4.0 * np.array([0.1, 0.0, 0.0]) + M * np.array([0.0, 1.0, -0.5])
    assert np.abs(a["linear"] - p0).max() < 1e-12 * np.linalg.norm(p0)  # 2.4e-16: the group's balance
    assert np.abs(a["angular"] - a["angular"][0]).max() < 1e-12 * np.linalg.norm(a["angular"][0])  # 3.9e-16
    dissipated = np.concatenate([[0.0], np.cumsum(0.5 * (a["energy/dissipated_power"][1:] +
                                                         a["energy/dissipated_power"][:-1]) * np.diff(a["time"]))])
    total = a["kinetic"] + a["energy/elements_potential"] + dissipated
    assert dissipated[-1] > 1e-3 * total[0]  # the damper works
    assert np.abs(total / total[0] - 1).max() < 2e-4  # 5.1e-5 measured (Newmark's, O(dt^2))


GROUND = {"point": [0.0, 0.0, 0.0]}


@pytest.mark.parametrize("kind", ["revolute", "prismatic", "fixed"])
def test_a_joint_that_needs_an_orientation_is_refused_on_a_point_mass(kind):
    raw = scene([ball()], joints=[{"name": "hinge", "kind": kind, "i": GROUND, "j": {"body": "ball"}}])
    refused(raw, "joints", "body 'ball' is a point mass, which has no orientation", "join it with a spherical joint")


def test_what_a_point_mass_does_not_take_is_refused_in_one_line():
    torque = {"name": "twist", "kind": "torque", "body": "ball", "axis": [0, 0, 1],
              "magnitude": {"kind": "constant", "value": 1.0}}
    refused(scene([ball()], loads=[torque]), "loads[0]", "a torque, which a point mass does not take")
    force = {**torque, "name": "push", "kind": "force", "direction": [1, 0, 0], "frame": "body"}
    force.pop("axis")
    refused(scene([ball()], loads=[force]), "loads[0]", "a force in the body frame", 'give frame = "inertial"')
    force.update(frame="inertial", point=[0.1, 0.0, 0.0])
    refused(scene([ball()], loads=[force]), "loads[0]", "off the mass", "give the point (0, 0, 0)")
    raw = scene([ball()])
    raw["sensors"][0]["point"] = [0.0, 0.2, 0.0]
    refused(raw, "sensors[0].point", "off the mass")
    raw = scene([{**ball(), "angular_velocity": [0.0, 0.0, 1.0]}])
    refused(raw, "bodies[0].angular_velocity", "does not apply to kind 'point_mass'")
    refused(scene([{k: v for k, v in ball().items() if k != "mass"}]), "bodies[0].mass", "is missing")
    rotational = {"name": "coil", "kind": "rotational", "i": GROUND, "j": {"body": "ball"}, "stiffness": 1.0}
    refused(scene([ball()], [rotational]), "elements", "point mass, which has no orientation")


def test_a_mass_sprung_to_a_free_flexible_beam_keeps_the_total_momenta():
    """A mass tethered to the tip of the bundled spatial beam (data/bodies/beam3d-4el-k3.h5, floating
    IBS over its reduction), both moving: linear and angular momentum about the origin to
    round-off (one balanced group), and energy less the damper's work (the beam's strain energy in
    'potential')."""
    beam = {"name": "beam", "kind": "flexible", "body_file": "beam3d-4el-k3.h5", "velocity": [0.0, 0.0, 0.1]}
    raw = scene([beam, ball(mass=0.05, position=(1.2, 0.0, 0.0), velocity=(0.0, 0.5, 0.0))],
                [spring({"body": "beam", "point": [1.0, 0.0, 0.0]}, {"body": "ball"}, stiffness=50.0, length=0.2,
                        damping=0.01)], dt=1e-4, duration=0.05)
    raw["solver"]["method"] = "ibs-reduced"
    s = parse_scene(copy.deepcopy(raw), BODIES / "point-mass.toml")
    problem, sensors = build(s)
    a = simulate(problem, s.newmark, s.solver["duration"], sensors, show_progress=False).recorder.arrays()
    p0, H0 = a["linear"][0], a["angular"][0]
    assert np.linalg.norm(p0) > 0.01 and np.linalg.norm(H0) > 0.01
    assert np.abs(a["linear"] - p0).max() < 1e-12 * np.linalg.norm(p0)  # 2.1e-16 measured (7.8e-10 unbalanced)
    assert np.abs(a["angular"] - H0).max() < 1e-12 * np.linalg.norm(H0)  # 2.2e-16 (2.4e-9 unbalanced)
    dissipated = np.concatenate([[0.0], np.cumsum(0.5 * (a["energy/dissipated_power"][1:] +
                                                         a["energy/dissipated_power"][:-1]) * np.diff(a["time"]))])
    total = a["kinetic"] + a["potential"] + a["energy/elements_potential"] + dissipated
    assert np.ptp(a["energy/elements_potential"]) > 1e-3 * total[0]  # the spring exchanges energy
    assert np.abs(total / total[0] - 1).max() < 1e-6  # 2.3e-8
