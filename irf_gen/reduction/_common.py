"""What the station bases share: the section kinematics that map 1D axial and transverse
fields u(x), v(x) to the nodal dofs, and the reference conditions applied to the station
values. A solid's sections also contract by Poisson (Saint-Venant), which keeps its reduced
axial and bending stiffness unlocked; the cross-section rotation is psi = v'(x), so bending
cannot lock. A spatial beam has four fields: u, v (along y), w (along z) and the twist phi,
with the section rotations theta_z = v', theta_y = -w', theta_x = phi; w is interpolated like v
and phi like u."""
from dataclasses import dataclass, field

import numpy as np

from irf_gen.fe_model import FEModel, X, Y, Z_OR_ROTATION
from irf_gen.held import Held
from irf_gen.reference_conditions import constrained_basis
from irf_gen.spatial_beam_model import RX, RY, RZ, UX, UY, UZ


@dataclass(frozen=True)
class Reduction:
    T: np.ndarray  # (n_dofs x n_r): nodal dofs = T q_bar (Eq. 21)
    stations: np.ndarray | None  # (k,) m, for the station bases
    basis: str = "lagrange"
    attrs: dict = field(default_factory=dict)  # the body file's /reduction attributes beside basis: k or modes


def section_kinematics(model: FEModel, u_shapes, v_shapes) -> np.ndarray:
    """Map from station values [u..., v...] (a spatial beam: [u..., v..., w..., phi...]) to all
    nodal dofs (n x (n_u + n_v ...)); ``u_shapes(x, d)`` and ``v_shapes(x, d)`` are the d-th
    derivatives of the fields' shape functions at x."""
    x = model.node_coords[model.dof_node][:, 0]
    U0, U1 = (u_shapes(x, d) for d in range(2))
    V0, V1, V2 = (v_shapes(x, d) for d in range(3))
    comp = model.dof_component[:, None]
    if model.kind == "beam3d":
        on = lambda c, A: np.where(comp == c, A, 0.0)  # noqa: E731
        return np.hstack([on(UX, U0), on(UY, V0) + on(RZ, V1), on(UZ, V0) - on(RY, V1), on(RX, U0)])
    if model.kind == "beam":
        u_part = np.where(comp == X, U0, np.zeros_like(U0))
        v_part = np.where(comp == Y, V0, np.where(comp == Z_OR_ROTATION, V1, np.zeros_like(V0)))
        return np.hstack([u_part, v_part])
    nu = model.material["nu"]
    xyz = model.node_coords[model.dof_node]
    y, z = xyz[:, 1:2], xyz[:, 2:3]
    # axial: u_x = u, lateral contraction -nu u' (y, z); bending: u_x = -y v', u_y = v,
    # Poisson's anticlastic terms from curvature kappa = v''.
    u_part = np.where(comp == X, U0, np.where(comp == Y, -nu * y * U1, -nu * z * U1))
    v_part = np.where(comp == X, -y * V1,
                      np.where(comp == Y, V0 + nu * (y**2 - z**2) / 2 * V2, nu * y * z * V2))
    return np.hstack([u_part, v_part])


def station_rigid_modes(model: FEModel) -> int:
    """How many rigid motions the station fields reproduce (the first of model.rigid_modes()):
    a spatial beam's all 6, the in-plane fields of a planar beam or a solid the 3 in-plane ones."""
    return 6 if model.kind == "beam3d" else 3


def station_constraints(held: Held, S: np.ndarray) -> np.ndarray:
    """The reference conditions as constraints on the station values: C S (S the section
    kinematics), reduced to its leading row space of the dimension of the station fields' rigid
    motions (station_rigid_modes). A solid's out-of-plane rows vanish on the in-plane station
    fields but for its mesh's asymmetry (1e-7 of the others at 74,000 dofs): they are dropped.
    The rows kept must hold the rigid motions, which the station fields reproduce exactly."""
    count = station_rigid_modes(held.model)
    _, s, Vt = np.linalg.svd(held.constraints @ S, full_matrices=False)
    rows = Vt[:count]
    rigid = np.linalg.lstsq(S, held.model.rigid_modes()[:, :count], rcond=None)[0]
    rigid /= np.linalg.norm(rigid, axis=0)
    if s.size < count or np.linalg.svd(rows @ rigid, compute_uv=False)[-1] < 1e-6:
        raise ValueError(f"reduction: the reference conditions {held.reference_conditions!r} do not hold the station "
                         "fields' rigid motions. Fix: choose reference conditions that hold the body "
                         + ("in space" if count == 6 else "in its plane"))
    return rows


def held_fields(held: Held, S: np.ndarray) -> np.ndarray:
    """T = S B_s: the station fields that satisfy the reference conditions."""
    return S @ constrained_basis(station_constraints(held, S)).toarray()


def check_stations(model: FEModel, k: int):
    from stepper.runtime.limits import stations_problem

    bad = stations_problem(k, np.unique(model.node_coords[:, 0]).size)
    if bad:
        raise ValueError(f"reduction: k {bad[1]}. Fix: {bad[2]}")
