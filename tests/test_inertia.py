"""Floating-frame inertia data (paper Eq. 12 constants) against hand formulas, and the mass
matrix of Eq. 12 against the kinetic energy computed by brute force from nodal velocities.

Straight beam along x from 0 to L, mass m = rho A L, rotary inertia rho I per length.
"""
import numpy as np
import pytest

from irf_gen.held import hold
from irf_gen.inertia import floating_frame_inertia
from irf_gen.reduction import reduction
from irf_gen.reference_conditions import constrained_basis, reference_constraints
from stepper.io.body_file import INERTIA_KEYS, Inertia
from stepper.model.frames.planar import mass_matrix, quadratic_velocity, rotation, rotation_derivative
from tolerances import assert_symmetric, roundoff

pytestmark = pytest.mark.dolfinx


def section(model):
    r = model.material["radius"]
    return np.pi * r**2, np.pi * r**4 / 4


def pinned_roller_basis(model):
    return constrained_basis(reference_constraints(model, "pinned-roller")).toarray()


def as_inertia(data) -> Inertia:
    return Inertia(mass=data["mass"], **{k: data[k] for k in INERTIA_KEYS})


@pytest.fixture(scope="module")
def beam(paper_beam):
    A, I = section(paper_beam)
    rho, L = paper_beam.material["rho"], paper_beam.length
    return dict(model=paper_beam, m=rho * A * L, L=L, rho=rho, A=A, I=I)


@pytest.fixture(scope="module")
def pinned(beam):
    B = pinned_roller_basis(beam["model"])
    return B, floating_frame_inertia(beam["model"], B)


def trapezoid(values, x):
    """Exact integral of a piecewise-linear function given by its nodal values."""
    return float(np.sum((values[1:] + values[:-1]) * np.diff(x)) / 2)


def test_mass_first_and_second_moment_match_hand_formulas(beam, pinned):
    _, d = pinned
    m, L = beam["m"], beam["L"]
    assert d["mass"] == pytest.approx(m, rel=1e-12)
    assert d["I0"].shape == (2,)
    assert d["I0"][0] == pytest.approx(m * L / 2, rel=1e-12)
    assert abs(d["I0"][1]) <= 1e-14 * m * L
    rotary = beam["rho"] * beam["I"] * L
    assert rotary / d["I02"] > 1e-6, "the rotary part must be big enough to be seen at rel=1e-12"
    assert d["I02"] == pytest.approx(m * L**2 / 3 + rotary, rel=1e-12)


def test_S1_of_uniform_translation_is_the_mass(beam):
    """With free-free coordinates (identity basis) a unit x (y) translation has S1 q = (m, 0) ((0, m))."""
    model = beam["model"]
    d = floating_frame_inertia(model, np.eye(model.n_dofs))
    ex = (model.dof_component == 0).astype(float)
    ey = (model.dof_component == 1).astype(float)
    psi = (model.dof_component == 2).astype(float)
    m = beam["m"]
    assert np.allclose(d["S1"] @ ex, [m, 0.0], rtol=1e-12, atol=1e-14 * m)
    assert np.allclose(d["S1"] @ ey, [0.0, m], rtol=1e-12, atol=1e-14 * m)
    assert np.abs(d["S1"] @ psi).max() == 0.0  # section rotations move no mass in the plane


def test_S1_is_the_integral_of_the_displacement_field(beam, pinned):
    """S1 q = rho A ∫ (u_x, u_y) dx for a random elastic q (piecewise-linear fields)."""
    B, d = pinned
    model, x = beam["model"], beam["model"].node_coords[:, 0]
    q = np.random.default_rng(1).standard_normal(B.shape[1])
    u = B @ q
    expected = beam["rho"] * beam["A"] * np.array([trapezoid(u[model.dof_component == c], x) for c in (0, 1)])
    assert np.allclose(d["S1"] @ q, expected, rtol=1e-12, atol=1e-13 * np.abs(expected).max())


def test_S3_is_skew_and_S2_is_the_translational_part_of_M_ff(beam, pinned):
    B, d = pinned
    model = beam["model"]
    S2, S3, M_ff = d["S2"], d["S3"], d["M_ff"]
    scale = np.abs(M_ff).max()
    assert np.abs(S3 + S3.T).max() <= roundoff(M_ff)
    assert np.abs(S3).max() > 1e-3 * scale  # skew, not zero
    assert_symmetric(S2)
    # translational part: M with the rotation rows/columns removed
    t = (model.dof_component < 2).astype(float)
    Mt = model.M.toarray() * np.outer(t, t)
    assert np.abs(S2 - B.T @ Mt @ B).max() <= roundoff(M_ff)
    # and what is left of M_ff is the rotary inertia of the section rotations, rho I h/6 [[2,1],[1,2]]
    x = model.node_coords[:, 0]
    Mr = np.zeros((model.n_dofs, model.n_dofs))
    for e in range(x.size - 1):
        idx = [3 * e + 2, 3 * e + 5]
        Mr[np.ix_(idx, idx)] += beam["rho"] * beam["I"] * (x[e + 1] - x[e]) / 6 * np.array([[2, 1], [1, 2]])
    assert np.abs(M_ff - S2 - B.T @ Mr @ B).max() <= 1e-12 * np.abs(B.T @ Mr @ B).max()


def test_S3_is_the_cross_product_integral(beam, pinned):
    """q^T S3 p = rho A ∫ (u_x(q) u_y(p) - u_y(q) u_x(p)) dx, from the hand-written element mass."""
    B, d = pinned
    model, x = beam["model"], beam["model"].node_coords[:, 0]
    rng = np.random.default_rng(2)
    q, p = rng.standard_normal((2, B.shape[1]))
    uq, up = B @ q, B @ p
    comp = model.dof_component
    expected = 0.0
    for e in range(x.size - 1):
        me = beam["rho"] * beam["A"] * (x[e + 1] - x[e]) / 6 * np.array([[2, 1], [1, 2]])
        sl_ = slice(e, e + 2)
        expected += uq[comp == 0][sl_] @ me @ up[comp == 1][sl_] - uq[comp == 1][sl_] @ me @ up[comp == 0][sl_]
    assert q @ d["S3"] @ p == pytest.approx(expected, rel=1e-11)


def test_I03_and_I04_for_the_beam(beam, pinned):
    """I03 = B^T M_t X0 (so I03 q = rho A ∫ x u_x dx); I04 q = rho A ∫ x u_y dx + rho I ∫ psi dx."""
    B, d = pinned
    model, x = beam["model"], beam["model"].node_coords[:, 0]
    q = np.random.default_rng(3).standard_normal(B.shape[1])
    u = B @ q
    comp = model.dof_component
    rA, rI = beam["rho"] * beam["A"], beam["rho"] * beam["I"]
    # ∫ x f dx for piecewise-linear x and f: Simpson on each element is exact (quadratic)
    def x_times(f):
        xm, fm = (x[1:] + x[:-1]) / 2, (f[1:] + f[:-1]) / 2
        return float(np.sum(np.diff(x) / 6 * (x[:-1] * f[:-1] + 4 * xm * fm + x[1:] * f[1:])))
    assert d["I03"] @ q == pytest.approx(rA * x_times(u[comp == 0]), rel=1e-12)
    # Ĩ = A_theta^T A = [[0, 1], [-1, 0]]: (x0 + u)^T Ĩ du has the x0 part x * du_y
    expected = rA * x_times(u[comp == 1]) + rI * trapezoid(u[comp == 2], x)
    assert d["I04"] @ q == pytest.approx(expected, rel=1e-12)


def brute_force_kinetic_energy(model, basis, R_dot, theta, theta_dot, q, q_dot):
    """T = 1/2 V^T M V, with V the inertial nodal velocities of r = R + A(theta) (x0 + u) in
    the translation slots and the inertial section rate theta_dot + psi_dot in the rotation
    slots. Exact for the FE fields: velocities are linear in the nodal values (linear shape
    functions reproduce x0 and sum to one), and M is invariant to rotating the x-y pairs."""
    comp = model.dof_component
    X0 = model.reference_positions()
    z = X0 + basis @ q  # body-frame nodal positions (translation slots)
    dz = basis @ q_dot
    zx, zy = z[comp == 0], z[comp == 1]
    dzx, dzy = dz[comp == 0], dz[comp == 1]
    A, A_t = rotation(theta), rotation_derivative(theta)
    vel = (R_dot[:, None] + theta_dot * A_t @ np.vstack([zx, zy]) + A @ np.vstack([dzx, dzy]))
    V = np.zeros(model.n_dofs)
    V[comp == 0], V[comp == 1] = vel
    V[comp == 2] = theta_dot + dz[comp == 2]
    return 0.5 * V @ (model.M @ V)


def basis_for(model, name):
    if name == "pinned-roller":
        return pinned_roller_basis(model)
    if name == "clamped":
        return constrained_basis(reference_constraints(model, "clamped")).toarray()
    return reduction(hold(model, "pinned-roller"), 6).T  # a dense Lagrange basis


@pytest.mark.parametrize("basis_name", ["pinned-roller", "clamped", "reduction"])
@pytest.mark.parametrize("model_name", ["paper_beam", "paper_coupler"])
def test_mass_matrix_reproduces_brute_force_kinetic_energy(request, model_name, basis_name):
    """Eq. 12's mass matrix: 1/2 Qdot^T M(Q) Qdot equals the kinetic energy of the FE
    material distribution for random (large) elastic coordinates and rates."""
    model = request.getfixturevalue(model_name)
    B = basis_for(model, basis_name)
    d = floating_frame_inertia(model, B)
    inertia = as_inertia(d)
    rng = np.random.default_rng(4)
    L = model.length
    for _ in range(5):
        q = 0.05 * L * rng.standard_normal(B.shape[1]) / np.abs(B).max()
        q_dot = 3.0 * rng.standard_normal(B.shape[1]) / np.abs(B).max()
        R_dot, theta, theta_dot = rng.standard_normal(2), rng.uniform(-np.pi, np.pi), 5 * rng.standard_normal()
        Q_dot = np.concatenate([R_dot, [theta_dot], q_dot])
        M = mass_matrix(inertia, d["M_ff"], theta, q)
        assert_symmetric(M)
        T_frame = 0.5 * Q_dot @ M @ Q_dot
        T_nodes = brute_force_kinetic_energy(model, B, R_dot, theta, theta_dot, q, q_dot)
        assert T_frame == pytest.approx(T_nodes, rel=1e-12)
        # each velocity component alone as well: no term can hide behind a larger one
        for sel in (slice(0, 2), slice(2, 3), slice(3, None)):
            part = np.zeros_like(Q_dot)
            part[sel] = Q_dot[sel]
            T_nodes_part = brute_force_kinetic_energy(model, B, part[:2], theta, part[2], q, part[3:])
            assert 0.5 * part @ M @ part == pytest.approx(T_nodes_part, rel=1e-12)


def test_quadratic_velocity_vector_follows_from_lagrange(beam, pinned):
    """Q_v (Eq. 12, right) = dT/dQ - (dM/dt) Qdot for T = 1/2 Qdot^T M(Q) Qdot.

    dM/dQ by central differences: M is quadratic in q (exact) and smooth in theta."""
    B, d = pinned
    inertia = as_inertia(d)
    n = B.shape[1]
    rng = np.random.default_rng(5)
    q = 1e-3 * rng.standard_normal(n)
    Q = np.concatenate([[0.1, -0.2, 0.7], q])
    Q_dot = np.concatenate([[0.3, 0.1, 2.5], 0.2 * rng.standard_normal(n)])

    def M_of(Qx):
        return mass_matrix(inertia, d["M_ff"], Qx[2], Qx[3:])

    h = 1e-5
    dM = np.empty((Q.size,) + (Q.size,) * 2)
    for k in range(Q.size):
        e = np.zeros(Q.size)
        e[k] = h
        dM[k] = (M_of(Q + e) - M_of(Q - e)) / (2 * h)
    dT_dQ = 0.5 * np.einsum("kij,i,j->k", dM, Q_dot, Q_dot)
    M_dot = np.einsum("kij,k->ij", dM, Q_dot)
    expected = dT_dQ - M_dot @ Q_dot
    Qv = quadratic_velocity(inertia, Q[2], Q_dot[2], Q[3:], Q_dot[3:])
    assert np.allclose(Qv, expected, rtol=0, atol=1e-7 * np.abs(expected).max())
