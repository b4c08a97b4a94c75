"""Spatial floating-frame inertia data (design notes section 11) for any basis B of elastic
coordinates, u = B q: every projection of the consistent mass matrix M that the spatial mass
matrix and quadratic velocity vector need (the nodal-based FFRF form, equivalent to the nine
inertia invariants).

With N_i = P_i B the nodal values of the displacement's component i (P_i picks the translation
dofs along axis i), x0_i the nodes' reference coordinate i and M_s the scalar mass matrix of the
translations (the translation part of M is M_s ⊗ I_3: every axis has the same mass), the
integrals over the body are nodal products:
  m = 1^T M_s 1                         (kg)
  I1_i = ∫rho x0_i = 1^T M_s x0_i       (3, kg m)
  X0_ij = ∫rho x0_i x0_j                (3 x 3, kg m^2)
  S_bar_i = ∫rho N_i = 1^T M_s N_i      (3 x n, kg)
  s_ij = ∫rho x0_i N_j = x0_i^T M_s N_j (3 x 3 x n, kg m)
  S_ij = ∫rho N_i^T N_j = N_i^T M_s N_j (3 x 3 x n x n, kg; S_ji = S_ij^T)
A spatial beam's section rotations add their rotary inertia: with R_a the rigid rotation about
axis a restricted to the rotation dofs (1 on the dofs about a) and M_r the rotation-dof block of M,
  J_rot = R^T M_r R     (3 x 3, kg m^2): the sections' rotary inertia when the body turns,
  C_rot = R^T M_r B     (3 x n, kg m^2 per coordinate): its coupling with the coordinates;
both zero for a solid. The section's angular velocity is the frame's plus the rotation dofs'
rates (linearised, as the planar data's I02 and I04 rotary parts). Then (body frame)
  J(q) = tr(U) I - U + J_rot,  U_ij = X0_ij + q.(s_ij + s_ji) + q^T S_ij q,
  (∫rho u~ N)_a = eps_abc (s_bc + q^T S_bc) + C_rot_a,   M_ff = sum_i S_ii + B^T M_r B.
"""
import numpy as np
import scipy.sparse as sp

from irf_gen.fe_model import FEModel


def _selector(model: FEModel, axis: int) -> sp.csr_matrix:
    """(n_nodes x n) picks the translation dof along ``axis`` of each node."""
    cols = np.flatnonzero(model.translation_axis == axis)
    return sp.csr_matrix((np.ones(cols.size), (model.dof_node[cols], cols)),
                         shape=(model.node_coords.shape[0], model.n_dofs))


def translation_mass(model: FEModel):
    """The selectors P_i and the scalar mass M_s (n_nodes x n_nodes, kg), checked: the
    translation part of M must be M_s ⊗ I_3 (no mass between axes, the same mass along each)."""
    if model.rigid_modes().shape[1] != 6:
        raise ValueError(f"spatial inertia: a {model.kind} model moves in its plane only. Fix: use a spatial "
                         "model (a solid, or the spatial beam: fibs irf ... --model beam3d)")
    P = [_selector(model, a) for a in range(3)]
    blocks = [[(Pi @ model.M @ Pj.T).tocsr() for Pj in P] for Pi in P]
    Ms = blocks[0][0]
    scale = abs(Ms).max()
    for i in range(3):
        for j in range(3):
            diff = blocks[i][j] - (Ms if i == j else 0 * Ms)
            if diff.nnz and abs(diff).max() > 1e-12 * scale:
                raise ValueError(f"spatial inertia: the {model.kind}'s translational mass differs between axes "
                                 f"{i} and {j}. Fix: a consistent mass of a vector field (rho u.v) is the same "
                                 "along every axis")
    return P, Ms


def rotary_parts(model: FEModel):
    """The rotation-dof block of M (n x n, kg m^2) and the rigid rotations there (n x 3)."""
    r = (model.rotation_axis >= 0).astype(float)
    Mr = sp.diags(r) @ model.M @ sp.diags(r)
    R = np.column_stack([model.rotation_axis == a for a in range(3)]).astype(float)
    return Mr, R


def spatial_inertia(model: FEModel, basis, square: bool = True) -> dict:
    """The spatial inertia data (SI, see the module docstring) for u = basis @ q; the n x n
    entries S are left out with ``square=False`` (a large solid's sparse full set). Sparse
    products throughout: a sparse basis gives dense 3 x n rows and sparse products for S."""
    B = basis if sp.issparse(basis) else np.asarray(basis, float)
    P, Ms = translation_mass(model)
    ones = np.ones(Ms.shape[0])
    x0 = model.node_coords.T  # (3, n_nodes)
    N = [Pi @ B for Pi in P]  # nodal values of each displacement component (n_nodes x n)
    MsN = [Ms @ Ni for Ni in N]
    dense = lambda A: np.asarray(A.toarray() if sp.issparse(A) else A)  # noqa: E731
    Mr, R = rotary_parts(model)
    data = {
        "mass": float(ones @ (Ms @ ones)),
        "I1": x0 @ (Ms @ ones),
        "X0": x0 @ (Ms @ x0.T),
        "S_bar": np.vstack([dense(MsNi.T @ ones) for MsNi in MsN]),
        "s": np.array([[dense(MsNj.T @ x0[i]) for MsNj in MsN] for i in range(3)]),
        "J_rot": R.T @ (Mr @ R),
        "C_rot": dense((Mr @ B).T @ R).T,
    }
    if square:
        data["S"] = np.array([[dense(Ni.T @ MsNj) for MsNj in MsN] for Ni in N])
    return data
