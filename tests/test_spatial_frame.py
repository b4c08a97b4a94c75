"""The spatial floating frame's terms (stepper.model.frames.spatial) against an independent model:
a body of particles (masses m_k at reference points x0_k with random displacement shapes N_k)
and "beam" nodes with rotary inertia J_k turning by their small rotations N_rot,k q, from which
the test forms the inertia invariants by plain sums, and its kinetic energy
T = sum m_k |r_k'|^2 / 2 + sum (omega + N_rot,k q')^T J_k (omega + N_rot,k q') / 2 directly.
The quadratic velocity vector is checked against Lagrange's equations of that T, differentiated
numerically in a rotation-vector chart A = A0 expm(theta~) (scipy's expm and its Frechet
derivative, not the module's tangent), per term."""
from dataclasses import dataclass

import numpy as np
import pytest
from scipy.linalg import expm, expm_frechet

from stepper.model.frames import spatial as sp
from stepper.solve.newmark import Newmark
from tolerances import EPS

N_ELASTIC = 4


def skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


@dataclass
class Particles:
    m: np.ndarray  # (K,) kg
    x0: np.ndarray  # (K, 3) m
    N: np.ndarray  # (K, 3, n)
    J: np.ndarray  # (L, 3, 3) kg m^2, rotary inertia of the beam nodes (body frame)
    N_rot: np.ndarray  # (L, 3, n)

    def invariants(self):
        """The inertia arrays in the module's order, and M_ff, by plain sums."""
        m, x0, N = self.m, self.x0, self.N
        mass = m.sum()
        I1 = np.einsum("k,ka->a", m, x0)
        X0 = np.einsum("k,ka,kb->ab", m, x0, x0)
        S_bar = np.einsum("k,kaj->aj", m, N)
        s = np.einsum("k,ka,kbj->abj", m, x0, N)
        S = np.einsum("k,kai,kbj->abij", m, N, N)
        J_rot = self.J.sum(axis=0)
        C_rot = np.einsum("kab,kbj->aj", self.J, self.N_rot)
        M_ff = np.einsum("kai,kaj->ij", N * m[:, None, None], N) + np.einsum("kai,kab,kbj->ij", self.N_rot, self.J,
                                                                            self.N_rot)
        return (mass, I1, X0, S_bar, s, S, J_rot, C_rot), M_ff

    def L(self, A, q):
        """r_k' = L_k v for each particle (K x 3 x (6+n))."""
        u = self.x0 + self.N @ q
        return np.array([np.hstack([np.eye(3), -A @ skew(uk), A @ Nk]) for uk, Nk in zip(u, self.N)])

    def kinetic(self, A, q, v):
        """T from the particles' velocities and the nodes' angular velocities."""
        Rd, omega, qd = v[:3], v[3:6], v[6:]
        u = self.x0 + self.N @ q
        r_dot = Rd + (np.cross(omega, u) + self.N @ qd) @ A.T
        w = omega + self.N_rot @ qd
        return 0.5 * np.sum(self.m * np.sum(r_dot**2, axis=1)) + 0.5 * np.einsum("ka,kab,kb->", w, self.J, w)


def make_body(seed=0, n=N_ELASTIC):
    rng = np.random.default_rng(seed)
    K, L = 9, 3
    return Particles(m=rng.uniform(0.5, 2.0, K), x0=rng.standard_normal((K, 3)), N=rng.standard_normal((K, 3, n)) * 0.3,
                     J=np.array([(lambda B: B @ B.T + 0.1 * np.eye(3))(rng.standard_normal((3, 3)) * 0.2)
                                 for _ in range(L)]),
                     N_rot=rng.standard_normal((L, 3, n)) * 0.5)


@pytest.fixture(scope="module")
def body():
    particles = make_body()
    arrays, M_ff = particles.invariants()
    return particles, arrays, M_ff


def random_rotation(seed):
    return sp.exp_rotation(np.random.default_rng(seed).standard_normal(3))


def state(seed, n=N_ELASTIC):
    rng = np.random.default_rng(seed)
    return random_rotation(seed + 100), rng.standard_normal(n) * 0.4, rng.standard_normal(6 + n)


# -- mass matrix and kinetic energy ---------------------------------------------------------------

def test_mass_matrix_is_the_particles(body):
    particles, arrays, M_ff = body
    for seed in range(3):
        A, q, v = state(seed)
        M = sp.mass_matrix(*arrays, M_ff, A, q)
        L = particles.L(A, q)
        rotary = np.array([np.hstack([np.zeros((3, 3)), np.eye(3), Nr]) for Nr in particles.N_rot])
        expected = np.einsum("k,kai,kaj->ij", particles.m, L, L) + np.einsum("kai,kab,kbj->ij", rotary, particles.J,
                                                                             rotary)
        assert np.abs(M - expected).max() <= 64 * EPS * np.abs(expected).max()
        assert 0.5 * v @ M @ v == pytest.approx(particles.kinetic(A, q, v), rel=64 * EPS)


# -- quadratic velocity vector against Lagrange's equations ----------------------------------------

def _central(f, h):
    """Richardson's extrapolation of central differences: O(h^4)."""
    return (4 * (f(h / 2) - f(-h / 2)) / h - (f(h) - f(-h)) / (2 * h)) / 3


def chart_inertia_force(particles, A0, Q, dQ):
    """d/dt dT/dQ' - dT/dQ at Q'' = 0 in the chart Q = [R, theta, q], A = A0 expm(theta~), at
    theta = Q[3:6] = 0: there omega = theta' and omega' = theta'', so it is h (module docstring)."""
    size = Q.size

    def angular_map(theta):
        """W of omega = W theta': A^T A' = omega~, from expm's Frechet derivative."""
        E = expm(skew(theta))
        W = np.empty((3, 3))
        for i, d in enumerate(np.eye(3)):
            Om = E.T @ expm_frechet(skew(theta), skew(d), compute_expm=False)
            W[:, i] = Om[2, 1], Om[0, 2], Om[1, 0]
        return E, W

    def kinetic(Q_, dQ_):
        E, W = angular_map(Q_[3:6])
        v = np.concatenate([dQ_[:3], W @ dQ_[3:6], dQ_[6:]])
        return particles.kinetic(A0 @ E, Q_[6:], v)

    def chart_mass(Q_):
        """M_c(Q) by polarisation of T (quadratic in Q'): exact to round-off."""
        E, W = angular_map(Q_[3:6])
        def T(dQ_):
            return particles.kinetic(A0 @ E, Q_[6:], np.concatenate([dQ_[:3], W @ dQ_[3:6], dQ_[6:]]))
        I = np.eye(size)
        diagonal = np.array([T(e) for e in I])
        M = np.empty((size, size))
        for i in range(size):
            for j in range(size):
                M[i, j] = 2 * diagonal[i] if i == j else T(I[i] + I[j]) - diagonal[i] - diagonal[j]
        return M

    M_dot = _central(lambda e: chart_mass(Q + e * dQ), 1e-3)
    dT_dQ = np.array([_central(lambda e: kinetic(Q + e * d, dQ), 1e-3) for d in np.eye(size)])
    return M_dot @ dQ - dT_dQ


def _h(arrays, A, q, v, c=1.0, k=1.0):
    return sp.quadratic_velocity(*arrays, A, q, v, c, k)


def _velocity(n, seed, parts):
    """A velocity with only the named parts (R', omega, q') nonzero."""
    v = np.random.default_rng(seed).standard_normal(6 + n)
    for name, sl in (("R", slice(0, 3)), ("omega", slice(3, 6)), ("q", slice(6, None))):
        if name not in parts:
            v[sl] = 0.0
    return v


@pytest.mark.parametrize("seed", [0, 1])
def test_quadratic_velocity_terms_are_lagrange(body, seed):
    """Each term of h against Lagrange's equations of the particles' T, isolated by the state:
    omega alone (centrifugal in the R and elastic rows, gyroscopic in the omega rows), q' alone
    and R' alone (no term: they must vanish), the omega-q' cross part (Coriolis), and all at
    once; the switches drop exactly the coupling of spin and deformation."""
    particles, arrays, M_ff = body
    n = N_ELASTIC
    A0, q, _ = state(seed)
    Q = np.concatenate([np.random.default_rng(seed).standard_normal(3), np.zeros(3), q])

    def chart(v):
        return chart_inertia_force(particles, A0, Q, v)

    spin, rates, drift = _velocity(n, seed, {"omega"}), _velocity(n, seed + 7, {"q"}), _velocity(n, seed + 9, {"R"})
    both = spin + rates
    scale = np.abs(chart(both)).max()
    tolerance = 1e-8 * scale
    # centrifugal and gyroscopic: omega alone
    expected = chart(spin)
    assert np.abs(_h(arrays, A0, q, spin) - expected).max() <= tolerance
    assert min(np.abs(expected[:3]).max(), np.abs(expected[6:]).max()) > 1e-3 * scale  # the terms are there
    # q' alone and R' alone make no term
    assert np.abs(chart(rates)).max() <= tolerance and np.abs(chart(drift)).max() <= tolerance
    assert np.abs(_h(arrays, A0, q, rates)).max() <= 64 * EPS * scale
    assert np.abs(_h(arrays, A0, q, drift)).max() == 0.0
    # Coriolis: the bilinear part
    coriolis = chart(both) - chart(spin) - chart(rates)
    assert np.abs(coriolis).max() > 1e-3 * scale
    assert np.abs(_h(arrays, A0, q, both) - _h(arrays, A0, q, both, k=0.0) - coriolis).max() <= tolerance
    # all at once
    full = spin + rates + drift
    assert np.abs(_h(arrays, A0, q, full) - chart(full)).max() <= tolerance
    # the switches: without centrifugal the rigid body's omega x (omega x I1) and omega x J0 omega
    # stay (the chart at q = 0), the elastic rows' centrifugal force goes
    rigid = chart_inertia_force(particles, A0, np.concatenate([Q[:6], np.zeros(n)]), spin)
    dropped = _h(arrays, A0, q, spin, c=0.0)
    assert np.abs(dropped[:6] - rigid[:6]).max() <= tolerance and np.abs(dropped[6:]).max() == 0.0
    assert np.abs(_h(arrays, A0, q, both, c=0.0, k=0.0) - dropped).max() <= 64 * EPS * scale


# -- Newton's matrix -------------------------------------------------------------------------------

def _loads(n, seed):
    """Two point forces (one inertial, one in the body frame), two torques (inertial at a section,
    body-frame on the frame), gravity."""
    rng = np.random.default_rng(seed)
    return dict(points=rng.standard_normal((2, 3)), shapes=rng.standard_normal((2, 3, n)) * 0.3,
                forces=rng.standard_normal((2, 3)), force_in_body=np.array([False, True]),
                torques=rng.standard_normal((2, 3)),
                torque_shapes=np.stack([rng.standard_normal((3, n)), np.zeros((3, n))]),
                torque_in_body=np.array([False, True]), g=np.array([0.3, -9.81, 1.2]))


def _force(arrays, A, q, loads):
    mass, I1, _, S_bar = arrays[:4]
    return sp.generalized_force(mass, I1, S_bar, A, q, loads["points"], loads["shapes"], loads["forces"],
                                loads["force_in_body"], loads["torques"], loads["torque_shapes"],
                                loads["torque_in_body"], loads["g"])


def _stiffness(n, seed):
    rng = np.random.default_rng(seed)
    B = rng.standard_normal((n, n))
    return B @ B.T + n * np.eye(n), 0.1 * (lambda C: C @ C.T)(rng.standard_normal((n, n)))


def _omitted(S, v, dv, k):
    """The two terms newton_terms_into leaves out of J_be (module docstring), from S by einsum:
    rows omega (3 .. 5) d(M_wf q'')/dq and d(Coriolis_w)/dq."""
    eps = np.zeros((3, 3, 3))
    eps[0, 1, 2] = eps[1, 2, 0] = eps[2, 0, 1] = 1.0
    eps[0, 2, 1] = eps[2, 1, 0] = eps[1, 0, 2] = -1.0
    omega = v[3:6]
    Sq = np.einsum("abij,j->abi", S, v[6:])  # S[a, b] q'
    rows = np.einsum("abc,bcij,j->ai", eps, S, dv[6:]) + k * (
        2 * np.outer(omega, np.einsum("aai->i", Sq)) - 2 * np.einsum("a,abi->bi", omega, Sq))
    return np.vstack([np.zeros((3, S.shape[2])), rows])


@pytest.mark.parametrize("coupled", [False, True])
def test_newton_matrix_is_the_residuals_derivative(body, coupled):
    """[[J_bb, J_be], [J_eb, J_ee]] with the two terms it leaves out (_omitted) equals the derivative
    of the residual over x = [R, psi, q] through Newmark's v = v_int + c_v x, v' = a_int + c_a x
    and A = A_n exp(psi~), by central differences: all terms, loads included, away from psi = 0
    (T(psi) matters). ``coupled``: floating IBS, the elastic force replaced by a given lambda."""
    particles, arrays, M_ff = body
    n = N_ELASTIC
    rng = np.random.default_rng(5)
    K_ff, C_ff = _stiffness(n, 6)
    loads = _loads(n, 7)
    A_n = random_rotation(8)
    a_int, v_int = rng.standard_normal(6 + n) * 3, rng.standard_normal(6 + n)
    c_a, c_v, cs, k = 40.0, 7.0, 1.0, 1.0
    x0 = np.concatenate([rng.standard_normal(3), [0.3, -0.2, 0.5], rng.standard_normal(n) * 0.3])
    coupling = rng.standard_normal(n) if coupled else np.zeros(0)

    def residual(x, blocks=False):
        A = A_n @ sp.exp_rotation(x[3:6])
        q = x[6:]
        Q_e, F_theta, F_q = _force(arrays, A, q, loads)
        out = sp.newton_terms(*arrays, M_ff, K_ff, C_ff, True, cs, k, A, x[3:6].copy(), q, q, v_int + c_v * x,
                              a_int + c_a * x, coupling, Q_e, F_theta, F_q, c_a, c_v)
        return out if blocks else out[0]

    r, J_bb, J_be, J_eb = residual(x0, blocks=True)
    J_ee = np.empty((n, n))
    v, dv = v_int + c_v * x0, a_int + c_a * x0
    sp.elastic_block_into(J_ee, arrays[5], M_ff, K_ff, C_ff, not coupled, True, cs, k, v[3:6], dv[3:6], c_a, c_v)
    J = np.block([[J_bb, J_be + _omitted(arrays[5], v, dv, k)], [J_eb, J_ee]])
    fd = np.column_stack([_central(lambda e: residual(x0 + e * d), 1e-4) for d in np.eye(6 + n)])
    assert np.abs(J - fd).max() <= 1e-8 * np.abs(fd).max()
    omitted = np.abs(_omitted(arrays[5], v, dv, k)).max()
    assert 1e-6 * np.abs(fd).max() < omitted < 0.1 * np.abs(fd).max()  # here large enough to be seen
    # the switches drop their terms from the matrix as from the residual
    for cs_, k_ in ((0.0, 1.0), (1.0, 0.0)):
        def switched(x):
            A = A_n @ sp.exp_rotation(x[3:6])
            Q_e, F_theta, F_q = _force(arrays, A, x[6:], loads)
            return sp.newton_terms(*arrays, M_ff, K_ff, C_ff, True, cs_, k_, A, x[3:6].copy(), x[6:], x[6:],
                                   v_int + c_v * x, a_int + c_a * x, coupling, Q_e, F_theta, F_q, c_a, c_v)
        _, J_bb, J_be, J_eb = switched(x0)
        sp.elastic_block_into(J_ee, arrays[5], M_ff, K_ff, C_ff, not coupled, True, cs_, k_, v[3:6], dv[3:6], c_a,
                              c_v)
        fd = np.column_stack([_central(lambda e: switched(x0 + e * d)[0], 1e-4) for d in np.eye(6 + n)])
        J = np.block([[J_bb, J_be + _omitted(arrays[5], v, dv, k_)], [J_eb, J_ee]])
        assert np.abs(J - fd).max() <= 1e-8 * np.abs(fd).max()


def test_linear_model_terms(body):
    """Without the floating frame: r = M(A0, 0) v' + K q + C q' - Q_e and the matrix c_a M (+ K, c_v C)."""
    particles, arrays, M_ff = body
    n = N_ELASTIC
    K_ff, C_ff = _stiffness(n, 6)
    rng = np.random.default_rng(9)
    A0, q, v, dv, Q_e = random_rotation(3), rng.standard_normal(n), rng.standard_normal(6 + n), \
        rng.standard_normal(6 + n), rng.standard_normal(6 + n)
    r, J_bb, J_be, J_eb = sp.newton_terms(*arrays, M_ff, K_ff, C_ff, False, 1.0, 1.0, A0, np.zeros(3), np.zeros(n), q,
                                          v, dv, np.zeros(0), Q_e, np.zeros((0, 3)), np.zeros((0, n)), 40.0, 7.0)
    M0 = sp.mass_matrix(*arrays, M_ff, A0, np.zeros(n))
    expected = M0 @ dv - Q_e
    expected[6:] += K_ff @ q + C_ff @ v[6:]
    assert np.abs(r - expected).max() <= 64 * EPS * np.abs(expected).max()
    bound = 16 * EPS * 40.0 * np.abs(M0).max()
    assert np.abs(np.hstack([J_bb, J_be]) - 40.0 * M0[:6]).max() <= bound
    assert np.abs(J_eb - 40.0 * M0[6:, :6]).max() <= bound
    J_ee = np.empty((n, n))
    sp.elastic_block_into(J_ee, arrays[5], M_ff, K_ff, C_ff, True, False, 1.0, 1.0, v[3:6], dv[3:6], 40.0, 7.0)
    assert np.abs(J_ee - (40.0 * M_ff + K_ff + 7.0 * C_ff)).max() <= 16 * EPS * np.abs(J_ee).max()


# -- loads ----------------------------------------------------------------------------------------

def test_generalized_force_is_virtual_work(body):
    """Q_e . dx = sum f . dr_point + tau . (A (dtheta + N_rot dq)) + sum m_k g . dr_k for the
    variation dx = [dR, dtheta (body frame), dq], the points' dr by central differences of
    r = R + A (p0 + N q); F_theta, F_q are Q_e's derivatives over theta and q."""
    particles, arrays, M_ff = body
    n = N_ELASTIC
    loads = _loads(n, 11)
    rng = np.random.default_rng(12)
    A, q, R = random_rotation(13), rng.standard_normal(n) * 0.4, rng.standard_normal(3)
    Q_e, F_theta, F_q = _force(arrays, A, q, loads)

    def moved(d, e):
        return R + e * d[:3], A @ sp.exp_rotation(e * d[3:6]), q + e * d[6:]

    for d in rng.standard_normal((4, 6 + n)):
        work = 0.0
        for i in range(2):
            f = A @ loads["forces"][i] if loads["force_in_body"][i] else loads["forces"][i]
            dr = _central(lambda e: (lambda R_, A_, q_: R_ + A_ @ (loads["points"][i] + loads["shapes"][i] @ q_))(
                *moved(d, e)), 1e-3)
            work += f @ dr
            tau = A @ loads["torques"][i] if loads["torque_in_body"][i] else loads["torques"][i]
            work += tau @ (A @ (d[3:6] + loads["torque_shapes"][i] @ d[6:]))
        for m_k, x0_k, N_k in zip(particles.m, particles.x0, particles.N):
            dr = _central(lambda e: (lambda R_, A_, q_: R_ + A_ @ (x0_k + N_k @ q_))(*moved(d, e)), 1e-3)
            work += m_k * loads["g"] @ dr
        assert Q_e @ d == pytest.approx(work, rel=1e-10, abs=1e-10 * np.abs(Q_e).max())
    fd_theta = np.column_stack([_central(lambda e: _force(arrays, A @ sp.exp_rotation(e * d), q, loads)[0], 1e-3)
                                for d in np.eye(3)])
    fd_q = np.column_stack([_central(lambda e: _force(arrays, A, q + e * d, loads)[0], 1e-3) for d in np.eye(n)])
    assert np.abs(F_theta - fd_theta).max() <= 1e-10 * np.abs(fd_theta).max()
    assert np.abs(F_q - fd_q[:6]).max() <= 1e-10 * np.abs(fd_q).max()
    assert np.abs(fd_q[6:]).max() <= 1e-10 * np.abs(fd_q).max()  # the elastic rows' is zero


# -- points and directions -------------------------------------------------------------------------

def _path(t, n):
    """A smooth motion: R(t), A(t) = A0 expm(theta(t)~), q(t)."""
    R = np.array([0.1 * t, np.sin(t), t**2])
    theta = np.array([0.5 * t, -t**2, 0.3 * np.sin(2 * t)])
    q = 0.2 * np.sin(np.arange(1, n + 1) * t)
    return R, random_rotation(21) @ expm(skew(theta)), q


def _rates(f, t, h=1e-3):
    """f(t) and its first two derivatives by Richardson-extrapolated differences."""
    d1 = (4 * (f(t + h / 2) - f(t - h / 2)) / h - (f(t + h) - f(t - h)) / (2 * h)) / 3
    d2 = (4 * (f(t + h / 2) - 2 * f(t) + f(t - h / 2)) / (h / 2) ** 2 - (f(t + h) - 2 * f(t) + f(t - h)) / h**2) / 3
    return f(t), d1, d2


@pytest.mark.parametrize("kind", ["point", "direction"])
def test_body_vector_kinematics(kind):
    """A material point (R + A (p0 + N q)) or a beam section's direction (A (e0 + (N_rot q) x e0)):
    value, rate and second rate against time differences of its path; the Jacobian over
    [R, psi, q] against differences of A_n exp(psi~) away from psi = 0; the rate term (dJ/dt) v
    as the second rate at v' = 0."""
    n = N_ELASTIC
    rng = np.random.default_rng(30)
    u0, N_rot = rng.standard_normal(3), rng.standard_normal((3, n))
    translates = kind == "point"
    N_u = rng.standard_normal((3, n)) if translates else sp.direction_shape(u0, N_rot)

    def value(R, A, q):
        u = u0 + N_u @ q if translates else u0 + np.cross(N_rot @ q, u0)
        return R + A @ u if translates else A @ u

    t = 0.7
    (R, dR, ddR), (A, dA, ddA), (q, dq, ddq) = [_rates(lambda t_: _path(t_, n)[i], t) for i in range(3)]
    A = _path(t, n)[1]
    W = A.T @ dA
    omega = np.array([W[2, 1], W[0, 2], W[1, 0]])
    Wd = A.T @ ddA - (A.T @ dA) @ (A.T @ dA)  # d/dt (A^T A') = A'^T A' + A^T A'' and A'^T A' = -(A^T A')^2
    domega = np.array([Wd[2, 1], Wd[0, 2], Wd[1, 0]])
    out = np.empty((3, 3))
    work = np.empty(sp.SMALL_WORK)
    sp.body_vector_kinematics_into(translates, R, dR, ddR, A, omega, domega, u0, N_u, q, dq, ddq, out, work)
    path = _rates(lambda t_: value(*_path(t_, n)), t)
    assert np.abs(out[0] - path[0]).max() <= 16 * EPS * np.abs(path[0]).max()
    assert np.abs(out[1] - path[1]).max() <= 1e-9 * np.abs(path[1]).max()
    assert np.abs(out[2] - path[2]).max() <= 1e-6 * np.abs(path[2]).max()
    # the Jacobian over the unknowns, at psi != 0
    psi = np.array([0.2, -0.4, 0.3])
    A_n = A @ sp.exp_rotation(-psi)
    got, J = np.empty(3), np.empty((3, 6 + n))
    sp.body_vector_jacobian_into(translates, R, A, psi, u0, N_u, q, got, J, work)
    assert np.abs(got - value(R, A, q)).max() <= 16 * EPS * np.abs(got).max()
    x = np.concatenate([R, psi, q])
    def at(y):
        return value(y[:3], A_n @ sp.exp_rotation(y[3:6]), y[6:])

    fd = np.column_stack([_central(lambda e: at(x + e * d), 1e-3) for d in np.eye(6 + n)])
    assert np.abs(J - fd).max() <= 1e-10 * np.abs(fd).max()
    # at psi = 0 the Jacobian maps v to the rate; its rate term is the second rate at v' = 0
    sp.body_vector_jacobian_into(translates, R, A, np.zeros(3), u0, N_u, q, got, J, work)
    v = np.concatenate([dR, omega, dq])
    assert np.abs(J @ v - out[1]).max() <= 16 * EPS * np.abs(out[1]).max()
    rate = np.empty(3)
    sp.body_vector_rate_into(A, omega, u0, N_u, q, dq, rate, work)
    assert np.abs(J @ np.concatenate([ddR, domega, ddq]) + rate - out[2]).max() <= 16 * EPS * np.abs(out[2]).max()


# -- momenta and energies --------------------------------------------------------------------------

def test_momenta_and_energies_are_the_particles(body):
    """Linear and angular momentum about the inertial origin (sum m r x r' + sum A J_k w_k),
    kinetic and potential energy (strain and gravity) per state, and the momentum rate of the
    loads (sum F, sum r x f + tau)."""
    particles, arrays, M_ff = body
    n = N_ELASTIC
    K_ff, _ = _stiffness(n, 6)
    g = np.array([0.0, -9.81, 0.5])
    rng = np.random.default_rng(40)
    Xs, Vs, expected = [], [], []
    for seed in range(3):
        A, q, v = state(seed)
        R = rng.standard_normal(3)
        u = particles.x0 + particles.N @ q
        r = R + u @ A.T
        r_dot = v[:3] + (np.cross(v[3:6], u) + particles.N @ v[6:]) @ A.T
        w = v[3:6] + particles.N_rot @ v[6:]
        p = particles.m @ r_dot
        H = np.sum(particles.m[:, None] * np.cross(r, r_dot), axis=0) + A @ np.einsum("kab,kb->a", particles.J, w)
        V = 0.5 * q @ K_ff @ q - np.sum(particles.m * (r @ g))
        expected.append(np.concatenate([[particles.kinetic(A, q, v), V], p, H]))
        Xs.append(np.concatenate([R, sp.matrix_quaternion(A), q]))
        Vs.append(v)
    got = sp.energies_momenta(*arrays, M_ff, K_ff, g, np.array(Xs), np.array(Vs))
    expected = np.array(expected)
    assert np.abs(got - expected).max() <= 256 * EPS * np.abs(expected).max()
    # the momentum matrix itself, and the loads' momentum rate
    A, q, v = state(0)
    R = Xs[0][:3]
    rows, Pi = np.empty((6, 6 + n)), np.empty((6, 6 + n))
    sp.mass_rows_into(rows, np.empty(sp.mass_work_size(n)), *arrays, A, q)
    sp.momentum_matrix_into(Pi, rows, A, R)
    assert np.abs(Pi @ v - expected[0, 2:]).max() <= 256 * EPS * np.abs(expected[0, 2:]).max()
    loads = _loads(n, 41)
    loads["g"] = np.zeros(3)
    Q_e = _force(arrays, A, q, loads)[0]
    rate = np.empty(6)
    sp.momentum_rate_into(Q_e, R, A, rate)
    forces = [A @ f if body_frame else f for f, body_frame in zip(loads["forces"], loads["force_in_body"])]
    points = [R + A @ (p0 + N @ q) for p0, N in zip(loads["points"], loads["shapes"])]
    torques = [A @ t if body_frame else t for t, body_frame in zip(loads["torques"], loads["torque_in_body"])]
    expected_rate = np.concatenate([sum(forces), sum(np.cross(r, f) for r, f in zip(points, forces)) + sum(torques)])
    assert np.abs(rate - expected_rate).max() <= 64 * EPS * np.abs(expected_rate).max()


def test_rigid_body_is_euler():
    """Without elastic coordinates h_w is omega x J omega about the frame origin, the mass matrix a
    rigid body's: Euler's equations and m (R'' + A (omega' x c + omega x (omega x c))) = F."""
    rng = np.random.default_rng(50)
    particles = Particles(m=rng.uniform(0.5, 2, 5), x0=rng.standard_normal((5, 3)), N=np.zeros((5, 3, 0)),
                          J=np.zeros((0, 3, 3)), N_rot=np.zeros((0, 3, 0)))
    arrays, M_ff = particles.invariants()
    A, v = random_rotation(51), rng.standard_normal(6)
    J0 = np.einsum("k,kab->ab", particles.m, np.array([x @ x * np.eye(3) - np.outer(x, x) for x in particles.x0]))
    h = sp.quadratic_velocity(*arrays, A, np.zeros(0), v, 1.0, 1.0)
    c = particles.m @ particles.x0
    assert np.abs(h[3:] - np.cross(v[3:], J0 @ v[3:])).max() <= 64 * EPS * np.abs(h).max()
    assert np.abs(h[:3] - A @ np.cross(v[3:], np.cross(v[3:], c))).max() <= 64 * EPS * np.abs(h).max()
    assert np.abs(sp.mass_matrix(*arrays, M_ff, A, np.zeros(0))[3:, 3:] - J0).max() <= 64 * EPS * np.abs(J0).max()


# -- the terms in a step loop ----------------------------------------------------------------------

def _free_flight(arrays, M_ff, K_ff, dt, duration):
    """A free flexible body by Newmark's vector rule on [R, psi, q] (psi_n = 0, A = A_n exp(psi~)),
    Newton on the whole matrix of newton_terms and elastic_block_into: energy and angular
    momentum per step, and each step's Newton increments."""
    n = K_ff.shape[0]
    nm = Newmark(dt)
    R, p, q = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]), np.zeros(n)
    v = np.concatenate([[0.1, 0.0, 0.0], [0.3, 2.0, 0.1], np.full(n, 0.5)])
    A = sp.quaternion_matrix(p)
    a = np.linalg.solve(sp.mass_matrix(*arrays, M_ff, A, q), -sp.quadratic_velocity(*arrays, A, q, v, 1.0, 1.0))
    none, loads = np.zeros((0, 0)), (np.zeros(6 + n), np.zeros((6 + n, 3)), np.zeros((6, n)))
    observed, increments, J_ee = [], [], np.empty((n, n))
    for step in range(int(round(duration / dt)) + 1):
        observed.append(sp.energies_momenta(*arrays, M_ff, K_ff, np.zeros(3), np.concatenate([R, p, q])[None],
                                            v[None])[0])
        y = np.concatenate([R, np.zeros(3), q])
        a_int, v_int = nm.history_terms(y, v, a)
        x, changes = y + dt * v + dt**2 / 2 * a, []
        A_n = sp.quaternion_matrix(p)
        while not changes or changes[-1] > 1e-13:
            v, a = v_int + nm.c_v * x, a_int + nm.c_a * x
            r, J_bb, J_be, J_eb = sp.newton_terms(*arrays, M_ff, K_ff, none, True, 1.0, 1.0,
                                                  A_n @ sp.exp_rotation(x[3:6]), x[3:6].copy(), x[6:].copy(),
                                                  x[6:].copy(), v, a, np.zeros(0), *loads, nm.c_a, nm.c_v)
            sp.elastic_block_into(J_ee, arrays[5], M_ff, K_ff, none, True, True, 1.0, 1.0, v[3:6].copy(),
                                  a[3:6].copy(), nm.c_a, nm.c_v)
            dx = np.linalg.solve(np.block([[J_bb, J_be], [J_eb, J_ee]]), -r)
            x += dx
            changes.append(np.abs(dx).max())
            assert len(changes) < 10
        increments.append(changes)
        a, v = nm.new_rates(x, a_int, v_int)
        R, q, turned = x[:3].copy(), x[6:].copy(), np.empty(4)
        sp.turn_quaternion_into(p, x[3:6].copy(), turned)
        p = turned
    observed = np.array(observed)
    return observed[:, 0] + observed[:, 1], observed[:, 5:8], increments


def test_lie_group_newmark_on_a_free_body():
    """The terms assembled into the convected Lie-group Newmark: a free, spinning, vibrating body
    keeps its energy and angular momentum to second order in dt (errors 4x smaller at dt/2), and
    Newton on newton_terms' and elastic_block's matrix cuts each increment 1e4-fold or more (the
    two terms left out of the border are 1e-5 of it here; exact, it would be quadratic)."""
    n = N_ELASTIC
    arrays, M_ff = make_body(3).invariants()
    K_ff = 50 * _stiffness(n, 4)[0]
    errors = []
    for dt in (1e-2, 5e-3):
        energy, momentum, increments = _free_flight(arrays, M_ff, K_ff, dt, 1.0)
        errors.append((np.abs(energy / energy[0] - 1).max(),
                       np.linalg.norm(momentum - momentum[0], axis=1).max() / np.linalg.norm(momentum[0])))
        for changes in increments:
            if len(changes) >= 2 and changes[0] > 1e-9:
                assert changes[1] <= 1e-4 * changes[0]
    for coarse, fine in zip(*errors):
        assert 3.6 <= coarse / fine <= 4.4
    assert max(errors[0]) < 1e-4


def test_planar_motion_is_the_planar_module():
    """A flat body (particles and shapes in the XY plane) turning about Z: the spatial mass matrix
    and quadratic velocity vector, restricted to [R_x, R_y, omega_z, q], are the planar module's
    Eq. 12 (stepper.model.frames.planar, invariants of the same particles: h = -Q_v there), and the
    out-of-plane rows vanish. The planar limit of issue 23 at the level of the body terms."""
    from stepper.model.frames import planar as ff
    from stepper.io.body_file import Inertia
    rng = np.random.default_rng(60)
    n, K = N_ELASTIC, 8
    x0 = np.column_stack([rng.standard_normal((K, 2)), np.zeros(K)])
    N = np.concatenate([rng.standard_normal((K, 2, n)) * 0.3, np.zeros((K, 1, n))], axis=1)
    particles = Particles(m=rng.uniform(0.5, 2, K), x0=x0, N=N, J=np.zeros((0, 3, 3)), N_rot=np.zeros((0, 3, n)))
    arrays, M_ff = particles.invariants()
    m, x2, N2 = particles.m, x0[:, :2], N[:, :2]
    I_tilde = ff.I_TILDE
    planar = Inertia(mass=m.sum(), I0=m @ x2, S1=np.einsum("k,kaj->aj", m, N2), I02=float(np.sum(m * np.sum(x2**2, 1))),
                     I03=np.einsum("k,ka,kaj->j", m, x2, N2), I04=np.einsum("k,ka,ab,kbj->j", m, x2, I_tilde, N2),
                     S2=np.einsum("k,kai,kaj->ij", m, N2, N2), S3=np.einsum("k,kai,ab,kbj->ij", m, N2, I_tilde, N2))
    theta, q = 0.7, rng.standard_normal(n) * 0.3
    dR, dtheta, dq = rng.standard_normal(2), 1.3, rng.standard_normal(n)
    A = sp.exp_rotation(np.array([0.0, 0.0, theta]))
    v = np.concatenate([dR, [0.0, 0.0, 0.0, dtheta], dq])
    plane = [0, 1, 5] + list(range(6, 6 + n))
    M = sp.mass_matrix(*arrays, M_ff, A, q)
    M_planar = ff.mass_matrix(planar, M_ff, theta, q)
    assert np.abs(M[np.ix_(plane, plane)] - M_planar).max() <= 64 * EPS * np.abs(M_planar).max()
    for c, k in ((1.0, 1.0), (0.0, 1.0), (1.0, 0.0)):
        h = sp.quadratic_velocity(*arrays, A, q, v, c, k)
        Q_v = ff.quadratic_velocity(planar, theta, dtheta, q, dq, bool(c), bool(k))
        assert np.abs(h[plane] + Q_v).max() <= 64 * EPS * np.abs(Q_v).max()
        assert np.abs(h[[2, 3, 4]]).max() <= 64 * EPS * np.abs(Q_v).max()
