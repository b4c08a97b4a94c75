"""Joints as constraint equations C(Q, t) = 0 with analytic Jacobians (paper Eq. 23-24).

A joint describes itself as one row of the joint table (stepper.model.tables) when a Problem is
made: its kind, its body points and constants. The equations are evaluated by the compiled
functions below over that table, for the Python callers (initial state, checks) and the step
loop alike. Points on flexible bodies move with the deformation: their Jacobian includes the
elastic coordinates (Eq. 9). Drivers take their prescribed angle, rate and acceleration from
``drive`` (one row per joint), evaluated at the time asked for.
"""
from dataclasses import dataclass
from typing import Callable

import numpy as np

from stepper.model.bodies import point_jacobian_rate, point_position_jacobian_into
from stepper.runtime.compiled import kernel
from stepper.model.tables import (ANGLE_DRIVER, FLOATING, J_A, J_ANGLE, J_B, J_KIND, J_NX, J_NY, J_ROW, J_THETA_A,
                            J_THETA_B, J_X, J_Y, KIND, P_BODY, P_COLUMNS, P_SHAPE, POINT_ON_LINE, R0X, R0Y, REVOLUTE,
                            SIZE, START, THETA0, WELD)
from stepper.model.time_functions import series


@dataclass(frozen=True)
class BodyPoint:
    body: str
    point: tuple = (0.0, 0.0)  # body-frame reference coordinates, m


@dataclass
class Revolute:
    """Point ``a`` coincides with point ``b`` of another body, or with ``ground`` (m)."""

    name: str
    a: BodyPoint
    b: BodyPoint | None = None
    ground: tuple = (0.0, 0.0)
    n_eq = 2
    kind = REVOLUTE

    def points(self):
        return [self.a] if self.b is None else [self.a, self.b]

    def angle_bodies(self):
        return []

    def constants(self):
        return tuple(self.ground)


@dataclass
class PointOnLine:
    """Slider: point ``a`` stays on the ground line through ``origin`` along ``direction``."""

    name: str
    a: BodyPoint
    origin: tuple = (0.0, 0.0)
    direction: tuple = (1.0, 0.0)
    n_eq = 1
    kind = POINT_ON_LINE

    def __post_init__(self):
        d = np.asarray(self.direction, float)
        if not np.linalg.norm(d) > 0:
            raise ValueError(f"joint {self.name!r}: the line direction must be non-zero")
        self.normal = np.array([-d[1], d[0]]) / np.linalg.norm(d)

    def points(self):
        return [self.a]

    def angle_bodies(self):
        return []

    def constants(self):
        return (*self.origin, *self.normal)


@dataclass
class AngleDriver:
    """Prescribes a body's frame angle theta(t) (rad); give its first two derivatives."""

    name: str
    body: str
    angle: Callable[[float], float]
    rate: Callable[[float], float]
    acceleration: Callable[[float], float]
    n_eq = 1
    kind = ANGLE_DRIVER

    def points(self):
        return []

    def angle_bodies(self):
        return [self.body]

    def constants(self):
        return ()

    def drive(self, times):
        """(angle, rate, acceleration) at each of ``times``, (times, 3)."""
        return np.column_stack([series(f, times) for f in (self.angle, self.rate, self.acceleration)])


@dataclass
class Weld:
    """Point ``a`` coincides with point ``b`` and the frames keep the relative angle ``angle``
    (rad): a clamp, e.g. an appendage on a hub."""

    name: str
    a: BodyPoint
    b: BodyPoint
    angle: float = 0.0
    n_eq = 3
    kind = WELD

    def points(self):
        return [self.a, self.b]

    def angle_bodies(self):
        return [self.a.body, self.b.body]

    def constants(self):
        return (0.0, 0.0, 0.0, 0.0, self.angle)


def joint_table(joints, bodies, starts):
    """JI, JF, PI, PF, JN (stepper.model.tables) of ``joints`` on ``bodies`` whose coordinates start
    at ``starts``; errors name the joint and the unknown body."""
    names = [b.name for b in bodies]
    JI, JF = np.zeros((len(joints), 6), dtype=np.int64), np.zeros((len(joints), 5))
    PI, PF, shapes, offset = [], [], [], 0
    row = 0
    for j, joint in enumerate(joints):
        JI[j, J_KIND], JI[j, J_ROW], JI[j, J_B] = joint.kind, row, -1
        row += joint.n_eq
        for column, bp in zip((J_A, J_B), joint.points()):
            if bp.body not in names:
                raise ValueError(f"joint {joint.name!r} names unknown body {bp.body!r}; bodies: {names}")
            body = bodies[names.index(bp.body)]
            h = body.point(*bp.point)
            JI[j, column] = len(PI)
            attachment = body.attachment(*bp.point, f"joint {joint.name!r}") if hasattr(body, "attachment") else -1
            PI.append((names.index(bp.body), offset, h.N.shape[1], attachment))
            PF.append(h.p0)
            shapes.append(np.ascontiguousarray(h.N, float).ravel())
            offset += h.N.size
        for column, name in zip((J_THETA_A, J_THETA_B), joint.angle_bodies()):
            if name not in names:
                raise ValueError(f"driver {joint.name!r} names unknown body {name!r}; bodies: {names}")
            if bodies[names.index(name)].n_frame < 3:
                raise ValueError(f"joint {joint.name!r}: body {name!r} has no frame angle (a point mass?)")
            JI[j, column] = starts[names.index(name)] + 2
        constants = joint.constants()
        JF[j, :len(constants)] = constants
    return (JI, JF, np.array(PI, dtype=np.int64).reshape(-1, 4), np.array(PF, float).reshape(-1, 2),
            np.concatenate(shapes) if shapes else np.zeros(0))


def drives(joints, t) -> np.ndarray:
    """Per joint, a driver's prescribed (angle, rate, acceleration) at t (zero for the others);
    for an array of times, at each: (times, joints, 3)."""
    times = np.atleast_1d(np.asarray(t, float))
    out = np.zeros((times.size, len(joints), 3))
    for j, joint in enumerate(joints):
        if joint.kind == ANGLE_DRIVER:
            out[:, j] = joint.drive(times)
    return out if np.ndim(t) else out[0]


@kernel
def _point_body(BI, PI, JN, p):
    """A joint point's body, that body's coordinates (start, size) and the point's shape rows N."""
    b, o = PI[p, P_BODY], PI[p, P_SHAPE]
    return b, BI[b, START], BI[b, SIZE], JN[o:o + 2 * PI[p, P_COLUMNS]].reshape((2, PI[p, P_COLUMNS]))


@kernel
def _point(BI, BF, PI, PF, JN, p, Q, position, J):
    """A joint point's inertial position (2,) and Jacobian over its body's coordinates (2, n),
    into position and J (2 x the largest body's size; returns its 2 x n part)."""
    b, s, n, N = _point_body(BI, PI, JN, p)
    point_position_jacobian_into(BI[b, KIND], BI[b, FLOATING] != 0, BF[b, THETA0], BF[b, R0X:R0Y + 1], PF[p], N,
                                 Q[s:s + n], position, J[:, :n])
    return J[:, :n]


@kernel
def constraint_work_size(BI):
    """Doubles of constraint_terms_into's workspace: a point's position, its Jacobian over the
    largest body and the joint's vector."""
    largest = 0
    for b in range(BI.shape[0]):
        largest = max(largest, BI[b, SIZE])
    return 4 + 2 * largest


@kernel
def constraint_terms(BI, BF, JI, JF, PI, PF, JN, drive, Q, C, C_Q):
    """C(Q, t) (m,) into C and C_Q (m x n) into the zeroed C_Q, each point evaluated once."""
    constraint_terms_into(BI, BF, JI, JF, PI, PF, JN, drive, Q, C, C_Q, np.empty(constraint_work_size(BI)))


@kernel
def constraint_terms_into(BI, BF, JI, JF, PI, PF, JN, drive, Q, C, C_Q, work):
    """constraint_terms with its workspace (constraint_work_size(BI) doubles)."""
    position, r, J_all = work[:2], work[2:4], work[4:].reshape((2, (work.size - 4) // 2))
    for j in range(JI.shape[0]):
        kind, row = JI[j, J_KIND], JI[j, J_ROW]
        if kind == ANGLE_DRIVER:
            C[row] = Q[JI[j, J_THETA_A]] - drive[j, 0]
            C_Q[row, JI[j, J_THETA_A]] += 1.0
            continue
        r[0] = r[1] = 0.0
        for point, sign in ((JI[j, J_A], 1.0), (JI[j, J_B], -1.0)):
            if point < 0:  # the ground point or line origin
                r[0] -= JF[j, J_X]
                r[1] -= JF[j, J_Y]
                continue
            J = _point(BI, BF, PI, PF, JN, point, Q, position, J_all)
            r[0] += sign * position[0]
            r[1] += sign * position[1]
            s = BI[PI[point, P_BODY], START]
            for i in range(J.shape[1]):
                if kind == POINT_ON_LINE:
                    C_Q[row, s + i] += JF[j, J_NX] * J[0, i] + JF[j, J_NY] * J[1, i]
                else:
                    C_Q[row, s + i] += sign * J[0, i]
                    C_Q[row + 1, s + i] += sign * J[1, i]
        if kind == POINT_ON_LINE:
            C[row] = JF[j, J_NX] * r[0] + JF[j, J_NY] * r[1]
            continue
        C[row], C[row + 1] = r[0], r[1]
        if kind == WELD:
            C[row + 2] = Q[JI[j, J_THETA_B]] - Q[JI[j, J_THETA_A]] - JF[j, J_ANGLE]
            C_Q[row + 2, JI[j, J_THETA_B]] += 1.0
            C_Q[row + 2, JI[j, J_THETA_A]] -= 1.0


@kernel
def constraint_time_derivatives(JI, drive, m):
    """(C_t, C_tt), nonzero in the drivers' rows."""
    C_t, C_tt = np.zeros(m), np.zeros(m)
    for j in range(JI.shape[0]):
        if JI[j, J_KIND] == ANGLE_DRIVER:
            C_t[JI[j, J_ROW]], C_tt[JI[j, J_ROW]] = -drive[j, 1], -drive[j, 2]
    return C_t, C_tt


@kernel
def constraint_acceleration_rhs(BI, BF, JI, JF, PI, PF, JN, drive, Q, dQ, m):
    """tau of Eq. 26 (m,): constraint_acceleration_rhs_into, into a new array."""
    tau = np.empty(m)
    constraint_acceleration_rhs_into(BI, BF, JI, JF, PI, PF, JN, drive, Q, dQ, tau)
    return tau


@kernel
def constraint_acceleration_rhs_into(BI, BF, JI, JF, PI, PF, JN, drive, Q, dQ, tau):
    """tau of Eq. 26 into tau: C_Q Qdd = tau = -C_tt - (d C_Q/dt) Qdot, the Jacobian's rate from
    each point's acceleration at Qdd = 0 (stepper.model.bodies.point_jacobian_rate); angle rows
    are linear, a driver's -C_tt its prescribed acceleration."""
    tau[:] = 0.0
    for j in range(JI.shape[0]):
        kind, row = JI[j, J_KIND], JI[j, J_ROW]
        if kind == ANGLE_DRIVER:
            tau[row] = drive[j, 2]
            continue
        a0 = a1 = 0.0
        for point, sign in ((JI[j, J_A], 1.0), (JI[j, J_B], -1.0)):
            if point >= 0:  # not the ground
                b, s, n, N = _point_body(BI, PI, JN, point)
                p0, p1 = point_jacobian_rate(BI[b, KIND], BI[b, FLOATING] != 0, PF[point], N, Q[s:s + n], dQ[s:s + n])
                a0, a1 = a0 + sign * p0, a1 + sign * p1
        if kind == POINT_ON_LINE:
            tau[row] -= JF[j, J_NX] * a0 + JF[j, J_NY] * a1
        else:
            tau[row] -= a0
            tau[row + 1] -= a1


@kernel
def point_reactions_into(JI, JF, multipliers, forces, torques):
    """The joints' forces on their body points (rows of the point table PI, inertial, N) into
    ``forces`` (points x 2) and their torques on frame angles (N m) into ``torques`` (one per
    coordinate, zero but at angles): -lambda^T dC/dr_point and -lambda^T dC/dtheta for the
    multipliers lambda (N, N m; the joints' rows): a revolute's or a weld's -lambda on point a
    and +lambda on point b, a slider's -lambda n on its point; a driver's -lambda on its angle,
    a weld's angle row -lambda on the angle of b and +lambda on that of a."""
    forces[:] = 0.0
    torques[:] = 0.0
    for j in range(JI.shape[0]):
        kind, row = JI[j, J_KIND], JI[j, J_ROW]
        if kind == ANGLE_DRIVER:
            torques[JI[j, J_THETA_A]] -= multipliers[row]
            continue
        if kind == WELD:
            torques[JI[j, J_THETA_B]] -= multipliers[row + 2]
            torques[JI[j, J_THETA_A]] += multipliers[row + 2]
        for point, sign in ((JI[j, J_A], -1.0), (JI[j, J_B], 1.0)):
            if point < 0:  # the ground
                continue
            if kind == POINT_ON_LINE:
                forces[point, 0] += sign * multipliers[row] * JF[j, J_NX]
                forces[point, 1] += sign * multipliers[row] * JF[j, J_NY]
            else:
                forces[point, 0] += sign * multipliers[row]
                forces[point, 1] += sign * multipliers[row + 1]
