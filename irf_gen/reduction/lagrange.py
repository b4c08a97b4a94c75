"""``lagrange`` (paper Eq. 21): the axial and transverse fields u(x), v(x) are Lagrange
polynomials through ``k`` stations along the axis, ends included, so the reference conditions
act on station values: 2k - 3 coordinates (a spatial beam's u, v, w and twist phi: 4k - 6). Stations are Gauss-Lobatto-Chebyshev points:
equidistant ones make high degree interpolation ill-conditioned (Runge). The subspace is the
polynomials of degree k - 1, whatever the station positions."""
import numpy as np

from irf_gen.held import Held
from irf_gen.reduction._common import Reduction, check_stations, held_fields, section_kinematics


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


def reduce(held: Held, k: int) -> Reduction:
    model = held.model
    check_stations(model, k)
    stations = lagrange_stations(k, model.length)
    shapes = lambda x, d: lagrange_basis(stations, x, d)  # noqa: E731  (u and v alike)
    T = held_fields(held, section_kinematics(model, shapes, shapes))
    return Reduction(T=T, stations=stations, basis="lagrange", attrs={"k": k})
