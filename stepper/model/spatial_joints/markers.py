"""Markers: a point and an orthonormal triad (x, y, z) on a body, where a joint acts (issue 23
item 5). A joint's axis is its markers' z.

- On a flexible body the point moves with the deformation, u0 + N_u q, and the triad turns with
  its section's small rotation N_rot q (a beam's rotational dofs): an axis e0 becomes
  e0 + (N_rot q) x e0 = e0 + N_e q (stepper.model.frames.spatial.direction_shape), in the frame
  turned by A. The triad stays orthonormal to first order in q.
- On a rigid body (a flexible one with n = 0) both are fixed in the body.
- On a point mass the point is the mass (its unknowns [R]); its triad does not turn.
- On the ground (``body`` None) both are fixed in space (inertial, m).
- On a named face of a solid (``face``: its interface, rigid or averaged, issue 24) the point and
  the small rotation are the interface's: the body's ``face(name)`` gives them as ``point`` does.

markers_into evaluates every marker of the table (stepper.model.spatial_joints.table) at a
state once per call, for all the basic constraints that share it: each vector's inertial value,
its Jacobian over its body's unknowns ([R, psi, q] or [R]), and with rates its velocity and its
acceleration at v' = 0 (frames.spatial.body_vector_kinematics_into).
"""
from dataclasses import dataclass

import numpy as np

from stepper.model.frames.spatial import (SMALL_WORK, body_vector_jacobian_into, body_vector_kinematics_into,
                                          direction_shape)
from stepper.model.spatial_joints.table import (ALL_VECTORS, FRAME, GROUND, M_BODY, M_ELASTIC, M_KIND, M_SHAPES,
                                                M_START, M_USES, MF_AXES, MF_COLUMNS, MF_POINT, MI_COLUMNS, POINT,
                                                VECTORS)
from stepper.runtime.compiled import kernel

PARALLEL_BELOW = 1e-6  # |x x z| / (|x| |z|) below which a given x axis is taken as parallel to z


@dataclass(frozen=True)
class Marker:
    """A point (m) and a triad on body ``body`` (body frame; None: the ground, inertial), or the
    interface point of its face ``face``. The triad's z is ``axis`` (normalised); its x is
    ``x_axis`` made perpendicular to z (Gram-Schmidt; by default the coordinate axis farthest
    from z, so any axis has one), y = z x x."""

    body: str | None
    point: tuple = (0.0, 0.0, 0.0)
    axis: tuple = (0.0, 0.0, 1.0)
    x_axis: tuple | None = None
    face: str | None = None

    def triad(self, where: str) -> np.ndarray:
        """The axes x, y, z as rows (3 x 3); ``where`` names the marker in an error."""
        z = np.asarray(self.axis, float)
        if z.shape != (3,) or not np.all(np.isfinite(z)) or not np.linalg.norm(z) > 0:
            raise ValueError(f"{where}: axis {tuple(np.ravel(z))} is not a non-zero 3-vector; give its 3 components "
                             "(body frame)")
        z = z / np.linalg.norm(z)
        x = np.eye(3)[np.argmin(np.abs(z))] if self.x_axis is None else np.asarray(self.x_axis, float)
        if x.shape != (3,) or not np.all(np.isfinite(x)) or \
                not np.linalg.norm(np.cross(x, z)) > PARALLEL_BELOW * np.linalg.norm(x):
            raise ValueError(f"{where}: x_axis {tuple(np.ravel(x))} is zero or parallel to the axis "
                             f"{tuple(z)}; give an x_axis across it")
        x = x - (x @ z) * z
        x /= np.linalg.norm(x)
        return np.array([x, np.cross(z, x), z])


def marker_rows(marker: Marker, body, index: int, start: int, offset: int, where: str):
    """The marker's MI row, MF row and MN part (stepper.model.spatial_joints.table) on ``body``
    (None: the ground), the body's row ``index`` and first unknown ``start``, its shapes at
    ``offset`` in MN, every vector used. A body gives ``point(x, y, z)``: the body point's p0 (3,),
    N (3 x n) and N_rot (3 x n), ``face(name)`` the same of a face's interface point where it has
    named faces, and ``marker_kind`` where it is not FRAME (a point mass: POINT)."""
    axes = marker.triad(where)
    if body is None:
        point = np.asarray(marker.point, float)
        return np.array([GROUND, -1, -1, 0, offset, ALL_VECTORS]), np.concatenate([point, axes.ravel()]), np.zeros(0)
    if marker.face is None:
        h = body.point(*marker.point)
    elif hasattr(body, "face"):
        h = body.face(marker.face)
    else:
        raise ValueError(f"{where}: body {marker.body!r} has no named faces (face {marker.face!r}); give a point "
                         "instead, or a solid's face")
    N_u, N_rot = (np.ascontiguousarray(a, float) for a in (h.N, h.N_rot))
    shapes = np.concatenate([N_u[None]] + [direction_shape(e, N_rot)[None] for e in axes])
    return (np.array([getattr(body, "marker_kind", FRAME), index, start, N_u.shape[1], offset, ALL_VECTORS]),
            np.concatenate([np.asarray(h.p0, float), axes.ravel()]), shapes.ravel())


class MarkerTable:
    """Markers' rows (MI, MF, MN of stepper.model.spatial_joints.table) as they are added, on the
    bodies ``bodies`` names, whose unknowns start at ``starts``."""

    def __init__(self, bodies, starts):
        self.bodies, self.starts, self.names = bodies, starts, [body.name for body in bodies]
        self.MI, self.MF, self.MN, self.size = [], [], [], 0

    def add(self, marker: Marker, where: str, uses: int, axes_for: str | None) -> int:
        """Add the marker whose vectors ``uses`` are read (M_USES bits), refusing an unknown body
        and, where its axes are read (``axes_for``: what reads them, and the fix), a point mass;
        returns its row."""
        body, b, start = None, -1, -1
        if marker.body is not None:
            if marker.body not in self.names:
                raise ValueError(f"{where} names unknown body {marker.body!r}; bodies: {self.names}")
            b = self.names.index(marker.body)
            body, start = self.bodies[b], self.starts[b]
            if axes_for is not None and getattr(body, "marker_kind", FRAME) == POINT:
                raise ValueError(f"{where}: body {marker.body!r} is a point mass, which has no orientation for "
                                 f"{axes_for}")
        mi, mf, mn = marker_rows(marker, body, b, start, self.size, where)
        if body is not None:
            mi[M_USES] = uses
        self.MI.append(mi)
        self.MF.append(mf)
        self.MN.append(mn)
        self.size += mn.size
        return len(self.MI) - 1

    def arrays(self):
        """MI, MF, MN."""
        return (np.array(self.MI, dtype=np.int64).reshape(-1, MI_COLUMNS), np.array(self.MF, float).reshape(
            -1, MF_COLUMNS), np.concatenate(self.MN) if self.MN else np.zeros(0))


@kernel
def marker_columns(MI, m):
    """How many of x's entries marker m's vectors depend on: its body's unknowns."""
    kind = MI[m, M_KIND]
    if kind == GROUND:
        return 0
    if kind == POINT:
        return 3
    return 6 + MI[m, M_ELASTIC]


@kernel
def widest_columns(MI):
    widest = 1
    for m in range(MI.shape[0]):
        widest = max(widest, marker_columns(MI, m))
    return widest


@kernel
def marker_work_size(MI):
    """Doubles of workspace markers_into (and the constraint kernels) take."""
    widest = widest_columns(MI)
    return MI.shape[0] * VECTORS * 3 * (3 + widest) + SMALL_WORK + 12 + widest


@kernel
def marker_views(MI, work):
    """The parts of markers_into's workspace: values, velocities, rates (markers x 4 x 3; the
    point, then the axes x, y, z) and Jacobians (markers x 4 x 3 x widest), then the scratch."""
    k, widest = MI.shape[0], widest_columns(MI)
    size = k * VECTORS * 3
    values = work[:size].reshape((k, VECTORS, 3))
    velocities = work[size:2 * size].reshape((k, VECTORS, 3))
    rates = work[2 * size:3 * size].reshape((k, VECTORS, 3))
    jacobians = work[3 * size:3 * size + size * widest].reshape((k, VECTORS, 3, widest))
    return values, velocities, rates, jacobians, work[3 * size + size * widest:]


@kernel
def markers_into(MI, MF, MN, x, v, A, with_rates, work):
    """Every marker's vectors at the unknowns x (global; a body's [R, psi, q] from M_START) and,
    ``with_rates``, the velocities v (global [R', omega, q']): into marker_views(MI, work).
    ``A`` (bodies x 3 x 3): each body's orientation at its psi, A_n exp(psi~). A Jacobian is
    over the body's unknowns (marker_columns); at psi = 0 it is also the velocity's matrix over
    v. Only the vectors a marker's M_USES names are evaluated on a body (the others keep their
    body-frame values). ``work``: marker_work_size(MI) doubles."""
    values, velocities, rates, jacobians, scratch = marker_views(MI, work)
    small, out = scratch[:SMALL_WORK], scratch[SMALL_WORK:SMALL_WORK + 9].reshape((3, 3))
    zero3, zeros = scratch[SMALL_WORK + 9:SMALL_WORK + 12], scratch[SMALL_WORK + 12:]
    zero3[:] = 0.0
    zeros[:] = 0.0
    jacobians[:] = 0.0
    velocities[:] = 0.0
    rates[:] = 0.0
    for m in range(MI.shape[0]):
        kind, s = MI[m, M_KIND], MI[m, M_START]
        for k in range(VECTORS):
            for a in range(3):
                values[m, k, a] = MF[m, MF_POINT + a] if k == 0 else MF[m, MF_AXES + 3 * (k - 1) + a]
        if kind == GROUND:
            continue
        if kind == POINT:
            for a in range(3):
                values[m, 0, a] += x[s + a]
                jacobians[m, 0, a, a] = 1.0
                if with_rates:
                    velocities[m, 0, a] = v[s + a]
            continue
        n = MI[m, M_ELASTIC]
        shapes = MN[MI[m, M_SHAPES]:MI[m, M_SHAPES] + VECTORS * 3 * n].reshape((VECTORS, 3, n))
        B = A[MI[m, M_BODY]]
        R, psi, q = x[s:s + 3], x[s + 3:s + 6], x[s + 6:s + 6 + n]
        for k in range(VECTORS):
            if not (MI[m, M_USES] >> k) & 1:
                continue
            u0 = MF[m, MF_POINT:MF_POINT + 3] if k == 0 else MF[m, MF_AXES + 3 * (k - 1):MF_AXES + 3 * k]
            body_vector_jacobian_into(k == 0, R, B, psi, u0, shapes[k], q, values[m, k], jacobians[m, k, :, :6 + n],
                                      small)
            if with_rates:
                body_vector_kinematics_into(k == 0, R, v[s:s + 3], zero3, B, v[s + 3:s + 6], zero3, u0, shapes[k], q,
                                            v[s + 6:s + 6 + n], zeros[:n], out, small)
                for a in range(3):
                    velocities[m, k, a] = out[1, a]
                    rates[m, k, a] = out[2, a]

