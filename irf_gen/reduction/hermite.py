"""``hermite``: at k equidistant stations (ends included) the transverse field v(x) is a
piecewise cubic Hermite interpolant of its values and slopes, so each station carries the
section rotation v' as a coordinate; the axial field u(x) is piecewise linear through its
station values (axial modes are stiff and a linear u holds a constant axial force exactly).
3k station values minus 3 reference conditions: 3k - 3 coordinates. A spatial beam's stations
carry 6 values each (u, v, v', w, w', phi; w like v, the twist phi like u): 6k - 6. The stations need not
be nodes: the fields are sampled at the nodes, so the basis is a Ritz subspace of the FE model."""
import numpy as np

from irf_gen.held import Held
from irf_gen.reduction._common import Reduction, check_stations, held_fields, section_kinematics


def _segments(stations: np.ndarray, x: np.ndarray):
    """Each x's segment index, its local coordinate t in [0, 1] and the segment length h."""
    h = stations[1] - stations[0]
    s = np.clip(np.floor(x / h).astype(int), 0, stations.size - 2)
    return s, (x - stations[s]) / h, h


def linear_shapes(stations: np.ndarray, x: np.ndarray, derivative: int = 0) -> np.ndarray:
    """Hat functions of the stations (and their derivatives) at x: (len(x), k)."""
    s, t, h = _segments(stations, x)
    out = np.zeros((x.size, stations.size))
    if derivative > 1:
        return out
    rows = np.arange(x.size)
    out[rows, s], out[rows, s + 1] = (1 - t, t) if derivative == 0 else (-1 / h, 1 / h)
    return out


def hermite_shapes(stations: np.ndarray, x: np.ndarray, derivative: int = 0) -> np.ndarray:
    """Cubic Hermite shape functions at x: columns [value at station 0..k-1, slope at 0..k-1]."""
    s, t, h = _segments(stations, x)
    k = stations.size
    # value/slope at the segment's left and right station as polynomials in t, and d/dx = (1/h) d/dt
    polys = [np.polynomial.Polynomial(c) for c in ([1, 0, -3, 2], [0, h, -2 * h, h], [0, 0, 3, -2], [0, 0, -h, h])]
    values = [p.deriv(derivative)(t) / h**derivative for p in polys]
    out = np.zeros((x.size, 2 * k))
    rows = np.arange(x.size)
    out[rows, s], out[rows, k + s], out[rows, s + 1], out[rows, k + s + 1] = values
    return out


def reduce(held: Held, k: int) -> Reduction:
    model = held.model
    check_stations(model, k)
    stations = np.linspace(0.0, model.length, k)
    S = section_kinematics(model, lambda x, d: linear_shapes(stations, x, d),
                           lambda x, d: hermite_shapes(stations, x, d))
    return Reduction(T=held_fields(held, S), stations=stations, basis="hermite",
                     attrs={"k": k})
