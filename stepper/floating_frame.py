"""Planar floating frame of reference (paper section 2): mass matrix and quadratic velocity
vector of Eq. 12 for one flexible body with coordinates Q = [R_x, R_y, theta, q_f].

Pure functions of the inertia data (stepper.body_file.Inertia) and the state. The formulas
are compiled kernels (stepper.compiled) over the inertia arrays ``Inertia.arrays`` =
(mass, I0, S1, I02, I03, I04, S2, S3); the functions taking an ``Inertia`` unpack it.
"""
import numpy as np

from stepper.body_file import Inertia
from stepper.compiled import kernel

I_TILDE = np.array([[0.0, 1.0], [-1.0, 0.0]])  # A_theta^T A


# 2 x 2 matrices are filled in place: compiled, that is cheaper than building them from nested lists
@kernel
def rotation(theta: float) -> np.ndarray:
    """A of Eq. 4."""
    c, s = np.cos(theta), np.sin(theta)
    A = np.empty((2, 2))
    A[0, 0], A[0, 1], A[1, 0], A[1, 1] = c, -s, s, c
    return A


@kernel
def rotation_derivative(theta: float) -> np.ndarray:
    """A_theta = dA/dtheta (Eq. 9)."""
    c, s = np.cos(theta), np.sin(theta)
    A_t = np.empty((2, 2))
    A_t[0, 0], A_t[0, 1], A_t[1, 0], A_t[1, 1] = -s, -c, c, -s
    return A_t


@kernel
def _turn(c, s, v):
    """A v for A = [[c, -s], [s, c]], in scalars: A_theta v is _turn(-s, c, v) (Eq. 9). A 2 x 2
    product through BLAS costs more than its arithmetic."""
    out = np.empty(2)
    out[0], out[1] = c * v[0] - s * v[1], s * v[0] + c * v[1]
    return out


@kernel
def _turn_rows(c, s, M, out):
    """out = A M for a 2 x n matrix M (shape rows: A S1, A N_p), column by column as _turn;
    written in place (a view of the rows it belongs to), as a fresh array costs more here."""
    for j in range(M.shape[1]):
        out[0, j], out[1, j] = c * M[0, j] - s * M[1, j], s * M[0, j] + c * M[1, j]


@kernel
def _frame_block(mass, I0, I02, I03, theta, q, S1q, S2q):
    """The mass matrix's block over (R, theta) (Eq. 12), from the shape products S1 q, S2 q."""
    c, s = np.cos(theta), np.sin(theta)
    M = np.zeros((3, 3))
    M[0, 0] = M[1, 1] = mass
    m1 = _turn(-s, c, I0 + S1q)  # A_theta (I0 + S1 q)
    M[0, 2] = M[2, 0] = m1[0]
    M[1, 2] = M[2, 1] = m1[1]
    M[2, 2] = I02 + 2 * (I03 @ q) + q @ S2q
    return M


@kernel
def _mass_rows_from(mass, I0, S1, I02, I03, I04, S3, theta, q, S1q, S2q):
    """_mass_rows with the shape products S1 q and S2 q given (shared with _gyroscopic_from)."""
    c, s = np.cos(theta), np.sin(theta)
    n = q.size
    rows = np.empty((3, 3 + n))
    rows[:, :3] = _frame_block(mass, I0, I02, I03, theta, q, S1q, S2q)
    _turn_rows(c, s, S1, rows[:2, 3:])
    rows[2, 3:] = I04 + q @ S3
    return rows


@kernel
def _mass_rows(mass, I0, S1, I02, I03, I04, S2, S3, theta, q):
    return _mass_rows_from(mass, I0, S1, I02, I03, I04, S3, theta, q, S1 @ q, S2 @ q)


def mass_rows(inertia: Inertia, theta: float, q: np.ndarray) -> np.ndarray:
    """Eq. 12, left: the rows of R and theta of the mass matrix over all of Q (3 x (3+n)).
    The elastic rows are their transpose beside the constant M_ff: only these change."""
    return _mass_rows(*inertia.arrays, float(theta), q)


def assemble_symmetric(rows: np.ndarray, elastic_block: np.ndarray) -> np.ndarray:
    """The symmetric matrix with frame rows ``rows`` and elastic block ``elastic_block``."""
    M = np.empty((rows.shape[1], rows.shape[1]))
    M[:3] = rows
    M[3:, :3] = rows[:, 3:].T
    M[3:, 3:] = elastic_block
    return M


def mass_matrix(inertia: Inertia, M_ff: np.ndarray, theta: float, q: np.ndarray) -> np.ndarray:
    """Eq. 12, left: the configuration-dependent mass matrix."""
    return assemble_symmetric(mass_rows(inertia, theta, q), M_ff)


@kernel
def _gyroscopic_from(I0, S1, I03, S3, theta, dtheta, q, dq, S1q, S2q, c, k):
    """Eq. 12, right: Q_v, and -dQ_v/dQdot where it changes with the state (its frame rows and
    the elastic rows' theta column), with the shape products S1 q and S2 q given."""
    cos, sin = np.cos(theta), np.sin(theta)
    spin = I03 + S2q  # B^T M_t (x0 + u)
    S1dq, S3dq = S1 @ dq, S3 @ dq
    centre = _turn(cos, sin, I0 + c * S1q)  # A (I0 + c S1 q)
    coriolis = _turn(-sin, cos, S1dq)  # A_theta S1 dq
    n = q.size
    Qv = np.empty(3 + n)
    Qv[0] = dtheta**2 * centre[0] - k * 2 * dtheta * coriolis[0]
    Qv[1] = dtheta**2 * centre[1] - k * 2 * dtheta * coriolis[1]
    Qv[2] = -k * 2 * dtheta * (dq @ spin)
    Qv[3:] = c * dtheta**2 * spin + k * 2 * dtheta * S3dq
    rows = np.zeros((3, 3 + n))
    rows[0, 2] = -(2 * dtheta * centre[0] - k * 2 * coriolis[0])
    rows[1, 2] = -(2 * dtheta * centre[1] - k * 2 * coriolis[1])
    w = k * 2 * dtheta
    _turn_rows(-w * sin, w * cos, S1, rows[:2, 3:])  # 2 k theta_dot A_theta S1
    rows[2, 3:] = w * spin
    rows[2, 2] = k * 2 * (dq @ spin)
    theta_column = -(c * 2 * dtheta * spin + k * 2 * S3dq)
    return Qv, rows, theta_column


@kernel
def _gyroscopic(mass, I0, S1, I02, I03, I04, S2, S3, theta, dtheta, q, dq, c, k):
    return _gyroscopic_from(I0, S1, I03, S3, theta, dtheta, q, dq, S1 @ q, S2 @ q, c, k)


def quadratic_velocity(inertia: Inertia, theta: float, dtheta: float, q: np.ndarray, dq: np.ndarray,
                       centrifugal: bool = True, coriolis: bool = True) -> np.ndarray:
    """Eq. 12, right: centrifugal (theta_dot^2) and Coriolis (theta_dot q_dot) terms Q_v.

    The switches drop the terms that couple the spin with the deformation; the rigid
    body's own centrifugal force theta_dot^2 A I0 always stays."""
    return _gyroscopic(*inertia.arrays, float(theta), float(dtheta), q, dq, float(centrifugal), float(coriolis))[0]


def velocity_jacobian_border(inertia: Inertia, theta: float, dtheta: float, q: np.ndarray, dq: np.ndarray,
                             centrifugal: bool = True, coriolis: bool = True):
    """-dQ_v/dQdot where it changes with the state: the frame rows (3 x (3+n)) and the
    elastic rows' theta column (n,); the elastic block is -2 theta_dot S3 (coriolis)."""
    return _gyroscopic(*inertia.arrays, float(theta), float(dtheta), q, dq, float(centrifugal), float(coriolis))[1:]


def velocity_jacobian(inertia: Inertia, theta: float, dtheta: float, q: np.ndarray, dq: np.ndarray,
                      centrifugal: bool = True, coriolis: bool = True) -> np.ndarray:
    """-dQ_v/dQdot: the gyroscopic matrix, for Newton's iteration matrix."""
    rows, theta_column = velocity_jacobian_border(inertia, theta, dtheta, q, dq, centrifugal, coriolis)
    D = np.zeros((rows.shape[1], rows.shape[1]))
    D[:3] = rows
    D[3:, 2] = theta_column
    D[3:, 3:] = -float(coriolis) * 2 * dtheta * inertia.S3
    return D


@kernel
def point_jacobian(theta: float, p: np.ndarray, N_p: np.ndarray) -> np.ndarray:
    """d r_P / dQ for a material point at body-frame position p = p0 + N_p q (Eq. 9)."""
    c, s = np.cos(theta), np.sin(theta)
    J = np.zeros((2, 3 + N_p.shape[1]))
    J[0, 0] = J[1, 1] = 1.0
    J[:, 2] = _turn(-s, c, p)
    _turn_rows(c, s, N_p, J[:, 3:])
    return J


@kernel
def _generalized_force(mass, I0, S1, I02, I03, I04, S2, S3, theta, q, points, shapes, forces, torque, g):
    """Q_e of Eq. 12 at (theta, q): inertial point forces ``forces`` (k x 2, N) at body points
    p0 + N q (``points`` k x 2, ``shapes`` k x 2 x n), a torque (N m), gravity ``g`` (m/s^2)."""
    c, s = np.cos(theta), np.sin(theta)
    F = np.zeros(3 + q.size)
    for i in range(points.shape[0]):  # point_jacobian(theta, p, N)^T f, without forming it
        f = forces[i]
        p = points[i] + shapes[i] @ q
        body_f = _turn(c, -s, f)  # A^T f
        F[0] += f[0]
        F[1] += f[1]
        F[2] += (-s * p[0] - c * p[1]) * f[0] + (c * p[0] - s * p[1]) * f[1]
        F[3:] += body_f @ shapes[i]
    F[2] += torque
    if g[0] != 0.0 or g[1] != 0.0:  # virtual work of rho g over the body
        F[:2] += mass * g
        F[2] += g @ _turn(-s, c, I0 + S1 @ q)
        F[3:] += _turn(c, -s, g) @ S1
    return F


@kernel
def _newton_terms(mass, I0, S1, I02, I03, I04, S2, S3, M_ff, K_ff, C_ff, K_spin, floating, c, k,
                  theta, q, Q, dQ, ddQ, coupling, Q_e, c_a, c_v):
    """Residual r = M Qdd + K Q - Q_v - Q_e of Eq. 12/15 and the frame border of Newton's
    matrix c_a M + c_v D + K, with the mass matrix and kinematics at (theta, q) (the state's,
    or the initial frame's for the linear model). With ``coupling`` (size n, floating IBS,
    Eq. 14) it stands for the elastic force M_ff q_f'' + C_ff q_f' + K_ff q_f. An empty
    C_ff or K_spin leaves that term out."""
    n = q.size
    S1q, S2q = S1 @ q, S2 @ q  # shared by the mass rows and, floating (q is Q[3:]), Q_v
    rows = _mass_rows_from(mass, I0, S1, I02, I03, I04, S3, theta, q, S1q, S2q)
    coupling_rows = np.ascontiguousarray(rows[:, 3:])  # M_R,f and M_theta,f
    r = np.empty(3 + n)
    r[:3] = rows @ ddQ
    r[3:] = coupling_rows.T @ ddQ[:3]
    J_rows = c_a * rows
    J_column = c_a * coupling_rows.T.copy()
    if floating:
        Qv, d_rows, d_column = _gyroscopic_from(I0, S1, I03, S3, theta, dQ[2], q, dQ[3:], S1q, S2q, c, k)
        r -= Qv
        J_rows += c_v * d_rows
        J_column[:, 2] += c_v * d_column
    if coupling.size:
        r[3:] += coupling
    else:
        r[3:] += M_ff @ ddQ[3:] + K_ff @ Q[3:]
        if C_ff.size:
            r[3:] += C_ff @ dQ[3:]
    if K_spin.size:  # axial pre-stress of the spin (not in Eq. 12)
        r[3:] += dQ[2] ** 2 * (K_spin @ Q[3:])
        J_column[:, 2] += c_v * 2 * dQ[2] * (K_spin @ Q[3:])
    r -= Q_e
    return r, J_rows[:, :3].copy(), J_rows[:, 3:].copy(), J_column


@kernel
def velocity_acceleration(theta, dtheta, p, N_dq):
    """The part of a material point's acceleration that the velocities make, its acceleration at
    Qdd = 0: centripetal -theta_dot^2 A p and Coriolis 2 theta_dot A_theta N q_dot (m/s^2)."""
    c, s = np.cos(theta), np.sin(theta)
    return -dtheta**2 * _turn(c, s, p) + 2 * dtheta * _turn(-s, c, N_dq)


@kernel
def point_kinematics(theta, dtheta, ddtheta, R, dR, ddR, p, N_p, dq, ddq):
    """Inertial position, velocity, acceleration of a material point (m, m/s, m/s^2)."""
    A, A_t = rotation(theta), rotation_derivative(theta)
    N_dq = N_p @ dq
    r = R + A @ p
    v = dR + dtheta * A_t @ p + A @ N_dq
    a = ddR + ddtheta * A_t @ p + A @ (N_p @ ddq) + velocity_acceleration(theta, dtheta, p, N_dq)
    return r, v, a


@kernel
def momentum_rate(Q_e, Q):
    """d/dt [p, J] from the generalized external force Q_e: the sum of forces, and the moment
    about the inertial origin R x F + F_theta."""
    return np.array([Q_e[0], Q_e[1], Q[0] * Q_e[1] - Q[1] * Q_e[0] + Q_e[2]])


@kernel
def _momentum_matrix(M, I0, S1, Q):
    R = Q[:2]
    c = _turn(np.cos(Q[2]), np.sin(Q[2]), I0 + S1 @ Q[3:])  # m * (centre of mass - frame origin)
    Pi = np.zeros((3, M.shape[1]))
    Pi[:2] = M[:2]
    Pi[2] = R[0] * M[1] - R[1] * M[0]
    Pi[2, 0] -= c[1]
    Pi[2, 1] += c[0]
    Pi[2, 2:] += M[2, 2:]
    return Pi


def momentum_matrix(M: np.ndarray, inertia: Inertia, Q: np.ndarray) -> np.ndarray:
    """Pi (3 x n): [linear momentum (N s); angular momentum about the inertial origin (N m s)]
    = Pi Qdot, i.e. p = M_R. Qdot and J = R x p + (A m1) x Rdot + M_theta. Qdot.
    ``M``: the mass matrix or just its frame rows (mass_rows)."""
    return _momentum_matrix(M, inertia.I0, inertia.S1, Q)


@kernel
def energies_momenta(mass, I0, S1, I02, I03, I04, S2, S3, M_ff, K_ff, g, rows0, Qs, dQs):
    """Per state (rows of Qs, dQs): kinetic energy, potential energy (strain + gravity) (J),
    linear momentum (2, N s) and angular momentum about the inertial origin (N m s). The mass
    rows are the state's, or ``rows0`` where given (the linear model's initial frame)."""
    out = np.empty((Qs.shape[0], 5))
    for i in range(Qs.shape[0]):
        Q, dQ = Qs[i], dQs[i]
        q, dq = Q[3:], dQ[3:]
        rows = _mass_rows(mass, I0, S1, I02, I03, I04, S2, S3, Q[2], q) if rows0.size == 0 else rows0
        height = mass * Q[:2] + rotation(Q[2]) @ (I0 + S1 @ q)
        out[i, 0] = 0.5 * (dQ[:3] @ (rows @ dQ) + dq @ (np.ascontiguousarray(rows[:, 3:]).T @ dQ[:3] + M_ff @ dq))
        out[i, 1] = 0.5 * (q @ K_ff) @ q - g @ height
        out[i, 2:] = _momentum_matrix(rows, I0, S1, Q) @ dQ
    return out


@kernel
def point_kinematics_series(p0, N_p, Qs, dQs, ddQs):
    """point_kinematics of the material point p0 + N_p q at each state (rows): (3, rows, 2)."""
    out = np.empty((3, Qs.shape[0], 2))
    for i in range(Qs.shape[0]):
        Q, dQ, ddQ = Qs[i], dQs[i], ddQs[i]
        out[0, i], out[1, i], out[2, i] = point_kinematics(Q[2], dQ[2], ddQ[2], Q[:2], dQ[:2], ddQ[:2],
                                                           p0 + N_p @ Q[3:], N_p, dQ[3:], ddQ[3:])
    return out
