"""What the interface kinds share: a face's nodes and weights, its point, the rigid motion of
its nodes with the point and the map D from nodal dofs to the point's 6 coordinates."""
import numpy as np
import scipy.sparse as sp

from irf_gen.fe_model import FEModel


def face(model: FEModel, name: str) -> tuple:
    """(nodes, weights) of the interface face ``name``; ValueError listing the faces there are."""
    if name not in model.interfaces:
        raise ValueError(f"interfaces: {name!r} is not a face group of the {model.kind} (it has: "
                         f"{', '.join(model.interfaces) or 'none'}). Fix: name one of them")
    nodes, weights = model.interfaces[name]
    return np.asarray(nodes, dtype=np.int64), np.asarray(weights, float)


def face_point(model: FEModel, nodes, weights) -> np.ndarray:
    """The face's area-weighted centroid P (3,), m: the interface point."""
    return weights @ model.node_coords[nodes] / weights.sum()


def rigid_motion(model: FEModel, nodes, point) -> sp.csr_matrix:
    """G (n_dofs x 6): the nodal displacement of the face's nodes moving rigidly with P, per unit
    translation (x, y, z) and rotation (about x, y, z) of P; zero off the face."""
    r = model.node_coords[nodes] - point
    rows, cols, vals = [], [], []
    for c in range(3):
        dof = model.dofs(nodes, c)
        rows.append(dof), cols.append(np.full(dof.size, c)), vals.append(np.ones(dof.size))
        e = np.eye(3)[c]
        for a in range(3):  # rotation about a moves component c by (e_a x r)_c
            moved = np.cross(np.eye(3)[a], r) @ e
            rows.append(dof), cols.append(np.full(dof.size, 3 + a)), vals.append(moved)
    G = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(model.n_dofs, 6))
    G.eliminate_zeros()
    return G


def point_map(model: FEModel, nodes, weights) -> tuple:
    """(P, D): the interface point (3,) m and D (6 x n_dofs, sparse): [u_P; theta] = D u."""
    if not weights.sum() > 0:
        raise ValueError(f"interfaces: a face's area weights sum to {weights.sum():g} m^2. Fix: tag a surface of "
                         "the volume's boundary")
    w = weights / weights.sum()
    point = face_point(model, nodes, weights)
    r = model.node_coords[nodes] - point
    point, r = point + w @ r, r - w @ r  # the centroid again, from the nodes' offsets: sum w r = 0 to their round-off
    J = np.einsum("i,ij,ik->jk", w, r, r)
    J = np.trace(J) * np.eye(3) - J
    if np.linalg.cond(J) > 1e12:
        raise ValueError("interfaces: a face whose nodes lie on a line has no mean rotation about it. Fix: tag a "
                         "surface, not a line")
    skew = np.zeros((nodes.size, 3, 3))  # (r x u)_b = sum_c skew[i, b, c] u_ic
    skew[:, 0, 1], skew[:, 0, 2] = -r[:, 2], r[:, 1]
    skew[:, 1, 0], skew[:, 1, 2] = r[:, 2], -r[:, 0]
    skew[:, 2, 0], skew[:, 2, 1] = -r[:, 1], r[:, 0]
    D = np.zeros((6, nodes.size, 3))
    for c in range(3):
        D[c, :, c] = w
    D[3:] = np.einsum("ab,ibc->aic", np.linalg.inv(J), w[:, None, None] * skew)
    cols = np.column_stack([model.dofs(nodes, c) for c in range(3)])  # (p, 3): the dofs of D's (node, component)
    D = sp.csr_matrix((D.ravel(), (np.repeat(np.arange(6), cols.size), np.tile(cols.ravel(), 6))),
                      shape=(6, model.n_dofs))
    return point, D


def point_translations(model: FEModel, basis, names) -> np.ndarray:
    """(3 p x n): the x, y, z translations of the interface points ``names`` in turn per
    coordinate of ``basis`` (what triaxial accelerometers there see; the transpose carries a
    hammer's x, y, z force at each point onto the coordinates)."""
    return np.vstack([np.asarray(point_map(model, *face(model, name))[1][:3] @ basis) for name in names])
