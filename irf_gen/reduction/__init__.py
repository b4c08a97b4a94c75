"""Reduction bases of the elastic coordinates (paper Eq. 21, q_f = T q̄_f): one module per basis.

Each basis (one module here) gives ``reduce(held, size, **options) -> Reduction``, a T whose
columns hold the reference conditions exactly; ``held`` is the held structure
(irf_gen.held.hold: the model, its reference conditions' constraints and basis, the held
matrices and modes), built once per body. The reduced model is the
Ritz model T^T M T, T^T K T: its IRFs make ``ibs-reduced`` agree with FFR on the same reduced
coordinates, so its error is the basis's alone. Adding a basis is one module and a line in
``BASES`` (and its coordinate count in ``stepper.runtime.limits.reduced_coordinates``).

- ``lagrange``: polynomials through k stations (the paper's), 2k - 3 coordinates (a spatial
  beam's u, v, w, phi: 4k - 6).
- ``hermite``: piecewise cubic Hermite v (value and slope at each station, so each station
  carries its rotation), piecewise linear u, 3k - 3 coordinates (a spatial beam: 6k - 6, 6 dofs
  per station).
- ``modal``: the lowest m constrained modes of the held structure, optionally with static
  correction modes for unit loads at both ends (in space, ``spatial``: forces and moments about
  all three axes).
- ``craig-bampton``: a jointed solid's: the lowest m modes with its interfaces (irf_gen.interfaces)
  fixed, plus the static constraint modes of each interface point's 6 dofs, held by the
  reference conditions (m + 6 i - 6 coordinates for i interfaces).
"""
from irf_gen.reduction import craig_bampton, hermite, lagrange, modal
from irf_gen.reduction._common import Reduction
from stepper.runtime.limits import BASES as BASIS_NAMES

BASES = {"lagrange": lagrange, "hermite": hermite, "modal": modal, "craig-bampton": craig_bampton}
assert tuple(BASES) == BASIS_NAMES  # the stepper validates names without importing irf_gen

__all__ = ["BASES", "Reduction", "reduction"]


def reduction(held, size: int, basis: str = "lagrange", static_correction: bool = False,
              spatial: bool = False) -> Reduction:
    """The reduction ``basis`` of ``size`` (k stations, or m modes for ``modal``) of the held
    structure ``held`` (irf_gen.held.hold); ``spatial``: a solid's static correction also for
    loads out of its plane (a spatial beam's always is)."""
    if basis not in BASES:
        raise ValueError(f"reduction: basis is {basis!r}. Fix: use one of {', '.join(BASES)}")
    if basis == "modal":
        return modal.reduce(held, size, static_correction=static_correction, spatial=spatial)
    if static_correction:
        raise ValueError(f"reduction: static_correction applies to basis 'modal', not {basis!r}. Fix: leave it out "
                         "or use basis 'modal'")
    return BASES[basis].reduce(held, size)
