"""Planar floating frame of reference (paper section 2): mass matrix and quadratic velocity
vector of Eq. 12 for one flexible body with coordinates Q = [R_x, R_y, theta, q_f].

Pure functions of the inertia data (stepper.body_file.Inertia) and the state.
"""
import numpy as np

from stepper.body_file import Inertia

I_TILDE = np.array([[0.0, 1.0], [-1.0, 0.0]])  # A_theta^T A


def rotation(theta: float) -> np.ndarray:
    """A of Eq. 4."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def rotation_derivative(theta: float) -> np.ndarray:
    """A_theta = dA/dtheta (Eq. 9)."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[-s, -c], [c, -s]])


def first_moment(inertia: Inertia, q: np.ndarray) -> np.ndarray:
    """∫ rho (x0 + u) dV in the body frame (kg m)."""
    return inertia.I0 + inertia.S1 @ q


def mass_matrix(inertia: Inertia, M_ff: np.ndarray, theta: float, q: np.ndarray) -> np.ndarray:
    """Eq. 12, left: the configuration-dependent mass matrix."""
    n = q.size
    A, A_t = rotation(theta), rotation_derivative(theta)
    M = np.zeros((3 + n, 3 + n))
    M[0, 0] = M[1, 1] = inertia.mass
    M[:2, 2] = A_t @ first_moment(inertia, q)
    M[:2, 3:] = A @ inertia.S1
    M[2, 2] = inertia.I02 + 2 * inertia.I03 @ q + q @ inertia.S2 @ q
    M[2, 3:] = inertia.I04 + q @ inertia.S3
    M[3:, 3:] = M_ff
    M[2:, :2] = M[:2, 2:].T
    M[3:, 2] = M[2, 3:]
    return M


def quadratic_velocity(inertia: Inertia, theta: float, dtheta: float, q: np.ndarray, dq: np.ndarray,
                       centrifugal: bool = True, coriolis: bool = True) -> np.ndarray:
    """Eq. 12, right: centrifugal (theta_dot^2) and Coriolis (theta_dot q_dot) terms Q_v.

    The switches drop the terms that couple the spin with the deformation; the rigid
    body's own centrifugal force theta_dot^2 A I0 always stays."""
    A, A_t = rotation(theta), rotation_derivative(theta)
    c, k = float(centrifugal), float(coriolis)
    spin = inertia.I03 + inertia.S2 @ q  # B^T M_t (x0 + u)
    return np.concatenate([
        dtheta**2 * A @ (inertia.I0 + c * inertia.S1 @ q) - k * 2 * dtheta * A_t @ (inertia.S1 @ dq),
        [-k * 2 * dtheta * dq @ spin],
        c * dtheta**2 * spin + k * 2 * dtheta * inertia.S3 @ dq,
    ])


def velocity_jacobian(inertia: Inertia, theta: float, dtheta: float, q: np.ndarray, dq: np.ndarray,
                      centrifugal: bool = True, coriolis: bool = True) -> np.ndarray:
    """-dQ_v/dQdot: the gyroscopic matrix, for Newton's iteration matrix."""
    n = q.size
    A, A_t = rotation(theta), rotation_derivative(theta)
    c, k = float(centrifugal), float(coriolis)
    spin = inertia.I03 + inertia.S2 @ q
    D = np.zeros((3 + n, 3 + n))
    D[:2, 2] = -(2 * dtheta * A @ (inertia.I0 + c * inertia.S1 @ q) - k * 2 * A_t @ (inertia.S1 @ dq))
    D[:2, 3:] = k * 2 * dtheta * A_t @ inertia.S1
    D[2, 3:] = k * 2 * dtheta * spin
    D[2, 2] = k * 2 * dq @ spin
    D[3:, 2] = -(c * 2 * dtheta * spin + k * 2 * inertia.S3 @ dq)
    D[3:, 3:] = -k * 2 * dtheta * inertia.S3
    return D


def point_jacobian(theta: float, p: np.ndarray, N_p: np.ndarray) -> np.ndarray:
    """d r_P / dQ for a material point at body-frame position p = p0 + N_p q (Eq. 9)."""
    return np.hstack([np.eye(2), (rotation_derivative(theta) @ p)[:, None], rotation(theta) @ N_p])


def point_kinematics(theta, dtheta, ddtheta, R, dR, ddR, p, N_p, dq, ddq):
    """Inertial position, velocity, acceleration of a material point (m, m/s, m/s^2)."""
    A, A_t = rotation(theta), rotation_derivative(theta)
    r = R + A @ p
    v = dR + dtheta * A_t @ p + A @ (N_p @ dq)
    a = ddR + ddtheta * A_t @ p - dtheta**2 * A @ p + 2 * dtheta * A_t @ (N_p @ dq) + A @ (N_p @ ddq)
    return r, v, a


def kinetic_energy(M: np.ndarray, dQ: np.ndarray) -> float:
    return 0.5 * dQ @ M @ dQ


def momentum_matrix(M: np.ndarray, inertia: Inertia, Q: np.ndarray) -> np.ndarray:
    """Pi (3 x n): [linear momentum (N s); angular momentum about the inertial origin (N m s)]
    = Pi Qdot, i.e. p = M_R. Qdot and J = R x p + (A m1) x Rdot + M_theta. Qdot."""
    R = Q[:2]
    c = rotation(Q[2]) @ first_moment(inertia, Q[3:])  # m * (centre of mass - frame origin)
    Pi = np.zeros((3, M.shape[0]))
    Pi[:2] = M[:2]
    Pi[2] = R[0] * M[1] - R[1] * M[0]
    Pi[2, :2] += [-c[1], c[0]]
    Pi[2, 2:] += M[2, 2:]
    return Pi


def momenta(M: np.ndarray, inertia: Inertia, Q: np.ndarray, dQ: np.ndarray) -> tuple[np.ndarray, float]:
    """Linear momentum (N s) and angular momentum about the inertial origin (N m s)."""
    h = momentum_matrix(M, inertia, Q) @ dQ
    return h[:2], h[2]
