"""Whether the joints let their bodies move as the drivers ask (issue 23 acceptance 7: a rigid
four-bar whose one axis is tilted locks). At the state, G v = nu (G the rows' velocity matrix,
nu their velocity right-hand side, stepper.model.spatial_joints.basic) must have a solution v.
Redundant rows (a planar four-bar of rigid bars in space: 3 of its 21) are allowed here where
nu is consistent with them; a drive outside G's range is refused in one line that names the
joints whose rows conflict (those the left null vector of G that nu meets weighs) and the fix.
redundant_rows says, in one line, where rows repeat (for a loop that needs them independent)."""
import numpy as np

from stepper.model.spatial_joints.basic import constraint_rhs_into, constraint_terms_into
from stepper.model.spatial_joints.joint import JointTables, drives
from stepper.model.spatial_joints.table import C_JOINT, C_ROW

RANK_BELOW = 1e-9  # singular values of G below this times the largest are taken as zero
LOCKED_ABOVE = 1e-8  # |G v - nu| / |nu| of the least-squares v above this: the drive cannot be met


def _rows(joints, tables: JointTables, x, v, A, t):
    """G (at psi = 0), nu, G's rank and an orthonormal basis of its left null space (y^T G = 0)."""
    drive = drives(joints, t)
    m = tables.rows
    C, G, nu, gamma = np.empty(m), np.empty((m, len(x))), np.empty(m), np.empty(m)
    work = np.empty(tables.work_size)
    constraint_terms_into(*tables[:4], drive, x, A, C, G, work)
    constraint_rhs_into(*tables[:4], drive, x, v, A, nu, gamma, work)
    U, sigma, _ = np.linalg.svd(G)
    rank = int(np.sum(sigma > RANK_BELOW * sigma[0])) if sigma.size else 0
    return G, nu, rank, U[:, rank:]


def _joints_of(joints, tables: JointTables, weights) -> str:
    """The names of the joints whose rows carry the weights (per row), as a quoted list."""
    row_joint = np.repeat(tables.CI[:, C_JOINT], np.diff(np.append(tables.CI[:, C_ROW], tables.rows)))
    per_joint = np.zeros(len(joints))
    np.maximum.at(per_joint, row_joint, np.abs(weights))
    return ", ".join(repr(joints[j].name) for j in np.flatnonzero(per_joint > 1e-6 * per_joint.max()))


def check_not_locked(joints, tables: JointTables, x, v, A, t: float = 0.0) -> None:
    """Refuse, in one line, joints that admit no velocity meeting their drivers at (x, v, A) and t
    (psi = 0: the state; v serves the right-hand sides' evaluation only)."""
    G, nu, rank, left = _rows(joints, tables, x, v, A, t)
    conflict = left @ (left.T @ nu)  # nu's part outside G's range
    if not np.any(nu) or np.linalg.norm(conflict) <= LOCKED_ABOVE * np.linalg.norm(nu):
        return
    driven = [joint.name for joint in joints if joint.driver is not None]
    raise ValueError(f"the joints {_joints_of(joints, tables, conflict)} lock the mechanism at t = {t:g} s: no motion "
                     f"of its bodies meets the driver{'s' if len(driven) > 1 else ''} {', '.join(map(repr, driven))} "
                     f"(the joints' {tables.rows} rows have rank {rank}; a part "
                     f"{np.linalg.norm(conflict) / np.linalg.norm(nu):.3g} of the drive's rate lies outside their "
                     "range); make the joint axes consistent (e.g. parallel hinge axes for a planar "
                     "linkage), give a joint more freedom (a spherical or universal for a revolute), or make a body "
                     "flexible")


def redundant_rows(joints, tables: JointTables, x, A, t: float = 0.0) -> str | None:
    """None if the joints' rows are independent at (x, A) and t, else one line saying how many are
    redundant, which joints they belong to and the fix (a rigid planar linkage in space repeats
    the plane's constraints: the step loop's matrix [M G^T; G 0] is then singular)."""
    G, _, rank, left = _rows(joints, tables, x, np.zeros(len(x)), A, t)
    if rank == tables.rows:
        return None
    return f"the joints {_joints_of(joints, tables, np.abs(left).max(axis=1))} repeat {tables.rows - rank} of their " \
        f"{tables.rows} rows at t = {t:g} s (rank {rank}): the mechanism is over-constrained; give joints more " \
        "freedom (e.g. a spherical and a universal joint for two revolutes of a planar four-bar), or make a body " \
        "flexible"
