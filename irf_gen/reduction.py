"""Lagrange-interpolation reduction of the elastic coordinates (paper Eq. 21, q_f = T q̄_f).

The body's axial and transverse displacement fields u(x), v(x) are Lagrange polynomials
through ``k`` stations along the axis, ends included, so the reference conditions act on
station values. Stations are Gauss-Lobatto-Chebyshev points: equidistant ones make high
degree interpolation ill-conditioned (Runge). The cross-section rotation is psi = v'(x),
so bending cannot lock; a solid's sections also contract by Poisson (Saint-Venant), which
keeps its reduced axial and bending stiffness unlocked.
"""
from dataclasses import dataclass

import numpy as np

from irf_gen.fe_model import FEModel, X, Y, Z_OR_ROTATION
from irf_gen.reference_conditions import constrained_basis, reference_constraints


def lagrange_stations(k: int, length: float) -> np.ndarray:
    """k stations on [0, length] (m), both ends included."""
    if k < 2:
        raise ValueError(f"the reduction needs at least 2 stations (both ends), got k = {k}")
    return length * (1 - np.cos(np.pi * np.arange(k) / (k - 1))) / 2


def lagrange_basis(stations: np.ndarray, x: np.ndarray, derivative: int = 0) -> np.ndarray:
    """Values (or derivatives) of the Lagrange polynomials of ``stations`` at ``x``: (len(x), k)."""
    # Built as Chebyshev series on the stations' interval mapped to [-1, 1]: power-basis
    # coefficients in x lose ~1e-9 at k = 12 and everything at k = 24 to cancellation.
    k = stations.size
    lo, hi = stations.min(), stations.max()
    to_unit = lambda y: (2 * np.asarray(y, float) - (lo + hi)) / (hi - lo)  # noqa: E731
    s_stations, s_x = to_unit(stations), to_unit(x)
    scale = (2 / (hi - lo)) ** derivative  # d/dx = 2/(hi - lo) d/ds
    out = np.empty((x.size, k))
    for s in range(k):
        others = np.delete(s_stations, s)
        poly = np.polynomial.Chebyshev.fromroots(others) / np.prod(s_stations[s] - others)
        out[:, s] = poly.deriv(derivative)(s_x) * scale if derivative else poly(s_x)
    return out


def _section_kinematics(model: FEModel, stations: np.ndarray) -> np.ndarray:
    """Map from station values [u_0..u_{k-1}, v_0..v_{k-1}] to all nodal dofs (n x 2k)."""
    xyz = model.node_coords[model.dof_node]
    L0, L1, L2 = (lagrange_basis(stations, xyz[:, 0], d) for d in range(3))
    zero = np.zeros_like(L0)
    comp = model.dof_component[:, None]
    if model.kind == "beam":
        u_part = np.where(comp == X, L0, zero)
        v_part = np.where(comp == Y, L0, np.where(comp == Z_OR_ROTATION, L1, zero))
        return np.hstack([u_part, v_part])
    nu = model.material["nu"]
    y, z = xyz[:, 1:2], xyz[:, 2:3]
    # axial: u_x = u, lateral contraction -nu u' (y, z); bending: u_x = -y v', u_y = v,
    # Poisson's anticlastic terms from curvature kappa = v''.
    u_part = np.where(comp == X, L0, np.where(comp == Y, -nu * y * L1, -nu * z * L1))
    v_part = np.where(comp == X, -y * L1,
                      np.where(comp == Y, L0 + nu * (y**2 - z**2) / 2 * L2, nu * y * z * L2))
    return np.hstack([u_part, v_part])


def station_constraints(model: FEModel, stations: np.ndarray, reference_conditions: str) -> np.ndarray:
    """The reference conditions as constraints on the 2k station values: C S (S the section
    kinematics), reduced to its leading row space of dimension 3, the station fields' rigid
    motions (u = 1, v = 1, v = x). A solid's out-of-plane rows vanish on the in-plane station
    fields but for its mesh's asymmetry (1e-7 of the others at 74,000 dofs): they are dropped."""
    CS = reference_constraints(model, reference_conditions) @ _section_kinematics(model, stations)
    _, s, Vt = np.linalg.svd(CS, full_matrices=False)
    k = stations.size
    rigid = np.zeros((2 * k, 3))
    rigid[:k, 0], rigid[k:, 1], rigid[k:, 2] = 1.0, 1.0, stations / stations[-1]
    held = Vt[:3]
    if s.size < 3 or np.linalg.svd(held @ rigid, compute_uv=False)[-1] < 1e-6:
        raise ValueError(f"reduction: the reference conditions {reference_conditions!r} do not hold the station "
                         "fields' rigid motions. Fix: choose reference conditions that hold the body in its plane")
    return held


@dataclass(frozen=True)
class Reduction:
    T: np.ndarray  # (n_dofs x n_r): nodal dofs = T q_bar (Eq. 21)
    stations: np.ndarray  # (k,) m


def reduction(model: FEModel, k: int, reference_conditions: str) -> Reduction:
    """Lagrange-interpolation reduction with k stations.

    The reduced model is the Ritz model T^T M T, T^T K T: its IRFs make ``ibs-reduced``
    agree with FFR on the same reduced coordinates, so its error is the reduction's alone.
    The subspace is the polynomials of degree k - 1, whatever the station positions.
    """
    from stepper.limits import stations_problem

    bad = stations_problem(k, np.unique(model.node_coords[:, 0]).size)
    if bad:
        raise ValueError(f"reduction: k {bad[1]}. Fix: {bad[2]}")
    stations = lagrange_stations(k, model.length)
    held = constrained_basis(station_constraints(model, stations, reference_conditions)).toarray()
    return Reduction(T=_section_kinematics(model, stations) @ held, stations=stations)
