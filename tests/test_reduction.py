"""Reduction bases (paper Eq. 21 and beyond): reference conditions, Rayleigh-Ritz bounds and
convergence of the reduced frequencies to the full model's, for each basis of irf_gen.reduction.

The reduced model is the Ritz model T^T M T, T^T K T. For nested subspaces (polynomials of
degree k - 1; Hermite cubics on halved station spacings; more modes) the min-max principle puts
every reduced eigenvalue above the full one and the error cannot grow with the size.
"""
import numpy as np
import pytest

from irf_gen.held import hold
from irf_gen.reduction import BASES, reduction
from irf_gen.reduction.hermite import hermite_shapes, linear_shapes
from irf_gen.reduction.lagrange import lagrange_basis, lagrange_stations
from irf_gen.reference_conditions import REFERENCE_CONDITIONS, constrained_basis, reference_constraints
from stepper.runtime.limits import BASES as STEPPER_BASES, reduced_coordinates
from tolerances import EPS, generalized_eigenvalues

pytestmark = pytest.mark.dolfinx

# nested sizes per basis: k stations (Lagrange any k, Hermite halving the spacing) or modes
NESTED = {"lagrange": [4, 6, 8, 10, 12], "hermite": [2, 3, 5, 9, 17], "modal": [3, 4, 8, 16]}


def full_eigenvalues(model, kind):
    """Eigenvalues of the held model and their round-off bounds."""
    B = constrained_basis(reference_constraints(model, kind)).toarray()
    return generalized_eigenvalues(B.T @ model.K.toarray() @ B, B.T @ model.M.toarray() @ B)


def reduced_eigenvalues(model, size, kind, basis="lagrange", static_correction=False):
    T = reduction(hold(model, kind), size, basis, static_correction).T
    return generalized_eigenvalues(T.T @ model.K.toarray() @ T, T.T @ model.M.toarray() @ T)


def test_the_stepper_knows_every_basis():
    assert tuple(BASES) == STEPPER_BASES


@pytest.mark.parametrize("basis", [b for b in BASES if b != "craig-bampton"])  # a jointed solid's: test_jointed_solid.py
@pytest.mark.parametrize("model_name", ["paper_beam", "paper_coupler"])
def test_reduced_frequencies_converge_to_the_full_model(request, model_name, basis):
    model = request.getfixturevalue(model_name)
    sizes = NESTED[basis]
    full, full_error = (a[:3] for a in full_eigenvalues(model, "pinned-roller"))
    errors, roundoff = [], []
    for size in sizes:
        red, red_error = (a[:3] for a in reduced_eigenvalues(model, size, "pinned-roller", basis))
        errors.append(np.sqrt(red / full) - 1)
        roundoff.append((red_error + full_error) / (2 * full))  # of the frequency ratio: half the eigenvalues'
    errors, roundoff = np.array(errors), np.array(roundoff)
    # non-increasing with the size (nested Ritz subspaces), up to round-off
    assert np.all(np.diff(errors, axis=0) <= roundoff[1:] + roundoff[:-1]), errors
    assert np.all(errors[-1] < 1e-3), errors
    if basis != "modal":  # a real convergence: the coarse reduction is visibly worse
        assert errors[0, 0] > 10 * errors[-1, 0]
    else:  # the held modes themselves: exact up to round-off once they are in the basis
        assert np.all(np.abs(errors[-1]) <= roundoff[-1]), errors


@pytest.mark.parametrize("basis,sizes", [("lagrange", (3, 5, 8, 12)), ("hermite", (2, 3, 5, 8)),
                                         ("modal", (2, 5, 12)), ("modal+static", (2, 5, 12))])
@pytest.mark.parametrize("kind", REFERENCE_CONDITIONS)
@pytest.mark.parametrize("model_name", ["paper_beam", "paper_coupler"])
def test_reduced_eigenvalues_bound_the_full_ones_from_above(request, model_name, kind, basis, sizes):
    """Cauchy interlacing for a Ritz subspace of the held FE model: lambda_i^red >= lambda_i."""
    model = request.getfixturevalue(model_name)
    name, static = basis.split("+")[0], basis.endswith("+static")
    full, full_error = full_eigenvalues(model, kind)
    for size in sizes:
        red, red_error = reduced_eigenvalues(model, size, kind, name, static)
        m = red.size
        if not static:
            assert m == reduced_coordinates(name, size)
        # up to the round-off of both eigensolutions (the coupler's pair is ill-conditioned)
        slack = red_error + full_error[:m]
        assert np.all(red >= full[:m] - slack), (size, red / full[:m], slack / full[:m])
        if name != "modal" and size <= 3:  # coarse station bases: the Ritz gap stands clear of the round-off
            assert np.all(red - full[:m] > slack), (size, red / full[:m], slack / full[:m])


@pytest.mark.parametrize("basis,sizes", [("lagrange", (2, 3, 5, 8, 12, 16, 20, 24)), ("hermite", (2, 3, 5, 9, 14)),
                                         ("modal", (1, 4, 10)), ("modal+static", (1, 4, 10))])
@pytest.mark.parametrize("kind", REFERENCE_CONDITIONS)
def test_reduction_satisfies_the_reference_conditions(paper_coupler, kind, basis, sizes):
    """C T = 0 up to round-off: n eps |C| |T| per entry, with |T| its column's largest entry (the
    entries T should have zero carry a few ulps of the column's scale: the factor 4)."""
    name, static = basis.split("+")[0], basis.endswith("+static")
    C = reference_constraints(paper_coupler, kind)
    for size in sizes:
        T = reduction(hold(paper_coupler, kind), size, name, static).T
        bound = 4 * C.shape[1] * EPS * np.abs(C).max(axis=1)[:, None] * np.abs(T).max(axis=0)
        assert np.all(np.abs(C @ T) <= bound), (size, np.abs(C @ T).max(), bound.max())
        assert np.linalg.matrix_rank(T) == T.shape[1]
        if static:  # the ends' unloaded directions: 3 (pinned-roller, clamped) or all 6 (mean-axis)
            assert T.shape[1] - size == (6 if kind == "mean-axis" else 3)


@pytest.mark.parametrize("k", [2, 3, 5, 8, 12, 16, 20, 24])
@pytest.mark.parametrize("length", [0.3, 1.0])
def test_lagrange_basis_reproduces_polynomials(k, length):
    """sum_s p(x_s) L_s^(d)(x) = p^(d)(x) for every polynomial p of degree k - 1."""
    stations = lagrange_stations(k, length)
    assert stations[0] == 0.0 and stations[-1] == length
    assert np.all(np.diff(stations) > 0)
    x = np.linspace(0.0, length, 37)
    p = np.polynomial.Polynomial(np.random.default_rng(k).standard_normal(k), domain=[0.0, length])
    for d in range(3):
        got = lagrange_basis(stations, x, d) @ p(stations)
        want = p.deriv(d)(x)
        assert np.abs(got - want).max() <= 1e-11 * np.abs(want).max(), (d, np.abs(got - want).max())
    assert np.abs(lagrange_basis(stations, stations) - np.eye(k)).max() <= 1e-13


@pytest.mark.parametrize("k", [2, 3, 6])
def test_hermite_shapes_reproduce_cubics_and_lines(k):
    """Values and slopes of a cubic at the stations give the cubic (and its derivatives) back
    everywhere; hat functions give a straight line back."""
    length = 0.7
    stations = np.linspace(0.0, length, k)
    x = np.linspace(0.0, length, 41)
    cubic = np.polynomial.Polynomial(np.random.default_rng(k).standard_normal(4), domain=[0.0, length])
    line = np.polynomial.Polynomial([0.3, -1.2])
    nodal = np.concatenate([cubic(stations), cubic.deriv()(stations)])
    for d in range(3):
        want = cubic.deriv(d)(x)
        got = hermite_shapes(stations, x, d) @ nodal
        assert np.abs(got - want).max() <= 1e-11 * np.abs(want).max(), d
    assert np.abs(linear_shapes(stations, x) @ line(stations) - line(x)).max() <= 1e-14
    assert np.abs(linear_shapes(stations, x, 1) @ line(stations) - line.deriv()(x)).max() <= 1e-13


@pytest.mark.parametrize("basis,k", [("lagrange", 5), ("hermite", 4)])
def test_reduction_maps_station_values_to_nodal_fields(paper_beam, basis, k):
    """T qbar is the nodal vector [u(x_j), v(x_j), v'(x_j)] of fields in the basis's span that
    satisfy the pinned-roller conditions u(0) = v(0) = v(L) = 0."""
    red = reduction(hold(paper_beam, "pinned-roller"), k, basis)
    rng = np.random.default_rng(0)
    L = paper_beam.length
    P = np.polynomial.Polynomial
    if basis == "lagrange":  # polynomials of degree k - 1
        u = P.fromroots([0.0]) * P(rng.standard_normal(k - 1))
        v = P.fromroots([0.0, L]) * P(rng.standard_normal(k - 2))
    else:  # a line and a cubic are in every piecewise space
        u, v = P.fromroots([0.0]) * rng.standard_normal(), P.fromroots([0.0, L]) * P(rng.standard_normal(2))
    x = paper_beam.node_coords[:, 0]
    nodal = np.zeros(paper_beam.n_dofs)
    nodal[0::3], nodal[1::3], nodal[2::3] = u(x), v(x), v.deriv()(x)
    qbar, *_ = np.linalg.lstsq(red.T, nodal, rcond=None)
    assert np.abs(red.T @ qbar - nodal).max() <= 1e-11 * np.abs(nodal).max()


def test_paper_reduction_size(paper_beam):
    """k = 5 stations: 2 x 5 station values minus 3 reference conditions = 7 coordinates."""
    assert reduction(hold(paper_beam, "pinned-roller"), 5).T.shape == (126, 7)


@pytest.mark.parametrize("args,words", [((1, "pinned-roller"), "at least 2 stations"),
                                        ((5, "sliding"), "unknown reference conditions"),
                                        ((5, "pinned-roller", "bezier"), "basis is 'bezier'"),
                                        ((1, "pinned-roller", "hermite"), "at least 2 stations"),
                                        ((43, "pinned-roller", "hermite"), "more stations than"),
                                        ((124, "pinned-roller", "modal"), "1 <= modes <= 123"),
                                        ((0, "mean-axis", "modal"), "1 <= modes <= 123"),
                                        ((5, "pinned-roller", "hermite", True), "applies to basis 'modal'")])
def test_reduction_rejects_bad_input(paper_beam, args, words):
    with pytest.raises(ValueError, match=words) as info:
        reduction(hold(paper_beam, args[1]), args[0], *args[2:])
    assert "Fix:" in str(info.value) or "unknown reference" in str(info.value)
