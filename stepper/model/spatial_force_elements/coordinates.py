"""The force elements' scalar coordinates as functions of their markers' vectors, with gradient
and Hessian over those vectors (for the exact Newton terms of stepper.model.spatial_force_elements.terms):

- distance L = |p_j - p_i| over (p_i, p_j): gradient (-n, n), n = (p_j - p_i) / L; Hessian
  blocks +-(I - n n^T) / L;
- angle theta = atan2(s, c), s = x_j . y_i, c = x_j . x_i, over (x_i, y_i, x_j) (the revolute
  driver's angle, stepper.model.spatial_joints.basic): gradient (c grad s - s grad c) / r2 and
  Hessian (grad s grad c^T - grad c grad s^T + c H_s - s H_c) / r2 - g (2 c grad c + 2 s grad s)^T / r2,
  r2 = s^2 + c^2.
"""
import numpy as np

from stepper.model.spatial_force_elements.table import DISTANCE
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
    H[:] = 0.0
    if coordinate == DISTANCE:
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
    sine = u[2, 0] * u[1, 0] + u[2, 1] * u[1, 1] + u[2, 2] * u[1, 2]
    cosine = u[2, 0] * u[0, 0] + u[2, 1] * u[0, 1] + u[2, 2] * u[0, 2]
    r2 = sine * sine + cosine * cosine
    grad_s[:] = 0.0
    grad_c[:] = 0.0
    for a in range(3):
        grad_s[1, a], grad_s[2, a] = u[2, a], u[1, a]  # s = x_j . y_i
        grad_c[0, a], grad_c[2, a] = u[2, a], u[0, a]  # c = x_j . x_i
    for k in range(3):
        for a in range(3):
            g[k, a] = (cosine * grad_s[k, a] - sine * grad_c[k, a]) / r2
    for k in range(3):
        for l in range(3):
            for a in range(3):
                for b in range(3):
                    H[k, l, a, b] = (grad_s[k, a] * grad_c[l, b] - grad_c[k, a] * grad_s[l, b] -
                                     2.0 * g[k, a] * (cosine * grad_c[l, b] + sine * grad_s[l, b])) / r2
    for a in range(3):  # the identity blocks of H_s (y_i, x_j) and H_c (x_i, x_j)
        H[1, 2, a, a] += cosine / r2
        H[2, 1, a, a] += cosine / r2
        H[0, 2, a, a] -= sine / r2
        H[2, 0, a, a] -= sine / r2
    return np.arctan2(sine, cosine)
