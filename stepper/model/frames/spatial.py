"""Spatial floating frame of reference (issue 23; design notes, sections 2, 7, 11): rotations,
and the inertia, load and kinematic terms of one flexible body whose frame turns in space.

Coordinates and rates. A material point is at r = R + A u, u = x0 + N q in the frame; R (3,
inertial) is the frame's origin, A its orientation, q (n) the elastic coordinates. The
generalised velocities are v = [R' (3, inertial), omega (3, body frame), q' (n)], with
A' = A omega~, and the accelerations v' = [R'', omega', q'']. A is kept as a unit quaternion
p = [p0, p1, p2, p3] (scalar first, Euler parameters) and updated on the Lie group: Newton and
Newmark see the incremental rotation vector psi of the step, A = A_n exp(psi~) with psi_n = 0,
so Newmark's vector rule (Eq. 19) on psi is the convected Lie-group Newmark (Simo & Vu-Quoc
1988, Cardona & Geradin 1989); after the step p_{n+1} = p_n exp(psi) (turn_quaternion_into).
A variation is dA = A (T(psi) dpsi)~, T the tangent operator of exp (tangent_into).

Body data (the "inertia arrays", in this order): mass m; I1 = int rho x0 (3); X0 = int rho x0
x0^T (3 x 3); S_bar = int rho N (3 x n); s[a, b] = int rho x0_a N_b (3 x 3 x n);
S[a, b] = int rho N_a^T N_b (3 x 3 x n x n, S[b, a] = S[a, b]^T); for beams J_rot (3 x 3), the
sections' rotary inertia, and C_rot (3 x n) its coupling with the sections' rotations
N_rot q (zero for solids); M_ff (the sum of S[a, a] plus the rotary block) beside them. A
section turns with the frame and its small rotation: its kinetic energy is
(omega + N_rot q')^T J_k (omega + N_rot q') / 2, kept constant in q (linear in the section).
From them, at q: E[a, b] = int rho u_a N_b = s[a, b] + S[b, a] q, c = int rho u = I1 + S_bar q,
U_ab = int rho u_a u_b = X0_ab + s[b, a].q + E[a, b].q, J = tr(U) I - U + J_rot (the inertia
tensor about the frame origin) and M_wf = int rho u~ N + C_rot, whose row a is
E[a+1, a+2] - E[a+2, a+1] + C_rot[a] (indices mod 3).

Mass matrix (T = v^T M v / 2 = sum over the particles of m_k |r_k'|^2 / 2 plus the sections'):
    M_RR = m I,   M_Rw = -A c~,   M_Rf = A S_bar,   M_ww = J,   M_wf,   M_ff.

Quadratic velocity vector h: the equations of motion read r = M v' + h + K q - Q_e = 0
(the sign of Q_v in Eq. 12 turned: h is on the left). For the particles D'Alembert's principle
gives h = sum_k m_k L_k^T (L_k' v) with r_k' = L_k v, L_k = [I, -A u_k~, A N_k], and
L_k' v = A (omega x (omega x u_k) + 2 omega x N_k q'); the sections add
omega x (J_rot omega + C_rot q') (Euler-Poincare: d/dt dT/domega + omega x dT/domega). Summed
with the invariants (w = N q', G_ab = int rho u_a w_b = E[a, b].q'):
    h_R = A [omega x (omega x c) + 2 omega x S_bar q']                    (centrifugal; Coriolis)
    h_w = omega x J omega                                                (gyroscopic)
        + 2 int rho u x (omega x w) + omega x C_rot q'
        = 2 tr(G) omega - 2 G^T omega + omega x C_rot q'                  (Coriolis; = J' omega + omega x M_wf q')
    h_f = sum_ab omega_a omega_b E[b, a] - |omega|^2 sum_a E[a, a]        (centrifugal: int rho N^T omega x (omega x u))
        - 2 sum_a omega_a (S[a+1, a+2] - S[a+2, a+1]) q'                  (Coriolis: 2 int rho N^T omega x w)
The switches ``c`` (centrifugal) and ``k`` (coriolis) mean what they mean in the planar
module (stepper.model.frames.planar): they drop the coupling of the spin with the deformation.
c weighs the deformation's part of c and J in h_R and h_w (the rigid body's omega x (omega x I1)
and omega x J0 omega, J0 = J(0), always stay) and all of h_f's centrifugal term; k weighs every
term linear in q'. Each term is tested against Lagrange's equations of an independent particle
model, differentiated numerically in a rotation-vector chart (tests/test_spatial_frame.py).

Newton (design notes section 7). With Newmark's v = v_int + c_v x, v' = a_int + c_a x over the
unknowns x = [R, psi, q], the derivative of r is c_a M + c_v dh/dv + (dr/dtheta) T(psi) + dr/dq,
dtheta the body-frame variation of A. newton_terms_into writes its frame border: all of it (the
mass matrix's configuration derivatives, the gyroscopic matrix and the loads' derivatives, the
tangent operator in the psi columns) except two terms of the omega rows' q columns that would
cost 9 n^2 more per call than the residual's 17 n^2 (products of S with q'' and q'):
d(M_wf q'')/dq, row a (S[a+1, a+2] q'' - S[a+2, a+1] q'')^T, of relative size
|q''| beta dt^2 / |u| against c_a M_wf, and the Coriolis row's
k (2 omega (sum_a S[a, a] q')^T - 2 sum_a omega_a (S[a, b] q')^T) (row b), |q'| beta dt / (gamma |u|)
against c_v k dh_w/dq'. Both are far below the frozen elastic block's own error (section 7);
the residual is exact, so the answer is. omitted_border_into adds them where they are not small (the
spatial step loop: always). elastic_block_into writes the elastic block exactly.
Workspaces are given (the ``_into`` functions allocate nothing).

Kernels compiled as the planar module's (stepper.runtime.compiled); SI units throughout.
"""
import math
from fractions import Fraction

import numpy as np

from stepper.runtime.compiled import kernel
from stepper.runtime.dense import matvec

# -- rotations -------------------------------------------------------------------------------------

# sin(phi/2)/phi has no cancellation: its series below 1e-2 rad only avoids 0/0 (the first term
# left out, phi^6 / 322560 relative, is below 1e-17 there).
HALF_SINC_SERIES_BELOW = 1e-2  # rad
# (phi - sin phi)/phi^3 and (1 - (phi/2) cot(phi/2))/phi^2 cancel: formed directly, their relative
# error is about 6 eps/phi^2 and 12 eps/phi^2 (1.3e-15 and 2.7e-15 at 1 rad, falling above); below
# 1 rad their Taylor series, summed to the terms below eps at 1 rad (9 and 11 terms), are exact to
# round-off. tests/test_spatial_frame.py checks both branches against mpmath.
SERIES_BELOW = 1.0  # rad
_C2_SERIES = np.array([(-1.0) ** k / math.factorial(2 * k + 3) for k in range(9)])  # of phi^(2k)
_BERNOULLI = ("1/6", "1/30", "1/42", "1/30", "5/66", "691/2730", "7/6", "3617/510", "43867/798", "174611/330",
              "854513/138")  # |B_2n|, n = 1 .. 11: 1 - x cot x = sum_n |B_2n| (2x)^(2n) / (2n)!
_C3_SERIES = np.array([float(Fraction(b) / math.factorial(2 * n)) for n, b in enumerate(_BERNOULLI, start=1)])


@kernel
def _horner(coefficients, x):
    total = 0.0
    for i in range(coefficients.size - 1, -1, -1):
        total = total * x + coefficients[i]
    return total


@kernel
def _norm3(v):
    return np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


@kernel
def _half_sinc(phi):
    """sin(phi/2) / phi."""
    if phi < HALF_SINC_SERIES_BELOW:
        x = phi * phi
        return 0.5 - x / 48.0 + x * x / 3840.0
    return np.sin(0.5 * phi) / phi


@kernel
def tangent_coefficients(phi):
    """(c1, c2) of T(psi) = I - c1 psi~ + c2 psi~^2 at phi = |psi|: (1 - cos phi)/phi^2 and
    (phi - sin phi)/phi^3."""
    f = _half_sinc(phi)
    if phi < SERIES_BELOW:
        return 2.0 * f * f, _horner(_C2_SERIES, phi * phi)
    return 2.0 * f * f, (phi - np.sin(phi)) / phi**3


@kernel
def tangent_inverse_coefficient(phi):
    """c3 of T(psi)^-1 = I + psi~/2 + c3 psi~^2: (1 - (phi/2) cot(phi/2)) / phi^2 (phi < 2 pi)."""
    if phi < SERIES_BELOW:
        return _horner(_C3_SERIES, phi * phi)
    return (1.0 - np.cos(0.5 * phi) / (2.0 * _half_sinc(phi))) / phi**2


@kernel
def _skew_polynomial_into(psi, a, b, out):
    """out = I + a psi~ + b psi~^2 (psi~^2 = psi psi^T - |psi|^2 I)."""
    x, y, z = psi[0], psi[1], psi[2]
    out[0, 0] = 1.0 - b * (y * y + z * z)
    out[1, 1] = 1.0 - b * (x * x + z * z)
    out[2, 2] = 1.0 - b * (x * x + y * y)
    out[0, 1], out[1, 0] = -a * z + b * x * y, a * z + b * x * y
    out[0, 2], out[2, 0] = a * y + b * x * z, -a * y + b * x * z
    out[1, 2], out[2, 1] = -a * x + b * y * z, a * x + b * y * z


@kernel
def skew_into(v, out):
    """out = v~, the matrix of v x (3 x 3)."""
    out[0, 0] = out[1, 1] = out[2, 2] = 0.0
    out[0, 1], out[0, 2], out[1, 2] = -v[2], v[1], -v[0]
    out[1, 0], out[2, 0], out[2, 1] = v[2], -v[1], v[0]


@kernel
def tangent_into(psi, T):
    """T(psi) (3 x 3): exp(psi~)^T d exp(psi~) = (T(psi) dpsi)~, the body-frame rotation of a
    variation dpsi; omega = T(psi) psi'."""
    c1, c2 = tangent_coefficients(_norm3(psi))
    _skew_polynomial_into(psi, -c1, c2, T)


@kernel
def tangent(psi):
    T = np.empty((3, 3))
    tangent_into(psi, T)
    return T


@kernel
def tangent_inverse_into(psi, T_inverse):
    """T(psi)^-1 (3 x 3), for |psi| < 2 pi."""
    _skew_polynomial_into(psi, 0.5, tangent_inverse_coefficient(_norm3(psi)), T_inverse)


@kernel
def exp_quaternion_into(psi, p):
    """The unit quaternion of exp(psi~): [cos(phi/2), sin(phi/2) psi / phi]."""
    phi = _norm3(psi)
    f = _half_sinc(phi)
    p[0] = np.cos(0.5 * phi)
    p[1], p[2], p[3] = f * psi[0], f * psi[1], f * psi[2]


@kernel
def quaternion_product_into(p, r, out):
    """out = p r (Hamilton's product, scalar first): A(p r) = A(p) A(r). out may not be p or r."""
    out[0] = p[0] * r[0] - p[1] * r[1] - p[2] * r[2] - p[3] * r[3]
    out[1] = p[0] * r[1] + r[0] * p[1] + p[2] * r[3] - p[3] * r[2]
    out[2] = p[0] * r[2] + r[0] * p[2] + p[3] * r[1] - p[1] * r[3]
    out[3] = p[0] * r[3] + r[0] * p[3] + p[1] * r[2] - p[2] * r[1]


@kernel
def normalise_quaternion(p):
    """p / |p| in place, and |p| (a zero quaternion is left as it is, returning 0)."""
    size = np.sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2] + p[3] * p[3])
    if size > 0.0:
        for i in range(4):
            p[i] /= size
    return size


@kernel
def turn_quaternion_into(p, psi, out):
    """The orientation after a step, A_n exp(psi~), as the normalised quaternion p exp(psi) into
    out (4; not p)."""
    exp_quaternion_into(psi, out)  # e = exp(psi), then p e in place, e's scalar part kept aside
    e0, e1, e2, e3 = out[0], out[1], out[2], out[3]
    out[0] = p[0] * e0 - p[1] * e1 - p[2] * e2 - p[3] * e3
    out[1] = p[0] * e1 + e0 * p[1] + p[2] * e3 - p[3] * e2
    out[2] = p[0] * e2 + e0 * p[2] + p[3] * e1 - p[1] * e3
    out[3] = p[0] * e3 + e0 * p[3] + p[1] * e2 - p[2] * e1
    normalise_quaternion(out)


@kernel
def quaternion_matrix_into(p, A):
    """The rotation matrix A (3 x 3) of a unit quaternion p (scalar first)."""
    w, x, y, z = p[0], p[1], p[2], p[3]
    A[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    A[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    A[2, 2] = 1.0 - 2.0 * (x * x + y * y)
    A[0, 1], A[1, 0] = 2.0 * (x * y - w * z), 2.0 * (x * y + w * z)
    A[0, 2], A[2, 0] = 2.0 * (x * z + w * y), 2.0 * (x * z - w * y)
    A[1, 2], A[2, 1] = 2.0 * (y * z - w * x), 2.0 * (y * z + w * x)


@kernel
def quaternion_matrix(p):
    A = np.empty((3, 3))
    quaternion_matrix_into(p, A)
    return A


@kernel
def exp_rotation(psi):
    """exp(psi~) (3 x 3), through its quaternion (orthogonal to round-off at any angle)."""
    p, A = np.empty(4), np.empty((3, 3))
    exp_quaternion_into(psi, p)
    quaternion_matrix_into(p, A)
    return A


@kernel
def matrix_quaternion_into(A, p):
    """The unit quaternion (p0 >= 0) of a rotation matrix A, by Shepperd's method: from the
    largest of 1 + tr A and 1 + 2 A_ii - tr A, so no square root of a small number is taken."""
    trace = A[0, 0] + A[1, 1] + A[2, 2]
    k, largest = -1, trace
    for i in range(3):
        if A[i, i] > largest:
            k, largest = i, A[i, i]
    if k < 0:
        w = 0.5 * np.sqrt(1.0 + trace)
        p[0], p[1], p[2], p[3] = w, (A[2, 1] - A[1, 2]) / (4 * w), (A[0, 2] - A[2, 0]) / (4 * w), \
            (A[1, 0] - A[0, 1]) / (4 * w)
    else:
        i, j, m = k, (k + 1) % 3, (k + 2) % 3
        x = 0.5 * np.sqrt(1.0 + 2.0 * A[i, i] - trace)
        p[1 + i] = x
        p[0] = (A[m, j] - A[j, m]) / (4 * x)
        p[1 + j] = (A[j, i] + A[i, j]) / (4 * x)
        p[1 + m] = (A[m, i] + A[i, m]) / (4 * x)
        if p[0] < 0.0:
            for r in range(4):
                p[r] = -p[r]
    normalise_quaternion(p)


@kernel
def matrix_quaternion(A):
    p = np.empty(4)
    matrix_quaternion_into(A, p)
    return p


# -- small algebra ---------------------------------------------------------------------------------

SMALL_WORK = 24  # doubles of workspace the load and body-vector kernels take (``work``)


@kernel
def _dot(x, y):
    total = 0.0
    for i in range(x.size):
        total += x[i] * y[i]
    return total


@kernel
def _cross_into(a, b, out):
    """out = a x b (out may not be a or b)."""
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@kernel
def _turn_into(A, x, out, transpose):
    """out = A x, or A^T x (3)."""
    for i in range(3):
        if transpose:
            out[i] = A[0, i] * x[0] + A[1, i] * x[1] + A[2, i] * x[2]
        else:
            out[i] = A[i, 0] * x[0] + A[i, 1] * x[1] + A[i, 2] * x[2]


@kernel
def _add_skew_product(out, a, b, weight):
    """out += weight a~ b~ = weight (b a^T - (a.b) I) (3 x 3)."""
    ab = a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    for i in range(3):
        for j in range(3):
            out[i, j] += weight * b[i] * a[j]
        out[i, i] -= weight * ab


@kernel
def _add_turned_skew(out, A, a, weight):
    """out += weight A a~ (3 x 3)."""
    for i in range(3):
        out[i, 0] += weight * (A[i, 1] * a[2] - A[i, 2] * a[1])
        out[i, 1] += weight * (A[i, 2] * a[0] - A[i, 0] * a[2])
        out[i, 2] += weight * (A[i, 0] * a[1] - A[i, 1] * a[0])


# -- inertia at a configuration -------------------------------------------------------------------

@kernel
def _moment_shapes_into(E, c, I1, S_bar, s, S, q):
    """E[a, b] = int rho u_a N_b = s[a, b] + S[b, a] q (3 x 3 x n) and c = int rho u = I1 + S_bar q.
    The nine products S[b, a] q in one, of S stacked (9 n x n; BLAS from stepper.runtime.dense's
    size: a fifth of nine small products' time at n = 14), into E in S's order, then turned."""
    n = q.size
    _stacked_products_into(E, S, q)  # E[b, a] = S[b, a] q
    for a in range(3):
        c[a] = I1[a] + _dot(S_bar[a], q)
        for j in range(n):
            E[a, a, j] += s[a, a, j]
        for b in range(a + 1, 3):
            for j in range(n):
                upper = E[a, b, j]
                E[a, b, j] = E[b, a, j] + s[a, b, j]
                E[b, a, j] = upper + s[b, a, j]


@kernel
def _stacked_products_into(P, S, x):
    """P[a, b] = S[a, b] x (3 x 3 x n) in one product of S stacked (9 n x n, _moment_shapes_into)."""
    n = x.size
    matvec(S.reshape((9 * n, n)), x, P.reshape(9 * n))


@kernel
def _skew_products_into(V, S, x, P):
    """V[a] = (S[a+1, a+2] - S[a+2, a+1]) x (3 x n); ``P``: 3 x 3 x n doubles (all S[a, b] x)."""
    _stacked_products_into(P, S, x)
    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3
        for j in range(x.size):
            V[a, j] = P[b, c, j] - P[c, b, j]


@kernel
def _rotational_inertia_into(J, X0, s, E, J_rot, q, weight):
    """J0 + weight (J(q) - J0), J(q) = tr(U) I - U + J_rot about the frame origin (3 x 3),
    U_ab = X0_ab + s[b, a].q + E[a, b].q; weight 1 gives J(q)."""
    for a in range(3):
        for b in range(3):
            J[a, b] = X0[a, b] + weight * (_dot(s[b, a], q) + _dot(E[a, b], q))
    trace = J[0, 0] + J[1, 1] + J[2, 2]
    for a in range(3):
        for b in range(3):
            J[a, b] = -J[a, b] + J_rot[a, b]
        J[a, a] += trace


@kernel
def _spin_shape_into(M_wf, E, C_rot):
    """M_wf = int rho u~ N + C_rot (3 x n): row a is E[a+1, a+2] - E[a+2, a+1] + C_rot[a]."""
    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3
        for j in range(M_wf.shape[1]):
            M_wf[a, j] = E[b, c, j] - E[c, b, j] + C_rot[a, j]


@kernel
def _mass_rows_into(rows, mass, S_bar, A, c, J, M_wf):
    """The frame rows of M (6 x (6+n)), rows R then omega, from c, J and M_wf."""
    rows[:, :6] = 0.0
    for i in range(3):
        rows[i, i] = mass
    _add_turned_skew(rows[:3, 3:6], A, c, -1.0)  # M_Rw = -A c~
    for i in range(3):
        for j in range(3):
            rows[3 + i, j] = rows[j, 3 + i]  # M_wR = M_Rw^T = c~ A^T
            rows[3 + i, 3 + j] = J[i, j]
        for j in range(S_bar.shape[1]):
            rows[i, 6 + j] = A[i, 0] * S_bar[0, j] + A[i, 1] * S_bar[1, j] + A[i, 2] * S_bar[2, j]
            rows[3 + i, 6 + j] = M_wf[i, j]


@kernel
def mass_work_size(n):
    """Doubles of workspace mass_rows_into takes for n elastic coordinates."""
    return 12 * n + 12


@kernel
def mass_rows_into(rows, work, mass, I1, X0, S_bar, s, S, J_rot, C_rot, A, q):
    """The frame rows [M_R.; M_w.] of the mass matrix at (A, q) into rows (6 x (6+n)); the
    elastic rows are their transpose beside the constant M_ff. ``work``: mass_work_size(n)."""
    n = q.size
    E, c = work[:9 * n].reshape((3, 3, n)), work[9 * n:9 * n + 3]
    J, M_wf = work[9 * n + 3:9 * n + 12].reshape((3, 3)), work[9 * n + 12:12 * n + 12].reshape((3, n))
    _moment_shapes_into(E, c, I1, S_bar, s, S, q)
    _rotational_inertia_into(J, X0, s, E, J_rot, q, 1.0)
    _spin_shape_into(M_wf, E, C_rot)
    _mass_rows_into(rows, mass, S_bar, A, c, J, M_wf)


@kernel
def mass_matrix(mass, I1, X0, S_bar, s, S, J_rot, C_rot, M_ff, A, q):
    """The mass matrix over v = [R', omega, q'] at (A, q) ((6+n) x (6+n))."""
    n = q.size
    M = np.empty((6 + n, 6 + n))
    mass_rows_into(M[:6], np.empty(mass_work_size(n)), mass, I1, X0, S_bar, s, S, J_rot, C_rot, A, q)
    M[6:, :6] = M[:6, 6:].T
    M[6:, 6:] = M_ff
    return M


# -- quadratic velocity vector --------------------------------------------------------------------

@kernel
def _quadratic_velocity_into(h, A, omega, dq, E, V, c_c, J_c, S_bar, C_rot, k, cs, t):
    """h (6+n) of the module docstring, from E, V[a] = (S[a+1, a+2] - S[a+2, a+1]) q', the weighted
    c_c = I1 + cs S_bar q and J_c = J0 + cs (J - J0); ``t``: workspace (12)."""
    n = dq.size
    w, x, y, z = t[:3], t[3:6], t[6:9], t[9:12]
    for a in range(3):
        w[a] = _dot(S_bar[a], dq)  # S_bar q'
    _cross_into(omega, c_c, x)
    _cross_into(omega, x, y)  # omega x (omega x c)
    _cross_into(omega, w, z)
    for a in range(3):
        x[a] = y[a] + 2.0 * k * z[a]
    _turn_into(A, x, h[:3], False)
    # omega rows: omega x J_c omega + k (2 tr(G) omega - 2 G^T omega + omega x C_rot q')
    for a in range(3):
        x[a] = J_c[a, 0] * omega[0] + J_c[a, 1] * omega[1] + J_c[a, 2] * omega[2]
    _cross_into(omega, x, y)
    trace = _dot(E[0, 0], dq) + _dot(E[1, 1], dq) + _dot(E[2, 2], dq)
    for b in range(3):
        z[b] = _dot(C_rot[b], dq)
        w[b] = 0.0  # G^T omega
        for a in range(3):
            w[b] += omega[a] * _dot(E[a, b], dq)
    _cross_into(omega, z, x)
    for b in range(3):
        h[3 + b] = y[b] + k * (2.0 * trace * omega[b] - 2.0 * w[b] + x[b])
    # elastic rows
    ww = omega[0] ** 2 + omega[1] ** 2 + omega[2] ** 2
    for j in range(n):
        total = -ww * (E[0, 0, j] + E[1, 1, j] + E[2, 2, j])
        for a in range(3):
            for b in range(3):
                total += omega[a] * omega[b] * E[b, a, j]
        h[6 + j] = cs * total - 2.0 * k * (omega[0] * V[0, j] + omega[1] * V[1, j] + omega[2] * V[2, j])


@kernel
def quadratic_velocity(mass, I1, X0, S_bar, s, S, J_rot, C_rot, A, q, v, centrifugal, coriolis):
    """h (6+n) at (A, q) and velocities v = [R', omega, q'] (module docstring);
    ``centrifugal``, ``coriolis``: the switches' weights (1 keeps the terms, 0 drops them)."""
    n = q.size
    E, V, c, c_c = np.empty((3, 3, n)), np.empty((3, n)), np.empty(3), np.empty(3)
    J_c, h = np.empty((3, 3)), np.empty(6 + n)
    _moment_shapes_into(E, c, I1, S_bar, s, S, q)
    _skew_products_into(V, S, v[6:], np.empty((3, 3, n)))
    for a in range(3):
        c_c[a] = I1[a] + centrifugal * (c[a] - I1[a])
    _rotational_inertia_into(J_c, X0, s, E, J_rot, q, centrifugal)
    _quadratic_velocity_into(h, A, v[3:6], v[6:], E, V, c_c, J_c, S_bar, C_rot, coriolis, centrifugal,
                             np.empty(12))
    return h


# -- residual and Newton's matrix -----------------------------------------------------------------

@kernel
def newton_work_size(n):
    """Doubles of workspace newton_terms_into takes for n elastic coordinates."""
    return 36 * n + 141


@kernel
def _dJ_times(E, j, x, out):
    """out = (dJ/dq_j) x = 2 tr(E_j) x - dU_j x, (dU_j)_ab = E[a, b, j] + E[b, a, j]."""
    trace = E[0, 0, j] + E[1, 1, j] + E[2, 2, j]
    for a in range(3):
        out[a] = 2.0 * trace * x[a]
        for b in range(3):
            out[a] -= (E[a, b, j] + E[b, a, j]) * x[b]


@kernel
def newton_terms_into(r, J_bb, J_be, J_eb, work, mass, I1, X0, S_bar, s, S, J_rot, C_rot, M_ff, K_ff, C_ff,
                      floating, c, k, A, psi, q_frame, q, v, dv, coupling, Q_e, F_theta, F_q, c_a, c_v, border=True):
    """Residual r = M v' + h + K q - Q_e (6+n) of one body and the frame border of Newton's
    matrix dr/dx over the unknowns x = [R, psi, q] with v = v_int + c_v x, v' = a_int + c_a x
    (Eq. 19): J_bb (6 x 6), J_be (6 x n) and J_eb (n x 6), exact but for two small terms (module
    docstring; the elastic block is elastic_block_into's). The kinematics are at (A, psi, q_frame): the state's, or
    for the linear model the initial frame's (``floating`` False: no h, no configuration
    derivatives). With ``coupling`` (size n, floating IBS, Eq. 14) the elastic force
    M_ff q'' + C_ff q' + K_ff q is the coupling; an empty C_ff leaves damping out. ``Q_e`` the
    generalised load and ``F_theta`` ((6+n) x 3), ``F_q`` (6 x n) its derivatives over the
    body-frame rotation and q (generalized_force_into; empty: left out). ``c``, ``k``: the
    centrifugal and Coriolis weights. Without ``border`` the residual only (the blocks left as they
    are: a step's later iterations keep its first iteration's border). ``work``: newton_work_size(n)
    doubles."""
    n = q.size
    at = 0
    E = work[at:at + 9 * n].reshape((3, 3, n))
    at += 9 * n
    V = work[at:at + 3 * n].reshape((3, n))
    at += 3 * n
    M_wf = work[at:at + 3 * n].reshape((3, n))
    at += 3 * n
    rows = work[at:at + 36 + 6 * n].reshape((6, 6 + n))
    at += 36 + 6 * n
    h = work[at:at + 6 + n]
    at += 6 + n
    G_theta = work[at:at + 18 + 3 * n].reshape((6 + n, 3))
    at += 18 + 3 * n
    temporary = work[at:at + n]
    at += n
    trE = work[at:at + n]
    at += n
    cm, c_c, rho, b_R, t3 = work[at:at + 3], work[at + 3:at + 6], work[at + 6:at + 9], work[at + 9:at + 12], \
        work[at + 12:at + 15]
    u3, x3, y3 = work[at + 15:at + 18], work[at + 18:at + 21], work[at + 21:at + 24]
    at += 24
    J = work[at:at + 9].reshape((3, 3))
    J_c = work[at + 9:at + 18].reshape((3, 3))
    G = work[at + 18:at + 27].reshape((3, 3))
    B = work[at + 27:at + 36].reshape((3, 3))
    T = work[at + 36:at + 45].reshape((3, 3))
    small = work[at + 45:at + 57]
    at += 57
    products = work[at:at + 9 * n].reshape((3, 3, n))
    omega, domega, dq, ddq = v[3:6], dv[3:6], v[6:], dv[6:]

    _moment_shapes_into(E, cm, I1, S_bar, s, S, q_frame)
    _rotational_inertia_into(J, X0, s, E, J_rot, q_frame, 1.0)
    _spin_shape_into(M_wf, E, C_rot)
    _mass_rows_into(rows, mass, S_bar, A, cm, J, M_wf)
    for i in range(6):  # M v' and c_a M in the border
        r[i] = _dot(rows[i], dv)
    for j in range(n):
        total = 0.0
        for i in range(6):
            total += rows[i, 6 + j] * dv[i]
        r[6 + j] = total
    if border:
        for i in range(6):
            for j in range(6):
                J_bb[i, j] = c_a * rows[i, j]
            for j in range(n):
                J_be[i, j] = c_a * rows[i, 6 + j]
                J_eb[j, i] = c_a * rows[i, 6 + j]
    if coupling.size:
        for j in range(n):
            r[6 + j] += coupling[j]
    else:
        matvec(M_ff, ddq, temporary)
        for j in range(n):
            r[6 + j] += temporary[j]
        matvec(K_ff, q, temporary)
        for j in range(n):
            r[6 + j] += temporary[j]
        if C_ff.size:
            matvec(C_ff, dq, temporary)
            for j in range(n):
                r[6 + j] += temporary[j]
    if floating:
        _skew_products_into(V, S, dq, products)
        for a in range(3):
            c_c[a] = I1[a] + c * (cm[a] - I1[a])
        _rotational_inertia_into(J_c, X0, s, E, J_rot, q_frame, c)
        _quadratic_velocity_into(h, A, omega, dq, E, V, c_c, J_c, S_bar, C_rot, k, c, small)
        for i in range(6 + n):
            r[i] += h[i]
    if floating and border:  # the configuration's and the velocities' derivatives
        _turn_into(A, dv[:3], rho, True)  # rho = A^T R''
        for j in range(n):
            trE[j] = E[0, 0, j] + E[1, 1, j] + E[2, 2, j]
        G_theta[:] = 0.0
        # R rows. b_R = -c~ omega' + S_bar q'' + omega x (omega x c_c) + 2 k omega x S_bar q'
        for a in range(3):
            u3[a] = _dot(S_bar[a], dq)  # S_bar q'
            x3[a] = _dot(S_bar[a], ddq)
        _cross_into(domega, cm, b_R)
        _cross_into(omega, c_c, t3)
        _cross_into(omega, t3, y3)
        for a in range(3):
            b_R[a] += x3[a] + y3[a]
        _cross_into(omega, u3, y3)
        for a in range(3):
            b_R[a] += 2.0 * k * y3[a]
        _add_turned_skew(G_theta[:3], A, b_R, -1.0)  # d(A b_R)/dtheta = -A b_R~
        # c_v A d b_R/d omega = c_v A [-(omega x c_c)~ - omega~ c_c~ - 2 k (S_bar q')~]
        B[:] = 0.0
        _add_skew_product(B, omega, c_c, -1.0)
        for a in range(3):
            y3[a] = -t3[a] - 2.0 * k * u3[a]
        skew_into(y3, T)  # T as scratch here: (-(omega x c_c) - 2 k S_bar q')~
        for a in range(3):
            for b in range(3):
                B[a, b] += T[a, b]
        for a in range(3):
            for b in range(3):
                J_bb[a, 3 + b] += c_v * (A[a, 0] * B[0, b] + A[a, 1] * B[1, b] + A[a, 2] * B[2, b])
        for j in range(n):  # A [2 k c_v omega x S_bar_j + omega' x S_bar_j + c omega x (omega x S_bar_j)]
            for a in range(3):
                u3[a] = S_bar[a, j]
            _cross_into(omega, u3, x3)
            _cross_into(omega, x3, y3)
            _cross_into(domega, u3, t3)
            for a in range(3):
                t3[a] += 2.0 * k * c_v * x3[a] + c * y3[a]
            for a in range(3):
                J_be[a, j] += A[a, 0] * t3[0] + A[a, 1] * t3[1] + A[a, 2] * t3[2]
        # omega rows: d(c~ A^T R'')/dtheta = c~ rho~
        _add_skew_product(G_theta[3:6], cm, rho, 1.0)
        for a in range(3):
            x3[a] = J_c[a, 0] * omega[0] + J_c[a, 1] * omega[1] + J_c[a, 2] * omega[2]  # J_c omega
            u3[a] = _dot(C_rot[a], dq)
            for b in range(3):
                G[a, b] = _dot(E[a, b], dq)
        trace = G[0, 0] + G[1, 1] + G[2, 2]
        skew_into(x3, B)
        skew_into(u3, T)
        for a in range(3):  # c_v [-(J_c omega)~ + omega~ J_c + k (2 tr(G) I - 2 G^T - (C_rot q')~)]
            for b in range(3):
                value = -B[a, b] + (omega[(a + 1) % 3] * J_c[(a + 2) % 3, b] - omega[(a + 2) % 3] * J_c[(a + 1) % 3, b])
                value += k * (-2.0 * G[b, a] - T[a, b])
                if a == b:
                    value += k * 2.0 * trace
                J_bb[3 + a, 3 + b] += c_v * value
        for j in range(n):
            # c_v k [2 omega tr(E)_j - 2 sum_a omega_a E[a, :, j] + omega x C_rot_j]
            for a in range(3):
                u3[a] = C_rot[a, j]
            _cross_into(omega, u3, t3)
            for b in range(3):
                value = 2.0 * omega[b] * trE[j] + t3[b]
                for a in range(3):
                    value -= 2.0 * omega[a] * E[a, b, j]
                J_be[3 + b, j] += c_v * k * value
            # configuration: -rho x S_bar_j + dJ_j omega' + c omega x dJ_j omega (the module
            # docstring's two small terms left out)
            for a in range(3):
                u3[a] = S_bar[a, j]
            _cross_into(rho, u3, t3)
            _dJ_times(E, j, domega, x3)
            _dJ_times(E, j, omega, y3)
            _cross_into(omega, y3, u3)
            for b in range(3):
                J_be[3 + b, j] += -t3[b] + x3[b] + c * u3[b]
        # elastic rows: d(S_bar^T A^T R'')/dtheta = S_bar^T rho~, row j (S_bar_j x rho)^T
        for j in range(n):
            for a in range(3):
                u3[a] = S_bar[a, j]
            _cross_into(u3, rho, t3)
            for b in range(3):
                G_theta[6 + j, b] = t3[b]
            for col in range(3):  # c_v [c dh_cent/d omega + k dh_cor/d omega]
                value = -2.0 * omega[col] * trE[j]
                for b in range(3):
                    value += omega[b] * (E[b, col, j] + E[col, b, j])
                J_eb[j, 3 + col] += c_v * (c * value - 2.0 * k * V[col, j])
        if F_theta.size:
            for i in range(6 + n):
                for b in range(3):
                    G_theta[i, b] -= F_theta[i, b]
        if F_q.size:
            for i in range(6):
                for j in range(n):
                    J_be[i, j] -= F_q[i, j]
        tangent_into(psi, T)  # the configuration's columns over psi: dr/dtheta T(psi)
        for i in range(6 + n):
            for b in range(3):
                value = G_theta[i, 0] * T[0, b] + G_theta[i, 1] * T[1, b] + G_theta[i, 2] * T[2, b]
                if i < 6:
                    J_bb[i, 3 + b] += value
                else:
                    J_eb[i - 6, 3 + b] += value
    for i in range(6 + n):
        r[i] -= Q_e[i]


@kernel
def omitted_border_into(J_be, S, omega, dq, ddq, k, work):
    """Adds to J_be (6 x n) the two terms newton_terms_into leaves out (module docstring): the
    omega rows' d(M_wf q'')/dq, row a (S[a+1, a+2] q'' - S[a+2, a+1] q'')^T, and the Coriolis
    row's k (2 omega_b (sum_a S[a, a] q')^T - 2 sum_a omega_a (S[a, b] q')^T): 15 n^2 more
    multiply-adds (as two products of S stacked, _stacked_products_into). Small against |u| while
    the modes the step excites are resolved; a step that does not resolve them (omega_mode dt ~ 1:
    SP1's torsion) converges linearly without them. ``work``: omitted_work_size(n) doubles."""
    n = dq.size
    P = work[:9 * n].reshape((3, 3, n))
    _stacked_products_into(P, S, ddq)
    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3
        for j in range(n):
            J_be[3 + a, j] += P[b, c, j] - P[c, b, j]
    if k == 0.0:
        return
    _stacked_products_into(P, S, dq)
    for a in range(3):
        for b in range(3):
            for j in range(n):
                J_be[3 + b, j] -= 2.0 * k * omega[a] * P[a, b, j]
                if a == b:
                    for r in range(3):
                        J_be[3 + r, j] += 2.0 * k * omega[r] * P[a, b, j]


@kernel
def omitted_work_size(n):
    """Doubles of workspace omitted_border_into takes for n elastic coordinates."""
    return 9 * n


@kernel
def newton_terms(mass, I1, X0, S_bar, s, S, J_rot, C_rot, M_ff, K_ff, C_ff, floating, c, k, A, psi, q_frame, q, v,
                 dv, coupling, Q_e, F_theta, F_q, c_a, c_v):
    n = q.size
    r, J_bb, J_be, J_eb = np.empty(6 + n), np.empty((6, 6)), np.empty((6, n)), np.empty((n, 6))
    newton_terms_into(r, J_bb, J_be, J_eb, np.empty(newton_work_size(n)), mass, I1, X0, S_bar, s, S, J_rot, C_rot,
                      M_ff, K_ff, C_ff, floating, c, k, A, psi, q_frame, q, v, dv, coupling, Q_e, F_theta, F_q, c_a,
                      c_v)
    return r, J_bb, J_be, J_eb


@kernel
def elastic_block_into(J_ee, S, M_ff, K_ff, C_ff, structural, floating, c, k, omega, domega, c_a, c_v):
    """The elastic block of Newton's matrix dr/dx into J_ee (n x n): c_a M_ff + K_ff + c_v C_ff
    where ``structural`` (FFR; floating IBS takes the elastic force from the coupling, whose
    block is I), and where ``floating`` the frame's terms: the gyroscopic c_v D_ff =
    -2 k c_v sum_a omega_a (S[a+1, a+2] - S[a+2, a+1]), the spin softening
    c (sum_ab omega_a omega_b S[a, b] - |omega|^2 sum_a S[a, a]) and the Euler stiffness
    -sum_a omega'_a (S[a+1, a+2] - S[a+2, a+1])."""
    n = J_ee.shape[0]
    if structural:
        for i in range(n):
            for j in range(n):
                J_ee[i, j] = c_a * M_ff[i, j] + K_ff[i, j]
        if C_ff.size:
            for i in range(n):
                for j in range(n):
                    J_ee[i, j] += c_v * C_ff[i, j]
    else:
        J_ee[:] = 0.0
    if not floating:
        return
    ww = omega[0] ** 2 + omega[1] ** 2 + omega[2] ** 2
    for a in range(3):
        for b in range(3):
            weight = c * omega[a] * omega[b] - (c * ww if a == b else 0.0)
            if b == (a + 1) % 3:  # S[a, a+1] is S[e+1, e+2] of e = a+2
                e = (a + 2) % 3
                weight -= 2.0 * k * c_v * omega[e] + domega[e]
            elif b == (a + 2) % 3:  # S[a, a+2] is S[e+2, e+1] of e = a+1
                e = (a + 1) % 3
                weight += 2.0 * k * c_v * omega[e] + domega[e]
            if weight != 0.0:
                block = S[a, b]
                for i in range(n):
                    for j in range(n):
                        J_ee[i, j] += weight * block[i, j]


# -- loads -----------------------------------------------------------------------------------------

@kernel
def generalized_force_into(F, F_theta, F_q, work, mass, I1, S_bar, A, q, points, shapes, forces, force_in_body,
                           torques, torque_shapes, torque_in_body, g):
    """Q_e (6+n) over [R, theta, q] into F, its derivative over the body-frame rotation
    ((6+n) x 3) into F_theta and the frame rows' over q (6 x n) into F_q (the elastic rows' is
    zero): point forces ``forces`` (k x 3, N; in the body frame where ``force_in_body``) at the
    body points p0 + N q (``points`` k x 3, ``shapes`` k x 3 x n), torques ``torques`` (l x 3,
    N m; body frame where ``torque_in_body``) on the frame and on the sections' rotations
    N_rot q (``torque_shapes`` l x 3 x n, zero for a torque on the frame alone), gravity ``g``
    (3, m/s^2): the virtual work of f at dr = dR - A u~ dtheta + A N dq, of a torque at
    A (dtheta + N_rot dq), of rho g over the body. ``work``: SMALL_WORK doubles."""
    n = q.size
    F[:] = 0.0
    F_theta[:] = 0.0
    F_q[:] = 0.0
    p, f, f_b, t = work[:3], work[3:6], work[6:9], work[9:12]
    for i in range(points.shape[0]):
        if forces[i, 0] == 0.0 and forces[i, 1] == 0.0 and forces[i, 2] == 0.0:
            continue  # adds nothing: each of its terms is a product with it (a pulse's steps outside it)
        for a in range(3):
            p[a] = points[i, a] + _dot(shapes[i, a], q)
        if force_in_body[i]:
            f_b[:] = forces[i]
            _turn_into(A, f_b, f, False)
            _add_turned_skew(F_theta[:3], A, f_b, -1.0)  # d(A f_b)/dtheta = -A f_b~
        else:
            f[:] = forces[i]
            _turn_into(A, f, f_b, True)
            _add_skew_product(F_theta[3:6], p, f_b, 1.0)  # d(p x A^T f)/dtheta = p~ f_b~
        _cross_into(p, f_b, t)
        for a in range(3):
            F[a] += f[a]
            F[3 + a] += t[a]
        for j in range(n):
            F[6 + j] += shapes[i, 0, j] * f_b[0] + shapes[i, 1, j] * f_b[1] + shapes[i, 2, j] * f_b[2]
            F_q[3, j] -= f_b[1] * shapes[i, 2, j] - f_b[2] * shapes[i, 1, j]  # -f_b x N_j
            F_q[4, j] -= f_b[2] * shapes[i, 0, j] - f_b[0] * shapes[i, 2, j]
            F_q[5, j] -= f_b[0] * shapes[i, 1, j] - f_b[1] * shapes[i, 0, j]
            if not force_in_body[i]:  # d(N^T A^T f)/dtheta = N^T f_b~, row j (N_j x f_b)^T
                F_theta[6 + j, 0] += shapes[i, 1, j] * f_b[2] - shapes[i, 2, j] * f_b[1]
                F_theta[6 + j, 1] += shapes[i, 2, j] * f_b[0] - shapes[i, 0, j] * f_b[2]
                F_theta[6 + j, 2] += shapes[i, 0, j] * f_b[1] - shapes[i, 1, j] * f_b[0]
    for i in range(torques.shape[0]):
        if torques[i, 0] == 0.0 and torques[i, 1] == 0.0 and torques[i, 2] == 0.0:
            continue
        if torque_in_body[i]:
            t[:] = torques[i]
        else:
            _turn_into(A, torques[i], t, True)
            for a in range(3):  # d(A^T tau)/dtheta = t~
                F_theta[3 + a, (a + 1) % 3] -= t[(a + 2) % 3]
                F_theta[3 + a, (a + 2) % 3] += t[(a + 1) % 3]
        for a in range(3):
            F[3 + a] += t[a]
        for j in range(n):
            N0, N1, N2 = torque_shapes[i, 0, j], torque_shapes[i, 1, j], torque_shapes[i, 2, j]
            F[6 + j] += N0 * t[0] + N1 * t[1] + N2 * t[2]
            if not torque_in_body[i]:
                F_theta[6 + j, 0] += N1 * t[2] - N2 * t[1]
                F_theta[6 + j, 1] += N2 * t[0] - N0 * t[2]
                F_theta[6 + j, 2] += N0 * t[1] - N1 * t[0]
    if g[0] != 0.0 or g[1] != 0.0 or g[2] != 0.0:
        for a in range(3):
            p[a] = I1[a] + _dot(S_bar[a], q)  # c = int rho u
        _turn_into(A, g, f_b, True)  # g in the body frame
        _cross_into(p, f_b, t)
        _add_skew_product(F_theta[3:6], p, f_b, 1.0)
        for a in range(3):
            F[a] += mass * g[a]
            F[3 + a] += t[a]
        for j in range(n):
            S0, S1, S2 = S_bar[0, j], S_bar[1, j], S_bar[2, j]
            F[6 + j] += S0 * f_b[0] + S1 * f_b[1] + S2 * f_b[2]
            F_theta[6 + j, 0] += S1 * f_b[2] - S2 * f_b[1]
            F_theta[6 + j, 1] += S2 * f_b[0] - S0 * f_b[2]
            F_theta[6 + j, 2] += S0 * f_b[1] - S1 * f_b[0]
            F_q[3, j] -= f_b[1] * S2 - f_b[2] * S1
            F_q[4, j] -= f_b[2] * S0 - f_b[0] * S2
            F_q[5, j] -= f_b[0] * S1 - f_b[1] * S0


@kernel
def generalized_force(mass, I1, S_bar, A, q, points, shapes, forces, force_in_body, torques, torque_shapes,
                      torque_in_body, g):
    """generalized_force_into's (Q_e, F_theta, F_q), allocated."""
    n = q.size
    F, F_theta, F_q = np.empty(6 + n), np.empty((6 + n, 3)), np.empty((6, n))
    generalized_force_into(F, F_theta, F_q, np.empty(SMALL_WORK), mass, I1, S_bar, A, q, points, shapes, forces,
                           force_in_body, torques, torque_shapes, torque_in_body, g)
    return F, F_theta, F_q


# -- points and directions of the body ------------------------------------------------------------

@kernel
def direction_shape(e0, N_rot):
    """N_e (3 x n) of a body-fixed direction e0 at a beam section whose small rotation is N_rot q:
    the direction in the frame is e0 + (N_rot q) x e0 = e0 + N_e q, N_e = -e0~ N_rot. A
    direction is then a body vector (body_vector_jacobian_into) that does not translate."""
    n = N_rot.shape[1]
    N_e = np.empty((3, n))
    for j in range(n):
        N_e[0, j] = N_rot[1, j] * e0[2] - N_rot[2, j] * e0[1]
        N_e[1, j] = N_rot[2, j] * e0[0] - N_rot[0, j] * e0[2]
        N_e[2, j] = N_rot[0, j] * e0[1] - N_rot[1, j] * e0[0]
    return N_e


@kernel
def body_vector_jacobian_into(translates, R, A, psi, u0, N_u, q, value, J, work):
    """A body vector u = u0 + N_u q turned into the inertial frame: a material point's position
    R + A u (``translates``) or a direction A u, into value (3), and its Jacobian over the
    unknowns [R, psi, q] (3 x (6+n)) into J: [I or 0, -A u~ T(psi), A N_u]. At psi = 0 it is
    also the velocity's matrix over v: value' = J v. ``work``: SMALL_WORK doubles."""
    n = q.size
    u, B, T = work[:3], work[3:12].reshape((3, 3)), work[12:21].reshape((3, 3))
    B[:] = 0.0
    for a in range(3):
        u[a] = u0[a] + _dot(N_u[a], q)
    _turn_into(A, u, value, False)
    _add_turned_skew(B, A, u, -1.0)
    tangent_into(psi, T)
    for a in range(3):
        if translates:
            value[a] += R[a]
        for b in range(3):
            J[a, b] = 1.0 if translates and a == b else 0.0
            J[a, 3 + b] = B[a, 0] * T[0, b] + B[a, 1] * T[1, b] + B[a, 2] * T[2, b]
        for j in range(n):
            J[a, 6 + j] = A[a, 0] * N_u[0, j] + A[a, 1] * N_u[1, j] + A[a, 2] * N_u[2, j]


@kernel
def body_vector_rate_into(A, omega, u0, N_u, q, dq, out, work):
    """(d/dt J) v of body_vector_jacobian_into's vector: its acceleration at v' = 0,
    A (omega x (omega x u) + 2 omega x N_u q'), for the joints' Eq. 25 right-hand side.
    ``work``: SMALL_WORK doubles."""
    u, w, x, y = work[:3], work[3:6], work[6:9], work[9:12]
    for a in range(3):
        u[a] = u0[a] + _dot(N_u[a], q)
        w[a] = _dot(N_u[a], dq)
    _cross_into(omega, u, x)
    _cross_into(omega, x, y)
    _cross_into(omega, w, x)
    for a in range(3):
        y[a] += 2.0 * x[a]
    _turn_into(A, y, out, False)


@kernel
def body_vector_kinematics_into(translates, R, dR, ddR, A, omega, domega, u0, N_u, q, dq, ddq, out, work):
    """Inertial value, rate and second rate (rows of out, 3 x 3) of body_vector_jacobian_into's
    vector: a point's position (m), velocity (m/s), acceleration (m/s^2), or a direction and its
    rates: R + A u, R' + A (omega x u + N_u q'), R'' + A (omega' x u + N_u q'') + the rate term.
    ``work``: SMALL_WORK doubles."""
    u, x, y = work[12:15], work[15:18], work[18:21]
    for a in range(3):
        u[a] = u0[a] + _dot(N_u[a], q)
    _turn_into(A, u, out[0], False)
    _cross_into(omega, u, x)
    for a in range(3):
        x[a] += _dot(N_u[a], dq)
    _turn_into(A, x, out[1], False)
    _cross_into(domega, u, x)
    for a in range(3):
        x[a] += _dot(N_u[a], ddq)
    _turn_into(A, x, y, False)
    body_vector_rate_into(A, omega, u0, N_u, q, dq, out[2], work)
    for a in range(3):
        out[2, a] += y[a]
        if translates:
            out[0, a] += R[a]
            out[1, a] += dR[a]
            out[2, a] += ddR[a]


# -- momenta and energies --------------------------------------------------------------------------

@kernel
def momentum_matrix_into(Pi, rows, A, R):
    """Pi (6 x (6+n)) into Pi from the mass rows (mass_rows_into): [linear momentum (N s);
    angular momentum about the inertial origin (N m s)] = Pi v, i.e. p = M_R. v and
    H = R x p + A M_w. v."""
    for j in range(rows.shape[1]):
        for a in range(3):
            Pi[a, j] = rows[a, j]
        for a in range(3):
            b, c = (a + 1) % 3, (a + 2) % 3
            Pi[3 + a, j] = R[b] * rows[c, j] - R[c] * rows[b, j] + A[a, 0] * rows[3, j] + A[a, 1] * rows[4, j] + \
                A[a, 2] * rows[5, j]


@kernel
def momentum_rate_into(Q_e, R, A, out):
    """d/dt [p, H] from the generalised load Q_e into out (6): the sum of forces Q_R, and the
    moment about the inertial origin R x Q_R + A Q_theta."""
    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3
        out[a] = Q_e[a]
        out[3 + a] = R[b] * Q_e[c] - R[c] * Q_e[b] + A[a, 0] * Q_e[3] + A[a, 1] * Q_e[4] + A[a, 2] * Q_e[5]


@kernel
def energies_momenta(mass, I1, X0, S_bar, s, S, J_rot, C_rot, M_ff, K_ff, g, Xs, Vs):
    """Per state (rows of Xs = [R (3), p (4, unit quaternion), q (n)] and Vs = [R', omega, q']):
    kinetic energy, potential energy (strain + gravity) (J), linear momentum (3, N s), angular
    momentum about the inertial origin (3, N m s): (states x 8)."""
    n = Xs.shape[1] - 7
    out = np.empty((Xs.shape[0], 8))
    A, rows, Pi = np.empty((3, 3)), np.empty((6, 6 + n)), np.empty((6, 6 + n))
    work, elastic, centre, turned = np.empty(mass_work_size(n)), np.empty(n), np.empty(3), np.empty(3)
    for i in range(Xs.shape[0]):
        X, V = Xs[i], Vs[i]
        q, dq = X[7:], V[6:]
        quaternion_matrix_into(X[3:7], A)
        mass_rows_into(rows, work, mass, I1, X0, S_bar, s, S, J_rot, C_rot, A, q)
        matvec(M_ff, dq, elastic)
        kinetic = 0.0
        for a in range(6):
            kinetic += V[a] * _dot(rows[a], V)
        for j in range(n):  # M_fb v_b + M_ff q'
            total = elastic[j]
            for a in range(6):
                total += rows[a, 6 + j] * V[a]
            kinetic += dq[j] * total
        matvec(K_ff, q, elastic)
        for a in range(3):
            centre[a] = I1[a] + _dot(S_bar[a], q)
        _turn_into(A, centre, turned, False)
        height = 0.0
        for a in range(3):
            height += g[a] * (mass * X[a] + turned[a])
        out[i, 0] = 0.5 * kinetic
        out[i, 1] = 0.5 * _dot(elastic, q) - height
        momentum_matrix_into(Pi, rows, A, X[:3])
        for a in range(6):
            out[i, 2 + a] = _dot(Pi[a], V)
    return out
