"""Material points of a flexible body: body-frame position p = p0 + N_p q (m)."""
import numpy as np

from stepper.body_file import Body, BodyFileError, CoordinateSet


def material_point(body: Body, cs: CoordinateSet, x: float, y: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Reference position p0 (2,) and displacement map N_p (2 x n) of the point (x, y).

    Beams interpolate nodal displacements linearly along the axis (the FE shape functions)
    and carry an off-axis point with the section rotation; solids use the area-weighted mean
    of an interface face whose centroid the point is (within 1e-6 of the length), else the
    nearest node.
    """
    coords = body.node_coords
    basis = cs.basis.tocsr()

    rows = lambda node, component: _rows(body, basis, [node], component)[0]  # noqa: E731

    if body.kind == "beam":
        xs = coords[:, 0]
        if not (xs.min() - 1e-12 <= x <= xs.max() + 1e-12):
            raise BodyFileError(body.path, f"material point x = {x} m", f"lies outside the beam [{xs.min()}, {xs.max()}] m",
                                "give a point on the body axis")
        order = np.argsort(xs)
        j = int(np.clip(np.searchsorted(xs[order], x) - 1, 0, len(xs) - 2))
        a, b = order[j], order[j + 1]
        w = (x - xs[a]) / (xs[b] - xs[a])
        shape = lambda comp: (1 - w) * rows(a, comp) + w * rows(b, comp)  # noqa: E731
        N_p = np.vstack([shape(0) - y * shape(2), shape(1)])
        return np.array([x, y]), N_p
    for face in body.interfaces.values():
        if np.hypot(face.centroid[0] - x, face.centroid[1] - y) <= 1e-6 * body.length:
            w = face.weights / face.weights.sum()
            return face.centroid[:2].copy(), np.vstack([w @ _rows(body, basis, face.nodes, c) for c in (0, 1)])
    node = int(np.argmin(np.hypot(coords[:, 0] - x, coords[:, 1] - y) + np.abs(coords[:, 2])))
    return coords[node, :2].copy(), np.vstack([rows(node, 0), rows(node, 1)])


def _rows(body: Body, basis, nodes, component) -> np.ndarray:
    """Basis rows (len(nodes) x n) of one displacement component at ``nodes`` (vectorised);
    zero where a node has no such dof."""
    table = dof_table(body.dof_node, body.dof_component, body.node_coords.shape[0])
    dofs = table[np.asarray(nodes, dtype=np.int64), component]
    out = basis[np.maximum(dofs, 0)].toarray()
    out[dofs < 0] = 0.0
    return out


def dof_table(dof_node, dof_component, n_nodes: int) -> np.ndarray:
    """The dof index of each node's component (n_nodes x c, c = 3, or 6 for a spatial beam), -1
    where the node has none: the one map from the body files' (dof_node, dof_component) lists,
    for the stepper and irf_gen."""
    width = max(3, int(np.max(dof_component, initial=-1)) + 1)
    table = np.full((n_nodes, width), -1, dtype=np.int64)
    table[dof_node, dof_component] = np.arange(len(dof_node))
    return table
