"""Geometric stiffening by load cases in space (issue 23; the planar side: stepper.model.load_cases):
the coefficients c of the spatial cases, K_G(t) = sum_i c_i(t) K_G,i with the stack of a body
file that serves spatial kinematics (``Body.geometric_stiffness(name, "spatial")``). The cases,
in the body frame (origin the frame's, reference geometry), in the canonical order
(stepper.io.load_case_layout.canonical_cases(p, spatial=True)):

- ``translation`` x, y, z: the d'Alembert field -rho e_i of a unit acceleration of the frame;
- ``angular_acceleration`` about x, y, z: the field -rho e_a x r;
- ``angular_velocity_squared``, the six products omega_a omega_b (Voigt xx, yy, zz, yz, xz, xy):
  the centrifugal field rho (|omega|^2 I - omega omega^T) r is sum_k (omega_a omega_b)_k times
  case k's field (irf_gen.load_cases.angular_velocity_squared);
- ``point_force`` x, y, z at each attachment point: a unit force there.

The coefficients are those of inertia relief, as in the plane. The forces f_p on the attachment
points (applied loads and the joints' reactions, given in the inertial frame, turned into the
body frame by A^T) and the torque T on the body (applied torques and the joints' reaction
torques, inertial) give the body's mean rigid motion: its centre of mass r_c = I1 / m
accelerates at a_c = sum f_p / m, and with the inertia tensor I_c about r_c (the full tensor:
I_c = J - m (|r_c|^2 I - r_c r_c^T), J about the frame origin) the angular momentum balance about
r_c, I_c alpha + omega x I_c omega = sum (p - r_c) x f_p + A^T T, gives alpha. omega is the body's
mean angular velocity (body frame: H_c = I_c omega, the angular momentum about the centre of mass,
not the frame's rate, for the planar module's reasons: ``mean_angular_velocity_into``, from the
mass matrix's frame rows). The rigid field's acceleration at the
frame origin is a_o = a_c - alpha x r_c - omega x (omega x r_c), so

    c = [a_o (3), alpha (3), omega_a omega_b (6, Voigt), A^T f_p (3 per point)].

The sum of the cases' loads is then self-equilibrated with the torque: its resultant vanishes and
its moment about the origin is -A^T T (the torque acts where the reference conditions hold the
body), up to the sections' own omega x J_rot omega of a spatial beam, which no case carries and
its axial-force K_G would not see (tests/test_spatial_stiffening.py). So the stress does not
depend on the reference conditions. Gravity adds nothing (stepper.model.load_cases).
"""
import numpy as np

from stepper.io.load_case_layout import case_count
from stepper.model.frames.spatial import _cross_into, _dot, _turn_into  # the frame's 3-vector kernels
from stepper.runtime.compiled import kernel
from stepper.runtime.dense import matvec

INERTIAL = 12  # the spatial cases before the points': 3 translations, 3 angular accelerations, 6 products
VOIGT_A = np.array([0, 1, 2, 1, 0, 0])  # (a, b) of each product, stepper.io.load_case_layout.VOIGT
VOIGT_B = np.array([0, 1, 2, 2, 2, 1])
assert case_count(0, True) == INERTIAL
SPATIAL_WORK = 54  # doubles of spatial_coefficients_into's workspace
MEAN_WORK = 30  # and of mean_angular_velocity_into's
STATE_WORK = MEAN_WORK + SPATIAL_WORK + 3  # and of state_coefficients_into's


@kernel
def _inverse3(M, out):
    """out = M^-1 of a 3 x 3 matrix (its adjugate over its determinant)."""
    for i in range(3):
        for j in range(3):
            a, b = (j + 1) % 3, (j + 2) % 3
            d, e = (i + 1) % 3, (i + 2) % 3
            out[i, j] = M[a, d] * M[b, e] - M[a, e] * M[b, d]  # cofactor of M[j, i]
    det = M[0, 0] * out[0, 0] + M[0, 1] * out[1, 0] + M[0, 2] * out[2, 0]
    for i in range(3):
        for j in range(3):
            out[i, j] /= det


@kernel
def _central_inertia_into(Ic, J, mass, r):
    """I_c = J - m (|r|^2 I - r r^T): the inertia tensor about the centre of mass r from J about the origin."""
    r2 = _dot(r, r)
    for i in range(3):
        for j in range(3):
            Ic[i, j] = J[i, j] - mass * ((r2 if i == j else 0.0) - r[i] * r[j])


@kernel
def mean_angular_velocity_into(omega, d_omega, rows, A, mass, v, work):
    """The body's mean angular velocity (body frame, rad/s) into ``omega``: I_c^-1 H_c, with H_c its
    angular momentum about its centre of mass, from the frame rows [M_R.; M_w.] of its mass matrix
    at the state (``rows``, 6 x (6 + n): stepper.model.frames.spatial.mass_rows_into; M_Rw = -A c~
    gives the first moment c, M_ww the inertia tensor J about the frame origin) and the velocities
    v = [R', omega_frame, q']: H_c = M_w. v - r_c x A^T M_R. v, r_c = c / m. A rigid motion's is
    the frame's rate; the elastic rates add theirs (a frame fixed to a material point follows its
    vibration, the mean does not). Into ``d_omega`` (3 x (6 + n)) its derivatives over v at the
    configuration (the R' columns vanish). ``work``: MEAN_WORK doubles."""
    r, P, H, tmp = work[0:3], work[3:6], work[6:9], work[9:12]
    Ic, Ic_inv = work[12:21].reshape(3, 3), work[21:30].reshape(3, 3)
    r[0], r[1], r[2] = 0.0, 0.0, 0.0
    for a in range(3):  # c = A^T (-M_Rw) read off c~: c_x = c~[2, 1], c_y = c~[0, 2], c_z = c~[1, 0]
        r[0] -= A[a, 2] * rows[a, 4]
        r[1] -= A[a, 0] * rows[a, 5]
        r[2] -= A[a, 1] * rows[a, 3]
    for a in range(3):
        r[a] /= mass
        tmp[a] = _dot(rows[a], v)  # inertial momentum
        H[a] = _dot(rows[3 + a], v)
    _turn_into(A, tmp, P, True)
    _cross_into(r, P, tmp)
    for a in range(3):
        H[a] -= tmp[a]
    _central_inertia_into(Ic, rows[3:6, 3:6], mass, r)
    _inverse3(Ic, Ic_inv)
    _turn_into(Ic_inv, H, omega, False)
    for j in range(rows.shape[1]):  # I_c^-1 (M_w.[:, j] - r_c x A^T M_R.[:, j])
        for a in range(3):
            tmp[a] = A[0, a] * rows[0, j] + A[1, a] * rows[1, j] + A[2, a] * rows[2, j]
        _cross_into(r, tmp, P)
        for a in range(3):
            H[a] = rows[3 + a, j] - P[a]
        _turn_into(Ic_inv, H, tmp, False)
        for a in range(3):
            d_omega[a, j] = tmp[a]


@kernel
def spatial_coefficients_into(c, dc, A, omega, mass, I1, J, points, point_forces, torque, work):
    """The coefficients c (12 + 3p, canonical order) of a body of ``mass`` (kg), first moment
    ``I1`` (3, kg m) and inertia tensor ``J`` (3 x 3, kg m^2) about the frame origin (body frame;
    stepper.io.spatial_data.SpatialInertia, at the state or the reference), at orientation ``A``
    (3 x 3, body to inertial) and mean angular velocity ``omega`` (3, body frame, rad/s), loaded
    by the forces ``point_forces`` (p x 3, inertial, N) on its attachment points ``points``
    (p x 3, body frame, m) and by ``torque`` (3, inertial, N m), into c; and into dc (cases x 3)
    their derivatives over omega (A, the forces and the inertia held). ``work``: SPATIAL_WORK
    doubles (nothing is allocated)."""
    r, F, moment, tmp = work[0:3], work[3:6], work[6:9], work[9:12]
    f, alpha, H, col, out = work[12:15], work[15:18], work[18:21], work[21:24], work[24:27]
    Ic, Ic_inv, G = work[27:36].reshape(3, 3), work[36:45].reshape(3, 3), work[45:54].reshape(3, 3)
    _turn_into(A, torque, moment, True)  # A^T T
    for i in range(3):
        r[i] = I1[i] / mass
        F[i] = 0.0
    for p in range(point_forces.shape[0]):
        _turn_into(A, point_forces[p], f, True)
        for i in range(3):
            c[INERTIAL + 3 * p + i] = f[i]
            F[i] += f[i]
            tmp[i] = points[p, i] - r[i]
        _cross_into(tmp, f, alpha)
        for i in range(3):
            moment[i] += alpha[i]
    _central_inertia_into(Ic, J, mass, r)
    _turn_into(Ic, omega, H, False)  # I_c omega
    _cross_into(omega, H, tmp)
    for i in range(3):
        tmp[i] = moment[i] - tmp[i]
    _inverse3(Ic, Ic_inv)
    _turn_into(Ic_inv, tmp, alpha, False)
    w_r, w2 = _dot(omega, r), _dot(omega, omega)
    _cross_into(alpha, r, tmp)
    for i in range(3):  # a_o = a_c - alpha x r_c - (omega (omega . r_c) - r_c |omega|^2)
        c[i] = F[i] / mass - tmp[i] - (omega[i] * w_r - r[i] * w2)
        c[3 + i] = alpha[i]
    for k in range(6):
        c[6 + k] = omega[VOIGT_A[k]] * omega[VOIGT_B[k]]
    # derivatives over omega: d alpha = -I_c^-1 (omega~ I_c - (I_c omega)~), d(omega x (omega x r)) =
    # (omega . r) I + omega r^T - 2 r omega^T, d(alpha x r) = -r~ d alpha
    dc[:, :] = 0.0
    for k in range(3):
        for i in range(3):
            col[i] = Ic[i, k]
        _cross_into(omega, col, out)  # omega~ I_c e_k
        G[0, k], G[1, k], G[2, k] = out[0], out[1], out[2]
    G[0, 1] += H[2]  # - (I_c omega)~
    G[0, 2] -= H[1]
    G[1, 0] -= H[2]
    G[1, 2] += H[0]
    G[2, 0] += H[1]
    G[2, 1] -= H[0]
    for k in range(3):
        for i in range(3):
            dc[3 + i, k] = -(Ic_inv[i, 0] * G[0, k] + Ic_inv[i, 1] * G[1, k] + Ic_inv[i, 2] * G[2, k])
        for i in range(3):
            col[i] = dc[3 + i, k]
        _cross_into(col, r, out)  # d alpha x r
        for i in range(3):
            dc[i, k] = -out[i] - ((w_r if i == k else 0.0) + omega[i] * r[k] - 2.0 * r[i] * omega[k])
    for k in range(6):
        a, b = VOIGT_A[k], VOIGT_B[k]
        dc[6 + k, a] += omega[b]
        dc[6 + k, b] += omega[a]


@kernel
def state_coefficients_into(c, dc, omega, d_omega, rows, A, mass, v, points, point_forces, torque, work):
    """The coefficients c and dc of spatial_coefficients_into at a state: the body's mean angular
    velocity ``omega`` and its derivatives ``d_omega`` over v (mean_angular_velocity_into, from the
    frame rows of the mass matrix at the state, ``rows``), and the first moment and inertia tensor
    at the state from the same rows (the deformed body's: its centre of mass and I_c follow q).
    ``work``: STATE_WORK doubles."""
    mean, first = work[:MEAN_WORK], work[MEAN_WORK:MEAN_WORK + 3]
    mean_angular_velocity_into(omega, d_omega, rows, A, mass, v, mean)
    for a in range(3):  # mean_angular_velocity_into left r_c in its work's first 3
        first[a] = mass * mean[a]
    spatial_coefficients_into(c, dc, A, omega, mass, first, rows[3:6, 3:6], points, point_forces, torque,
                              work[MEAN_WORK + 3:])


@kernel
def weights_into(weights, rates, c, dc, d_omega, active, c_v):
    """The active cases' coefficients into ``weights`` and their derivatives over Newton's rotation
    unknowns into ``rates`` (active x 3): through the mean angular velocity's frame-rate columns,
    dc/domega d omega/d omega_frame c_v (omega_frame = v_int + c_v psi). A modified Newton: the
    dependence through the elastic rates, through the orientation in A^T f and through the loads
    (a joint's multipliers) is left out, as in the plane (stepper.model.load_cases)."""
    for i in range(active.size):
        case = int(active[i])
        weights[i] = c[case]
        for m in range(3):
            total = 0.0
            for k in range(3):
                total += dc[case, k] * d_omega[k, 3 + m]
            rates[i, m] = c_v * total


@kernel
def stiffening_terms_into(r_e, J_eb, geometric, weights, rates, q, products):
    """K_G(c) q = sum_i c_i K_G,i q added to the elastic rows' residual r_e (n), and its frame border:
    sum_i K_G,i q dc_i/dpsi into J_eb's rotation columns (J_eb: n x 6; ``rates``: weights_into's;
    empty: the residual only, a residual-only iteration's). ``geometric``: the active cases' K_G
    stacked (active n x n); ``products``: active n doubles (all K_G,i q in one product). The elastic
    block's K_G(c) is the caller's (it is frozen)."""
    n, border = q.size, rates.shape[0] > 0
    matvec(geometric, q, products)
    for i in range(weights.size):
        for j in range(n):
            g = products[i * n + j]
            r_e[j] += weights[i] * g
            if border:
                for m in range(3):
                    J_eb[j, 3 + m] += rates[i, m] * g


def mean_angular_velocity(rows, A, mass, v):
    """(omega, d_omega) of mean_angular_velocity_into, allocated."""
    omega, d_omega = np.empty(3), np.empty((3, rows.shape[1]))
    mean_angular_velocity_into(omega, d_omega, np.ascontiguousarray(rows, dtype=float),
                               np.ascontiguousarray(A, dtype=float), float(mass), np.asarray(v, float),
                               np.empty(MEAN_WORK))
    return omega, d_omega


def spatial_coefficients(A, omega, mass, I1, J, points, point_forces, torque):
    """(c, dc) of spatial_coefficients_into, allocated (for tests and Python callers)."""
    points = np.ascontiguousarray(np.reshape(points, (-1, 3)), dtype=float)
    c, dc = np.empty(INERTIAL + 3 * len(points)), np.empty((INERTIAL + 3 * len(points), 3))
    spatial_coefficients_into(c, dc, np.ascontiguousarray(A, dtype=float), np.asarray(omega, float), float(mass),
                              np.asarray(I1, float), np.ascontiguousarray(J, dtype=float), points,
                              np.ascontiguousarray(np.reshape(point_forces, (-1, 3)), dtype=float),
                              np.asarray(torque, float), np.empty(SPATIAL_WORK))
    return c, dc
