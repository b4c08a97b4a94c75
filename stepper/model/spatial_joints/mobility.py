"""Whether the joints let their bodies move as the drivers ask (issue 23 acceptance 7: a rigid
four-bar whose one axis is tilted locks). At the state, G v = nu (G the rows' velocity matrix,
nu their velocity right-hand side, stepper.model.spatial_joints.basic) must have a solution v.
Redundant rows (a planar four-bar of rigid bars in space: 3 of its 21) are allowed where nu is
consistent with them; a drive outside G's range is refused in one line that names the joints
whose rows conflict (those the left null vector of G that nu meets weighs) and the fix."""
import numpy as np

from stepper.model.spatial_joints.basic import constraint_rhs_into, constraint_terms_into
from stepper.model.spatial_joints.joint import JointTables, drives
from stepper.model.spatial_joints.table import C_JOINT, C_ROW

RANK_BELOW = 1e-9  # singular values of G below this times the largest are taken as zero
LOCKED_ABOVE = 1e-8  # |G v - nu| / |nu| of the least-squares v above this: the drive cannot be met


def check_not_locked(joints, tables: JointTables, x, v, A, t: float = 0.0) -> None:
    """Refuse, in one line, joints that admit no velocity meeting their drivers at (x, v, A) and t
    (psi = 0: the state; v serves the right-hand sides' evaluation only)."""
    drive = drives(joints, t)
    m = tables.rows
    C, G, nu, gamma = np.empty(m), np.empty((m, len(x))), np.empty(m), np.empty(m)
    work = np.empty(tables.work_size)
    constraint_terms_into(*tables[:4], drive, x, A, C, G, work)
    constraint_rhs_into(*tables[:4], drive, x, v, A, nu, gamma, work)
    if not np.any(nu):
        return
    U, sigma, _ = np.linalg.svd(G)
    rank = int(np.sum(sigma > RANK_BELOW * sigma[0])) if sigma.size else 0
    left = U[:, rank:]  # y with y^T G = 0
    conflict = left @ (left.T @ nu)  # nu's part outside G's range
    if np.linalg.norm(conflict) <= LOCKED_ABOVE * np.linalg.norm(nu):
        return
    row_joint = np.repeat(tables.CI[:, C_JOINT], np.diff(np.append(tables.CI[:, C_ROW], m)))
    weight = np.zeros(len(joints))
    np.maximum.at(weight, row_joint, np.abs(conflict))
    named = [joints[j].name for j in np.flatnonzero(weight > 1e-6 * weight.max())]
    driven = [joint.name for joint in joints if joint.driver is not None]
    raise ValueError(f"the joints {', '.join(map(repr, named))} lock the mechanism at t = {t:g} s: no motion of its "
                     f"bodies meets the driver{'s' if len(driven) > 1 else ''} {', '.join(map(repr, driven))} (the "
                     f"joints' {m} rows have rank {rank}; a part "
                     f"{np.linalg.norm(conflict) / np.linalg.norm(nu):.3g} of the drive's rate lies outside their "
                     "range); make the joint axes consistent (e.g. parallel hinge axes for a planar "
                     "linkage), give a joint more freedom (a spherical or universal for a revolute), or make a body "
                     "flexible")
