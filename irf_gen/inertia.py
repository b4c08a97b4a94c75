"""Floating-frame inertia data of paper Eq. 12, for any basis of elastic coordinates.

With u = N B q for the in-plane translations and z = X0 + B q the nodal position vector in
the body frame, every shape integral is a mass-weighted product of nodal vectors:
  S1 (2 x n) = ∫ρ N B,  S2 = B^T M_t B,  S3 = B^T (M_t ⊗ Ĩ) B,  I0 = ∫ρ N X0,
  I02 = X0^T M_t X0 (+ rotary inertia),  I03 = B^T M_t X0,  I04 = B^T (M_t ⊗ Ĩ)^T X0 (+ rotary),
where M_t is the mass of the in-plane translation dofs and Ĩ = A_θ^T A = [[0, 1], [-1, 0]]
per node. A beam's cross-section rotation psi carries rotary inertia rho*I: it adds the
constant ∫ρI to I02 and couples the frame rate with psi-rates (the ``I04`` rotary part),
since the section turns by theta + psi.
"""
import numpy as np
import scipy.sparse as sp

from irf_gen.fe_model import FEModel, X, Y


def _component_selector(model: FEModel, component: int) -> sp.csr_matrix:
    """(n_nodes x n) picks one translation component per node (zero where absent)."""
    rows = model.dof_node[model.dof_component == component]
    cols = np.flatnonzero(model.dof_component == component)
    return sp.csr_matrix((np.ones(cols.size), (rows, cols)), shape=(model.node_coords.shape[0], model.n_dofs))


def _planar_parts(model: FEModel):
    """M_t, M_r, M_t ⊗ Ĩ and the unit x, y translation fields (see the module docstring)."""
    t = model.planar_translation.astype(float)
    r = model.rotation_z.astype(float)
    Mt = sp.diags(t) @ model.M @ sp.diags(t)
    Mr = sp.diags(r) @ model.M @ sp.diags(r)
    Px, Py = _component_selector(model, X), _component_selector(model, Y)
    # M_t ⊗ Ĩ: couples x of one node with y of another through the scalar mass m_ab
    Mxy = Px.T @ (Px @ Mt @ Px.T) @ Py  # m_ab from x-x block, placed in (x_a, y_b)
    S3_full = Mxy - Mxy.T  # Ĩ = [[0, 1], [-1, 0]]
    ex = t * (model.dof_component == X)
    ey = t * (model.dof_component == Y)
    return Mt, Mr, S3_full, ex, ey, r


def momentum_rows(model: FEModel, parts=None) -> np.ndarray:
    """Rows (3 x n) giving the linear (x, y) and angular momentum about the frame origin that a
    nodal velocity field carries relative to the frame: S1 = rows[:2] B, I04^T = rows[2] B.
    ``parts``: _planar_parts(model), if already at hand."""
    Mt, Mr, S3_full, ex, ey, r = parts or _planar_parts(model)
    return np.vstack([Mt @ ex, Mt @ ey, S3_full.T @ model.reference_positions() + Mr @ r])


def floating_frame_inertia(model: FEModel, basis, square: bool = True) -> dict:
    """Inertia data (kg, kg m, kg m^2) for elastic coordinates q with u = basis @ q.

    Sparse products throughout: for a sparse basis the n x n entries (M_ff, K_ff, S2, S3;
    left out with ``square=False``) stay sparse, for a dense one (a reduction's T, n x 2k)
    they are dense."""
    B = basis if sp.issparse(basis) else np.asarray(basis)
    parts = _planar_parts(model)
    Mt, Mr, S3_full, ex, ey, r = parts
    X0 = model.reference_positions()
    momentum = momentum_rows(model, parts)
    first = momentum[:2]  # ∫ρ N as rows acting on nodal vectors (2 x n)
    data = {
        "mass": float(ex @ Mt @ ex),
        "I0": first @ X0,
        "S1": np.asarray(first @ B),
        "I02": float(X0 @ Mt @ X0 + r @ Mr @ r),
        "I03": np.asarray(B.T @ (Mt @ X0)),
        "I04": np.asarray(B.T @ momentum[2]),
    }
    if square:
        data.update(S2=B.T @ (Mt @ B), S3=B.T @ (S3_full @ B), M_ff=B.T @ (model.M @ B), K_ff=B.T @ model.stiffness_times(B))
    return data
