"""The force elements' scalar coordinates as functions of their markers' vectors, with gradient
and Hessian over those vectors (for the exact Newton terms of stepper.model.spatial_force_elements.terms):

- distance L = |p_j - p_i| over (p_i, p_j): gradient (-n, n), n = (p_j - p_i) / L; Hessian
  blocks +-(I - n n^T) / L;
- angle theta = atan2(x_j . y_i, x_j . x_i) over (x_i, y_i, x_j), the revolute driver's angle
  (stepper.model.spatial_joints.scalar_loads.angle_into).
"""
import numpy as np

from stepper.model.spatial_force_elements.table import DISTANCE
from stepper.model.spatial_joints.scalar_loads import angle_into
from stepper.runtime.compiled import kernel


@kernel
def vector_count(coordinate):
    """How many marker vectors the coordinate reads: 2 points, or the axes x_i, y_i, x_j."""
    return 2 if coordinate == DISTANCE else 3


@kernel
def coordinate_into(coordinate, u, g, H, grad_s, grad_c):
    """The coordinate of the vectors u (K x 3) into its return value, its gradient into g (K x 3)
    and Hessian into H (K x K x 3 x 3, H[k, l, a, b] = d2 f / du_k,a du_l,b); ``grad_s``,
    ``grad_c``: workspaces (3 x 3)."""
    if coordinate == DISTANCE:
        H[:] = 0.0
        length = np.sqrt((u[1, 0] - u[0, 0]) ** 2 + (u[1, 1] - u[0, 1]) ** 2 + (u[1, 2] - u[0, 2]) ** 2)
        for a in range(3):
            g[1, a] = (u[1, a] - u[0, a]) / length
            g[0, a] = -g[1, a]
        for a in range(3):
            for b in range(3):
                P = ((1.0 if a == b else 0.0) - g[1, a] * g[1, b]) / length
                H[0, 0, a, b] = H[1, 1, a, b] = P
                H[0, 1, a, b] = H[1, 0, a, b] = -P
        return length
    return angle_into(u, g, H, grad_s, grad_c)
