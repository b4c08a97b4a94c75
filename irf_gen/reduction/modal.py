"""``modal``: the lowest m constrained modes of the auxiliary structure held by its reference
conditions (B^T K B, B^T M B), M-normalised, T = B Phi: the Ritz optimum for m coordinates.
With ``static_correction`` the static responses to unit forces (and, for a beam, moments) at
both ends are added, with their modal part removed (residual attachment modes), so loads and
joints at the interfaces are followed statically; held directions give none. In space (a
spatial beam; a solid with ``spatial``) the loads are forces along x, y, z and moments about
x, y, z at both ends (a solid's as face means, its moments as the faces' mean rotations)."""
import numpy as np
import scipy.linalg as sl
import scipy.sparse.linalg as spl

from irf_gen.fe_model import FEModel, X, Y, Z_OR_ROTATION
from irf_gen.reduction._common import Reduction
from irf_gen.reference_conditions import constrained_basis, reference_constraints
from irf_gen.reference_conditions._faces import face_mean, mean_rotation

DENSE_LIMIT = 3000  # held dofs up to which the eigenproblem is solved dense


def held_modes(K, M, m: int):
    """Lowest m eigenpairs of K x = w² M x (held, definite matrices), M-normalised."""
    if K.shape[0] <= DENSE_LIMIT:
        return sl.eigh(K.toarray(), M.toarray(), subset_by_index=[0, m - 1])
    w2, Phi = spl.eigsh(K.tocsc(), m, M.tocsc(), sigma=0.0, which="LM")
    order = np.argsort(w2)
    return w2[order], Phi[:, order]


def interface_loads(model: FEModel, spatial: bool = False) -> np.ndarray:
    """Unit loads (columns) at both ends: forces in x and y (a solid's as face means), beam moments;
    in space forces and moments about all three axes."""
    if model.kind == "solid" and spatial:
        return np.array([row for end in "ab" for row in [face_mean(model, end, c) for c in (X, Y, Z_OR_ROTATION)]
                         + [mean_rotation(model, end, axis) for axis in (X, Y, Z_OR_ROTATION)]]).T
    components = {"beam": (X, Y, Z_OR_ROTATION), "beam3d": range(len(model.components))}.get(model.kind, (X, Y))
    return np.array([face_mean(model, end, c) for end in "ab" for c in components]).T


def residual_attachment_modes(model: FEModel, B, K, M, Phi, spatial: bool = False) -> np.ndarray:
    """Static responses to the interface loads, M-orthogonal to Phi and to each other."""
    F = B.T @ interface_loads(model, spatial)
    F = F[:, np.linalg.norm(F, axis=0) > 1e-12 * np.abs(F).max()]  # held directions carry no load
    X_ = spl.spsolve(K.tocsc(), F).reshape(F.shape)
    X_ -= Phi @ (Phi.T @ (M @ X_))
    g, V = np.linalg.eigh(X_.T @ (M @ X_))
    keep = g > 1e-10 * g.max()  # dependent or (with all modes kept) vanishing responses
    return X_ @ (V[:, keep] / np.sqrt(g[keep]))


def reduce(model: FEModel, m: int, reference_conditions: str, static_correction: bool = False,
           spatial: bool = False) -> Reduction:
    B = constrained_basis(reference_constraints(model, reference_conditions))
    K, M = (B.T @ A @ B for A in (model.K, model.M))
    n = K.shape[0]
    if not 1 <= m <= n:
        raise ValueError(f"reduction: modes is {m}; the held structure ({reference_conditions}) has {n} modes. "
                         f"Fix: give 1 <= modes <= {n}")
    _, Phi = held_modes(K, M, m)
    held = np.hstack([Phi, residual_attachment_modes(model, B, K, M, Phi, spatial)]) if static_correction else Phi
    return Reduction(T=B @ held, stations=None, basis="modal",
                     attrs={"modes": m, "static_modes": held.shape[1] - m})
