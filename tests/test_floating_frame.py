"""Eq. 12 checked against Lagrange's equations by finite differences (independent of the
hand-derived quadratic velocity vector), on random inertia data of the right structure."""
import numpy as np
import pytest

from stepper.model.frames import planar as ff
from stepper.io.body_file import Inertia


@pytest.fixture(scope="module")
def inertia():
    rng = np.random.default_rng(3)
    n = 5
    S2 = rng.standard_normal((n, n))
    S2 = S2 @ S2.T + n * np.eye(n)
    S3 = rng.standard_normal((n, n))
    return Inertia(mass=2.0, I0=rng.standard_normal(2), S1=rng.standard_normal((2, n)), I02=3.0,
                   I03=rng.standard_normal(n), I04=rng.standard_normal(n), S2=S2, S3=S3 - S3.T)


def _state(n, seed):
    rng = np.random.default_rng(seed)
    return rng.standard_normal(3 + n) * 0.3, rng.standard_normal(3 + n)


def test_quadratic_velocity_is_lagrange(inertia):
    """Q_v = dT/dQ - (dM/dt) Qdot with T = Qdot^T M(Q) Qdot / 2, by central differences."""
    n = inertia.I03.size
    M_ff = np.eye(n)
    Q, dQ = _state(n, 1)
    T = lambda Q_: 0.5 * dQ @ ff.mass_matrix(inertia, M_ff, Q_[2], Q_[3:]) @ dQ  # noqa: E731
    h = 1e-6
    E = np.eye(3 + n)
    dT_dQ = np.array([(T(Q + h * e) - T(Q - h * e)) / (2 * h) for e in E])
    M_dot = (ff.mass_matrix(inertia, M_ff, *(lambda q: (q[2], q[3:]))(Q + h * dQ))
             - ff.mass_matrix(inertia, M_ff, *(lambda q: (q[2], q[3:]))(Q - h * dQ))) / (2 * h)
    expected = dT_dQ - M_dot @ dQ
    got = ff.quadratic_velocity(inertia, Q[2], dQ[2], Q[3:], dQ[3:])
    assert np.allclose(got, expected, rtol=1e-7, atol=1e-7 * np.abs(expected).max())


def test_velocity_jacobian_matches_differences(inertia):
    n = inertia.I03.size
    Q, dQ = _state(n, 2)
    h = 1e-6
    fd = np.column_stack([(ff.quadratic_velocity(inertia, Q[2], (dQ + h * e)[2], Q[3:], (dQ + h * e)[3:])
                           - ff.quadratic_velocity(inertia, Q[2], (dQ - h * e)[2], Q[3:], (dQ - h * e)[3:])) / (2 * h)
                          for e in np.eye(3 + n)])
    assert np.allclose(ff.velocity_jacobian(inertia, Q[2], dQ[2], Q[3:], dQ[3:]), -fd, atol=1e-7)


def test_point_kinematics_differentiate_position():
    """Velocity and acceleration of a material point are the time derivatives of its position."""
    rng = np.random.default_rng(4)
    n = 3
    N = rng.standard_normal((2, n))
    p0 = np.array([0.7, 0.1])
    path = lambda t: (np.array([0.1 * t, np.sin(t)]), 0.5 * t**2, rng_q(t))  # noqa: E731
    rng_q = lambda t: np.array([np.sin(2 * t), t**2, np.cos(t)]) * 1e-2  # noqa: E731

    def r(t):
        R, th, q = path(t)
        return R + ff.rotation(th) @ (p0 + N @ q)

    t, h = 0.4, 1e-4
    R, th, q = path(t)
    dR, ddR = np.array([0.1, np.cos(t)]), np.array([0.0, -np.sin(t)])
    dq = np.array([2 * np.cos(2 * t), 2 * t, -np.sin(t)]) * 1e-2
    ddq = np.array([-4 * np.sin(2 * t), 2.0, -np.cos(t)]) * 1e-2
    pos, vel, acc = ff.point_kinematics(th, t, 1.0, R, dR, ddR, p0 + N @ q, N, dq, ddq)
    assert np.allclose(pos, r(t))
    assert np.allclose(vel, (r(t + h) - r(t - h)) / (2 * h), atol=1e-7)
    assert np.allclose(acc, (r(t + h) - 2 * r(t) + r(t - h)) / h**2, atol=1e-5)
