"""Spatial joints (stepper.model.spatial_joints) and rigid bodies (stepper.model.spatial_rigid).

Every joint kind between flexible, rigid, point-mass and ground markers: the Jacobian over the
unknowns [R, psi, q] against central differences in the incremental rotation chart
A = A_n expm(psi~) (scipy's expm, not the module's rotations); nu and gamma against time
differences of the rows along a smooth motion (C' = G v - nu, C'' = G v' - gamma); the rows
vanish on a configuration built to satisfy the joint and keep their values under a rigid motion
of both bodies; the velocities a joint allows are those its kind names (the null space of G);
a revolute driver's angle is its definition; a joint that does not hold at t = 0 is refused in one
line. The rigid body against Euler's equations and a torque-free symmetric top's analytic motion."""
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.linalg import expm, expm_frechet
from scipy.special import ellipk

from stepper.model.frames import spatial as sp
from stepper.model.spatial_joints.basic import constraint_rhs_into, constraint_terms_into, wrap_angle
from stepper.model.spatial_joints.forces import constraint_forces_into, force_work_size
from stepper.model.spatial_joints.joint import SpatialJoint, check_assembly, drives, joint_tables
from stepper.model.spatial_joints.markers import Marker, marker_views, markers_into
from stepper.model.spatial_joints.mobility import check_not_locked, redundant_rows
from stepper.model.spatial_joints.reactions import marker_loads_into
from stepper.model.spatial_joints.registry import KINDS
from stepper.model.spatial_joints.table import FRAME, MF_AXES, MF_POINT
from stepper.model.spatial_rigid import SpatialPointMass, SpatialRigidBody, point_mass_terms_into
from stepper.model.time_functions import TimeFunction
from tolerances import EPS


def skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def vee(W):
    return np.array([W[2, 1], W[0, 2], W[1, 0]])


def rotation(seed):
    return expm(skew(np.random.default_rng(seed).standard_normal(3)))


class Flexible:
    """A stand-in flexible body: random shapes N, N_rot (3 x n) at each marker point."""

    def __init__(self, name, n, seed):
        self.name, self.n, self.rng, self.shapes = name, 6 + n, np.random.default_rng(seed), {}

    def point(self, *point):
        if point not in self.shapes:
            self.shapes[point] = tuple(0.3 * self.rng.standard_normal((3, self.n - 6)) for _ in range(2))
        return SimpleNamespace(p0=np.array(point, float), N=self.shapes[point][0], N_rot=self.shapes[point][1])


BODIES = [Flexible("beam", 3, 1), Flexible("plate", 2, 2),
          SpatialRigidBody("block", 2.0, np.diag([0.1, 0.2, 0.25]), centre=(0.05, -0.02, 0.01)),
          SpatialRigidBody("arm", 1.5, np.diag([0.05, 0.3, 0.32])), SpatialPointMass("ball", 0.5)]
STARTS = np.concatenate([[0], np.cumsum([b.n for b in BODIES])[:-1]])
SIZE = sum(b.n for b in BODIES)
INDEX = {b.name: i for i, b in enumerate(BODIES)}
DRIVERS = {"revolute": TimeFunction("spin_up", {"rate": 2.0, "time": 1.5}),
           "prismatic": TimeFunction("sine", {"amplitude": 0.05, "frequency": 0.7})}
PAIRS = [("beam", "plate"), ("beam", "block"), ("block", None), (None, "plate")]
CASES = [(kind, pair) for kind in KINDS for pair in PAIRS] + [("spherical", ("ball", "beam")),
                                                              ("spherical", ("plate", "ball"))]


def make_joint(kind, pair, seed, driven=True):
    rng = np.random.default_rng(seed)
    markers = [Marker(body, tuple(rng.standard_normal(3) * 0.4), tuple(rng.standard_normal(3)),
                      tuple(rng.standard_normal(3))) if body != "ball" else Marker(body) for body in pair]
    return SpatialJoint(f"{kind}-{pair[0]}-{pair[1]}", kind, *markers, driver=DRIVERS.get(kind) if driven else None)


def random_state(seed, psi_scale=0.4):
    """x (global unknowns) and the bodies' A_n."""
    rng = np.random.default_rng(seed)
    x, A_n = np.empty(SIZE), np.array([rotation(seed * 10 + b) for b in range(len(BODIES))])
    for body, s in zip(BODIES, STARTS):
        x[s:s + 3] = rng.standard_normal(3)
        if getattr(body, "marker_kind", FRAME) == FRAME:
            x[s + 3:s + 6] = psi_scale * rng.standard_normal(3)
            x[s + 6:s + body.n] = 0.2 * rng.standard_normal(body.n - 6)
    return x, A_n


def orientations(x, A_n):
    return np.array([A_n[b] @ expm(skew(x[s + 3:s + 6])) if getattr(body, "marker_kind", FRAME) == FRAME else np.eye(3)
                     for b, (body, s) in enumerate(zip(BODIES, STARTS))])


def terms(tables, joints, x, A_n, t=0.3):
    C, C_x = np.empty(tables.rows), np.empty((tables.rows, SIZE))
    constraint_terms_into(*tables[:4], drives(joints, t), x, orientations(x, A_n), C, C_x,
                          np.empty(tables.work_size))
    return C, C_x


def derivatives(f, t, h):
    """f(t), f'(t), f''(t) by Richardson-extrapolated central differences of wrap(f(t + s) - f(t))
    (an angle row may sit near its wrap)."""
    f0 = f(t)

    def g(s):
        return wrap_angle(f(t + s) - f0)

    d1 = (4 * (g(h / 2) - g(-h / 2)) / h - (g(h) - g(-h)) / (2 * h)) / 3
    d2 = (4 * (g(h / 2) + g(-h / 2)) / (h / 2) ** 2 - (g(h) + g(-h)) / h**2) / 3
    return f0, d1, d2


@pytest.mark.parametrize("kind, pair", CASES)
def test_jacobian_against_central_differences(kind, pair):
    """C_x over [R, psi, q] of every body, away from psi = 0, against differences of C with
    A = A_n expm(psi~)."""
    joints = [make_joint(kind, pair, 3)]
    tables = joint_tables(joints, BODIES, STARTS)
    x, A_n = random_state(4)
    C, C_x = terms(tables, joints, x, A_n)
    h = 1e-3
    fd = np.column_stack([derivatives(lambda e: terms(tables, joints, x + e * d, A_n)[0], 0.0, h)[1]
                          for d in np.eye(SIZE)])
    assert np.abs(C_x - fd).max() <= 1e-9 * np.abs(fd).max()
    C_all, C_x_all = terms(tables.every_vector(), joints, x, A_n)  # the vectors left out are not read
    assert np.array_equal(C, C_all) and np.array_equal(C_x, C_x_all)
    # only the joined bodies' columns
    joined = np.zeros(SIZE, bool)
    for body in pair:
        if body is not None:
            joined[STARTS[INDEX[body]]:STARTS[INDEX[body]] + BODIES[INDEX[body]].n] = True
    assert not np.any(C_x[:, ~joined])


def _motion(t, seed):
    """A smooth motion of every body in the psi = 0 chart: x(t), A(t) and v(t)."""
    rng = np.random.default_rng(seed)
    x, v, A = np.zeros(SIZE), np.zeros(SIZE), np.empty((len(BODIES), 3, 3))
    for b, (body, s) in enumerate(zip(BODIES, STARTS)):
        a, w, c = rng.standard_normal((3, 3))
        x[s:s + 3] = a + w * t + c * np.sin(1.3 * t)
        v[s:s + 3] = w + 1.3 * c * np.cos(1.3 * t)
        A[b] = np.eye(3)
        if getattr(body, "marker_kind", FRAME) == FRAME:
            p, r, k = rng.standard_normal((3, 3))
            phi, dphi = p + r * t + 0.5 * k * t**2, r + k * t
            A_n = rotation(100 + b)
            A[b] = A_n @ expm(skew(phi))
            v[s + 3:s + 6] = vee(A[b].T @ A_n @ expm_frechet(skew(phi), skew(dphi), compute_expm=False))
            n = body.n - 6
            amplitude, frequency = 0.2 * rng.standard_normal(n), rng.uniform(0.5, 2.0, n)
            x[s + 6:s + body.n] = amplitude * np.sin(frequency * t)
            v[s + 6:s + body.n] = amplitude * frequency * np.cos(frequency * t)
    return x, A, v


@pytest.mark.parametrize("kind, pair", CASES)
def test_velocity_and_acceleration_right_hand_sides(kind, pair):
    """Along a smooth motion (with the drivers' time functions): C' = G v - nu, and the velocity
    constraint's rate (G v - nu)' = C'' = G v' - gamma, G = C_x at psi = 0, from time differences
    of C and of G v - nu."""
    joints = [make_joint(kind, pair, 5)]
    tables = joint_tables(joints, BODIES, STARTS)
    t, seed = 0.6, 6

    def rows(t_, velocity=False):
        x, A, v = _motion(t_, seed)
        C, G, nu = np.empty(tables.rows), np.empty((tables.rows, SIZE)), np.empty(tables.rows)
        work = np.empty(tables.work_size)
        constraint_terms_into(*tables[:4], drives(joints, t_), x, A, C, G, work)
        if not velocity:
            return C
        constraint_rhs_into(*tables[:4], drives(joints, t_), x, v, A, nu, np.empty(tables.rows), work)
        return G @ v - nu

    C, dC, ddC = derivatives(rows, t, 2e-3)
    _, velocity_rate, _ = derivatives(lambda t_: rows(t_, velocity=True), t, 1e-3)
    _, dv, _ = derivatives(lambda t_: _motion(t_, seed)[2], t, 2e-3)
    x, A, v = _motion(t, seed)
    G, nu, gamma = np.empty((tables.rows, SIZE)), np.empty(tables.rows), np.empty(tables.rows)
    work = np.empty(tables.work_size)
    constraint_terms_into(*tables[:4], drives(joints, t), x, A, C, G, work)
    constraint_rhs_into(*tables[:4], drives(joints, t), x, v, A, nu, gamma, work)
    assert np.abs(dC - (G @ v - nu)).max() <= 1e-9 * np.abs(G @ v).max()
    assert np.abs(ddC - (G @ dv - gamma)).max() <= 1e-6 * np.abs(G @ dv).max()
    scale = max(np.abs(G @ dv).max(), np.abs(gamma).max())
    assert np.abs(velocity_rate - (G @ dv - gamma)).max() <= 1e-9 * scale
    if joints[0].driver is not None:
        f = joints[0].driver
        assert nu[-1] == f.rate(t) and np.all(nu[:-1] == 0.0)
        assert f.acceleration(t) != 0.0


@pytest.mark.parametrize("kind, pair", CASES)
def test_constraint_forces_and_their_geometric_stiffness(kind, pair):
    """F = G^T lambda with G the velocity matrix (C_x at psi = 0, the same A; also given), and F_x,
    over [R, psi, q] away from psi = 0, against central differences of F in the chart."""
    joints = [make_joint(kind, pair, 31)]
    tables = joint_tables(joints, BODIES, STARTS)
    x, A_n = random_state(32)
    lam = np.random.default_rng(33).standard_normal(tables.rows)

    def forces(y):
        F, F_x, G = np.empty(SIZE), np.empty((SIZE, SIZE)), np.empty((tables.rows, SIZE))
        constraint_forces_into(*tables[:4], y, orientations(y, A_n), lam, F, F_x, G,
                               np.empty(force_work_size(tables.MI, SIZE)))
        return F, F_x, G

    F, F_x, G_forces = forces(x)
    at_zero = x.copy()
    for body, s in zip(BODIES, STARTS):
        if getattr(body, "marker_kind", FRAME) == FRAME:
            at_zero[s + 3:s + 6] = 0.0
    G = np.empty((tables.rows, SIZE))
    constraint_terms_into(*tables[:4], drives(joints, 0.3), at_zero, orientations(x, A_n), np.empty(tables.rows), G,
                          np.empty(tables.work_size))
    assert np.abs(F - G.T @ lam).max() <= 1e-13 * np.abs(G).max() * np.abs(lam).max() * tables.rows
    assert np.abs(G_forces - G).max() <= 1e-14 * np.abs(G).max()
    fd = np.column_stack([derivatives(lambda e: forces(x + e * d)[0], 0.0, 1e-3)[1] for d in np.eye(SIZE)])
    assert np.abs(F_x - fd).max() <= 1e-8 * np.abs(fd).max()


@pytest.mark.parametrize("kind, pair", CASES)
def test_marker_loads_do_the_rows_virtual_work(kind, pair):
    """For random multipliers, the markers' forces and moments do the work -lambda^T C_x dx of
    the rows over any dx: f . dp + tau . A (dpsi + N_rot dq) per marker (q = 0, psi = 0)."""
    joints = [make_joint(kind, pair, 18)]
    tables = joint_tables(joints, BODIES, STARTS)
    x, A_n = random_state(19, psi_scale=0.0)
    for body, s in zip(BODIES, STARTS):
        x[s + 6:s + body.n] = 0.0
    A = orientations(x, A_n)
    C, C_x = terms(tables, joints, x, A_n)
    rng = np.random.default_rng(20)
    lam, dx = rng.standard_normal(tables.rows), rng.standard_normal(SIZE)
    forces, moments = np.empty((2, 3)), np.empty((2, 3))
    work = np.empty(tables.work_size)
    marker_loads_into(*tables[:4], x, A, lam, forces, moments, work)
    markers_into(*tables.every_vector()[:3], x, x, A, False, work)
    jacobians = marker_views(tables.MI, work)[3]
    done = 0.0
    for m, marker in enumerate((joints[0].i, joints[0].j)):
        if marker.body is None:
            continue
        b = INDEX[marker.body]
        s, body = STARTS[b], BODIES[b]
        done += forces[m] @ (jacobians[m, 0, :, :body.n] @ dx[s:s + body.n])
        if getattr(body, "marker_kind", FRAME) == FRAME:
            N_rot = body.point(*marker.point).N_rot
            done += moments[m] @ (A[b] @ (dx[s + 3:s + 6] + N_rot @ dx[s + 6:s + body.n]))
        else:
            assert not np.any(moments[m])
    assert done == pytest.approx(-lam @ C_x @ dx, rel=1e-12, abs=1e-12 * np.abs(C_x).max() * np.abs(lam).max())


def _triad(values, m):
    return values[m, 1:4].copy()  # rows x, y, z (inertial)


def _assembled_triad(kind, axes, p_i, rng):
    """A triad (rows) and point for marker j that satisfy the joint with marker i (axes rows, not
    quite orthonormal on a flexible body), moved by the joint's own freedoms."""
    z = np.cross(axes[0], axes[1])
    z /= np.linalg.norm(z)
    x = axes[0] / np.linalg.norm(axes[0])
    F = np.array([x, np.cross(z, x), z])
    alpha, beta, s = rng.uniform(-3, 3), rng.uniform(-1.5, 1.5), rng.uniform(-0.5, 0.5)

    def turned(triad, axis, angle):
        return triad @ expm(skew(angle * axis)).T

    if kind == "spherical":
        return turned(F, rng.standard_normal(3), 1.0), p_i
    if kind == "revolute":
        return turned(F, F[2], alpha), p_i
    if kind == "fixed":
        return F, p_i
    if kind == "prismatic":
        return F, p_i + s * F[2]
    if kind == "cylindrical":
        return turned(F, F[2], alpha), p_i + s * F[2]
    G = turned(F, F[0], alpha)  # universal: about marker i's x, then about marker j's y
    return turned(G, G[1], beta), p_i


def assemble(kind, pair, seed, driven=False):
    """A joint, its tables and a state (x, A_n) at which it holds: body i's at random (a flexible
    body deformed), body j (rigid, or flexible undeformed) placed by the joint's freedoms."""
    rng = np.random.default_rng(seed)
    joints = [make_joint(kind, pair, seed, driven)]
    tables = joint_tables(joints, BODIES, STARTS)
    x, A_n = random_state(seed)
    b = INDEX[pair[1]]
    s, body = STARTS[b], BODIES[b]
    x[s + 3:s + body.n] = 0.0  # undeformed, psi = 0
    work = np.empty(tables.work_size)
    markers_into(*tables.every_vector()[:3], x, x, orientations(x, A_n), False, work)
    values = marker_views(tables.MI, work)[0]
    triad, point = _assembled_triad(kind, _triad(values, 0), values[0, 0], rng)
    E = tables.MF[1, MF_AXES:MF_AXES + 9].reshape(3, 3)
    A_n[b] = triad.T @ E
    x[s:s + 3] = point - A_n[b] @ tables.MF[1, MF_POINT:MF_POINT + 3]
    return joints, tables, x, A_n


INVARIANCE = [(kind, pair) for kind in KINDS for pair in [("beam", "plate"), ("beam", "block"), (None, "arm")]]


@pytest.mark.parametrize("kind, pair", INVARIANCE)
def test_rows_vanish_when_assembled_and_keep_under_rigid_motion(kind, pair):
    joints, tables, x, A_n = assemble(kind, pair, 7)
    C, _ = terms(tables, joints, x, A_n)
    assert np.abs(C).max() <= 64 * EPS * (1 + np.abs(x).max())
    check_assembly(joints, tables, x, orientations(x, A_n), 0.3)  # holds: no error
    if pair[0] is None:
        return
    driven = [make_joint(kind, pair, 7, driven=True)]
    tables = joint_tables(driven, BODIES, STARTS)
    C, _ = terms(tables, driven, x, A_n)
    Q, b = rotation(8), np.array([0.3, -1.2, 2.0])
    moved, A_moved = x.copy(), A_n.copy()
    for i, (body, s) in enumerate(zip(BODIES, STARTS)):
        moved[s:s + 3] = Q @ x[s:s + 3] + b
        A_moved[i] = Q @ A_n[i]
    C_moved, _ = terms(tables, driven, moved, A_moved)
    assert np.abs(C_moved - C).max() <= 64 * EPS * (1 + np.abs(moved).max())


ALLOWED = {"spherical": ("rot x_i", "rot y_i", "rot z_i"), "revolute": ("rot z_i",), "prismatic": ("move z_i",),
           "cylindrical": ("rot z_i", "move z_i"), "universal": ("rot x_i", "rot y_j"), "fixed": ()}


@pytest.mark.parametrize("kind", KINDS)
def test_the_joint_allows_the_motions_its_kind_names(kind):
    """Two rigid bodies, assembled: G's rank is the joint's rows, its null space the bodies'
    common rigid motions and the relative ones the kind names (body j turning about or moving
    along marker i's or j's axes); a driver takes its freedom away."""
    joints, tables, x, A_n = assemble(kind, ("block", "arm"), 9)
    rows = joints[0].rows
    assert rows == 6 - len(ALLOWED[kind])
    A_n = A = orientations(x, A_n)  # psi = 0: C_x is the velocities' matrix G
    s = STARTS[INDEX["block"]]
    x[s + 3:s + 6] = 0.0
    work = np.empty(tables.work_size)
    markers_into(*tables.every_vector()[:3], x, x, A, False, work)
    values = marker_views(tables.MI, work)[0]
    p_j = values[1, 0]

    def velocity(body, w, u):
        """v of a rigid body turning at w (inertial) about p_j while p_j moves at u."""
        v = np.zeros(SIZE)
        s = STARTS[INDEX[body]]
        v[s:s + 3] = u + np.cross(w, x[s:s + 3] - p_j)
        v[s + 3:s + 6] = A[INDEX[body]].T @ w
        return v

    G = terms(tables, joints, x, A_n)[1]
    columns = np.r_[STARTS[INDEX["block"]]:STARTS[INDEX["block"]] + 6, STARTS[INDEX["arm"]]:STARTS[INDEX["arm"]] + 6]
    assert np.linalg.matrix_rank(G[:, columns], tol=1e-10) == rows
    for w, u in zip(np.eye(3).tolist() + [[0.0] * 3] * 3, [[0.0] * 3] * 3 + np.eye(3).tolist()):
        common = velocity("block", np.array(w), np.array(u)) + velocity("arm", np.array(w), np.array(u))
        assert np.abs(G @ common).max() <= 1e-13
    axes = {"x_i": values[0, 1], "y_i": values[0, 2], "z_i": values[0, 3], "y_j": values[1, 2]}
    for motion in ALLOWED[kind]:
        what, axis = motion.split()
        v = velocity("arm", axes[axis], np.zeros(3)) if what == "rot" else velocity("arm", np.zeros(3), axes[axis])
        assert np.abs(G @ v).max() <= 1e-13, motion
    if kind in DRIVERS:
        driven = [make_joint(kind, ("block", "arm"), 9, driven=True)]
        tables = joint_tables(driven, BODIES, STARTS)
        G = terms(tables, driven, x, A_n)[1]
        assert np.linalg.matrix_rank(G[:, columns], tol=1e-10) == rows + 1


@pytest.mark.parametrize("alpha, value", [(0.3, 0.0), (2.9, 0.0), (-3.1, 0.0), (4.0, 0.0), (7.0, 7.0), (7.0, 0.5),
                                          (-2.0, 12.0)])
def test_revolute_driver_angle_is_its_definition(alpha, value):
    """Marker j's triad turned by alpha about marker i's z: the driver's row is alpha minus the
    prescribed angle wrapped to [-pi, pi), for a constant drive and for spin_up's angle during
    its ramp and long after it (15 rad)."""
    joints, tables, x, A_n = assemble("revolute", ("block", "arm"), 11)
    b = INDEX["arm"]
    work = np.empty(tables.work_size)
    markers_into(*tables.every_vector()[:3], x, x, orientations(x, A_n), False, work)
    values = marker_views(tables.MI, work)[0]
    z_i, x_i, x_j = values[0, 3], values[0, 1], values[1, 1]
    start = np.arctan2(x_j @ values[0, 2], x_j @ x_i)  # the assembled configuration's own angle
    turn = expm(skew((alpha - start) * z_i))
    point = values[1, 0]
    x[STARTS[b]:STARTS[b] + 3] = point + turn @ (x[STARTS[b]:STARTS[b] + 3] - point)
    A_n[b] = turn @ A_n[b]
    spin_up = TimeFunction("spin_up", {"rate": 0.5, "time": 4.0})
    for driver, t in ((TimeFunction("constant", {"value": value}), 0.0), (spin_up, 2.5), (spin_up, 30.0)):
        driven = [SpatialJoint("hinge", "revolute", joints[0].i, joints[0].j, driver)]
        tables = joint_tables(driven, BODIES, STARTS)
        C, _ = terms(tables, driven, x, A_n, t)
        want = (alpha - driver.value(t) + np.pi) % (2 * np.pi) - np.pi
        assert abs(C[-1] - want) <= 1e-12 * (1 + abs(alpha) + abs(driver.value(t))), (driver.kind, t)
        assert np.abs(C[:-1]).max() <= 1e-13 * (1 + np.abs(x).max())


def test_a_joint_that_does_not_hold_at_t0_is_refused_in_one_line():
    joints, tables, x, A_n = assemble("revolute", ("block", "arm"), 12)
    A = orientations(x, A_n)
    check_assembly(joints, tables, x, A)
    i, j = joints[0].i, joints[0].j
    E = tables.MF[1, MF_AXES:MF_AXES + 9].reshape(3, 3)
    tilted = expm(skew(np.radians(5.0) * E[0])) @ E[2]  # marker j's axis tilted by 5 deg about its x
    bad = [SpatialJoint("C", "revolute", i, Marker(j.body, j.point, tuple(tilted), tuple(E[0])))]
    with pytest.raises(ValueError) as error:
        check_assembly(bad, joint_tables(bad, BODIES, STARTS), x, A)
    message = str(error.value)
    assert "\n" not in message and message.startswith("joint 'C' (revolute) does not hold at t = 0 s")
    assert "z axes (the hinge axis) agree" in message and "of marker j on body 'arm' are 5 deg apart" in message
    assert "give both markers the same inertial axes at t = 0" in message
    apart = [SpatialJoint("ball", "spherical", i, Marker(j.body, tuple(np.add(j.point, (0.0, 0.01, 0.0)))))]
    with pytest.raises(ValueError, match=r"joint 'ball' \(spherical\) does not hold at t = 0 s .* 0\.01 m apart"):
        check_assembly(apart, joint_tables(apart, BODIES, STARTS), x, A)
    late = [SpatialJoint("motor", "revolute", i, j, TimeFunction("constant", {"value": 0.5}))]
    with pytest.raises(ValueError, match=r"joint 'motor' .* the driver prescribes 0\.5 rad; start the driver's"):
        check_assembly(late, joint_tables(late, BODIES, STARTS), x, A)
    joints, tables, x, A_n = assemble("cylindrical", ("block", "arm"), 12)
    i, j = joints[0].i, joints[0].j
    across = tuple(np.add(j.point, 0.02 * j.triad("marker j")[0]))  # 2 cm along its x: off the common axis
    off = [SpatialJoint("sleeve", "cylindrical", i, Marker(j.body, across, j.axis, j.x_axis))]
    with pytest.raises(ValueError, match=r"joint 'sleeve' \(cylindrical\) .* marker j's point .* is 0\.02 m off "
                                         r"marker i's z axis"):
        check_assembly(off, joint_tables(off, BODIES, STARTS), x, orientations(x, A_n))


def test_a_marker_at_a_beam_tip_moves_and_turns_with_its_section():
    """The spatial FE beam (irf_gen.spatial_beam_model, Euler-Bernoulli limit) clamped at x = 0
    with tip loads P_y, P_z and a torque T_x: a tip marker's point is at the deflections
    P L^3 / (3 E I), its axis along the beam slopes by P L^2 / (2 E I) towards y and z, and its
    x axis twists by T_x L / (G J): beam theory, through the marker's N_u and N_rot (the beam's
    rotational dofs) in markers_into."""
    from irf_gen.sections import circular
    from irf_gen.spatial_beam_model import RX, RY, RZ, UX, UY, UZ, spatial_beam_model

    L, r, E, nu = 1.0, 5e-3, 70e9, 0.33
    model = spatial_beam_model(L, circular(r, nu), E, 2780.0, nu, elements=10, shear="euler-bernoulli")
    xs = model.node_coords[model.dof_node, 0]
    free = np.flatnonzero(xs > 1e-12)  # clamped at x = 0

    def tip(component):
        return np.flatnonzero((np.abs(xs - L) < 1e-12) & (model.dof_component == component))[0]

    P_y, P_z, T_x = 0.3, -0.2, 0.01
    f = np.zeros(len(xs))
    f[tip(UY)], f[tip(UZ)], f[tip(RX)] = P_y, P_z, T_x
    q = np.linalg.solve(model.K.toarray()[np.ix_(free, free)], f[free])
    basis = np.eye(len(xs))[:, free]
    shapes = SimpleNamespace(p0=np.array([L, 0.0, 0.0]), N=basis[[tip(UX), tip(UY), tip(UZ)]],
                             N_rot=basis[[tip(RX), tip(RY), tip(RZ)]])
    beam = SimpleNamespace(name="beam", n=6 + free.size, point=lambda *point: shapes)
    joints = [SpatialJoint("tip", "fixed", Marker("beam", (L, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
                           Marker(None, (L, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)))]
    tables = joint_tables(joints, [beam], [0]).every_vector()
    x = np.concatenate([np.zeros(6), q])
    work = np.empty(tables.work_size)
    markers_into(*tables[:3], x, x, np.eye(3)[None], False, work)
    point, x_axis, _, z_axis = marker_views(tables.MI, work)[0][0]
    I, G = np.pi * r**4 / 4, E / (2 * (1 + nu))
    assert point == pytest.approx([L, P_y * L**3 / (3 * E * I), P_z * L**3 / (3 * E * I)], rel=1e-7, abs=1e-12)
    assert z_axis == pytest.approx([1.0, P_y * L**2 / (2 * E * I), P_z * L**2 / (2 * E * I)], rel=1e-7)
    assert x_axis[2] == pytest.approx(T_x * L / (G * 2 * I), rel=1e-7)


def test_a_marker_on_a_face_takes_its_interface_points_shapes():
    """A marker on a named face gets the point and small rotation the body's face() gives (an
    interface's map times the basis): the same rows as a marker at that point."""

    class Solid(Flexible):
        def face(self, name):
            assert name == "hinge"
            return self.point(0.1, 0.2, 0.3)

    solid = Solid("panel", 3, 30)
    bodies, starts = [solid, BODIES[2]], [0, solid.n]
    on_face = [SpatialJoint("hinge", "revolute", Marker("panel", face="hinge"), Marker("block"))]
    at_point = [SpatialJoint("hinge", "revolute", Marker("panel", (0.1, 0.2, 0.3)), Marker("block"))]
    for a, b in zip(joint_tables(on_face, bodies, starts), joint_tables(at_point, bodies, starts)):
        assert np.array_equal(a, b)
    with pytest.raises(ValueError, match=r"marker j: body 'block' has no named faces \(face 'top'\); give a point"):
        joint_tables([SpatialJoint("j", "fixed", Marker("panel", face="hinge"), Marker("block", face="top"))],
                     bodies, starts)


def test_bad_joints_and_bodies_are_refused_in_one_line():
    with pytest.raises(ValueError, match=r"joint 'j', marker i: axis \(0.0, 0.0, 0.0\) is not a non-zero 3-vector"):
        joint_tables([SpatialJoint("j", "revolute", Marker("block", axis=(0, 0, 0)), Marker(None))], BODIES, STARTS)
    with pytest.raises(ValueError, match=r"x_axis .* parallel to the axis"):
        Marker("block", axis=(0, 0, 2), x_axis=(0, 0, 1)).triad("marker")
    with pytest.raises(ValueError, match=r"body 'ball' is a point mass, .* join it with a spherical joint"):
        joint_tables([SpatialJoint("j", "revolute", Marker("ball"), Marker(None))], BODIES, STARTS)
    with pytest.raises(ValueError, match=r"names unknown body 'nope'"):
        joint_tables([SpatialJoint("j", "fixed", Marker("nope"), Marker(None))], BODIES, STARTS)
    with pytest.raises(ValueError, match=r"unknown kind 'hinge'; known: spherical, revolute"):
        SpatialJoint("j", "hinge", Marker("block"), Marker(None))
    with pytest.raises(ValueError, match=r"only revolute and prismatic joints are driven"):
        SpatialJoint("j", "spherical", Marker("block"), Marker(None), TimeFunction("constant", {"value": 1.0}))
    with pytest.raises(ValueError, match=r"not a unit quaternion .* \(norm 2\)"):
        SpatialRigidBody("r", 1.0, np.eye(3), orientation=(2.0, 0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match=r"principal moments .* are not a body's"):
        SpatialRigidBody("r", 1.0, np.diag([1.0, 1.0, 3.0]))
    with pytest.raises(ValueError, match=r"a point at .* off the mass"):
        SpatialPointMass("m", 1.0).point(0.1)


def four_bar(tilt_deg, c_kind="revolute", flexible=False, d_kind="revolute"):
    """The four-bar of issue 23's SP5 (AB = 0.12 m, BC = 0.24 m, CD = 0.12 m, steel bars of
    16 and 8 mm squares, driven at 0.6 rad/s at A) with rigid bars, joint C's axis tilted about BC;
    with ``flexible`` bar BC a stand-in flexible body."""
    def bar(name, length, along, R0, side, sign=1.0):
        m = 7800.0 * side**2 * length
        J_long, J_across = m * side**2 / 6, m * (length**2 + side**2) / 12
        J = np.diag([J_long if along == 0 else J_across, J_long if along == 1 else J_across, J_across])
        centre = np.zeros(3)
        centre[along] = sign * length / 2
        return SpatialRigidBody(name, m, J, centre=tuple(centre), R0=R0)

    bc = Flexible("bar2", 3, 17) if flexible else bar("bar2", 0.24, 0, (0.0, 0.12, 0.0), 0.016)
    bodies = [bar("bar1", 0.12, 1, (0.0, 0.0, 0.0), 0.016), bc, bar("bar3", 0.12, 1, (0.24, 0.12, 0.0), 0.008, -1.0)]
    starts = np.concatenate([[0], np.cumsum([b.n for b in bodies])[:-1]])
    axis = tuple(expm(skew(np.radians(tilt_deg) * np.array([1.0, 0.0, 0.0]))) @ [0.0, 0.0, 1.0])
    cross = ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0)) if d_kind == "universal" else ()  # D's arms along z and x
    drive = TimeFunction("ramp", {"value": 7.2, "end": 12.0})  # 0.6 rad/s
    joints = [SpatialJoint("A", "revolute", Marker(None), Marker("bar1"), drive),
              SpatialJoint("B", "revolute", Marker("bar1", (0.0, 0.12, 0.0)), Marker("bar2")),
              SpatialJoint("C", c_kind, Marker("bar2", (0.24, 0.0, 0.0), axis), Marker("bar3", axis=axis)),
              SpatialJoint("D", d_kind, Marker("bar3", (0.0, -0.12, 0.0), *cross),
                           Marker(None, (0.24, 0.0, 0.0), *cross))]
    tables = joint_tables(joints, bodies, starts)
    x = np.zeros(sum(b.n for b in bodies))
    for body, s in zip(bodies, starts):
        x[s:s + 3] = (0.0, 0.12, 0.0) if body is bc else body.R0
    return joints, tables, x, np.array([np.eye(3)] * 3)


def test_a_rigid_four_bar_with_a_tilted_axis_is_reported_locked():
    """Parallel axes: the rigid four-bar moves (3 of its 21 rows redundant); joint C's axis tilted
    by 5 deg: locked, in one line; a flexible bar BC, or a spherical joint at C, frees it."""
    joints, tables, x, A = four_bar(0.0)
    check_assembly(joints, tables, x, A)
    check_not_locked(joints, tables, x, np.zeros(x.size), A)
    joints, tables, x, A = four_bar(5.0)
    check_assembly(joints, tables, x, A)
    with pytest.raises(ValueError) as error:
        check_not_locked(joints, tables, x, np.zeros(x.size), A)
    message = str(error.value)
    assert "\n" not in message and message.startswith("the joints 'A', 'B', 'C', 'D' lock the mechanism at t = 0 s")
    assert "meets the driver 'A'" in message and "21 rows have rank 18" in message and "make a body flexible" in message
    for joints, tables, x, A in (four_bar(5.0, flexible=True), four_bar(5.0, c_kind="spherical")):
        check_not_locked(joints, tables, x, np.zeros(x.size), A)


def test_the_rows_a_rigid_planar_four_bar_repeats_are_said_in_one_line():
    """Parallel axes: 3 of the rigid four-bar's 21 rows (with its driver) repeat the plane's (rank
    18), 2 with a universal joint at C; a spherical at C and a universal at D, or a flexible bar,
    leave none."""
    message = redundant_rows(*[four_bar(0.0)[k] for k in (0, 1, 2, 3)])
    assert message is not None and "\n" not in message
    assert message.startswith("the joints 'A', 'B', 'C', 'D' repeat 3 of their 21 rows at t = 0 s (rank 18)")
    assert redundant_rows(*four_bar(0.0, flexible=True)) is None
    joints, tables, x, A = four_bar(0.0, c_kind="universal")
    assert tables.rows == 20 and redundant_rows(joints, tables, x, A) == \
        "the joints 'A', 'B', 'C', 'D' repeat 2 of their 20 rows at t = 0 s (rank 18): the mechanism is " \
        "over-constrained; give joints more freedom (e.g. a spherical and a universal joint for two revolutes of a " \
        "planar four-bar), or make a body flexible"
    joints, tables, x, A = four_bar(0.0, c_kind="spherical", d_kind="universal")
    assert tables.rows == 18 and redundant_rows(joints, tables, x, A) is None
    check_assembly(joints, tables, x, A)
    check_not_locked(joints, tables, x, np.zeros(x.size), A)


# -- rigid bodies ----------------------------------------------------------------------------------

TOP = SpatialRigidBody("top", 3.0, np.diag([0.4, 0.4, 0.7]), centre=(0.1, -0.2, 0.3))


def rigid_terms(body, A, psi, v, dv, c_a=0.0, c_v=0.0):
    r, J_bb = np.empty(6), np.empty((6, 6))
    empty = np.zeros(0)
    sp.newton_terms_into(r, J_bb, np.empty((6, 0)), np.empty((0, 6)), np.empty(sp.newton_work_size(0)),
                         *body.arrays, *body.elastic_matrices, True, 1.0, 1.0, A, psi, empty, empty, v, dv,
                         empty, np.zeros(6), np.zeros((0, 3)), np.zeros((6, 0)), c_a, c_v)
    return r, J_bb


def rk4(rate, y, dt, steps):
    """y after ``steps`` classical Runge-Kutta steps of dt (the tests' own integrations)."""
    for _ in range(steps):
        k1 = rate(y)
        k2 = rate(y + dt / 2 * k1)
        k3 = rate(y + dt / 2 * k2)
        k4 = rate(y + dt * k3)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return y


def accelerations(body, A, v):
    """v' of the torque-free body from the shared kernels: M v' = -h."""
    arrays = body.arrays
    M = sp.mass_matrix(*arrays, body.elastic_matrices[0], A, np.zeros(0))
    h = sp.quadratic_velocity(*arrays, A, np.zeros(0), v, 1.0, 1.0)
    return np.linalg.solve(M, -h)


def test_rigid_body_against_eulers_equations():
    """With the centre at the origin the omega rows are Euler's J omega' + omega x J omega = 0;
    with it offset the centre of mass does not accelerate and omega' is the same."""
    J = np.diag([0.4, 0.7, 0.9])
    omega = np.array([1.3, -0.4, 2.1])
    A = rotation(13)
    euler = np.array([(J[1, 1] - J[2, 2]) * omega[1] * omega[2] / J[0, 0],
                      (J[2, 2] - J[0, 0]) * omega[2] * omega[0] / J[1, 1],
                      (J[0, 0] - J[1, 1]) * omega[0] * omega[1] / J[2, 2]])
    for centre in ((0.0, 0.0, 0.0), (0.1, -0.2, 0.3)):
        body = SpatialRigidBody("r", 3.0, J, centre=centre)
        v = np.concatenate([np.array([0.5, 0.1, -0.2]) - A @ np.cross(omega, centre), omega])  # any R'
        dv = accelerations(body, A, v)
        assert np.abs(dv[3:] - euler).max() <= 1e-13 * np.abs(euler).max()
        c = np.asarray(centre)
        centre_acceleration = dv[:3] + A @ (np.cross(dv[3:], c) + np.cross(omega, np.cross(omega, c)))
        assert np.abs(centre_acceleration).max() <= 1e-13 * np.abs(dv).max()
    c = np.array([0.1, -0.2, 0.3])  # the parallel axes: J about the origin from J about the centre
    J_O = J + 3.0 * (c @ c * np.eye(3) - np.outer(c, c))
    assert np.abs(SpatialRigidBody("r", 3.0, J, centre=c).spatial.inertia_tensor(np.zeros(0)) - J_O).max() <= 1e-15
    gyroscopic = sp.quadratic_velocity(*SpatialRigidBody("r", 3.0, J).arrays, A, np.zeros(0), v, 1.0, 1.0)
    assert np.abs(gyroscopic[3:] - np.cross(omega, J @ omega)).max() <= 1e-14 * np.abs(J @ omega).max() ** 2
    assert not np.any(gyroscopic[:3])


def test_rigid_newton_border_against_central_differences():
    """newton_terms_into's 6 x 6 block for the rigid body's arrays (n = 0) against differences of
    its residual over x = [R, psi] with Newmark's v = v_int + c_v x, v' = a_int + c_a x."""
    rng = np.random.default_rng(14)
    A_n, x0 = rotation(15), np.concatenate([rng.standard_normal(3), 0.3 * rng.standard_normal(3)])
    v_int, a_int, c_a, c_v = rng.standard_normal(6), rng.standard_normal(6), 40.0, 7.0

    def residual(x):
        return rigid_terms(TOP, A_n @ expm(skew(x[3:])), x[3:], v_int + c_v * x, a_int + c_a * x, c_a, c_v)

    _, J = residual(x0)
    fd = np.column_stack([derivatives(lambda e: residual(x0 + e * d)[0], 0.0, 1e-3)[1] for d in np.eye(6)])
    assert np.abs(J - fd).max() <= 1e-9 * np.abs(fd).max()


def test_torque_free_symmetric_top_precesses_at_the_analytic_rates():
    """A symmetric top (J_1 = J_2) with an offset centre of mass, integrated (RK4, in the test)
    from the kernels' v' = -M^-1 h: in the body frame omega precesses about the symmetry axis at
    (J_3 - J_1) omega_3 / J_1; in space the symmetry axis precesses about the angular momentum
    about the centre at |H| / J_1; the centre of mass moves uniformly."""
    J1, J3 = 0.4, 0.7
    c = np.asarray(TOP.centre)
    w_perp, w3 = 0.8, 3.0
    A0, omega0, u_c = rotation(16), np.array([w_perp, 0.0, w3]), np.array([0.2, -0.1, 0.05])
    R0 = np.array([1.0, 2.0, -0.5]) - A0 @ c
    state = np.concatenate([R0, u_c - A0 @ np.cross(omega0, c), omega0, A0.ravel()])

    def rate(y):
        A = y[9:].reshape(3, 3)
        dv = accelerations(TOP, A, y[3:9])
        return np.concatenate([y[3:6], dv, (A @ skew(y[6:9])).ravel()])

    dt, steps = 2e-3, 1000
    state = rk4(rate, state, dt, steps)
    t = dt * steps
    A, omega = state[9:].reshape(3, 3), state[6:9]
    Omega = (J3 - J1) / J1 * w3
    assert np.abs(omega - [w_perp * np.cos(Omega * t), w_perp * np.sin(Omega * t), w3]).max() <= 1e-9
    H = A0 @ np.diag([J1, J1, J3]) @ omega0
    axis = expm(skew(np.linalg.norm(H) / J1 * t * H / np.linalg.norm(H))) @ A0[:, 2]
    assert np.abs(A[:, 2] - axis).max() <= 1e-9
    centre = state[:3] + A @ c
    assert np.abs(centre - (R0 + A0 @ c + u_c * t)).max() <= 1e-10


def constrained_accelerations(body, joints, tables, x, A, v, t, g=np.zeros(3), extra=0.0):
    """v' and lambda of one rigid body (unknowns 0..5) held by ``joints``: M v' + h + G^T lambda
    = Q (gravity, and ``extra``), G v' = gamma, from the kernels (the loop's index-1 form, for the
    tests' integrations)."""
    arrays = body.arrays
    M = sp.mass_matrix(*arrays, body.elastic_matrices[0], A[0], np.zeros(0))
    h = sp.quadratic_velocity(*arrays, A[0], np.zeros(0), v, 1.0, 1.0)
    none = np.zeros((0, 3))
    Q = sp.generalized_force(arrays[0], arrays[1], arrays[3], A[0], np.zeros(0), none, np.zeros((0, 3, 0)), none,
                             np.zeros(0, bool), none, np.zeros((0, 3, 0)), np.zeros(0, bool), g)[0] + extra
    m = tables.rows
    C, G, nu, gamma, work = np.empty(m), np.empty((m, 6)), np.empty(m), np.empty(m), np.empty(tables.work_size)
    drive = drives(joints, t)
    constraint_terms_into(*tables[:4], drive, x, A, C, G, work)
    constraint_rhs_into(*tables[:4], drive, x, v, A, nu, gamma, work)
    solution = np.linalg.solve(np.block([[M, G.T], [G, np.zeros((m, m))]]), np.concatenate([Q - h, gamma]))
    return solution[:6], solution[6:], C


@pytest.mark.parametrize("kind", ["revolute", "spherical"])
def test_a_compound_pendulum_swings_at_its_analytic_period(kind):
    """A rigid body hung from the ground by a revolute about x (or a spherical joint, swinging in
    the plane of a principal axis), released at 1 rad: integrated (RK4, in the test) from the
    kernels' v' and lambda, its period is the elliptic-integral one,
    T = 4 sqrt(J_P / (m g d)) K(sin^2(theta0 / 2)); energy and the rows hold."""
    m, d, J_xx, theta0, g = 2.0, 0.5, 0.02, 1.0, np.array([0.0, 0.0, -9.81])
    pivot_body, pivot = np.array([0.1, 0.2, 0.0]), np.array([0.3, -0.2, 1.0])
    A0 = expm(skew([theta0, 0.0, 0.0]))
    body = SpatialRigidBody("pendulum", m, np.diag([J_xx, 0.03, 0.015]), centre=(0.1, 0.2, -d),
                            R0=tuple(pivot - A0 @ pivot_body))
    joints = [SpatialJoint("pivot", kind, Marker(None, tuple(pivot), (1.0, 0.0, 0.0)),
                           Marker("pendulum", tuple(pivot_body), (1.0, 0.0, 0.0)))]
    tables = joint_tables(joints, [body], [0])
    check_assembly(joints, tables, np.concatenate([body.R0, np.zeros(3)]), A0[None])

    def rate(y):  # y = [R, A (9), v = [R', omega]]
        A = y[3:12].reshape(3, 3)
        dv = constrained_accelerations(body, joints, tables, np.concatenate([y[:3], np.zeros(3)]), A[None],
                                       y[12:], 0.0, g)[0]
        return np.concatenate([y[12:15], (A @ skew(y[15:])).ravel(), dv])

    def angle(y):
        r = y[3:12].reshape(3, 3) @ np.array([0.0, 0.0, -d])  # pivot to centre of mass
        return np.arctan2(r[1], -r[2])

    def energy(y):
        A, v = y[3:12].reshape(3, 3), y[12:]
        M = sp.mass_matrix(*body.arrays, body.elastic_matrices[0], A, np.zeros(0))
        return 0.5 * v @ M @ v - m * g @ (y[:3] + A @ np.asarray(body.centre))

    y = np.concatenate([body.R0, A0.ravel(), np.zeros(6)])
    E0, dt, t, crossings = energy(y), 1e-3, 0.0, []
    while len(crossings) < 2:
        previous, y, t = angle(y), rk4(rate, y, dt, 1), t + dt
        if np.sign(angle(y)) != np.sign(previous):
            crossings.append(t - dt * angle(y) / (angle(y) - previous))
    period = 2 * (crossings[1] - crossings[0])
    J_P = J_xx + m * d**2
    want = 4 * np.sqrt(J_P / (m * 9.81 * d)) * ellipk(np.sin(theta0 / 2) ** 2)
    assert period == pytest.approx(want, rel=1e-9)
    assert abs(energy(y) - E0) <= 1e-9 * m * 9.81 * d
    C = constrained_accelerations(body, joints, tables, np.concatenate([y[:3], np.zeros(3)]),
                                  y[3:12].reshape(1, 3, 3), y[12:], t, g)[2]
    assert np.abs(C).max() <= 1e-9


def test_a_driven_revolute_applies_the_torque_of_the_spin_up():
    """A rigid body on a revolute about z at its centre of mass, driven by spin_up: the kernels'
    v' is the prescribed angular acceleration and the joint's loads on the body
    (marker_loads_into) are the moment J_zz theta'' about z and no force."""
    J = np.diag([0.3, 0.4, 0.5])
    body = SpatialRigidBody("rotor", 4.0, J)
    spin_up = TimeFunction("spin_up", {"rate": 3.0, "time": 2.0})
    joints = [SpatialJoint("motor", "revolute", Marker(None), Marker("rotor"), spin_up)]
    tables = joint_tables(joints, [body], [0])
    t = 0.7
    A = expm(skew([0.0, 0.0, spin_up.value(t)]))[None]
    x, v = np.zeros(6), np.array([0.0, 0.0, 0.0, 0.0, 0.0, spin_up.rate(t)])
    check_assembly(joints, tables, x, A, t)
    dv, lam, _ = constrained_accelerations(body, joints, tables, x, A, v, t)
    assert np.abs(dv - [0.0, 0.0, 0.0, 0.0, 0.0, spin_up.acceleration(t)]).max() <= 1e-13
    forces, moments = np.empty((2, 3)), np.empty((2, 3))
    marker_loads_into(*tables[:4], x, A, lam, forces, moments, np.empty(tables.work_size))
    assert np.abs(forces[1]).max() <= 1e-13
    assert np.abs(moments[1] - [0.0, 0.0, 0.5 * spin_up.acceleration(t)]).max() <= 1e-13


def test_point_mass_terms():
    r, J = np.empty(3), np.empty((3, 3))
    point_mass_terms_into(r, J, 2.0, np.array([0.0, 0.0, -9.81]), np.array([1.0, 2.0, 3.0]),
                          np.array([0.5, 1.0, -8.31]), 1e4)
    assert np.allclose(r, [0.0, 0.0, 0.0], atol=1e-12) and np.array_equal(J, 2e4 * np.eye(3))
