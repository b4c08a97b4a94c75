"""Basic constraints between two markers i and j (issue 23 item 5; Shabana's "dot-1" and
"dot-2"), from which every spatial joint is built (its module's CONSTRAINTS), and the compiled
functions that evaluate a table of them (stepper.model.spatial_joints.table) for the step loop:

- spherical (3 rows): p_i - p_j = 0, the points coincide;
- dot-1 (1 row): a_i . b_j = 0, an axis of marker i stays perpendicular to an axis of marker j;
- dot-2 (1 row): a_i . (p_j - p_i) = 0, marker j's point stays in the plane through p_i across a_i;
  driven, a_i . (p_j - p_i) = s(t): a prescribed translation along a_i;
- angle (1 row, driven): theta - theta_d(t) = 0, theta = atan2(x_j . y_i, x_j . x_i) the angle
  from marker i's x axis to marker j's about z_i (its revolute's axis), the difference wrapped
  to [-pi, pi) so that the angle may grow without bound.

Per state: the rows C, their Jacobian C_x over the unknowns x (global; each body's [R, psi, q],
psi the step's incremental rotation: at psi = 0 C_x is also the velocity's matrix G, C' = G v
+ C_t), the velocity right-hand side nu = -C_t (G v = nu) and the acceleration one gamma =
-G' v - C_tt (G v' = gamma), for consistent initial velocities and accelerations. A driven
row's prescribed value, rate and acceleration are the joint's row of ``drive`` (joints x 3).
"""
from dataclasses import dataclass

import numpy as np

from stepper.model.frames.spatial import _dot
from stepper.model.spatial_joints.markers import marker_columns, marker_views, markers_into
from stepper.model.spatial_joints.table import (ANGLE, C_AXIS_I, C_AXIS_J, C_DRIVEN, C_I, C_J, C_JOINT, C_KIND,
                                                C_ROW, DOT1, DOT2, M_START, SPHERICAL)
from stepper.runtime.compiled import kernel

AXES = "xyz"


@dataclass(frozen=True)
class Basic:
    """One basic constraint of a joint: its kind (stepper.model.spatial_joints.table), the axes
    of markers i and j it uses (0, 1, 2: x, y, z), whether the joint's drive is subtracted, and
    what it keeps (for the assembly check's message)."""

    kind: int
    axis_i: int = 0
    axis_j: int = 0
    driven: bool = False
    keeps: str = ""

    @property
    def rows(self) -> int:
        return 3 if self.kind == SPHERICAL else 1

    def uses(self) -> tuple:
        """The vectors of markers i and j it reads, as M_USES bits (0: the point, 1 + k: axis k)."""
        axis_i, axis_j = 1 << (1 + self.axis_i), 1 << (1 + self.axis_j)
        return {SPHERICAL: (1, 1), DOT1: (axis_i, axis_j), DOT2: (1 | axis_i, 1), ANGLE: (0b110, 0b10)}[self.kind]


def spherical() -> Basic:
    return Basic(SPHERICAL, keeps="its markers' points coincide")


def dot1(axis_i: str, axis_j: str, keeps: str) -> Basic:
    return Basic(DOT1, AXES.index(axis_i), AXES.index(axis_j), keeps=keeps)


def dot2(axis_i: str, keeps: str, driven: bool = False) -> Basic:
    return Basic(DOT2, AXES.index(axis_i), driven=driven, keeps=keeps)


def angle() -> Basic:
    return Basic(ANGLE, driven=True, keeps="the angle from marker i's x axis to marker j's about z follows its "
                                         "driver")


@kernel
def _add_row(C_x, row, MI, m, k, w, weight, jacobians):
    """C_x[row] += weight w^T dv_k/dx over marker m's columns (v_k its vector k)."""
    s = MI[m, M_START]
    for c in range(marker_columns(MI, m)):
        C_x[row, s + c] += weight * (w[0] * jacobians[m, k, 0, c] + w[1] * jacobians[m, k, 1, c] +
                                     w[2] * jacobians[m, k, 2, c])


@kernel
def wrap_angle(angle):
    """angle + 2 pi k in [-pi, pi)."""
    return angle - 2.0 * np.pi * np.floor((angle + np.pi) / (2.0 * np.pi))


@kernel
def constraint_terms_into(MI, MF, MN, CI, drive, x, A, C, C_x, work):
    """The rows C (m) and their Jacobian C_x (m x x.size, overwritten) at the unknowns x, the
    bodies' orientations A at their psi (bodies x 3 x 3) and the drive (joints x 3) of the time.
    ``work``: marker_work_size(MI) doubles."""
    markers_into(MI, MF, MN, x, x, A, False, work)
    values, _, _, jacobians, scratch = marker_views(MI, work)
    d, w = scratch[:3], scratch[3:6]
    C_x[:] = 0.0
    for b in range(CI.shape[0]):
        kind, row, i, j = CI[b, C_KIND], CI[b, C_ROW], CI[b, C_I], CI[b, C_J]
        ai, aj = 1 + CI[b, C_AXIS_I], 1 + CI[b, C_AXIS_J]
        prescribed = drive[CI[b, C_JOINT], 0] if CI[b, C_DRIVEN] else 0.0
        if kind == SPHERICAL:
            for a in range(3):
                C[row + a] = values[i, 0, a] - values[j, 0, a]
                for m, sign in ((i, 1.0), (j, -1.0)):
                    s = MI[m, M_START]
                    for c in range(marker_columns(MI, m)):
                        C_x[row + a, s + c] += sign * jacobians[m, 0, a, c]
        elif kind == DOT1:
            C[row] = _dot(values[i, ai], values[j, aj])
            _add_row(C_x, row, MI, i, ai, values[j, aj], 1.0, jacobians)
            _add_row(C_x, row, MI, j, aj, values[i, ai], 1.0, jacobians)
        elif kind == DOT2:
            for a in range(3):
                d[a] = values[j, 0, a] - values[i, 0, a]
            C[row] = _dot(values[i, ai], d) - prescribed
            _add_row(C_x, row, MI, i, ai, d, 1.0, jacobians)
            _add_row(C_x, row, MI, j, 0, values[i, ai], 1.0, jacobians)
            _add_row(C_x, row, MI, i, 0, values[i, ai], -1.0, jacobians)
        else:  # ANGLE: theta = atan2(s, c), s = x_j . y_i, c = x_j . x_i
            sine, cosine = _dot(values[j, 1], values[i, 2]), _dot(values[j, 1], values[i, 1])
            r2 = sine * sine + cosine * cosine
            C[row] = wrap_angle(np.arctan2(sine, cosine) - prescribed)
            for a in range(3):  # d theta = (c ds - s dc) / r2
                w[a] = (cosine * values[i, 2, a] - sine * values[i, 1, a]) / r2
            _add_row(C_x, row, MI, j, 1, w, 1.0, jacobians)
            _add_row(C_x, row, MI, i, 2, values[j, 1], cosine / r2, jacobians)
            _add_row(C_x, row, MI, i, 1, values[j, 1], -sine / r2, jacobians)


@kernel
def _second_rate(a, da, ra, b, db, rb):
    """(a . b)'' at v' = 0: ra . b + 2 a' . b' + a . rb, from values, velocities and rates."""
    return _dot(ra, b) + 2.0 * _dot(da, db) + _dot(a, rb)


@kernel
def constraint_rhs_into(MI, MF, MN, CI, drive, x, v, A, nu, gamma, work):
    """The velocity right-hand side nu = -C_t (m) and the acceleration one gamma = -G' v - C_tt
    (m) at the unknowns x (psi = 0: the state), velocities v, orientations A and the drive of the
    time. ``work``: marker_work_size(MI) doubles."""
    markers_into(MI, MF, MN, x, v, A, True, work)
    values, velocities, rates, _, scratch = marker_views(MI, work)
    d, dd, rd = scratch[:3], scratch[3:6], scratch[6:9]
    for b in range(CI.shape[0]):
        kind, row, i, j = CI[b, C_KIND], CI[b, C_ROW], CI[b, C_I], CI[b, C_J]
        ai, aj = 1 + CI[b, C_AXIS_I], 1 + CI[b, C_AXIS_J]
        driven = CI[b, C_DRIVEN] != 0
        rate = drive[CI[b, C_JOINT], 1] if driven else 0.0
        acceleration = drive[CI[b, C_JOINT], 2] if driven else 0.0
        if kind == SPHERICAL:
            for a in range(3):
                nu[row + a] = 0.0
                gamma[row + a] = rates[j, 0, a] - rates[i, 0, a]
            continue
        nu[row] = rate
        if kind == DOT1:
            gamma[row] = -_second_rate(values[i, ai], velocities[i, ai], rates[i, ai], values[j, aj],
                                       velocities[j, aj], rates[j, aj])
        elif kind == DOT2:
            for a in range(3):
                d[a] = values[j, 0, a] - values[i, 0, a]
                dd[a] = velocities[j, 0, a] - velocities[i, 0, a]
                rd[a] = rates[j, 0, a] - rates[i, 0, a]
            gamma[row] = acceleration - _second_rate(values[i, ai], velocities[i, ai], rates[i, ai], d, dd, rd)
        else:  # ANGLE: theta'' = (c s'' - s c'') / r2 - 2 theta' (c c' + s s') / r2
            sine, cosine = _dot(values[j, 1], values[i, 2]), _dot(values[j, 1], values[i, 1])
            d_sine = _dot(velocities[j, 1], values[i, 2]) + _dot(values[j, 1], velocities[i, 2])
            d_cosine = _dot(velocities[j, 1], values[i, 1]) + _dot(values[j, 1], velocities[i, 1])
            r_sine = _second_rate(values[j, 1], velocities[j, 1], rates[j, 1], values[i, 2], velocities[i, 2],
                                  rates[i, 2])
            r_cosine = _second_rate(values[j, 1], velocities[j, 1], rates[j, 1], values[i, 1], velocities[i, 1],
                                    rates[i, 1])
            r2 = sine * sine + cosine * cosine
            theta_rate = (cosine * d_sine - sine * d_cosine) / r2
            gamma[row] = acceleration - (cosine * r_sine - sine * r_cosine) / r2 + \
                2.0 * theta_rate * (cosine * d_cosine + sine * d_sine) / r2
