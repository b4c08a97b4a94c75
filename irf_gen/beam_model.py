"""Planar beam on a line mesh: 3 dofs per node (u_x, u_y, cross-section rotation psi).

Linear two-node Timoshenko element with one-point shear integration and the residual
bending flexibility correction (MacNeal 1978): the effective shear stiffness
``1 / (1/(kappa G A) + h^2/(12 E I))`` makes each element's stiffness the exact beam
stiffness, so slender beams neither lock nor stiffen. With ``shear="euler-bernoulli"``
(kappa G A -> infinity) the element is the Euler-Bernoulli limit. Consistent mass with
translational (rho A) and rotary (rho I) inertia.
"""
import hashlib
from pathlib import Path
from tempfile import TemporaryDirectory

import numpy as np
import scipy.sparse as sp

from irf_gen.fe_model import FEModel, check_rod
from irf_gen.sections import circular
from meshes.beam_line import beam_line_mesh


def planar_beam_model(length: float, radius: float, E: float, rho: float, nu: float = 0.3,
                      elements: int = 41, shear: str = "timoshenko") -> FEModel:
    if shear not in ("timoshenko", "euler-bernoulli"):
        raise ValueError(f"shear must be 'timoshenko' or 'euler-bernoulli', got {shear!r}")
    check_rod(length, radius, E, rho, nu)
    if not (isinstance(elements, int) and elements >= 1):
        raise ValueError(f"beam model: elements is {elements!r}. Fix: give at least 1 element")
    import ufl

    from irf_gen import dolfinx_compat as dc

    with TemporaryDirectory() as tmp:
        msh = beam_line_mesh(length, elements, Path(tmp) / "beam.msh")
        mesh_hash = hashlib.sha256(msh.read_bytes()).hexdigest()
        mesh = dc.read_msh(msh, gdim=1)[0]

    section = circular(radius, nu)
    A, I = section.area, section.I_z
    V = dc.vector_space(mesh, 1, 3)
    w, dw = ufl.TrialFunction(V), ufl.TestFunction(V)
    h = ufl.CellDiameter(mesh)
    bending_shear = h**2 / (12 * E * I)
    if shear == "timoshenko":
        G = E / (2 * (1 + nu))
        k_shear = 1 / (1 / (section.k_y * G * A) + bending_shear)
    else:
        k_shear = 1 / bending_shear
    d = lambda f: f.dx(0)  # noqa: E731 - derivative along the axis
    gamma, dgamma = d(w[1]) - w[2], d(dw[1]) - dw[2]
    dx = ufl.dx(metadata={"quadrature_degree": 2})
    dx_shear = ufl.dx(metadata={"quadrature_degree": 0})  # one point: no shear locking
    k = E * A * d(w[0]) * d(dw[0]) * dx + E * I * d(w[2]) * d(dw[2]) * dx + k_shear * gamma * dgamma * dx_shear
    m = rho * A * (w[0] * dw[0] + w[1] * dw[1]) * dx + rho * I * w[2] * dw[2] * dx
    K, M = (dc.assemble_owned_rows(form) for form in (k, m))  # serial: all rows
    # Geometric stiffness of the axial force N = EA u' of a displacement field (a load case's,
    # irf_gen.load_cases): int N w' dw' dx. On linear elements N is constant per cell (a DG0
    # field) and, the bar being nodally exact in 1D, the mean of the exact N over the cell; w' is
    # constant too, so this K_G equals the one of the exact N.
    geometric = dc.coefficient_assembler(lambda u: E * A * d(u[0]) * d(w[1]) * d(dw[1]) * dx_shear, V)

    # Renumber nodes by x so the dof map reads naturally: node j at x_j, dofs 3j, 3j+1, 3j+2.
    x = dc.node_coordinates(V)[:, 0]
    order = np.argsort(x, kind="stable")
    dofs = (3 * order[:, None] + np.arange(3)).ravel()
    K, M = (A_[dofs][:, dofs].tocsr() for A_ in (K, M))

    def geometric_stiffness(u: np.ndarray) -> sp.csr_matrix:
        field = np.empty(u.size)
        field[dofs] = u  # new dof i is DOLFINx's dofs[i]
        return geometric(field)[dofs][:, dofs].tocsr()

    n_nodes = x.size
    coords = np.zeros((n_nodes, 3))
    coords[:, 0] = x[order]
    return FEModel(
        kind="beam", M=M, K=K,
        dof_node=np.repeat(np.arange(n_nodes), 3), dof_component=np.tile(np.arange(3), n_nodes),
        node_coords=coords, length=float(length),
        material={"E": E, "rho": rho, "nu": nu, "radius": radius, "area": A, "second_moment": I,
                  "shear": shear, "elements": elements},
        mesh_hash=mesh_hash, end_a_nodes=np.array([0]), end_b_nodes=np.array([n_nodes - 1]),
        geometric_stiffness=geometric_stiffness,
    )
