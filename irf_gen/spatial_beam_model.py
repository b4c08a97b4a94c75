"""Spatial beam on a line mesh along x: 6 dofs per node (u_x, u_y, u_z and the cross-section
rotations theta_x, theta_y, theta_z about x, y, z).

Linear two-node elements, locking-free the way the planar element is (irf_gen.beam_model):
one-point shear integration with MacNeal's residual bending flexibility, so in each bending
plane the element stiffness is the exact Timoshenko beam stiffness. Shear strains (right-handed
rotations: theta_z turns x towards y, theta_y turns z towards x):
  gamma_y = u_y' - theta_z   (bending in x-y, E I_z, kappa_y G A)
  gamma_z = u_z' + theta_y   (bending in x-z, E I_y, kappa_z G A)
plus the axial strain u_x' (E A) and the Saint-Venant twist theta_x' (G J). With
``shear="euler-bernoulli"`` (kappa G A -> infinity) the element is the Euler-Bernoulli limit.

Consistent mass: rho A for the three translations and the section's rotary inertia
rho I_p, rho I_y, rho I_z for theta_x, theta_y, theta_z. All three rotary terms are kept: the
polar one is the torsion dof's only inertia (without it M is singular), and the bending ones are
Timoshenko's rotary inertia, kept as in the planar element, so that the spatial beam moving in
its x-y plane is the planar beam exactly. The section is doubly symmetric (centroid = shear
centre, principal axes y and z): no coupling between the planes, torsion and the axial motion.

Geometric stiffness (the load cases of geometric stiffening, irf_gen.load_cases): the initial-stress
terms of the axial force N = E A u_x' of a displacement field,

    K_G = int N (u_y' du_y' + u_z' du_z' + (I_p / A) theta_x' dtheta_x') dx,

both bending planes and the torsion (Wagner's term of a doubly symmetric section: the fibres at
distance rho from the axis tilt by rho theta_x' as the section twists, and the axial stress
N / A over them gives N I_p / A; a compressed bar buckles in torsion where N I_p / A reaches
G J). It is the solid's initial-stress form int sigma_xx |d(u_y, u_z)/dx|^2 dA dx integrated over
the section with the beam's kinematics u = u_c + theta x (0, y, z) and sigma_xx = N / A; the
bending moments' stresses, whose section integrals couple theta_x' with u_y', u_z' (lateral-
torsional buckling of deep sections), and the axial terms sigma_xx u_x'^2 are left out, as the
planar element (irf_gen.beam_model) leaves them: the spatial beam moving in its x-y plane keeps
the planar beam's K_G exactly, and a spin or an end load stresses a straight beam through N. On
linear elements N, u' and theta' are constant per cell, so one-point integration is exact.
"""
import hashlib
from pathlib import Path
from tempfile import TemporaryDirectory

import numpy as np
import scipy.sparse as sp

from irf_gen.fe_model import FEModel
from irf_gen.sections import Section
from meshes.beam_line import beam_line_mesh
from stepper.runtime.limits import material_problem

UX, UY, UZ, RX, RY, RZ = range(6)  # dof components (stepper.io.dof_components.COMPONENTS["beam3d"])
DOFS_PER_NODE = 6
SHEAR = ("timoshenko", "euler-bernoulli")


def check_inputs(length, section: Section, E, rho, nu, elements, shear):
    """The generator's inputs within physical limits, else one ValueError naming the input."""
    if shear not in SHEAR:
        raise ValueError(f"spatial beam model: shear is {shear!r}. Fix: use one of {', '.join(SHEAR)}")
    bad = material_problem(E, rho, nu, "beam")
    if bad:
        raise ValueError(f"spatial beam model: {bad[0]} {bad[1]}. Fix: {bad[2]}")
    if not (np.isfinite(length) and length >= section.size):
        raise ValueError(f"spatial beam model: length is {length:g} m, below the section's size "
                         f"{section.size:g} m. Fix: give a slender beam (length >= its largest section dimension)")
    if not (isinstance(elements, int) and elements >= 1):
        raise ValueError(f"spatial beam model: elements is {elements!r}. Fix: give at least 1 element")


def spatial_beam_model(length: float, section: Section, E: float, rho: float, nu: float = 0.3,
                       elements: int = 41, shear: str = "timoshenko") -> FEModel:
    """Free-free FE model of a straight beam along x (m, Pa, kg/m^3) of ``section``."""
    check_inputs(length, section, E, rho, nu, elements, shear)
    import ufl

    from irf_gen import dolfinx_compat as dc

    with TemporaryDirectory() as tmp:
        msh = beam_line_mesh(length, elements, Path(tmp) / "beam.msh")
        mesh_hash = hashlib.sha256(msh.read_bytes()).hexdigest()
        mesh = dc.read_msh(msh, gdim=1)[0]

    A, Iy, Iz = section.area, section.I_y, section.I_z
    G = E / (2 * (1 + nu))
    V = dc.vector_space(mesh, 1, DOFS_PER_NODE)
    w, dw = ufl.TrialFunction(V), ufl.TestFunction(V)
    h = ufl.CellDiameter(mesh)

    def shear_stiffness(kappa, I):
        """kappa G A in series with the residual bending flexibility h^2 / (12 E I) (MacNeal)."""
        residual = h**2 / (12 * E * I)
        return 1 / residual if shear == "euler-bernoulli" else 1 / (1 / (kappa * G * A) + residual)

    d = lambda f: f.dx(0)  # noqa: E731 - derivative along the axis
    gamma_y = lambda f: d(f[UY]) - f[RZ]  # noqa: E731
    gamma_z = lambda f: d(f[UZ]) + f[RY]  # noqa: E731
    dx = ufl.dx(metadata={"quadrature_degree": 2})
    dx_shear = ufl.dx(metadata={"quadrature_degree": 0})  # one point: no shear locking
    k = ((E * A * d(w[UX]) * d(dw[UX]) + G * section.J * d(w[RX]) * d(dw[RX])
          + E * Iy * d(w[RY]) * d(dw[RY]) + E * Iz * d(w[RZ]) * d(dw[RZ])) * dx
         + (shear_stiffness(section.k_y, Iz) * gamma_y(w) * gamma_y(dw)
            + shear_stiffness(section.k_z, Iy) * gamma_z(w) * gamma_z(dw)) * dx_shear)
    m = (rho * A * (w[UX] * dw[UX] + w[UY] * dw[UY] + w[UZ] * dw[UZ])
         + rho * section.I_p * w[RX] * dw[RX] + rho * Iy * w[RY] * dw[RY] + rho * Iz * w[RZ] * dw[RZ]) * dx
    K, M = (dc.assemble_owned_rows(form) for form in (k, m))  # serial: all rows
    polar_radius2 = section.I_p / A  # Wagner's torsion term of the axial stress (module docstring)
    geometric = dc.coefficient_assembler(lambda u: E * A * d(u[UX]) * (
        d(w[UY]) * d(dw[UY]) + d(w[UZ]) * d(dw[UZ]) + polar_radius2 * d(w[RX]) * d(dw[RX])) * dx_shear, V)

    # Renumber nodes by x: node j at x_j owns dofs 6j .. 6j + 5
    x = dc.node_coordinates(V)[:, 0]
    order = np.argsort(x, kind="stable")
    dofs = (DOFS_PER_NODE * order[:, None] + np.arange(DOFS_PER_NODE)).ravel()
    K, M = (A_[dofs][:, dofs].tocsr() for A_ in (K, M))

    def geometric_stiffness(u: np.ndarray) -> sp.csr_matrix:
        field = np.empty(u.size)
        field[dofs] = u  # new dof i is DOLFINx's dofs[i]
        return geometric(field)[dofs][:, dofs].tocsr()

    n_nodes = x.size
    coords = np.zeros((n_nodes, 3))
    coords[:, 0] = x[order]
    return FEModel(
        kind="beam3d", M=M, K=K, dof_node=np.repeat(np.arange(n_nodes), DOFS_PER_NODE),
        dof_component=np.tile(np.arange(DOFS_PER_NODE), n_nodes), node_coords=coords, length=float(length),
        material={"E": E, "rho": rho, "nu": nu, **section.record(), "shear": shear, "elements": elements},
        mesh_hash=mesh_hash, end_a_nodes=np.array([0]), end_b_nodes=np.array([n_nodes - 1]),
        geometric_stiffness=geometric_stiffness,
    )
