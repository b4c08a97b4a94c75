"""Spatial beam FE model (6 dofs per node) and its sections, against closed-form results that do
not use the code under test: section constants (Roark's torsion table), Euler-Bernoulli and
Timoshenko bending frequencies in both planes, the exact discrete axial and torsional spectra of
linear elements and their continuum limits n pi / (2L) sqrt(E / rho), sqrt(G J / (rho I_p)),
and the static deflections of a cantilever (SI units)."""
import math

import numpy as np
import pytest
import scipy.linalg as sl

from irf_gen.sections import circular, rectangle_torsion_constant, rectangular, section
from irf_gen.spatial_beam_model import RX, RY, RZ, UX, UY, UZ, spatial_beam_model
from tolerances import assert_symmetric

pytestmark = pytest.mark.dolfinx

E, RHO, NU = 70e9, 2780.0, 0.33  # the paper beam's aluminium
G = E / (2 * (1 + NU))
L = 1.0
FREE_FREE = np.array([4.7300407, 7.8532046, 10.9956078])  # beta_n L
CANTILEVER = np.array([1.8751041, 4.6940911, 7.8547574])
FAMILIES = {"bending y": (UY, RZ), "bending z": (UZ, RY), "axial": (UX,), "torsion": (RX,)}


@pytest.fixture(scope="module")
def round_beam():
    """The paper beam (r = 5 mm, L/r = 200) in space."""
    return spatial_beam_model(L, circular(5e-3, NU), E, RHO, NU, elements=41)


@pytest.fixture(scope="module")
def flat_beam():
    """A slender 6 mm x 3 mm bar (width along y): bending in x-y twice as stiff in frequency."""
    return spatial_beam_model(L, rectangular(6e-3, 3e-3, NU), E, RHO, NU, elements=41)


@pytest.fixture(scope="module")
def stubby():
    """L/h = 10 in x-z and L/b = 20 in x-y: shear and rotary inertia matter (Timoshenko)."""
    shape = rectangular(0.05, 0.1, NU)
    return {shear: spatial_beam_model(L, shape, E, RHO, NU, elements=100, shear=shear)
            for shear in ("timoshenko", "euler-bernoulli")}


def family_hz(model, family, held_nodes=(), held_components=None):
    """Frequencies (Hz) of one decoupled family of dofs, with the dofs ``held_components`` (default
    all of the family's) of ``held_nodes`` removed; the rigid modes of a free family are kept (0 Hz)."""
    comps = FAMILIES[family]
    held_components = comps if held_components is None else held_components
    keep = [d for d in range(model.n_dofs) if model.dof_component[d] in comps
            and not (model.dof_node[d] in held_nodes and model.dof_component[d] in held_components)]
    K, M = (A.toarray()[np.ix_(keep, keep)] for A in (model.K, model.M))
    w2 = sl.eigh(K, M, eigvals_only=True)
    return np.sqrt(np.clip(w2, 0, None)) / (2 * np.pi)


def euler_bernoulli_hz(beta_L, I, A):
    return np.asarray(beta_L) ** 2 / (2 * np.pi * L**2) * np.sqrt(E * I / (RHO * A))


def test_section_constants():
    """Circle: J = I_p = pi r^4 / 2. Rectangle: J = k a b^3 with Roark's k for a/b = 1, 2, 4, 10
    (Roark's Formulas for Stress and Strain, table 10.7) and the thin-strip limit 1/3 - 0.21 b/a.
    Cowper's factors: 5/6 for a rectangle at nu = 0, 6(1 + nu)/(7 + 6 nu) = 0.886 for a circle at 0.3."""
    c = circular(0.01, 0.3)
    assert c.area == pytest.approx(math.pi * 1e-4, rel=1e-15)
    assert c.I_y == c.I_z == pytest.approx(math.pi * 1e-8 / 4, rel=1e-15)
    assert c.J == pytest.approx(c.I_p, rel=1e-15)
    assert c.k_y == pytest.approx(0.886, abs=5e-4)
    for ratio, k in ((1, 0.1406), (2, 0.2287), (4, 0.2808), (10, 0.3123)):
        a, b = 0.02 * ratio, 0.02
        assert rectangle_torsion_constant(a, b) / (a * b**3) == pytest.approx(k, abs=1e-4), ratio
        assert rectangle_torsion_constant(b, a) == rectangle_torsion_constant(a, b)
    a, b = 1.0, 0.01  # thin strip: J = a b^3 (1/3 - 0.2100 b/a)
    assert rectangle_torsion_constant(a, b) / (a * b**3) == pytest.approx(1 / 3 - 0.2100 * b / a, abs=1e-6)
    r = rectangular(0.04, 0.01, 0.0)
    assert (r.I_y, r.I_z) == pytest.approx((0.04 * 0.01**3 / 12, 0.01 * 0.04**3 / 12), rel=1e-15)
    assert r.k_y == r.k_z == pytest.approx(5 / 6, rel=1e-15)


@pytest.mark.parametrize("args,words", [
    (("circular", 0.3), "radius is None"), (("rectangular", 0.3, None, 0.01, -1.0), "height is -1.0"),
    (("hexagonal", 0.3), "shape is 'hexagonal'")])
def test_bad_sections_are_refused(args, words):
    with pytest.raises(ValueError, match=words) as info:
        section(*args)
    assert "Fix:" in str(info.value)


def test_bad_model_inputs_are_refused():
    with pytest.raises(ValueError, match="below the section's size.*Fix"):
        spatial_beam_model(0.01, circular(0.01, NU), E, RHO, NU)
    with pytest.raises(ValueError, match="shear is 'bernoulli'.*Fix"):
        spatial_beam_model(L, circular(0.01, NU), E, RHO, NU, shear="bernoulli")
    with pytest.raises(ValueError, match="nu .*Fix"):
        spatial_beam_model(L, circular(0.01, NU), E, RHO, 0.7)


def test_dofs_mass_and_six_rigid_modes(flat_beam):
    m = flat_beam
    s = m.material
    assert m.n_dofs == 42 * 6 and np.array_equal(m.dof_component, np.tile(np.arange(6), 42))
    M, K = m.M.toarray(), m.K.toarray()
    assert_symmetric(M)
    assert_symmetric(K)
    # translational mass rho A L along each axis, rotary rho I_p L, rho I_y L, rho I_z L
    for comp, density in ((UX, s["area"]), (UY, s["area"]), (UZ, s["area"]), (RX, s["polar_moment"]),
                          (RY, s["I_y"]), (RZ, s["I_z"])):
        ones = (m.dof_component == comp).astype(float)
        assert ones @ M @ ones == pytest.approx(RHO * density * L, rel=1e-12), comp
    # the families are decoupled in K and M (doubly symmetric section)
    for f1, c1 in FAMILIES.items():
        for f2, c2 in FAMILIES.items():
            if f1 != f2:
                a, b = np.isin(m.dof_component, c1), np.isin(m.dof_component, c2)
                assert np.abs(K[np.ix_(a, b)]).max() == 0 and np.abs(M[np.ix_(a, b)]).max() == 0, (f1, f2)
    w2 = sl.eigh(K, M, eigvals_only=True)
    first = (2 * np.pi * euler_bernoulli_hz(FREE_FREE[0], s["I_y"], s["area"])) ** 2
    assert np.sum(np.abs(w2) < 1e-6 * first) == 6
    R = m.rigid_modes()  # u = e x x0, section rotations 1 about e: no strain
    assert R.shape == (m.n_dofs, 6) and np.abs(K @ R).max() <= 1e-9 * np.abs(K).max()
    assert np.linalg.matrix_rank(R) == 6


@pytest.mark.parametrize("name", ["round_beam", "flat_beam"])
def test_bending_frequencies_match_euler_bernoulli_in_both_planes(request, name):
    m = request.getfixturevalue(name)
    s = m.material
    for family, I in (("bending y", s["I_z"]), ("bending z", s["I_y"])):
        free = family_hz(m, family)[2:5]  # after the plane's translation and rotation
        clamped = family_hz(m, family, held_nodes=(0,))[:3]
        for got, beta in ((free, FREE_FREE), (clamped, CANTILEVER)):
            assert np.all(np.abs(got / euler_bernoulli_hz(beta, I, s["area"]) - 1) < 5e-3), (family, got)


def test_a_rectangle_bends_at_two_frequencies(flat_beam):
    """The 6 mm (y) x 3 mm (z) bar: f_y / f_z = sqrt(I_z / I_y) = b / h = 2, mode by mode."""
    fy, fz = (family_hz(flat_beam, f, held_nodes=(0,))[:3] for f in ("bending y", "bending z"))
    assert np.allclose(fy / fz, 2.0, rtol=1e-3)


def linear_element_hz(wavenumber, h, c):
    """The exact discrete dispersion of two-node linear elements with consistent mass on a uniform
    mesh, from the interior node's equation for u_j = exp(i k j h): (EA / h)(2 - 2 cos kh) =
    w^2 (rho A h / 6)(4 + 2 cos kh), so w^2 = 6 c^2 / h^2 (1 - cos kh) / (2 + cos kh); free and
    fixed ends keep the continuum's wavenumbers (the mode is symmetric about a free end node)."""
    kh = wavenumber * h
    return np.sqrt(6 * c**2 / h**2 * (1 - np.cos(kh)) / (2 + np.cos(kh))) / (2 * np.pi)


@pytest.mark.parametrize("name", ["round_beam", "flat_beam"])
def test_axial_and_torsional_frequencies(request, name):
    """Free-free (k = n pi / L) and fixed-free (k = (2n - 1) pi / (2L)): n pi / (2L) c with
    n = 2, 4, 6 and 1, 3, 5; c = sqrt(E / rho) axially, sqrt(G J / (rho I_p)) in torsion.
    Exact for the discrete dispersion; within its (kh)^2 / 24 of the continuum."""
    m = request.getfixturevalue(name)
    s = m.material
    h = L / s["elements"]
    for family, c in (("axial", math.sqrt(E / RHO)), ("torsion", math.sqrt(G * s["J"] / (RHO * s["polar_moment"])))):
        for n, held in ((np.array([2, 4, 6]), ()), (np.array([1, 3, 5]), (0,))):
            got = family_hz(m, family, held_nodes=held)
            got = got[1:4] if not held else got[:3]  # a free family keeps its rigid mode
            k = n * math.pi / (2 * L)
            assert np.allclose(got, linear_element_hz(k, h, c), rtol=1e-9), (family, held)
            continuum = n * c / (4 * L)
            assert np.all(np.abs(got / continuum - 1) <= 1.05 * (k * h) ** 2 / 24), (family, got / continuum - 1)


def timoshenko_ss_hz(n, I, kappa, A, shear=True):
    """Lowest root of the simply supported Timoshenko beam's frequency equation for mode n
    (w = W sin(alpha x), psi = Psi cos(alpha x), alpha = n pi / L):
    (kGA alpha^2 - rho A w^2)(EI alpha^2 + kGA - rho I w^2) = (kGA alpha)^2; without shear
    (kGA -> infinity) the Rayleigh beam w^2 = EI alpha^4 / (rho A + rho I alpha^2)."""
    a = n * math.pi / L
    if not shear:
        return math.sqrt(E * I * a**4 / (RHO * A + RHO * I * a**2)) / (2 * math.pi)
    kGA = kappa * G * A
    # (rho A)(rho I) w^4 - (rho A (EI a^2 + kGA) + rho I kGA a^2) w^2 + kGA EI a^4 = 0
    c2, c1, c0 = RHO * A * RHO * I, -(RHO * A * (E * I * a**2 + kGA) + RHO * I * kGA * a**2), kGA * E * I * a**4
    w2 = (-c1 - math.sqrt(c1**2 - 4 * c2 * c0)) / (2 * c2)
    return math.sqrt(w2) / (2 * math.pi)


@pytest.mark.parametrize("shear", ["timoshenko", "euler-bernoulli"])
def test_stubby_simply_supported_frequencies_match_timoshenko(stubby, shear):
    """Simply supported (u held at both ends, rotations free) in both planes: Timoshenko's shear
    and rotary corrections (or, in the Euler-Bernoulli limit, the rotary one alone) to 0.2 %, where
    plain Euler-Bernoulli is 3 % or more off by the third mode."""
    m = stubby[shear]
    s = m.material
    last = s["elements"]
    for family, I, kappa in (("bending y", s["I_z"], s["k_y"]), ("bending z", s["I_y"], s["k_z"])):
        translation = FAMILIES[family][0]
        got = family_hz(m, family, held_nodes=(0, last), held_components=(translation,))[:3]
        want = np.array([timoshenko_ss_hz(n, I, kappa, s["area"], shear == "timoshenko") for n in (1, 2, 3)])
        assert np.all(np.abs(got / want - 1) < 2e-3), (family, got / want - 1)
        plain = euler_bernoulli_hz(np.pi * np.arange(1, 4), I, s["area"])
        if shear == "timoshenko":  # the third mode: 3.7 % (x-y, L/b = 20), 13 % (x-z, L/h = 10)
            assert abs(plain[2] / want[2] - 1) > 0.03, plain / want


@pytest.mark.parametrize("elements", [1, 2, 5, 20])
def test_cantilever_tip_loads_are_exact_at_every_mesh(elements):
    """Tip forces along y, z and a torque: P L^3 / (3 E I) + P L / (kappa G A) and T L / (G J).
    The element's stiffness is the exact beam stiffness, so nodal values are exact for nodal loads."""
    shape = rectangular(0.05, 0.1, NU)
    m = spatial_beam_model(L, shape, E, RHO, NU, elements=elements)
    u = clamped_solution(m, {UY: 1.0, UZ: 2.0, RX: 3.0})
    tip = u[-6:]
    assert tip[UY] == pytest.approx(L**3 / (3 * E * shape.I_z) + L / (shape.k_y * G * shape.area), rel=1e-9)
    assert tip[UZ] == pytest.approx(2 * (L**3 / (3 * E * shape.I_y) + L / (shape.k_z * G * shape.area)), rel=1e-9)
    assert tip[RX] == pytest.approx(3 * L / (G * shape.J), rel=1e-9)


def test_cantilever_under_a_uniform_load_converges_at_second_order():
    """Uniform load q along y: tip deflection q L^4 / (8 E I_z) + q L^2 / (2 kappa G A); the linear
    element's consistent load lacks the q h^2 / 12 end moments, so the error falls as h^2."""
    shape = rectangular(0.05, 0.1, NU)
    exact = L**4 / (8 * E * shape.I_z) + L**2 / (2 * shape.k_y * G * shape.area)
    errors = []
    for elements in (4, 8, 16, 32):
        m = spatial_beam_model(L, shape, E, RHO, NU, elements=elements)
        x = m.node_coords[:, 0]
        share = np.zeros(x.size)  # ∫ N_j dx of the hat functions
        share[:-1] += np.diff(x) / 2
        share[1:] += np.diff(x) / 2
        errors.append(abs(clamped_solution(m, {UY: share}, per_node=True)[-6 + UY] / exact - 1))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(orders - 2) < 0.05), (errors, orders)
    assert errors[-1] < 1e-3


def clamped_solution(m, loads, per_node=False):
    """Static displacement of the model clamped at node 0 under loads {component: tip load, or
    (per_node) one load per node}."""
    F = np.zeros(m.n_dofs)
    for comp, value in loads.items():
        if per_node:
            F[comp::6] = value
        else:
            F[-6 + comp] = value
    free = np.arange(6, m.n_dofs)
    u = np.zeros(m.n_dofs)
    u[free] = np.linalg.solve(m.K.toarray()[np.ix_(free, free)], F[free])
    return u
