"""The joints' loads on their bodies (issue 23 item 5): for the rows' multipliers lambda, the
force each marker takes at its point and the moment on its body or section (inertial), whose
virtual work f . dp + tau . dtheta is the rows' -lambda^T C_x dx (dtheta the inertial rotation
of the marker's triad: of its body, and on a flexible body of its section, A (T(psi) dpsi +
N_rot dq); exact at q = 0, to first order in q beyond: the triad is linear in q). What the
joint does to the body's points: for the load cases' attachment forces (geometric stiffening),
the reactions in results, and the driver's torque or force.

- spherical: -lambda on marker i's point, +lambda on marker j's;
- dot-1 a_i . b_j: the moment -lambda a_i x b_j on i, +lambda a_i x b_j on j;
- dot-2 a_i . d, d = p_j - p_i: +lambda a_i on i's point, -lambda a_i on j's, and the moment
  -lambda a_i x d on i;
- angle: the moment -lambda dtheta/dtheta_j on j and its opposite on i, dtheta/dtheta_j =
  (c x_j x y_i - s x_j x x_i) / (c^2 + s^2) (about z for aligned markers: the driver's torque)."""
from stepper.model.frames.spatial import _cross_into, _dot
from stepper.model.spatial_joints.markers import marker_views, markers_into
from stepper.model.spatial_joints.table import C_AXIS_I, C_AXIS_J, C_I, C_J, C_KIND, C_ROW, DOT1, DOT2, SPHERICAL
from stepper.runtime.compiled import kernel


@kernel
def marker_loads_into(MI, MF, MN, CI, x, A, multipliers, forces, moments, work):
    """Each marker's force (markers x 3, N, inertial, at its point) and moment (markers x 3,
    N m, inertial) from the rows' ``multipliers`` at the unknowns x and orientations A.
    ``work``: marker_work_size(MI) doubles."""
    markers_into(MI, MF, MN, x, x, A, False, work)
    values, _, _, _, scratch = marker_views(MI, work)
    t, d, u = scratch[:3], scratch[3:6], scratch[6:9]
    forces[:] = 0.0
    moments[:] = 0.0
    for b in range(CI.shape[0]):
        kind, row, i, j = CI[b, C_KIND], CI[b, C_ROW], CI[b, C_I], CI[b, C_J]
        ai, aj = 1 + CI[b, C_AXIS_I], 1 + CI[b, C_AXIS_J]
        lam = multipliers[row]
        if kind == SPHERICAL:
            for a in range(3):
                forces[i, a] -= multipliers[row + a]
                forces[j, a] += multipliers[row + a]
            continue
        if kind == DOT1:
            _cross_into(values[i, ai], values[j, aj], t)
            for a in range(3):
                moments[i, a] -= lam * t[a]
                moments[j, a] += lam * t[a]
        elif kind == DOT2:
            for a in range(3):
                d[a] = values[j, 0, a] - values[i, 0, a]
            _cross_into(values[i, ai], d, t)
            for a in range(3):
                moments[i, a] -= lam * t[a]
                forces[i, a] += lam * values[i, ai, a]
                forces[j, a] -= lam * values[i, ai, a]
        else:  # ANGLE
            sine, cosine = _dot(values[j, 1], values[i, 2]), _dot(values[j, 1], values[i, 1])
            r2 = sine * sine + cosine * cosine
            _cross_into(values[j, 1], values[i, 2], t)
            _cross_into(values[j, 1], values[i, 1], u)
            for a in range(3):
                turn = (cosine * t[a] - sine * u[a]) / r2
                moments[j, a] -= lam * turn
                moments[i, a] += lam * turn
