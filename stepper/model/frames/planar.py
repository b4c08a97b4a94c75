"""Planar floating frame of reference (paper section 2): mass matrix and quadratic velocity
vector of Eq. 12 for one flexible body with coordinates Q = [R_x, R_y, theta, q_f].

Pure functions of the inertia data (stepper.io.body_file.Inertia) and the state. The formulas
are compiled kernels (stepper.runtime.compiled) over the inertia arrays ``Inertia.arrays`` =
(mass, I0, S1, I02, I03, I04, S2, S3); the functions taking an ``Inertia`` unpack it.
"""
import numpy as np

from stepper.io.body_file import Inertia
from stepper.runtime.compiled import kernel
from stepper.runtime.dense import matvec, vecmat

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
def _rotate(c, s, x, y):
    """A (x, y) for A = [[c, -s], [s, c]], as two scalars: A_theta v is _rotate(-s, c, ...) and
    A^T v is _rotate(c, -s, ...) (Eq. 9). A 2 x 2 product through BLAS, or a fresh 2-vector,
    costs more than this arithmetic."""
    return c * x - s * y, s * x + c * y


@kernel
def _turn(c, s, v):
    """A v as a 2-vector (_rotate)."""
    out = np.empty(2)
    out[0], out[1] = _rotate(c, s, v[0], v[1])
    return out


@kernel
def _turn_rows(c, s, M, out):
    """out = A M for a 2 x n matrix M (shape rows: A S1, A N_p), column by column (_rotate);
    written in place (a view of the rows it belongs to), as a fresh array costs more here."""
    for j in range(M.shape[1]):
        out[0, j], out[1, j] = _rotate(c, s, M[0, j], M[1, j])


@kernel
def _frame_block_into(M, mass, I0, I02, I03, theta, q, S1q, S2q):
    """The mass matrix's block over (R, theta) (Eq. 12) into M (3 x 3), from the shape products
    S1 q, S2 q."""
    c, s = np.cos(theta), np.sin(theta)
    m0, m1 = _rotate(-s, c, I0[0] + S1q[0], I0[1] + S1q[1])  # A_theta (I0 + S1 q)
    M[0, 0] = M[1, 1] = mass
    M[0, 1] = M[1, 0] = 0.0
    M[0, 2] = M[2, 0] = m0
    M[1, 2] = M[2, 1] = m1
    M[2, 2] = I02 + 2 * (I03 @ q) + q @ S2q


@kernel
def _mass_rows_into(rows, mass, I0, S1, I02, I03, I04, S3, theta, q, S1q, S2q):
    """_mass_rows into ``rows`` (3 x (3+n)), with the shape products S1 q and S2 q given (shared
    with _gyroscopic_into)."""
    c, s = np.cos(theta), np.sin(theta)
    _frame_block_into(rows[:, :3], mass, I0, I02, I03, theta, q, S1q, S2q)
    _turn_rows(c, s, S1, rows[:2, 3:])
    vecmat(q, S3, rows[2, 3:])
    for j in range(q.size):
        rows[2, 3 + j] += I04[j]


@kernel
def _mass_rows(mass, I0, S1, I02, I03, I04, S2, S3, theta, q):
    rows = np.empty((3, 3 + q.size))
    _mass_rows_into(rows, mass, I0, S1, I02, I03, I04, S3, theta, q, S1 @ q, S2 @ q)
    return rows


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
def _gyroscopic_into(Qv, rows, theta_column, spin, S3dq, I0, S1, I03, S3, theta, dtheta, q, dq, S1q, S2q, c, k):
    """Eq. 12, right: Q_v (3+n) into Qv, and -dQ_v/dQdot where it changes with the state, its
    frame rows (3 x (3+n)) and the elastic rows' theta column (n), with the shape products
    S1 q and S2 q given; ``spin``, ``S3dq``: workspace (n)."""
    cos, sin = np.cos(theta), np.sin(theta)
    n = q.size
    for i in range(n):
        spin[i] = I03[i] + S2q[i]  # B^T M_t (x0 + u)
    matvec(S3, dq, S3dq)
    S1dq0, S1dq1 = S1[0] @ dq, S1[1] @ dq
    centre0, centre1 = _rotate(cos, sin, I0[0] + c * S1q[0], I0[1] + c * S1q[1])  # A (I0 + c S1 q)
    coriolis0, coriolis1 = _rotate(-sin, cos, S1dq0, S1dq1)  # A_theta S1 dq
    dq_spin = dq @ spin
    Qv[0] = dtheta**2 * centre0 - k * 2 * dtheta * coriolis0
    Qv[1] = dtheta**2 * centre1 - k * 2 * dtheta * coriolis1
    Qv[2] = -k * 2 * dtheta * dq_spin
    w = k * 2 * dtheta
    for i in range(n):
        Qv[3 + i] = c * dtheta**2 * spin[i] + w * S3dq[i]
        theta_column[i] = -(c * 2 * dtheta * spin[i] + k * 2 * S3dq[i])
        rows[2, 3 + i] = w * spin[i]
    rows[:, :3] = 0.0
    rows[0, 2] = -(2 * dtheta * centre0 - k * 2 * coriolis0)
    rows[1, 2] = -(2 * dtheta * centre1 - k * 2 * coriolis1)
    rows[2, 2] = k * 2 * dq_spin
    _turn_rows(-w * sin, w * cos, S1, rows[:2, 3:])  # 2 k theta_dot A_theta S1


@kernel
def _gyroscopic(mass, I0, S1, I02, I03, I04, S2, S3, theta, dtheta, q, dq, c, k):
    n = q.size
    Qv, rows, theta_column = np.empty(3 + n), np.empty((3, 3 + n)), np.empty(n)
    _gyroscopic_into(Qv, rows, theta_column, np.empty(n), np.empty(n), I0, S1, I03, S3, theta, dtheta, q, dq,
                     S1 @ q, S2 @ q, c, k)
    return Qv, rows, theta_column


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
def _generalized_force_into(F, mass, I0, S1, theta, q, points, shapes, forces, torque, g):
    """Q_e of Eq. 12 at (theta, q) into F (3+n): inertial point forces ``forces`` (k x 2, N) at
    body points p0 + N q (``points`` k x 2, ``shapes`` k x 2 x n), a torque (N m), gravity ``g``
    (m/s^2)."""
    c, s = np.cos(theta), np.sin(theta)
    F[:] = 0.0
    n = q.size
    for i in range(points.shape[0]):  # the point's Jacobian (Eq. 9, bodies.point_position_jacobian)^T f, unformed
        f0, f1 = forces[i, 0], forces[i, 1]
        a0, a1 = _rotate(-s, c, points[i, 0] + shapes[i, 0] @ q, points[i, 1] + shapes[i, 1] @ q)  # A_theta p
        b0, b1 = _rotate(c, -s, f0, f1)  # A^T f
        F[0] += f0
        F[1] += f1
        F[2] += a0 * f0 + a1 * f1
        for j in range(n):
            F[3 + j] += b0 * shapes[i, 0, j] + b1 * shapes[i, 1, j]
    F[2] += torque
    if g[0] != 0.0 or g[1] != 0.0:  # virtual work of rho g over the body
        F[0] += mass * g[0]
        F[1] += mass * g[1]
        a0, a1 = _rotate(-s, c, I0[0] + S1[0] @ q, I0[1] + S1[1] @ q)  # A_theta (I0 + S1 q)
        F[2] += g[0] * a0 + g[1] * a1
        h0, h1 = _rotate(c, -s, g[0], g[1])  # A^T g
        for j in range(n):
            F[3 + j] += h0 * S1[0, j] + h1 * S1[1, j]


@kernel
def _generalized_force(mass, I0, S1, I02, I03, I04, S2, S3, theta, q, points, shapes, forces, torque, g):
    F = np.empty(3 + q.size)
    _generalized_force_into(F, mass, I0, S1, theta, q, points, shapes, forces, torque, g)
    return F


@kernel
def newton_work_size(n):
    """Doubles of workspace _newton_terms_into takes for n elastic coordinates."""
    return 12 * n + 23


@kernel
def _newton_terms_into(r, J_bb, J_be, J_eb, work, mass, I0, S1, I02, I03, I04, S2, S3, M_ff, K_ff, C_ff,
                       geometric, weights, weight_rates, products, floating, c, k, theta, q, Q, dQ, ddQ, coupling, Q_e,
                       c_a, c_v):
    """Residual r = M Qdd + K Q - Q_v - Q_e of Eq. 12/15 and the frame border of Newton's
    matrix c_a M + c_v D + K, into r (3+n), J_bb (3 x 3), J_be (3 x n) and J_eb (n x 3), with
    the mass matrix and kinematics at (theta, q) (the state's, or the initial frame's for the
    linear model). With ``coupling`` (size n, floating IBS, Eq. 14) it stands for the elastic
    force M_ff q_f'' + C_ff q_f' + K_ff q_f. An empty C_ff leaves damping out. Geometric
    stiffening (stepper.model.load_cases, not in Eq. 12): K_G(c) q = sum_i c_i K_G,i q for the cases
    stacked in ``geometric`` (cases n x n), c in ``weights`` and dc/d(R, theta) in
    ``weight_rates`` (cases x 3), all K_G,i q in one product into ``products`` (cases n); none
    if ``weights`` is empty. ``work``: newton_work_size(n) doubles."""
    n = q.size
    S1q, S2q, Qv, theta_column = work[:2], work[2:2 + n], work[2 + n:5 + 2 * n], work[5 + 2 * n:5 + 3 * n]
    spin, S3dq, temporary = work[5 + 3 * n:5 + 4 * n], work[5 + 4 * n:5 + 5 * n], work[5 + 5 * n:5 + 6 * n]
    rows = work[5 + 6 * n:14 + 9 * n].reshape((3, 3 + n))
    d_rows = work[14 + 9 * n:23 + 12 * n].reshape((3, 3 + n))
    matvec(S1, q, S1q)  # shared by the mass rows and, floating (q is Q[3:]), Q_v
    matvec(S2, q, S2q)
    _mass_rows_into(rows, mass, I0, S1, I02, I03, I04, S3, theta, q, S1q, S2q)
    for i in range(3):
        r[i] = rows[i] @ ddQ
        for j in range(3):
            J_bb[i, j] = c_a * rows[i, j]
        for j in range(n):
            J_be[i, j] = c_a * rows[i, 3 + j]
    for j in range(n):  # the elastic rows' frame part: M_R,f^T and M_theta,f^T
        r[3 + j] = rows[0, 3 + j] * ddQ[0] + rows[1, 3 + j] * ddQ[1] + rows[2, 3 + j] * ddQ[2]
        for i in range(3):
            J_eb[j, i] = c_a * rows[i, 3 + j]
    if floating:
        _gyroscopic_into(Qv, d_rows, theta_column, spin, S3dq, I0, S1, I03, S3, theta, dQ[2], q, dQ[3:], S1q, S2q,
                         c, k)
        for i in range(3 + n):
            r[i] -= Qv[i]
        for i in range(3):
            for j in range(3):
                J_bb[i, j] += c_v * d_rows[i, j]
            for j in range(n):
                J_be[i, j] += c_v * d_rows[i, 3 + j]
        for j in range(n):
            J_eb[j, 2] += c_v * theta_column[j]
    if coupling.size:
        for j in range(n):
            r[3 + j] += coupling[j]
    else:
        matvec(M_ff, ddQ[3:], temporary)
        for j in range(n):
            r[3 + j] += temporary[j]
        matvec(K_ff, Q[3:], temporary)
        for j in range(n):
            r[3 + j] += temporary[j]
        if C_ff.size:
            matvec(C_ff, dQ[3:], temporary)
            for j in range(n):
                r[3 + j] += temporary[j]
    if weights.size:  # the pre-stress of the loads of the moment, the columns of its coefficients' frame terms
        matvec(geometric, Q[3:], products)
        for i in range(weights.size):
            for j in range(n):
                g = products[i * n + j]
                r[3 + j] += weights[i] * g
                for m in range(3):
                    J_eb[j, m] += weight_rates[i, m] * g
    for i in range(3 + n):
        r[i] -= Q_e[i]


@kernel
def _newton_terms(mass, I0, S1, I02, I03, I04, S2, S3, M_ff, K_ff, C_ff, geometric, weights, weight_rates, floating,
                  c, k, theta, q, Q, dQ, ddQ, coupling, Q_e, c_a, c_v):
    n = q.size
    r, J_bb, J_be, J_eb = np.empty(3 + n), np.empty((3, 3)), np.empty((3, n)), np.empty((n, 3))
    _newton_terms_into(r, J_bb, J_be, J_eb, np.empty(newton_work_size(n)), mass, I0, S1, I02, I03, I04, S2, S3,
                       M_ff, K_ff, C_ff, geometric, weights, weight_rates, np.empty(geometric.shape[0]), floating,
                       c, k, theta, q, Q, dQ, ddQ, coupling, Q_e, c_a, c_v)
    return r, J_bb, J_be, J_eb


@kernel
def _velocity_acceleration(c, s, dtheta, p0, p1, n0, n1):
    """velocity_acceleration in scalars: (cos, sin) of the angle, p and N q_dot by component."""
    A_p0, A_p1 = _rotate(c, s, p0, p1)
    At_n0, At_n1 = _rotate(-s, c, n0, n1)  # A_theta N q_dot
    return -dtheta**2 * A_p0 + 2 * dtheta * At_n0, -dtheta**2 * A_p1 + 2 * dtheta * At_n1


@kernel
def velocity_acceleration(theta, dtheta, p, N_dq):
    """The part of a material point's acceleration that the velocities make, its acceleration at
    Qdd = 0: centripetal -theta_dot^2 A p and Coriolis 2 theta_dot A_theta N q_dot (m/s^2)."""
    out = np.empty(2)
    out[0], out[1] = _velocity_acceleration(np.cos(theta), np.sin(theta), dtheta, p[0], p[1], N_dq[0], N_dq[1])
    return out


@kernel
def _point_kinematics_into(theta, dtheta, ddtheta, R, dR, ddR, p, N_p, dq, ddq, out):
    """point_kinematics into out (3 x 2): rows position, velocity, acceleration."""
    c, s = np.cos(theta), np.sin(theta)
    n0, n1 = N_p[0] @ dq, N_p[1] @ dq  # N q_dot
    m0, m1 = N_p[0] @ ddq, N_p[1] @ ddq  # N q_ddot
    a0, a1 = _velocity_acceleration(c, s, dtheta, p[0], p[1], n0, n1)
    A_p, At_p = _rotate(c, s, p[0], p[1]), _rotate(-s, c, p[0], p[1])  # A p, A_theta p
    A_n, A_m = _rotate(c, s, n0, n1), _rotate(c, s, m0, m1)
    for i in range(2):
        out[0, i] = R[i] + A_p[i]
        out[1, i] = dR[i] + dtheta * At_p[i] + A_n[i]
        out[2, i] = ddR[i] + ddtheta * At_p[i] + A_m[i] + (a0 if i == 0 else a1)


@kernel
def point_kinematics(theta, dtheta, ddtheta, R, dR, ddR, p, N_p, dq, ddq):
    """Inertial position, velocity, acceleration of a material point (m, m/s, m/s^2)."""
    out = np.empty((3, 2))
    _point_kinematics_into(theta, dtheta, ddtheta, R, dR, ddR, p, N_p, dq, ddq, out)
    return out[0], out[1], out[2]


@kernel
def mean_angular_velocity(mass, I0, S1, I02, I03, I04, S2, S3, theta, q, dQ):
    """The body's mean angular velocity H_c / I_c (rad/s, Tisserand's): its angular momentum about
    its centre of mass over its moment of inertia there, at (theta, q) and the velocities dQ, from
    Eq. 12's frame rows (momentum M_R. dQ, angular momentum about the frame origin M_theta. dQ)
    without forming them. The frame's own rate theta_dot follows the body point or tangent the
    frame is fixed to, with its vibration."""
    c, s = np.cos(theta), np.sin(theta)
    w, dq = dQ[2], dQ[3:]
    r0, r1 = I0[0] + S1[0] @ q, I0[1] + S1[1] @ q  # first moment in the body frame
    m0, m1 = _rotate(-s, c, r0, r1)  # A_theta (I0 + S1 q)
    a0, a1 = _rotate(c, s, S1[0] @ dq, S1[1] @ dq)  # A S1 q_dot
    p0, p1 = mass * dQ[0] + m0 * w + a0, mass * dQ[1] + m1 * w + a1
    inertia = I02 + 2 * (I03 @ q)
    h = m0 * dQ[0] + m1 * dQ[1] + I04 @ dq
    for i in range(q.size):
        inertia += q[i] * (S2[i] @ q)
        h += q[i] * (S3[i] @ dq)
    h += inertia * w
    d0, d1 = _rotate(c, s, r0 / mass, r1 / mass)  # centre of mass - frame origin
    return (h - (d0 * p1 - d1 * p0)) / (inertia - mass * (d0**2 + d1**2))


@kernel
def momentum_rate_into(Q_e, Q, out):
    """d/dt [p, J] from the generalized external force Q_e, into out (3): the sum of forces, and
    the moment about the inertial origin R x F + F_theta."""
    out[0], out[1], out[2] = Q_e[0], Q_e[1], Q[0] * Q_e[1] - Q[1] * Q_e[0] + Q_e[2]


@kernel
def momentum_rate(Q_e, Q):
    out = np.empty(3)
    momentum_rate_into(Q_e, Q, out)
    return out


@kernel
def _momentum_matrix_into(Pi, M, I0, S1, Q):
    """Pi (3 x n) into Pi, from the mass rows M (see momentum_matrix)."""
    # m * (centre of mass - frame origin)
    c0, c1 = _rotate(np.cos(Q[2]), np.sin(Q[2]), I0[0] + S1[0] @ Q[3:], I0[1] + S1[1] @ Q[3:])
    for j in range(M.shape[1]):
        Pi[0, j], Pi[1, j] = M[0, j], M[1, j]
        Pi[2, j] = Q[0] * M[1, j] - Q[1] * M[0, j]
        if j >= 2:
            Pi[2, j] += M[2, j]
    Pi[2, 0] -= c1
    Pi[2, 1] += c0


@kernel
def _momentum_matrix(M, I0, S1, Q):
    Pi = np.empty((3, M.shape[1]))
    _momentum_matrix_into(Pi, M, I0, S1, Q)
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
    n = Qs.shape[1] - 3
    out = np.empty((Qs.shape[0], 5))
    S1q, S2q, elastic = np.empty(2), np.empty(n), np.empty(n)
    rows, Pi = np.empty((3, 3 + n)), np.empty((3, 3 + n))
    if rows0.size:
        rows[:] = rows0
    for i in range(Qs.shape[0]):
        Q, dQ = Qs[i], dQs[i]
        q, dq = Q[3:], dQ[3:]
        matvec(S1, q, S1q)
        if rows0.size == 0:
            matvec(S2, q, S2q)
            _mass_rows_into(rows, mass, I0, S1, I02, I03, I04, S3, Q[2], q, S1q, S2q)
        h0, h1 = _rotate(np.cos(Q[2]), np.sin(Q[2]), I0[0] + S1q[0], I0[1] + S1q[1])
        height = g[0] * (mass * Q[0] + h0) + g[1] * (mass * Q[1] + h1)
        matvec(M_ff, dq, elastic)
        for j in range(n):  # M_R,f^T and M_theta,f^T times the frame rates, plus M_ff q_dot
            elastic[j] += rows[0, 3 + j] * dQ[0] + rows[1, 3 + j] * dQ[1] + rows[2, 3 + j] * dQ[2]
        out[i, 0] = 0.5 * (dQ[0] * (rows[0] @ dQ) + dQ[1] * (rows[1] @ dQ) + dQ[2] * (rows[2] @ dQ) + dq @ elastic)
        vecmat(q, K_ff, elastic)
        out[i, 1] = 0.5 * (elastic @ q) - height
        _momentum_matrix_into(Pi, rows, I0, S1, Q)
        out[i, 2], out[i, 3], out[i, 4] = Pi[0] @ dQ, Pi[1] @ dQ, Pi[2] @ dQ
    return out


@kernel
def point_kinematics_series(p0, N_p, Qs, dQs, ddQs):
    """point_kinematics of the material point p0 + N_p q at each state (rows): (3, rows, 2)."""
    out, p, state = np.empty((3, Qs.shape[0], 2)), np.empty(2), np.empty((3, 2))
    for i in range(Qs.shape[0]):
        Q, dQ, ddQ = Qs[i], dQs[i], ddQs[i]
        p[0], p[1] = p0[0] + N_p[0] @ Q[3:], p0[1] + N_p[1] @ Q[3:]
        _point_kinematics_into(Q[2], dQ[2], ddQ[2], Q[:2], dQ[:2], ddQ[:2], p, N_p, dQ[3:], ddQ[3:], state)
        out[:, i] = state
    return out
