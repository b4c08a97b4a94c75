"""Lagrange-interpolation reduction (paper Eq. 21): reference conditions, Rayleigh-Ritz
bounds and convergence of the reduced frequencies to the full model's.

The reduced model is the Ritz model T^T M T, T^T K T. Its subspaces are nested (polynomials
of degree k - 1), so by the min-max principle every reduced eigenvalue lies above the
full one and the error cannot grow with k.
"""
import numpy as np
import pytest

from irf_gen.reduction import lagrange_basis, lagrange_stations, reduction
from irf_gen.reference_conditions import constrained_basis, reference_constraints
from tolerances import generalized_eigenvalues

pytestmark = pytest.mark.dolfinx

KS = [4, 6, 8, 10, 12]


def full_eigenvalues(model, kind):
    """Eigenvalues of the held model and their round-off bounds."""
    B = constrained_basis(reference_constraints(model, kind)).toarray()
    return generalized_eigenvalues(B.T @ model.K.toarray() @ B, B.T @ model.M.toarray() @ B)


def reduced_eigenvalues(model, k, kind):
    T = reduction(model, k, kind).T
    return generalized_eigenvalues(T.T @ model.K.toarray() @ T, T.T @ model.M.toarray() @ T)


@pytest.mark.parametrize("model_name", ["paper_beam", "paper_coupler"])
def test_reduced_frequencies_converge_to_the_full_model(request, model_name):
    model = request.getfixturevalue(model_name)
    full, full_error = (a[:3] for a in full_eigenvalues(model, "pinned-roller"))
    errors, roundoff = [], []
    for k in KS:
        red, red_error = (a[:3] for a in reduced_eigenvalues(model, k, "pinned-roller"))
        errors.append(np.sqrt(red / full) - 1)
        roundoff.append((red_error + full_error) / (2 * full))  # of the frequency ratio: half the eigenvalues'
    errors, roundoff = np.array(errors), np.array(roundoff)
    # non-increasing with k (nested Ritz subspaces), up to round-off
    assert np.all(np.diff(errors, axis=0) <= roundoff[1:] + roundoff[:-1]), errors
    assert np.all(errors[[KS.index(10), KS.index(12)]] < 1e-3), errors
    # and it is a real convergence: the coarse reduction is visibly worse
    assert errors[0, 0] > 10 * errors[-1, 0]


@pytest.mark.parametrize("kind", ["pinned-roller", "clamped"])
@pytest.mark.parametrize("model_name", ["paper_beam", "paper_coupler"])
def test_reduced_eigenvalues_bound_the_full_ones_from_above(request, model_name, kind):
    """Cauchy interlacing for a Ritz subspace of the held FE model: lambda_i^red >= lambda_i."""
    model = request.getfixturevalue(model_name)
    full, full_error = full_eigenvalues(model, kind)
    for k in (3, 5, 8, 12):
        red, red_error = reduced_eigenvalues(model, k, kind)
        m = red.size
        assert m == 2 * k - 3
        # up to the round-off of both eigensolutions (the coupler's pair is ill-conditioned)
        slack = red_error + full_error[:m]
        assert np.all(red >= full[:m] - slack), (k, red / full[:m], slack / full[:m])
        if k <= 5:  # coarse bases: the Ritz gap itself stands clear of the round-off
            assert np.all(red - full[:m] > slack), (k, red / full[:m], slack / full[:m])


@pytest.mark.parametrize("kind", ["pinned-roller", "clamped"])
@pytest.mark.parametrize("k", [2, 3, 5, 8, 12, 16, 20, 24])
def test_reduction_satisfies_the_reference_conditions(paper_coupler, kind, k):
    T = reduction(paper_coupler, k, kind).T
    C = reference_constraints(paper_coupler, kind)
    assert T.shape == (paper_coupler.n_dofs, 2 * k - 3)
    assert np.abs(C @ T).max() <= 1e-12 * np.abs(T).max()
    assert np.linalg.matrix_rank(T) == 2 * k - 3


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


def test_reduction_maps_station_values_to_nodal_fields(paper_beam):
    """T qbar is the nodal vector [u(x_j), v(x_j), v'(x_j)] of the interpolated fields."""
    k = 5
    red = reduction(paper_beam, k, "pinned-roller")
    rng = np.random.default_rng(0)
    L = paper_beam.length
    # polynomials of degree k-1 that satisfy u(0) = v(0) = v(L) = 0
    u = np.polynomial.Polynomial.fromroots([0.0]) * np.polynomial.Polynomial(rng.standard_normal(k - 1))
    v = np.polynomial.Polynomial.fromroots([0.0, L]) * np.polynomial.Polynomial(rng.standard_normal(k - 2))
    x = paper_beam.node_coords[:, 0]
    nodal = np.zeros(paper_beam.n_dofs)
    nodal[0::3], nodal[1::3], nodal[2::3] = u(x), v(x), v.deriv()(x)
    qbar, *_ = np.linalg.lstsq(red.T, nodal, rcond=None)
    assert np.abs(red.T @ qbar - nodal).max() <= 1e-11 * np.abs(nodal).max()


def test_paper_reduction_size(paper_beam):
    """k = 5 stations: 2 x 5 station values minus 3 reference conditions = 7 coordinates."""
    assert reduction(paper_beam, 5, "pinned-roller").T.shape == (126, 7)


def test_reduction_rejects_bad_input(paper_beam):
    with pytest.raises(ValueError, match="at least 2 stations"):
        reduction(paper_beam, 1, "pinned-roller")
    with pytest.raises(ValueError, match="unknown reference conditions"):
        reduction(paper_beam, 5, "sliding")
