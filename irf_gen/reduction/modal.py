"""``modal``: the lowest m constrained modes of the auxiliary structure held by its reference
conditions (B^T K B, B^T M B), M-normalised, T = B Phi: the Ritz optimum for m coordinates.
With ``static_correction`` the static responses to unit forces (and, for a beam, moments) at
both ends are added, with their modal part removed (residual attachment modes), so loads and
joints at the interfaces are followed statically; held directions give none. In space (a
spatial beam; a solid with ``spatial``) the loads are forces along x, y, z and moments about
x, y, z at both ends (a solid's as face means, its moments as the faces' mean rotations). The
modes and K^-1 come from the held structure (irf_gen.held), which the full set has decomposed
already."""
import numpy as np

from irf_gen.fe_model import FEModel, X, Y, Z_OR_ROTATION
from irf_gen.held import Held
from irf_gen.reduction._common import Reduction
from irf_gen.reference_conditions._faces import face_mean, mean_rotation


def interface_loads(model: FEModel, spatial: bool = False) -> np.ndarray:
    """Unit loads (columns) at both ends: forces in x and y (a solid's as face means), beam moments;
    in space forces and moments about all three axes."""
    if model.kind == "solid" and spatial:
        return np.array([row for end in "ab" for row in [face_mean(model, end, c) for c in (X, Y, Z_OR_ROTATION)]
                         + [mean_rotation(model, end, axis) for axis in (X, Y, Z_OR_ROTATION)]]).T
    components = {"beam": (X, Y, Z_OR_ROTATION), "beam3d": range(len(model.components))}.get(model.kind, (X, Y))
    return np.array([face_mean(model, end, c) for end in "ab" for c in components]).T


def residual_attachment_modes(held: Held, Phi, spatial: bool = False) -> np.ndarray:
    """Static responses to the interface loads, M-orthogonal to Phi and to each other."""
    F = held.basis.T @ interface_loads(held.model, spatial)
    F = F[:, np.linalg.norm(F, axis=0) > 1e-12 * np.abs(F).max()]  # held directions carry no load
    M = held.held_matrices()[1]
    X_ = held.solve(F)
    X_ -= Phi @ (Phi.T @ (M @ X_))
    g, V = np.linalg.eigh(X_.T @ (M @ X_))
    keep = g > 1e-10 * g.max()  # dependent or (with all modes kept) vanishing responses
    return X_ @ (V[:, keep] / np.sqrt(g[keep]))


def reduce(held: Held, m: int, static_correction: bool = False, spatial: bool = False) -> Reduction:
    n = held.n
    if not 1 <= m <= (n if held.dense else n - 1):  # shift-invert finds fewer than all
        raise ValueError(f"reduction: modes is {m}; the held structure ({held.reference_conditions}) has {n} modes. "
                         f"Fix: give 1 <= modes <= {n if held.dense else n - 1}")
    _, Phi = held.lowest_modes(m)
    shapes = np.hstack([Phi, residual_attachment_modes(held, Phi, spatial)]) if static_correction else Phi
    return Reduction(T=held.basis @ shapes, stations=None, basis="modal",
                     attrs={"modes": m, "static_modes": shapes.shape[1] - m})
