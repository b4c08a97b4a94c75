"""Physics preconditions of a Problem, checked at t = 0 before any step is taken.

The stepper solves with the mass matrix (initial accelerations, the projection of the rates)
and with the saddle-point matrix [M C_Q^T; C_Q 0]; both are regular exactly when every
body's mass matrix is positive definite and the joints' equations are independent on the
frame coordinates. Checking that here turns a LinAlgError deep in a run into a message
naming the body or the joint.
"""
import numpy as np

RANK_TOLERANCE = 1e-10  # relative to the largest singular value of the constraint rows
# condition number of a mass matrix scaled to unit diagonal (units removed): beyond it, a
# float64 solve keeps fewer than ~4 digits (e.g. a rigid body's centre 1e6 lengths away)
CONDITION_LIMIT = 1e12
SPREAD_LIMIT = 1e15


def initial_coordinates(problem):
    return np.concatenate([b.initial_state()[0] for b in problem.bodies])


def singular_body(problem, Q):
    """(index, scaled condition number) of the first body whose mass matrix at Q is not
    positive definite or is too ill-conditioned to solve with, or None."""
    for i, (body, Qb) in enumerate(zip(problem.bodies, problem.split(Q))):
        M = np.asarray(body.mass_matrix(Qb), float)
        d = np.diag(M)
        if not np.all(d > 0):
            return i, np.inf
        root = np.sqrt(d)
        scaled = M / root[:, None] / root[None, :]  # not / sqrt(outer(d, d)): that underflows
        try:
            np.linalg.cholesky(scaled)
            condition = np.linalg.cond(scaled)
        except np.linalg.LinAlgError:
            return i, np.inf
        if not condition <= CONDITION_LIMIT:
            return i, condition
    return None


def mass_spread(problem, Q):
    """(largest over smallest diagonal entry of the problem's mass matrix, index of the largest,
    index of the smallest): the Newton matrix is scaled by the largest, so a spread of 1e15 leaves
    the lightest coordinate about one digit."""
    d = np.diag(problem.mass_matrix(Q))
    if not d.size:
        return 1.0, 0, 0
    hi, lo = int(np.argmax(d)), int(np.argmin(d))
    return (float(d[hi] / d[lo]) if d[lo] > 0 else np.inf), hi, lo


def coordinate_name(problem, index) -> tuple[int, str]:
    """(body index, words) of coordinate ``index`` of the problem: a frame coordinate or an elastic one."""
    for i, (body, sl) in enumerate(zip(problem.bodies, problem.slices)):
        if sl.start <= index < sl.stop:
            k = index - sl.start
            if k < body.n_frame:
                return i, ("x", "y", "angle")[k] + (" (its mass)" if k < 2 else " (its inertia about the frame origin)")
            return i, f"elastic coordinate {k - body.n_frame}"
    raise IndexError(index)


def dependent_joint(problem, t, Q):
    """(index of the first joint whose equations depend on those before it, rank, rows), or None.

    Rows are taken on the frame coordinates, where the stepper projects the rates."""
    C_Q = problem.constraint_jacobian(t, Q)[:, problem.rigid_mask()]
    row = 0
    for k, joint in enumerate(problem.joints):
        row += joint.n_eq
        try:
            s = np.linalg.svd(C_Q[:row], compute_uv=False)
        except np.linalg.LinAlgError:  # NaN or Inf in the Jacobian: nothing to rank
            return k, 0, row
        rank = int(np.sum(s > RANK_TOLERANCE * max(s[0], 1e-300))) if s.size else 0
        if rank < row:
            return k, rank, row
    return None
