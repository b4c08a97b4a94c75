"""Every DOLFINx call whose name or signature changed between 0.5 and 0.9 lives here.

The rest of irf_gen talks to DOLFINx only through these functions.
"""
import contextlib
import logging
import warnings

import numpy as np
import scipy.sparse as sp
from mpi4py import MPI

from meshes.gmsh_session import gmsh_api

gmsh_api()  # before dolfinx, whose io.gmshio imports Gmsh: Gmsh 4.8 would take the process's Ctrl-C
import dolfinx  # noqa: E402
import dolfinx.fem  # noqa: E402
import dolfinx.fem.petsc  # noqa: E402
import ufl  # noqa: E402
from dolfinx.io import gmshio  # noqa: E402

# FFCx adds a handler to the root logger and distutils (which compiles each new form) resets
# the root level to INFO: keep its "building ..." chatter out of the user's terminal.
for _handler in logging.getLogger().handlers:
    _handler.setLevel(logging.WARNING)
logging.captureWarnings(False)  # FFCx routes every Python warning into logging; give them back


@contextlib.contextmanager
def _jit():
    """Around every call that may JIT-compile (a form, an element, a mesh's coordinate element):
    FFCx 0.5 claims each new module's C file in its cache with ``open(name, "x")`` and never
    closes it (ffcx/codegeneration/jit.py, get_cached_module), so a cold cache gives a
    ResourceWarning per module, which no user can act on. Only those are silenced: category,
    message and the module they are raised in; everything else still shows."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r"unclosed file <_io\.TextIOWrapper name='.*libffcx_",
                                category=ResourceWarning, module=r"ffcx\.codegeneration\.jit")
        yield


def _form(a):
    """The compiled form of UFL form ``a``."""
    with _jit():
        return dolfinx.fem.form(a)


DOLFINX_VERSION = tuple(int(p) for p in dolfinx.__version__.split(".")[:2])
_NEW_API = DOLFINX_VERSION >= (0, 7)


def read_msh(path, gdim: int, comm=MPI.COMM_SELF):
    """Mesh, cell tags and facet tags from a Gmsh ``.msh`` file, read on rank 0 of ``comm`` and
    distributed over it.

    Opens the file in Gmsh and converts the model: 0.5.2's ``read_from_msh`` has a bug.
    """
    gmsh = gmsh_api()
    root = comm.rank == 0
    if root:
        gmsh.initialize(readConfigFiles=False)
    try:
        if root:
            gmsh.option.setNumber("General.Terminal", 0)
            gmsh.open(str(path))
        # Interior facet integrals (sections) need the cells on both sides of a partition's
        # facets: 0.5 ghosts them by default; 0.7+ wants partitioner=create_cell_partitioner(
        # GhostMode.shared_facet) here.
        with _jit():
            mesh, cell_tags, facet_tags = gmshio.model_to_mesh(gmsh.model, comm, 0, gdim=gdim)[:3]
    finally:
        if root:
            gmsh.finalize()
    return mesh, cell_tags, facet_tags


def vector_space(mesh, degree: int, dim: int):
    """Continuous Lagrange space with ``dim`` components per node."""
    with _jit():
        if _NEW_API:
            return dolfinx.fem.functionspace(mesh, ("Lagrange", degree, (dim,)))
        return dolfinx.fem.FunctionSpace(mesh, ufl.VectorElement("Lagrange", mesh.ufl_cell(), degree, dim=dim))


def scalar_space(mesh, family: str, degree: int):
    with _jit():
        if _NEW_API:
            return dolfinx.fem.functionspace(mesh, (family, degree))
        return dolfinx.fem.FunctionSpace(mesh, (family, degree))


def assemble_owned_rows(a) -> sp.csr_matrix:
    """This rank's rows of an assembled bilinear form (UFL or compiled; CSR, rows x all global
    columns), in PETSc's global numbering (all rows in serial)."""
    A = dolfinx.fem.petsc.assemble_matrix(_form(a) if isinstance(a, ufl.Form) else a)
    A.assemble()
    first, last = A.getOwnershipRange()
    indptr, indices, data = A.getValuesCSR()
    shape = (last - first, A.getSize()[1])
    A.destroy()
    return sp.csr_matrix((data, indices, indptr), shape=shape)


def assemble_vector(L) -> np.ndarray:
    """This rank's owned entries of an assembled linear form (UFL or compiled; ghost
    contributions added)."""
    from petsc4py import PETSc

    b = dolfinx.fem.petsc.assemble_vector(_form(L) if isinstance(L, ufl.Form) else L)
    b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
    out = b.getArray().copy()
    b.destroy()
    return out


def action_assembler(a, V):
    """``apply(U) -> A U`` for this rank's owned dof values U (rows x columns) of fields in V:
    the bilinear form ``a``'s action assembled cell by cell (ghost values exchanged first),
    this rank's owned rows of the result."""
    field = dolfinx.fem.Function(V)
    L = _form(ufl.action(a, field))

    def apply(U: np.ndarray) -> np.ndarray:
        out = np.empty_like(U)
        for c in range(U.shape[1]):
            field.x.array[: U.shape[0]] = U[:, c]
            field.x.scatter_forward()
            out[:, c] = assemble_vector(L)
        return out

    return apply


def coefficient_assembler(make_form, V):
    """``apply(U) -> A(u)``: the bilinear form ``make_form(u)`` of a field u in V (e.g. the
    geometric stiffness of the stress of a displacement), compiled once, assembled for this
    rank's owned dof values U of u (ghost values exchanged first): this rank's rows (CSR)."""
    field = dolfinx.fem.Function(V)
    a = _form(make_form(field))

    def apply(U: np.ndarray) -> sp.csr_matrix:
        field.x.array[: U.size] = U
        field.x.scatter_forward()
        return assemble_owned_rows(a)

    return apply


def owned_nodes(V) -> tuple[int, int]:
    """(first global node, count) of the nodes this rank owns; its local nodes 0..count-1."""
    index_map = V.dofmap.index_map
    return int(index_map.local_range[0]), int(index_map.size_local)


def node_coordinates(V) -> np.ndarray:
    """Reference coordinates (m) of this rank's owned nodes of a blocked space, one row per node,
    the same to the bit on any number of ranks.

    ``tabulate_dof_coordinates`` pushes each node's reference point forward through one of its
    cells, with round-off (2.5e-16 m on the paper coupler) that depends on the cell, hence on
    the partition; the reduction's near-rigid Ritz products amplify that 10^5 times (the lowest
    reduced frequency moved 1.6e-11 between 1 and 2 ranks). So a node that is a node of the
    geometry takes the mesh's (Gmsh's) coordinates, and a node inside a straight simplex's edge
    (degree 2 on an order-1 mesh) the exact barycentric sum of the edge's vertices (0.5 a + 0.5 b
    rounds the same whichever cell sums it). Other nodes keep the tabulated coordinates."""
    import basix

    x = np.asarray(V.tabulate_dof_coordinates(), dtype=float).copy()
    geometry = V.mesh.geometry
    points = np.asarray(V.element.interpolation_points())  # reference point of each of a cell's nodes
    cell_nodes = V.dofmap.list.array.reshape(-1, points.shape[0])
    geometry_nodes = geometry.dofmap.array.reshape(cell_nodes.shape[0], -1)
    cell = getattr(basix.CellType, V.mesh.topology.cell_type.name)
    geometry_points = basix.create_element(basix.ElementFamily.P, cell, geometry.cmap.degree,
                                           basix.LagrangeVariant.gll_warped).points
    simplex = cell.name in ("interval", "triangle", "tetrahedron")
    for i, p in enumerate(points):
        same = np.flatnonzero(np.all(geometry_points == p, axis=1))
        if same.size:
            x[cell_nodes[:, i]] = geometry.x[geometry_nodes[:, same[0]]]
        elif simplex and geometry.cmap.degree == 1:
            weights = np.concatenate([[1 - p.sum()], p])  # barycentric: exact on a degree-2 lattice
            x[cell_nodes[:, i]] = sum(w * geometry.x[geometry_nodes[:, k]] for k, w in enumerate(weights) if w)
    return x[: owned_nodes(V)[1]]


def block_size(V) -> int:
    return V.dofmap.index_map_bs


def assemble_scalar(f) -> float:
    """Assemble a functional (a UFL form with no arguments), e.g. ``1 * dx`` for the volume."""
    return float(dolfinx.fem.assemble_scalar(_form(f)))


def facet_measures(mesh, facet_tags):
    """Boundary and interior facet measures ``ds``, ``dS``: ``ds(tag)`` integrates over the
    boundary facets tagged ``tag``, ``dS(tag)`` over the interior ones (a section)."""
    return (ufl.Measure("ds", domain=mesh, subdomain_data=facet_tags),
            ufl.Measure("dS", domain=mesh, subdomain_data=facet_tags))


def nodes_on_facets(V, facet_tags, tag: int) -> np.ndarray:
    """This rank's owned nodes (local blocked dof indices) of ``V`` on the facets tagged ``tag``, sorted."""
    mesh = V.mesh
    fdim = mesh.topology.dim - 1
    mesh.topology.create_connectivity(fdim, mesh.topology.dim)
    facets = facet_tags.indices[facet_tags.values == tag]
    nodes = np.sort(dolfinx.fem.locate_dofs_topological(V, fdim, facets)).astype(np.int64)
    return nodes[nodes < owned_nodes(V)[1]]
