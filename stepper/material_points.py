"""Material points of a flexible body: body-frame position p = p0 + N_p q (m)."""
import numpy as np
import scipy.sparse as sp

from stepper.body_file import Body, BodyFileError, CoordinateSet


def material_point(body: Body, cs: CoordinateSet, x: float, y: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Reference position p0 (2,) and displacement map N_p (2 x n) of the point (x, y): the
    point's nodal interpolation (``nodal_interpolation``) times the coordinate set's basis."""
    faces = [(face.nodes, face.weights, face.centroid) for face in body.interfaces.values()]
    p0, W = nodal_interpolation(body.kind, body.node_coords, body.dof_node, body.dof_component, faces, body.length,
                                x, y, body.path)
    return p0, np.asarray((W @ cs.basis.tocsr()).todense())


def nodal_interpolation(kind: str, node_coords, dof_node, dof_component, faces, length: float, x: float,
                        y: float = 0.0, path="body") -> tuple[np.ndarray, sp.csr_matrix]:
    """Reference position p0 (2,) of the point (x, y) and the map W (2 x n_dofs, sparse) from
    the nodal dofs to its in-plane displacement; a unit force f on the point loads the nodes with
    W^T f. Beams interpolate nodal displacements linearly along the axis (the FE shape
    functions) and carry an off-axis point with the section rotation; solids use the
    area-weighted mean of a face (``faces``: (nodes, weights, centroid) each) whose centroid the
    point is (within 1e-6 of the ``length``, m), else the nearest node. One rule for the stepper's
    material points and the generator's point load cases (irf_gen.load_cases)."""
    table = dof_table(dof_node, dof_component, node_coords.shape[0])
    n_dofs = len(dof_node)

    def rows(nodes, weights, component):  # sum_k w_k e_(dof of component at node k); none where absent
        dofs = table[np.asarray(nodes, dtype=np.int64), component]
        keep = dofs >= 0
        return sp.csr_matrix((np.asarray(weights, float)[keep], (np.zeros(keep.sum(), int), dofs[keep])),
                             shape=(1, n_dofs))

    if kind == "beam":
        xs = node_coords[:, 0]
        if not (xs.min() - 1e-12 <= x <= xs.max() + 1e-12):
            raise BodyFileError(path, f"material point x = {x} m", f"lies outside the beam [{xs.min()}, {xs.max()}] m",
                                "give a point on the body axis")
        order = np.argsort(xs)
        j = int(np.clip(np.searchsorted(xs[order], x) - 1, 0, len(xs) - 2))
        a, b = order[j], order[j + 1]
        w = (x - xs[a]) / (xs[b] - xs[a])
        shape = lambda comp: rows([a, b], [1 - w, w], comp)  # noqa: E731
        return np.array([x, y]), sp.vstack([shape(0) - y * shape(2), shape(1)]).tocsr()
    for nodes, weights, centroid in faces:
        if np.hypot(centroid[0] - x, centroid[1] - y) <= 1e-6 * length:
            w = np.asarray(weights, float) / np.sum(weights)
            return np.asarray(centroid[:2], float).copy(), sp.vstack([rows(nodes, w, c) for c in (0, 1)]).tocsr()
    node = int(np.argmin(np.hypot(node_coords[:, 0] - x, node_coords[:, 1] - y) + np.abs(node_coords[:, 2])))
    return node_coords[node, :2].copy(), sp.vstack([rows([node], [1.0], c) for c in (0, 1)]).tocsr()


def dof_table(dof_node, dof_component, n_nodes: int) -> np.ndarray:
    """The dof index of each node's component (n_nodes x c, c = 3, or 6 for a spatial beam), -1
    where the node has none: the one map from the body files' (dof_node, dof_component) lists,
    for the stepper and irf_gen."""
    width = max(3, int(np.max(dof_component, initial=-1)) + 1)
    table = np.full((n_nodes, width), -1, dtype=np.int64)
    table[dof_node, dof_component] = np.arange(len(dof_node))
    return table
