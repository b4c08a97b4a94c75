"""Solid cylinder of tetrahedra: 3D isotropic linear elasticity, 3 dofs per node (u_x, u_y, u_z).

Vector Lagrange elements of degree 1 or 2 on a mesh of geometry order 1 or 2; consistent
mass. Nodes are DOLFINx's: node j owns dofs 3j, 3j+1, 3j+2. The end faces carry area
weights (the integral of each node's shape function over the face), which the reference
conditions use to hold the faces' mean motion.
"""
import dataclasses
import hashlib
import math
from pathlib import Path
from tempfile import TemporaryDirectory

import numpy as np

from irf_gen.distributed import (FieldMatrix, RowOperator, canonical_numbering, gather_faces, gather_rows, idle_barrier,
                                 world)
from irf_gen.fe_model import FEModel, check_rod
from irf_gen.mesh_fields import mesh_cells
from irf_gen.stages import Stages
from meshes.solid_beam import PHYSICAL, solid_beam_mesh


def lame_parameters(E: float, nu: float) -> tuple[float, float]:
    """Lame's lambda and shear modulus mu (Pa) from Young's modulus (Pa) and Poisson's ratio."""
    return E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))


def solid_beam_model(length: float, radius: float, E: float, rho: float, nu: float, element_size: float,
                     degree: int = 1, order: int = 1, stages=None) -> FEModel:
    """Free-free FE model of a solid cylinder along x (m, Pa, kg/m^3); ``order`` is the geometry's.

    Use ``degree=2`` for bending: linear tetrahedra lock and need very fine meshes.
    """
    if degree not in (1, 2):
        raise ValueError(f"solid_beam_model: degree must be 1 or 2, got {degree}")
    if not 0 <= nu < 0.5:
        raise ValueError(f"solid_beam_model: Poisson's ratio must be in [0, 0.5), got {nu}")
    check_rod(length, radius, E, rho, nu, model="solid")
    if not (math.isfinite(element_size) and element_size > 0):
        raise ValueError(f"solid_beam_model: element_size is {element_size}. Fix: give a mesh size > 0 m")
    stages = stages or Stages(stream=False)
    comm = world()
    with TemporaryDirectory() as tmp:
        msh = Path(tmp) / "solid.msh"
        with stages("mesh", f"Gmsh, element size {element_size:g} m, order {order}"):
            if comm.rank == 0:  # the mesh is made once and distributed by DOLFINx
                solid_beam_mesh(length, radius, element_size, msh, order=order)
            idle_barrier(comm)
        with stages("assembly", f"DOLFINx, degree {degree}, {comm.size} rank(s)"):
            model = solid_model(msh, E, rho, nu, degree, {k: PHYSICAL[k] for k in ("end_a", "end_b", "mid")},
                                "end_a", "end_b")
    if model is None:  # not rank 0
        return None
    return dataclasses.replace(model, length=float(length), material={
        "E": E, "rho": rho, "nu": nu, "radius": radius, "element_size": element_size, "degree": degree, "order": order})


def solid_model(msh: Path, E: float, rho: float, nu: float, degree: int, faces: dict, end_a: str | None,
                end_b: str | None) -> FEModel:
    """Free-free FE model of the solid in the Gmsh file ``msh`` (SI): consistent mass and
    isotropic stiffness on vector Lagrange elements of ``degree``. ``faces`` maps names to
    facet tags: each becomes an interface (its nodes and area weights, the faces' means are
    what joints and reference conditions act on); ``end_a``/``end_b`` name the faces the
    reference conditions hold (None for mean axes). ``length`` is the nodes' extent in x.
    Collective over the MPI world: each rank assembles its part, rank 0 gets the model (nodes
    in canonical order, irf_gen.distributed), the others None."""
    import ufl

    from irf_gen import dolfinx_compat as dc

    comm = world()
    mesh, _, facet_tags = dc.read_msh(msh, gdim=3, comm=comm)
    V = dc.vector_space(mesh, degree, 3)
    if dc.block_size(V) != 3:
        raise RuntimeError(f"expected 3 dofs per node, DOLFINx gave block size {dc.block_size(V)}")
    first_node = dc.owned_nodes(V)[0]
    numbering = canonical_numbering(comm, dc.node_coordinates(V), first_node)
    u, v = ufl.TrialFunction(V), ufl.TestFunction(V)
    lam, mu = lame_parameters(E, nu)
    eps = lambda w: ufl.sym(ufl.grad(w))  # noqa: E731
    stress = lambda w: 2 * mu * eps(w) + lam * ufl.tr(eps(w)) * ufl.Identity(3)  # noqa: E731
    stiffness = ufl.inner(stress(u), eps(v)) * ufl.dx
    # each gathered as soon as it is assembled: the second reuses the first's memory
    K, M = (gather_rows(comm, dc.assemble_owned_rows(a), numbering)
            for a in (stiffness, rho * ufl.inner(u, v) * ufl.dx))

    # Face weights: the x component of the vector test function is the scalar shape function
    # of the same degree, so its face integrals are the nodes' area weights (m^2). For
    # degree 2 the corner weights are (near) zero and the edge midpoints carry the area.
    # A face is on the boundary (ds) or inside the volume (dS, a section): both terms, one is 0.
    ds, dS = dc.facet_measures(mesh, facet_tags)
    faces_here = {}
    for name, tag in faces.items():
        nodes = dc.nodes_on_facets(V, facet_tags, tag)
        weights = dc.assemble_vector(v[0] * ds(tag) + ufl.avg(v[0]) * dS(tag))
        faces_here[name] = (nodes, weights[3 * nodes])
    interfaces = gather_faces(comm, numbering, first_node, faces_here)
    # K X for a few fields (the reduction's, mode shapes), assembled cell by cell: their
    # near-rigid part cancels inside each cell, before the partition-dependent sums
    # (FEModel.stiffness_times)
    action = RowOperator(comm, "stiffness action", numbering.rows, dc.action_assembler(stiffness, V))
    # the initial-stress form of a displacement's stress sigma (a load case's, irf_gen.load_cases):
    # int sigma_ij du_k,i dv_k,j dV
    geometric = FieldMatrix(comm, "geometric stiffness", numbering, dc.coefficient_assembler(
        lambda w: ufl.inner(ufl.dot(ufl.grad(u), stress(w)), ufl.grad(v)) * ufl.dx, V))
    if comm.rank != 0:
        return None
    for name, (nodes, _) in interfaces.items():
        if nodes.size == 0:
            raise ValueError(f"{msh}: physical group {name!r} (tag {faces[name]}) has no facets on the mesh's "
                             "boundary. Fix: tag surfaces of the volume's boundary")
    coords = numbering.coords
    dofs = np.arange(3 * len(coords))
    a, b = (interfaces.get(end, (None, None)) for end in (end_a, end_b))
    return FEModel(
        kind="solid", M=M, K=K, dof_node=dofs // 3, dof_component=dofs % 3,
        node_coords=coords, length=float(coords[:, 0].max()),
        material={"E": E, "rho": rho, "nu": nu, "degree": degree},
        mesh_hash=hashlib.sha256(Path(msh).read_bytes()).hexdigest(),
        end_a_nodes=a[0], end_b_nodes=b[0], end_a_weights=a[1], end_b_weights=b[1], interfaces=interfaces,
        cells=mesh_cells(msh, coords, degree),
        stiffness_action=action, geometric_stiffness=geometric,
    )
