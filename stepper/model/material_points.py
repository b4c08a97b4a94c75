"""Material points of a flexible body: body-frame position p = p0 + N_p q (m)."""
import json

import numpy as np
import scipy.sparse as sp

from stepper.io.body_file import Body, BodyFileError, CoordinateSet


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


def dof_table(dof_node, dof_component, n_nodes: int) -> np.ndarray:
    """The dof index of each node's component (n_nodes x c, c = 3, or 6 for a spatial beam), -1
    where the node has none: the one map from the body files' (dof_node, dof_component) lists,
    for the stepper and irf_gen."""
    width = max(3, int(np.max(dof_component, initial=-1)) + 1)
    table = np.full((n_nodes, width), -1, dtype=np.int64)
    table[dof_node, dof_component] = np.arange(len(dof_node))
    return table
