"""The joints' forces in the equations of motion and their Newton terms: G^T lambda (the
constraint force the residual adds, G the rows' velocity matrix, lambda the multipliers) and its
derivative over the unknowns x = [R, psi, q] (psi through T(psi)), the joints' geometric
stiffness, which makes Newton's matrix exact for large reactions. Each basic constraint's row is
a scalar of its markers' vectors (stepper.model.spatial_joints.scalar_loads) whose load is
-lambda G^T:

- spherical row a: p_i,a - p_j,a, gradient (e_a, -e_a), no Hessian;
- dot-1: a_i . b_j, gradient (b_j, a_i), Hessian blocks I between a_i and b_j;
- dot-2: a_i . (p_j - p_i), gradient (p_j - p_i, -a_i, a_i) over (a_i, p_i, p_j), Hessian blocks
  -I (a_i, p_i) and I (a_i, p_j);
- angle: the revolute driver's (scalar_loads.angle_into).
"""
from stepper.model.spatial_joints.markers import markers_into
from stepper.model.spatial_joints.scalar_loads import angle_into, scalar_load_into, scalar_rows_into, scalar_views, \
    scalar_work_size
from stepper.model.spatial_joints.table import C_AXIS_I, C_AXIS_J, C_I, C_J, C_KIND, C_ROW, DOT1, DOT2, SPHERICAL
from stepper.runtime.compiled import kernel


@kernel
def force_work_size(MI, unknowns):
    """Doubles of workspace constraint_forces_into takes, for ``unknowns`` entries of x."""
    return scalar_work_size(MI, unknowns)


@kernel
def _row_scalar_into(kind, a_row, ai, aj, i, j, values, u, g, H, grad_s, grad_c):
    """The vectors (markers, vectors, count) of one row of a basic constraint and its gradient g
    and Hessian H over them, from the markers' values."""
    H[:] = 0.0
    g[:] = 0.0
    if kind == SPHERICAL:
        g[0, a_row], g[1, a_row] = 1.0, -1.0
        return (i, j, 0), (0, 0, 0), 2
    if kind == DOT1:
        for a in range(3):
            g[0, a], g[1, a] = values[j, aj, a], values[i, ai, a]
            H[0, 1, a, a] = H[1, 0, a, a] = 1.0
        return (i, j, 0), (ai, aj, 0), 2
    if kind == DOT2:
        for a in range(3):
            g[0, a] = values[j, 0, a] - values[i, 0, a]
            g[1, a], g[2, a] = -values[i, ai, a], values[i, ai, a]
            H[0, 1, a, a] = H[1, 0, a, a] = -1.0
            H[0, 2, a, a] = H[2, 0, a, a] = 1.0
        return (i, i, j), (ai, 0, 0), 3
    for a in range(3):  # ANGLE over (x_i, y_i, x_j)
        u[0, a], u[1, a], u[2, a] = values[i, 1, a], values[i, 2, a], values[j, 1, a]
    angle_into(u, g, H, grad_s, grad_c)
    return (i, i, j), (1, 2, 1), 3


@kernel
def constraint_forces_into(MI, MF, MN, CI, x, A, multipliers, F, F_x, G, work):
    """F = G^T lambda (x.size; over the body-frame variations, as the residual takes it),
    F_x = dF/dx (x.size squared, psi columns through T(psi)) and G, the rows' velocity matrix
    (rows x x.size: dF/dlambda = G^T, Newton's multiplier columns), all overwritten, for the rows'
    ``multipliers`` at the unknowns x and the bodies' orientations A (at their psi). ``work``:
    force_work_size(MI, x.size) doubles."""
    markers_into(MI, MF, MN, x, x, A, False, work)
    views = scalar_views(MI, work, x.size)
    values, u, g, H, grad_s, grad_c, gv = views[0], views[3], views[4], views[5], views[6], views[7], views[15]
    F[:] = 0.0
    F_x[:] = 0.0
    for b in range(CI.shape[0]):
        kind, row, i, j = CI[b, C_KIND], CI[b, C_ROW], CI[b, C_I], CI[b, C_J]
        for a_row in range(3 if kind == SPHERICAL else 1):
            vm, vk, K = _row_scalar_into(kind, a_row, 1 + CI[b, C_AXIS_I], 1 + CI[b, C_AXIS_J], i, j, values, u, g,
                                         H, grad_s, grad_c)
            scalar_rows_into(MI, MF, MN, K, vm, vk, x, x, A, views)
            G[row + a_row] = gv
            scalar_load_into(MI, MN, K, vm, vk, x, A, -multipliers[row + a_row], 0.0, 0.0, views, F, F_x, F_x)
