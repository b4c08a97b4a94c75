"""Planar beam FE model: mass, matrix properties, rigid modes, and natural frequencies
against Euler-Bernoulli beam theory (SI units).

Expected values come from closed-form beam theory and hand-written element matrices, never
from the code under test.
"""
import numpy as np
import pytest
import scipy.linalg as sl

from irf_gen.reference_conditions import constrained_basis, reference_constraints
from irf_gen.inertia import floating_frame_inertia
from tolerances import assert_symmetric, generalized_eigenvalues, roundoff

pytestmark = pytest.mark.dolfinx

BEAMS = ["paper_beam", "paper_coupler"]
FREQ_TOL = 5e-3  # 0.5 %
# beta_n L of the lowest three bending modes
BETA_L = {
    "simply-supported": np.pi * np.arange(1, 4),
    "free-free": np.array([4.7300407, 7.8532046, 10.9956078]),
    "cantilever": np.array([1.8751041]),
}


def section(model):
    """Area (m^2) and second moment (m^4) of the circular section, from its radius."""
    r = model.material["radius"]
    return np.pi * r**2, np.pi * r**4 / 4


def euler_bernoulli_hz(model, beta_L):
    """f_n = (beta_n L)^2 / (2 pi L^2) sqrt(E I / (rho A))."""
    A, I = section(model)
    E, rho, L = model.material["E"], model.material["rho"], model.length
    return np.asarray(beta_L) ** 2 / (2 * np.pi * L**2) * np.sqrt(E * I / (rho * A))


def held(model, kind):
    """M_ff, K_ff = B^T M B, B^T K B for the reference conditions ``kind``."""
    B = constrained_basis(reference_constraints(model, kind)).toarray()
    return B.T @ model.M.toarray() @ B, B.T @ model.K.toarray() @ B


def frequencies_hz(M, K):
    w2 = sl.eigh(K, M, eigvals_only=True)
    return np.sign(w2) * np.sqrt(np.abs(w2)) / (2 * np.pi)


@pytest.fixture(params=BEAMS)
def model(request):
    return request.getfixturevalue(request.param)


def test_dof_layout_is_three_per_node_sorted_along_x(model):
    assert model.n_dofs == 126
    assert np.array_equal(model.dof_node, np.repeat(np.arange(42), 3))
    assert np.array_equal(model.dof_component, np.tile(np.arange(3), 42))
    x = model.node_coords[:, 0]
    assert np.allclose(x, np.linspace(0.0, model.length, 42), rtol=0, atol=1e-10 * model.length)  # Gmsh places nodes to ~1e-12
    assert np.all(model.node_coords[:, 1:] == 0)


def test_total_mass_is_rho_pi_r2_L_in_x_and_y(model):
    A, _ = section(model)
    mass = model.material["rho"] * A * model.length
    for component in (0, 1):
        ones = (model.dof_component == component).astype(float)  # unit rigid translation
        assert ones @ (model.M @ ones) == pytest.approx(mass, rel=1e-12)
    # the section rotations carry rotary inertia rho I L, no translational mass
    _, I = section(model)
    psi = (model.dof_component == 2).astype(float)
    assert psi @ (model.M @ psi) == pytest.approx(model.material["rho"] * I * model.length, rel=1e-12)


def test_mass_matrix_is_the_consistent_linear_element_mass(model):
    """Hand-assembled: rho A h/6 [[2, 1], [1, 2]] for u_x and u_y, rho I h/6 [...] for psi."""
    A, I = section(model)
    rho, x = model.material["rho"], model.node_coords[:, 0]
    M = np.zeros((model.n_dofs, model.n_dofs))
    for e in range(x.size - 1):
        h = x[e + 1] - x[e]
        for comp, density in ((0, rho * A), (1, rho * A), (2, rho * I)):
            idx = [3 * e + comp, 3 * (e + 1) + comp]
            M[np.ix_(idx, idx)] += density * h / 6 * np.array([[2.0, 1.0], [1.0, 2.0]])
    assert np.abs(model.M.toarray() - M).max() <= 1e-12 * np.abs(M).max()


def test_axial_stiffness_is_EA_over_h(model):
    """The u_x block of K is the bar stiffness EA/h [[1, -1], [-1, 1]] per element."""
    A, _ = section(model)
    x = model.node_coords[:, 0]
    Kx = np.zeros((42, 42))
    for e in range(41):
        Kx[e:e + 2, e:e + 2] += model.material["E"] * A / (x[e + 1] - x[e]) * np.array([[1.0, -1.0], [-1.0, 1.0]])
    ux = np.flatnonzero(model.dof_component == 0)
    K = model.K.toarray()
    assert np.abs(K[np.ix_(ux, ux)] - Kx).max() <= 1e-12 * np.abs(Kx).max()
    # and axial motion does not couple to bending
    bend = np.flatnonzero(model.dof_component != 0)
    assert np.abs(K[np.ix_(ux, bend)]).max() <= 1e-12 * np.abs(K).max()


def test_mass_symmetric_positive_definite(model):
    M = model.M.toarray()
    assert_symmetric(M)  # FFCx kernels with FMA are not bitwise symmetric
    eig = np.linalg.eigvalsh(M)
    assert eig.min() > 0
    sl.cholesky(M)  # raises if not positive definite


def test_stiffness_symmetric_with_exactly_three_rigid_modes(model):
    M, K = model.M.toarray(), model.K.toarray()
    assert_symmetric(K)
    w2 = sl.eigh(K, M, eigvals_only=True)
    w2_first_bending = (2 * np.pi * euler_bernoulli_hz(model, BETA_L["free-free"][0])) ** 2
    near_zero = np.abs(w2) < 1e-6 * w2_first_bending
    assert near_zero.sum() == 3
    assert np.all(near_zero[:3])
    # the rigid modes are the planar ones: x and y translation and the rotation about z
    X0 = model.reference_positions()
    rigid = np.zeros((model.n_dofs, 3))
    rigid[model.dof_component == 0, 0] = 1.0
    rigid[model.dof_component == 1, 1] = 1.0
    rigid[model.dof_component == 1, 2] = X0[model.dof_component == 0]  # u_y = x theta
    rigid[model.dof_component == 2, 2] = 1.0  # psi = theta
    assert np.abs(K @ rigid).max() <= 1e-9 * np.abs(K).max()


@pytest.mark.parametrize("kind", ["pinned-roller", "clamped", "mean-axis"])
def test_reference_conditions_leave_123_flexible_dofs_and_no_rigid_mode(model, kind):
    B = constrained_basis(reference_constraints(model, kind))
    assert B.shape == (126, 123)
    M_ff, K_ff = held(model, kind)
    assert_symmetric(K_ff)
    sl.cholesky(K_ff)  # positive definite: no (near-)zero eigenvalue left
    w2 = sl.eigh(K_ff, M_ff, eigvals_only=True)
    lowest_expected = (2 * np.pi * euler_bernoulli_hz(model, BETA_L["cantilever"][0])) ** 2
    assert w2.min() > 0.5 * lowest_expected


def test_simply_supported_frequencies_match_euler_bernoulli(model):
    f = frequencies_hz(*held(model, "pinned-roller"))[:3]
    expected = euler_bernoulli_hz(model, BETA_L["simply-supported"])
    err = f / expected - 1
    assert np.all(np.abs(err) < FREQ_TOL), (f, expected, err)


def test_free_free_frequencies_match_euler_bernoulli(model):
    M, K = model.M.toarray(), model.K.toarray()
    w2, phi = sl.eigh(K, M)
    f = np.sqrt(np.abs(w2)) / (2 * np.pi)
    bending = f[3:6]  # skip the 3 rigid modes
    expected = euler_bernoulli_hz(model, BETA_L["free-free"])
    err = bending / expected - 1
    assert np.all(np.abs(err) < FREQ_TOL), (bending, expected, err)
    # the first free-free axial mode, c / (2 L), lies far above the third bending mode
    axial_hz = np.sqrt(model.material["E"] / model.material["rho"]) / (2 * model.length)
    assert axial_hz > 3 * expected[-1]
    # ... so modes 4-6 are bending: no axial displacement in their shapes
    ux = model.dof_component == 0
    for j in range(3, 6):
        shape = phi[:, j]
        assert np.abs(shape[ux]).max() < 1e-8 * np.abs(shape[model.dof_component == 1]).max()


def test_mean_axis_holds_the_free_free_modes_and_no_relative_momentum(model):
    """Tisserand frame: the held structure's spectrum is the free-free elastic one (rigid modes
    M-orthogonally removed), and its coordinates carry no momentum relative to the frame."""
    M_ff, K_ff = held(model, "mean-axis")
    w2_held, bound = generalized_eigenvalues(K_ff, M_ff)
    w2_free, bound_free = generalized_eigenvalues(model.K.toarray(), model.M.toarray())
    assert np.all(np.abs(w2_held - w2_free[3:]) <= 10 * (bound + bound_free[3:]) + 1e-9 * w2_held)
    f = np.sqrt(w2_held[:3]) / (2 * np.pi)
    assert np.all(np.abs(f / euler_bernoulli_hz(model, BETA_L["free-free"]) - 1) < FREQ_TOL)
    B = constrained_basis(reference_constraints(model, "mean-axis")).toarray()
    data = floating_frame_inertia(model, B)
    for key in ("S1", "I04"):
        assert np.abs(data[key]).max() <= roundoff(data["M_ff"]) * model.length, key


def test_clamped_first_frequency_matches_cantilever(model):
    f1 = frequencies_hz(*held(model, "clamped"))[0]
    expected = euler_bernoulli_hz(model, BETA_L["cantilever"])[0]
    assert abs(f1 / expected - 1) < FREQ_TOL, (f1, expected)


def test_paper_numbers():
    """Design notes: the paper beam's first SS frequency is 19.7 Hz, free-free 44.7 Hz."""
    from types import SimpleNamespace

    beam = SimpleNamespace(material={"radius": 5e-3, "E": 70e9, "rho": 2780.0}, length=1.0)
    assert euler_bernoulli_hz(beam, BETA_L["simply-supported"][:1])[0] == pytest.approx(19.7, abs=0.05)
    assert euler_bernoulli_hz(beam, BETA_L["free-free"][:1])[0] == pytest.approx(44.7, abs=0.05)
