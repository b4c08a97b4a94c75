"""Reference conditions and reduction bases in space: each kind holds exactly the six rigid modes
of a spatial beam and of a solid, the held beam's spectra are the analytic cantilever, simply
supported and free-free ones, and every reduction basis holds the conditions exactly, contains
the six rigid motions before they are held, and converges to the full model from above."""
import math

import numpy as np
import pytest

from irf_gen.held import hold
from irf_gen.reduction import reduction
from irf_gen.reduction.hermite import hermite_shapes, linear_shapes
from irf_gen.reduction._common import section_kinematics
from irf_gen.reduction.lagrange import lagrange_basis, lagrange_stations
from irf_gen.reduction.modal import interface_loads
from irf_gen.reference_conditions import (REFERENCE_CONDITIONS, constrained_basis, reference_constraints,
                                          unheld_rigid_modes)
from irf_gen.sections import rectangular
from irf_gen.spatial_beam_model import spatial_beam_model
from irf_gen.spatial_inertia import spatial_inertia
from stepper.runtime.limits import reduced_coordinates
from tolerances import EPS, generalized_eigenvalues

pytestmark = pytest.mark.dolfinx

E, RHO, NU, L = 70e9, 2780.0, 0.33, 1.0
SECTION = rectangular(6e-3, 3e-3, NU)  # f_y = 2 f_z
NESTED = {"lagrange": [4, 6, 8, 10, 12], "hermite": [2, 3, 5, 9, 17], "modal": [6, 8, 16, 24]}


@pytest.fixture(scope="module")
def beam():
    return spatial_beam_model(L, SECTION, E, RHO, NU, elements=41)


@pytest.fixture(scope="module")
def solid():
    from irf_gen.solid_model import solid_beam_model

    return solid_beam_model(0.06, 0.01, 200e9, 7870.0, 0.3, element_size=0.01, degree=2, order=2)


def held_eigenvalues(model, kind):
    B = constrained_basis(reference_constraints(model, kind)).toarray()
    return generalized_eigenvalues(B.T @ model.K.toarray() @ B, B.T @ model.M.toarray() @ B)


def beam_hz(beta_L, I):
    return np.asarray(beta_L) ** 2 / (2 * np.pi * L**2) * np.sqrt(E * I / (RHO * SECTION.area))


@pytest.mark.parametrize("name", ["beam", "solid"])
@pytest.mark.parametrize("kind", REFERENCE_CONDITIONS)
def test_each_kind_holds_exactly_the_six_rigid_modes(request, name, kind):
    model = request.getfixturevalue(name)
    C = reference_constraints(model, kind)
    assert C.shape[0] == 6 and unheld_rigid_modes(model, C) == 0
    R = model.rigid_modes()
    s = np.linalg.svd(C @ (R / np.linalg.norm(R, axis=0)), compute_uv=False)
    assert s[-1] > 1e-6 * s[0]  # 6 conditions, 6 rigid modes held: a square, nonsingular C R
    if name == "beam":
        lam, bound = held_eigenvalues(model, kind)
        assert lam[0] > 0  # positive definite: nothing rigid left


def test_held_spectra_are_cantilever_simply_supported_and_free_free(beam):
    """clamped: cantilever in both planes (beta L = 1.8751, 4.6941, ...); pinned-roller (3-2-1): simply
    supported in both planes (n pi); mean-axis: the free-free elastic spectrum, with no linear or
    angular momentum of the coordinates (S_bar B = 0, and the angular rows)."""
    planes = (SECTION.I_y, SECTION.I_z)  # bending in x-z is the lower
    expected = {"clamped": [1.8751041, 4.6940911, 7.8547574], "pinned-roller": [math.pi, 2 * math.pi, 3 * math.pi],
                "mean-axis": [4.7300407, 7.8532046, 10.9956078]}
    for kind, beta in expected.items():
        f = np.sqrt(held_eigenvalues(beam, kind)[0][:4]) / (2 * np.pi)
        want = np.sort(np.concatenate([beam_hz(beta, I) for I in planes]))[:4]
        assert np.all(np.abs(f / want - 1) < 5e-3), (kind, f / want)
    lam_held, b_held = held_eigenvalues(beam, "mean-axis")
    lam_free, b_free = generalized_eigenvalues(beam.K.toarray(), beam.M.toarray())
    assert np.all(np.abs(lam_held - lam_free[6:]) <= 10 * (b_held + b_free[6:]) + 1e-9 * lam_held)
    B = constrained_basis(reference_constraints(beam, "mean-axis"))
    d = spatial_inertia(beam, B)
    momentum = np.vstack([d["S_bar"], [np.einsum("bc,bcn->n", eps, d["s"]) + d["C_rot"][a]
                                       for a, eps in enumerate(levi_civita())]])
    assert np.abs(momentum).max() <= 1e-13 * d["mass"] * L


def levi_civita():
    e = np.zeros((3, 3, 3))
    for a, b, c in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        e[a, b, c], e[a, c, b] = 1.0, -1.0
    return e


@pytest.mark.parametrize("basis,k", [("lagrange", 2), ("lagrange", 5), ("hermite", 2), ("hermite", 4)])
def test_station_fields_contain_the_six_rigid_motions(beam, basis, k):
    """Before the reference conditions hold them: u = e x x0 and theta = e for all three axes."""
    if basis == "lagrange":
        stations = lagrange_stations(k, L)
        shapes = lambda x, d: lagrange_basis(stations, x, d)  # noqa: E731
        S = section_kinematics(beam, shapes, shapes)
        assert S.shape[1] == 4 * k
    else:
        stations = np.linspace(0.0, L, k)
        S = section_kinematics(beam, lambda x, d: linear_shapes(stations, x, d),
                               lambda x, d: hermite_shapes(stations, x, d))
        assert S.shape[1] == 6 * k  # 6 dofs per station
    R = beam.rigid_modes()
    coefficients = np.linalg.lstsq(S, R, rcond=None)[0]
    assert np.abs(S @ coefficients - R).max() <= 1e-12 * np.abs(R).max()


@pytest.mark.parametrize("basis", list(NESTED))
@pytest.mark.parametrize("kind", REFERENCE_CONDITIONS)
def test_reductions_hold_the_conditions_and_converge_from_above(beam, basis, kind):
    C = reference_constraints(beam, kind)
    full, full_error = held_eigenvalues(beam, kind)
    errors, slack = [], []
    for size in NESTED[basis]:
        T = reduction(hold(beam, kind), size, basis).T
        assert T.shape[1] == reduced_coordinates(basis, size, model="beam3d")
        assert np.linalg.matrix_rank(T) == T.shape[1]
        bound = 4 * C.shape[1] * EPS * np.abs(C).max(axis=1)[:, None] * np.abs(T).max(axis=0)
        assert np.all(np.abs(C @ T) <= bound), (size, np.abs(C @ T).max())
        red, red_error = generalized_eigenvalues(T.T @ beam.K.toarray() @ T, T.T @ beam.M.toarray() @ T)
        m = min(6, red.size)
        assert np.all(red >= full[:red.size] - red_error - full_error[:red.size])  # Ritz: from above
        errors.append(np.sqrt(red[:m] / full[:m]) - 1)
        slack.append((red_error[:m] + full_error[:m]) / full[:m])
    last = errors[-1]
    assert np.all(last < 1e-3), (basis, kind, last)
    for a, b, sa, sb in zip(errors[:-1], errors[1:], slack[:-1], slack[1:]):  # nested subspaces
        n = min(a.size, b.size)
        assert np.all(b[:n] <= a[:n] + sa[:n] + sb[:n]), errors
    if basis != "modal":
        assert errors[0][0] > 10 * last[0]


@pytest.mark.parametrize("kind,static", [("clamped", 6), ("pinned-roller", 6), ("mean-axis", 12)])
def test_modal_static_correction_takes_forces_and_moments_in_space(beam, solid, kind, static):
    """Unit forces along x, y, z and moments about x, y, z at both ends, less the held ones: a
    spatial beam always, a solid when asked for its spatial data."""
    assert interface_loads(beam).shape == (beam.n_dofs, 12)
    assert interface_loads(solid, spatial=True).shape == (solid.n_dofs, 12)
    for model, spatial in ((beam, False), (solid, True)):
        red = reduction(hold(model, kind), 6, "modal", static_correction=True, spatial=spatial)
        assert red.attrs == {"modes": 6, "static_modes": static}
        C = reference_constraints(model, kind)
        assert np.abs(C @ red.T).max() <= 1e-10 * np.abs(C).max() * np.abs(red.T).max()
        Mr = red.T.T @ (model.M @ red.T)
        assert np.abs(Mr - np.eye(Mr.shape[0])).max() < 1e-9  # M-orthonormal
    # a solid's planar body keeps its planar static correction (forces in x, y at the free ends)
    assert reduction(hold(solid, "clamped"), 6, "modal", static_correction=True).attrs["static_modes"] == 2
