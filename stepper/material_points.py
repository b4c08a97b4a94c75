"""Material points of a flexible body: body-frame position p = p0 + N_p q (m)."""
import json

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


def off_body(body: Body, x: float, y: float):
    """None if (x, y) is a material point of the body (body frame, m), else (problem, fix).

    A beam's points lie along its axis, 0 <= x <= length, and within its section, |y| <= the
    radius its body file records (a file that records none is given the benefit of the doubt).
    A solid's lie in or on it, to its mesh's resolution: within the reach of a nearby node, the
    longest element edge at that node (to the nodes its stiffness couples it to). A body file
    keeps no cells, but a point of an element lies within that reach of each of its nodes."""
    if body.kind == "beam":
        length = body.length
        if not -1e-12 * length <= x <= length * (1 + 1e-12):
            return f"has x = {x:g} m, off the beam (0 to its length {length:g} m)", \
                f"give x between 0 and {length:g} m"
        radius = section_radius(body)
        if radius is not None and not abs(y) <= radius * (1 + 1e-12):
            return f"has y = {y:g} m, outside the beam's section (radius {radius:g} m about its axis y = 0)", \
                f"give |y| <= {radius:g} m (a point of the section), or put the point on another body"
        return None
    tree, reach = _node_reach(body)
    gaps, nodes = (np.atleast_1d(v) for v in tree.query([x, y, 0.0], k=min(16, reach.size)))
    if np.any(gaps <= reach[nodes] * (1 + 1e-9)):
        return None
    near = body.node_coords[nodes[0]]
    return f"lies {gaps[0]:.3g} m from the nearest node of the solid (x = {near[0]:.4g}, y = {near[1]:.4g}, " \
           f"z = {near[2]:.4g} m), beyond the elements there", \
        "give a point in or on the solid (body-frame x, y at z = 0, m)"


def _node_reach(body: Body):
    """A k-d tree of the nodes and each node's reach: its longest edge to a node its free
    stiffness couples it to (m); once per body."""
    if "_node_reach" not in body.__dict__:
        from scipy.spatial import cKDTree

        K = body.free_K.tocoo()
        a, b = body.dof_node[K.row], body.dof_node[K.col]
        reach = np.zeros(body.node_coords.shape[0])
        np.maximum.at(reach, a, np.linalg.norm(body.node_coords[a] - body.node_coords[b], axis=1))
        body.__dict__["_node_reach"] = cKDTree(body.node_coords), reach
    return body.__dict__["_node_reach"]


def section_radius(body: Body) -> float | None:
    """The radius of a beam's circular section, as its body file's material records it (m)."""
    try:
        radius = json.loads(body.attrs.get("material", "{}")).get("radius")
    except (ValueError, AttributeError, TypeError):
        return None
    return float(radius) if isinstance(radius, (int, float)) and radius > 0 else None


def _rows(body: Body, basis, nodes, component) -> np.ndarray:
    """Basis rows (len(nodes) x n) of one displacement component at ``nodes`` (vectorised);
    zero where a node has no such dof."""
    table = dof_table(body.dof_node, body.dof_component, body.node_coords.shape[0])
    dofs = table[np.asarray(nodes, dtype=np.int64), component]
    out = basis[np.maximum(dofs, 0)].toarray()
    out[dofs < 0] = 0.0
    return out


def dof_table(dof_node, dof_component, n_nodes: int) -> np.ndarray:
    """The dof index of each node's component (n_nodes x 3), -1 where the node has none: the one
    map from the body files' (dof_node, dof_component) lists, for the stepper and irf_gen."""
    table = np.full((n_nodes, 3), -1, dtype=np.int64)
    table[dof_node, dof_component] = np.arange(len(dof_node))
    return table
