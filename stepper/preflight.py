"""Physics preconditions of a Problem, checked at t = 0 before any step is taken.

The stepper solves with the mass matrix (initial accelerations, the projection of the rates)
and with the saddle-point matrix [M C_Q^T; C_Q 0]; both are regular exactly when every
body's mass matrix is positive definite and the joints' equations are independent on the
frame coordinates. Checking that here turns a LinAlgError deep in a run into a message
naming the body or the joint.
"""
import numpy as np

RANK_TOLERANCE = 1e-10  # relative to the largest singular value of the constraint rows


def initial_coordinates(problem):
    return np.concatenate([b.initial_state()[0] for b in problem.bodies])


def singular_body(problem, Q):
    """Index of the first body whose mass matrix at Q is not positive definite, or None."""
    for i, (body, Qb) in enumerate(zip(problem.bodies, problem.split(Q))):
        try:
            np.linalg.cholesky(body.mass_matrix(Qb))
        except np.linalg.LinAlgError:
            return i
    return None


def dependent_joint(problem, t, Q):
    """(index of the first joint whose equations depend on those before it, rank, rows), or None.

    Rows are taken on the frame coordinates, where the stepper projects the rates."""
    C_Q = problem.constraint_jacobian(t, Q)[:, problem.rigid_mask()]
    row = 0
    for k, joint in enumerate(problem.joints):
        row += joint.n_eq
        s = np.linalg.svd(C_Q[:row], compute_uv=False)
        rank = int(np.sum(s > RANK_TOLERANCE * max(s[0], 1e-300))) if s.size else 0
        if rank < row:
            return k, rank, row
    return None
