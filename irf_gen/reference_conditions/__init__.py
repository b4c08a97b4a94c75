"""Reference conditions: how the auxiliary structure is held so the floating frame is defined.

Each kind (one module here) gives linear constraints ``C u = 0`` on the free-free dof vector
``u`` that remove exactly the rigid modes; the flexible coordinates are ``u = B q_f`` with
``C B = 0``. ``HELD_FACES`` names the mesh groups it holds (``frame`` at end a, ``roller`` at
end b). A solid is held through area-weighted means over its end faces (its centroids and
mean rotations), plus the out-of-plane rigid modes a 3D body has. Adding a kind is one module
with ``constraints(model) -> rows`` and ``HELD_FACES``, a line in ``KINDS`` and its name in
``stepper.io.body_file.REFERENCE_CONDITIONS`` (which the stepper validates without irf_gen); a kind whose held modes are the
free-free elastic modes says so with ``FREE_FREE_MODES = True`` (the sparse pipeline then
finds them without the eliminated matrices, whose dense rows would fill in).
"""
import numpy as np
import scipy.linalg as sl
import scipy.sparse as sp

from irf_gen.fe_model import FEModel
from irf_gen.reference_conditions import clamped, mean_axis, pinned_roller
from stepper.io.body_file import REFERENCE_CONDITIONS

KINDS = {"pinned-roller": pinned_roller, "clamped": clamped, "mean-axis": mean_axis}
assert tuple(KINDS) == REFERENCE_CONDITIONS  # the stepper validates names without importing irf_gen


def reference_constraints(model: FEModel, kind: str) -> np.ndarray:
    """Constraint rows C (m x n) of the reference conditions ``kind``."""
    if kind not in KINDS:
        raise ValueError(f"unknown reference conditions {kind!r}; use one of {REFERENCE_CONDITIONS}")
    return _normalised(KINDS[kind].constraints(model))


def held_faces(kind: str) -> tuple:
    """The mesh groups (``frame``, ``roller``) that the reference conditions ``kind`` hold."""
    return KINDS[kind].HELD_FACES


def free_free_modes(kind: str) -> bool:
    """Whether the held structure's modes are the free-free elastic modes (mean axes)."""
    return getattr(KINDS[kind], "FREE_FREE_MODES", False)


def unheld_rigid_modes(model: FEModel, C: np.ndarray) -> int:
    """How many independent rigid motions satisfy C u = 0: a held structure is singular (its
    stiffness cannot be factorised) unless this is 0. Checked before any factorisation."""
    R = model.rigid_modes()
    CR = C @ (R / np.linalg.norm(R, axis=0))
    s = np.linalg.svd(CR, compute_uv=False)
    return R.shape[1] - int(np.sum(s > 1e-9 * max(s.max(initial=0.0), 1e-300)))


def _normalised(rows) -> np.ndarray:
    """Scale each constraint to unit largest coefficient (conditioning only)."""
    C = np.array(rows)
    return C / np.abs(C).max(axis=1, keepdims=True)


def constrained_basis(C: np.ndarray) -> sp.csr_matrix:
    """Sparse basis B (n x (n - m)) of the null space of C by eliminating m pivot dofs.

    Pivots come from QR with column pivoting, so C_p is well conditioned; for constraints
    on single dofs B is Boolean (the paper's B_2).
    """
    m, n = C.shape
    # pivots chosen on C rounded to 1e-9 of its largest entry: ties (a symmetric face's equal
    # weights) then fall the same way whatever the round-off, e.g. on any number of MPI ranks
    pivots = sl.qr(np.round(C / np.abs(C).max(), 9), pivoting=True, mode="r")[1][:m]
    if np.linalg.matrix_rank(C[:, pivots]) < m:
        raise ValueError("reference conditions are linearly dependent")
    rest = np.setdiff1d(np.arange(n), pivots)
    eliminated = -np.linalg.solve(C[:, pivots], C[:, rest])  # u_p = E u_rest
    eliminated[np.abs(eliminated) < 1e-14] = 0.0
    piv_rows, piv_cols = np.nonzero(eliminated)
    rows = np.concatenate([rest, pivots[piv_rows]])
    cols = np.concatenate([np.arange(n - m), piv_cols])
    values = np.concatenate([np.ones(n - m), eliminated[piv_rows, piv_cols]])
    return sp.csr_matrix((values, (rows, cols)), shape=(n, n - m))
