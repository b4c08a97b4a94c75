"""A solid's mesh for output (its tetrahedra over the model's nodes) and the nodal stress of
displacement fields on it (stress modes of a basis: stress is linear in the displacement, so
the stress of u = basis @ q is stress_modes @ q). SI units: m, Pa.

Node order of a cell is VTK's (and XDMF's, ParaView's): vertices 0-3, then the midpoints of
the edges (0,1), (1,2), (0,2), (0,3), (1,3), (2,3) for 10-node tetrahedra.
"""
import numpy as np
import scipy.sparse as sp

CELL_TYPES = {1: "tetra", 2: "tetra10"}  # the element degree's cell (meshio's and XDMF's names)
EDGES = ((0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3))  # VTK's edge order of tetra10
VOIGT = ((0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1))  # xx, yy, zz, yz, xz, xy
# cells whose gradients are evaluated at once: ~40 MB of float64 for 7 fields
CELL_BLOCK = 8192


def mesh_cells(msh, node_coords: np.ndarray, degree: int) -> np.ndarray:
    """The tetrahedra of the Gmsh file ``msh`` (first or second order geometry) as rows of
    indices into ``node_coords`` (the model's nodes, any order): 4 vertices for ``degree`` 1,
    VTK-ordered 10 nodes for degree 2 (a first-order mesh's edge midpoints are the P2 nodes
    there). Each cell node is found by its coordinates; a node farther than 1e-9 of the mesh's
    extent from every model node is an error (the model is not of this mesh)."""
    import meshio
    from scipy.spatial import cKDTree

    mesh = meshio.read(msh)
    blocks = [c.data for c in mesh.cells if c.type in ("tetra", "tetra10")]
    if not blocks:
        raise ValueError(f"{msh}: has no tetrahedra. Fix: mesh the volume (3D) with Gmsh")
    if degree == 2 and len({b.shape[1] for b in blocks}) > 1:
        raise ValueError(f"{msh}: mixes first- and second-order tetrahedra. Fix: mesh it at one order")
    cells = np.vstack([b[:, :4] if degree == 1 else b for b in blocks])
    points = mesh.points
    corners = points[cells[:, :4]]  # (c, 4, 3)
    wanted = [corners]
    if degree == 2:  # a second-order mesh's own edge nodes (meshio gives them in VTK's order), else the midpoints
        wanted.append(points[cells[:, 4:]] if cells.shape[1] == 10 else
                      np.stack([(corners[:, i] + corners[:, j]) / 2 for i, j in EDGES], axis=1))
    wanted = np.concatenate(wanted, axis=1)
    extent = float(np.ptp(node_coords, axis=0).max())
    gap, index = cKDTree(node_coords).query(wanted.reshape(-1, 3))
    if gap.max() > 1e-9 * extent:
        raise ValueError(f"{msh}: a cell node lies {gap.max():.3g} m from every node of the model. Fix: assemble "
                         "the model on this mesh")
    if np.unique(index).size != node_coords.shape[0]:
        raise ValueError(f"{msh}: its cells reach {np.unique(index).size} of the model's {node_coords.shape[0]} nodes. "
                         "Fix: assemble the model on this mesh, at this degree")
    return index.reshape(wanted.shape[:2]).astype(np.int64)


def _reference_gradients(nodes_per_cell: int) -> np.ndarray:
    """d N_a / d xi at each of the cell's own nodes (nodes x shape functions x 3), VTK order."""
    ref = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    if nodes_per_cell == 10:
        ref = np.vstack([ref] + [(ref[i] + ref[j]) / 2 for i, j in EDGES])
    L = np.column_stack([1 - ref.sum(axis=1), ref])  # barycentric coordinates at the nodes
    dL = np.array([[-1, -1, -1], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    if nodes_per_cell == 4:
        return np.broadcast_to(dL, (4, 4, 3)).copy()
    grads = [(4 * L[:, i, None] - 1) * dL[i] for i in range(4)]
    grads += [4 * (L[:, i, None] * dL[j] + L[:, j, None] * dL[i]) for i, j in EDGES]
    return np.stack(grads, axis=1)


def nodal_stress(node_coords: np.ndarray, cells: np.ndarray, fields: np.ndarray, E: float, nu: float) -> np.ndarray:
    """Stress (n_nodes x 6 x m, Pa, Voigt order xx, yy, zz, yz, xz, xy) of the m displacement
    fields ``fields`` (n_nodes x 3 x m, m) on the isoparametric tetrahedra ``cells``: each
    cell's stress at its own nodes, averaged over the cells that share a node (exact for a
    field whose strain is uniform; elsewhere the usual nodal average of a discontinuous field)."""
    lam, mu = E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))
    dN = _reference_gradients(cells.shape[1])  # (e, a, 3)
    m = fields.shape[2]
    total = np.zeros((node_coords.shape[0], 6, m))
    for start in range(0, cells.shape[0], CELL_BLOCK):
        c = cells[start:start + CELL_BLOCK]
        J = np.einsum("cai,eaj->ceij", node_coords[c], dN)  # dx_i / dxi_j at each cell node
        G = np.einsum("eak,ceki->ceai", dN, np.linalg.inv(J))  # dN_a / dx_i at node e
        H = np.einsum("caim,ceaj->ceijm", fields[c], G)  # displacement gradients
        strain = (H + np.swapaxes(H, 2, 3)) / 2
        trace = np.einsum("ceiim->cem", strain)
        sigma = np.stack([2 * mu * strain[:, :, i, j] + (lam * trace if i == j else 0.0) for i, j in VOIGT], axis=2)
        gather = sp.csr_matrix((np.ones(c.size), (c.ravel(), np.arange(c.size))), shape=(total.shape[0], c.size))
        total += (gather @ sigma.reshape(c.size, 6 * m)).reshape(total.shape)
    count = np.bincount(cells.ravel(), minlength=node_coords.shape[0]).astype(float)
    return total / np.maximum(count, 1.0)[:, None, None]


def nodal_fields(basis, dof_node: np.ndarray, dof_component: np.ndarray, n_nodes: int) -> np.ndarray:
    """The basis's columns as displacement fields at the nodes (n_nodes x 3 x n), m per coordinate."""
    out = np.zeros((n_nodes, 3, basis.shape[1]))
    out[dof_node, dof_component] = basis.toarray() if sp.issparse(basis) else basis
    return out
