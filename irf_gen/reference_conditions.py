"""Reference conditions: how the auxiliary structure is held so the floating frame is defined.

Each kind gives linear constraints ``C u = 0`` on the free-free dof vector ``u`` that remove
exactly the rigid modes; the flexible coordinates are ``u = B q_f`` with ``C B = 0``.

- ``pinned-roller`` (paper Fig. 5): the frame origin is pinned at end a (u_x = u_y = 0) and
  end b is held transversally (u_y = 0): the frame's x axis is the chord a-b.
- ``clamped``: end a fixed in position and rotation: the frame is tangent at end a.

A solid is held through area-weighted means over its end faces (its centroids and mean
rotations), plus the out-of-plane rigid modes (u_z, rotations about x and y) a 3D body has.
"""
import numpy as np
import scipy.linalg as sl
import scipy.sparse as sp

from irf_gen.fe_model import FEModel, X, Y, Z_OR_ROTATION

REFERENCE_CONDITIONS = ("pinned-roller", "clamped")


def _face_mean_row(model: FEModel, nodes, weights, component, factor=None) -> np.ndarray:
    row = np.zeros(model.n_dofs)
    w = np.ones(len(nodes)) if weights is None else np.asarray(weights, float)
    if factor is not None:
        w = w * factor
    for node, wi in zip(nodes, w):
        row[model.dof(int(node), component)] += wi
    return row


def reference_constraints(model: FEModel, kind: str) -> np.ndarray:
    """Constraint rows C (m x n) of the reference conditions ``kind``."""
    if kind not in REFERENCE_CONDITIONS:
        raise ValueError(f"unknown reference conditions {kind!r}; use one of {REFERENCE_CONDITIONS}")
    a, b = model.end_a_nodes, model.end_b_nodes
    wa, wb = model.end_a_weights, model.end_b_weights
    mean = lambda nodes, w, comp, f=None: _face_mean_row(model, nodes, w, comp, f)  # noqa: E731
    rows = [mean(a, wa, X), mean(a, wa, Y)]
    if model.kind == "beam":
        rows.append(mean(b, wb, Y) if kind == "pinned-roller" else mean(a, wa, Z_OR_ROTATION))
        return _normalised(rows)
    ya, za = model.node_coords[a, 1], model.node_coords[a, 2]
    torsion = mean(a, wa, Z_OR_ROTATION, ya) - mean(a, wa, Y, za)  # mean rotation about x
    if kind == "pinned-roller":
        rows += [mean(b, wb, Y), mean(a, wa, Z_OR_ROTATION), mean(b, wb, Z_OR_ROTATION), torsion]
    else:
        rows += [-mean(a, wa, X, ya), mean(a, wa, Z_OR_ROTATION), mean(a, wa, X, za), torsion]
    return _normalised(rows)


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
    pivots = sl.qr(C, pivoting=True, mode="r")[1][:m]
    if np.linalg.matrix_rank(C[:, pivots]) < m:
        raise ValueError("reference conditions are linearly dependent")
    rest = np.setdiff1d(np.arange(n), pivots)
    eliminated = -np.linalg.solve(C[:, pivots], C[:, rest])  # u_p = E u_rest
    eliminated[np.abs(eliminated) < 1e-14] = 0.0
    B = sp.lil_matrix((n, n - m))
    B[rest, np.arange(n - m)] = 1.0
    for i, p in enumerate(pivots):
        nz = np.flatnonzero(eliminated[i])
        B[p, nz] = eliminated[i, nz]
    return B.tocsr()
