"""A scalar function f of markers' vectors u_k as a load on the bodies, with exact Newton terms:
the shared core of the joints' constraint forces (stepper.model.spatial_joints.forces, f a basic
constraint's row, P its multiplier) and the force elements (stepper.model.spatial_force_elements,
f their distance or angle, P their law).

For a scalar P: the load Q = -P G_f^T over the body-frame variations [dR, dtheta, dq] (the form
of frames.spatial's loads), G_f = sum_k g_k^T J_k the velocity row (J_k = [I or 0, -A u_k~,
A N_k] the vector's velocity matrix, f' = G_f v), and over the unknowns x = [R, psi, q] (psi
columns through T(psi)) and the velocities v:
    dQ/dv = -P_f' G_f^T G_f,
    dQ/dx = -P_e G_f^T C_f - P_f' G_f^T df'/dx - P (sum_kl J_k^T H_kl C_l + sum_k d(J_k^T g_k)/dx),
for P's derivatives P_e over f and P_f' over f', g and H f's gradient and Hessian over the
vectors, C_l the vector's Jacobian over x (stepper.model.spatial_joints.markers) and
df'/dx = sum_l (sum_k u_k'^T H_kl) C_l + g_l^T d(J_l v)/dx. The angle's gradient and Hessian are
here too (angle_into): the revolute driver's and the rotational elements' coordinate.
"""
import numpy as np

from stepper.model.frames.spatial import tangent_into
from stepper.model.spatial_joints.markers import marker_columns, marker_views, marker_work_size, widest_columns
from stepper.model.spatial_joints.table import FRAME, M_BODY, M_ELASTIC, M_KIND, M_SHAPES, M_START, MF_AXES, \
    MF_POINT, POINT, VECTORS
from stepper.runtime.compiled import kernel

FIXED_WORK = 141  # doubles of a scalar's small arrays


@kernel
def scalar_work_size(MI, unknowns):
    """Doubles of workspace the scalar loads take (with markers_into's), for ``unknowns`` entries of x."""
    widest = widest_columns(MI)
    return marker_work_size(MI) + FIXED_WORK + 18 * widest + 3 * widest * widest + 3 * unknowns


@kernel
def scalar_views(MI, work, unknowns):
    """markers_into's views (marker_views) and the scalar's: u, g (3 x 3), H (3 x 3 x 3 x 3),
    grad_s, grad_c, ub, T (3 x 3), b, t3 (3), Jv, Rv (3 x 3 x widest), F (3 x widest x widest),
    gv, gx, dsx (unknowns)."""
    values, velocities, rates, jacobians, scratch = marker_views(MI, work)
    W = jacobians.shape[3]
    at = FIXED_WORK
    return (values, velocities, jacobians, scratch[0:9].reshape((3, 3)), scratch[9:18].reshape((3, 3)),
            scratch[18:99].reshape((3, 3, 3, 3)), scratch[99:108].reshape((3, 3)), scratch[108:117].reshape((3, 3)),
            scratch[117:126].reshape((3, 3)), scratch[126:135].reshape((3, 3)), scratch[135:138], scratch[138:141],
            scratch[at:at + 9 * W].reshape((3, 3, W)), scratch[at + 9 * W:at + 18 * W].reshape((3, 3, W)),
            scratch[at + 18 * W:at + 18 * W + 3 * W * W].reshape((3, W, W)),
            scratch[at + 18 * W + 3 * W * W:at + 18 * W + 3 * W * W + unknowns],
            scratch[at + 18 * W + 3 * W * W + unknowns:at + 18 * W + 3 * W * W + 2 * unknowns],
            scratch[at + 18 * W + 3 * W * W + 2 * unknowns:at + 18 * W + 3 * W * W + 3 * unknowns])


@kernel
def angle_into(u, g, H, grad_s, grad_c):
    """theta = atan2(s, c), s = x_j . y_i, c = x_j . x_i, of the vectors u = (x_i, y_i, x_j)
    (3 x 3), its gradient into g (3 x 3) and Hessian into H (3 x 3 x 3 x 3, H[k, l, a, b] =
    d2 theta / du_k,a du_l,b): g = (c grad s - s grad c) / r2, H = (grad s grad c^T - grad c
    grad s^T + c H_s - s H_c) / r2 - g (2 c grad c + 2 s grad s)^T / r2, r2 = s^2 + c^2.
    ``grad_s``, ``grad_c``: workspaces (3 x 3)."""
    sine = u[2, 0] * u[1, 0] + u[2, 1] * u[1, 1] + u[2, 2] * u[1, 2]
    cosine = u[2, 0] * u[0, 0] + u[2, 1] * u[0, 1] + u[2, 2] * u[0, 2]
    r2 = sine * sine + cosine * cosine
    grad_s[:] = 0.0
    grad_c[:] = 0.0
    for a in range(3):
        grad_s[1, a], grad_s[2, a] = u[2, a], u[1, a]  # s = x_j . y_i
        grad_c[0, a], grad_c[2, a] = u[2, a], u[0, a]  # c = x_j . x_i
    for k in range(3):
        for a in range(3):
            g[k, a] = (cosine * grad_s[k, a] - sine * grad_c[k, a]) / r2
    for k in range(3):
        for l in range(3):
            for a in range(3):
                for b in range(3):
                    H[k, l, a, b] = (grad_s[k, a] * grad_c[l, b] - grad_c[k, a] * grad_s[l, b] -
                                     2.0 * g[k, a] * (cosine * grad_c[l, b] + sine * grad_s[l, b])) / r2
    for a in range(3):  # the identity blocks of H_s (y_i, x_j) and H_c (x_i, x_j)
        H[1, 2, a, a] += cosine / r2
        H[2, 1, a, a] += cosine / r2
        H[0, 2, a, a] -= sine / r2
        H[2, 0, a, a] -= sine / r2
    return np.arctan2(sine, cosine)


@kernel
def vector_terms_into(MI, MF, MN, m, k, x, v, A, ub, Jv, Rv, T, w):
    """Marker m's vector k in its body frame (ub), its velocity matrix Jv (3 x columns) and the
    derivative of its velocity Jv v over x (Rv, 3 x columns), and its body's T(psi); ``w``:
    workspace (3)."""
    Jv[:] = 0.0
    Rv[:] = 0.0
    for a in range(3):
        ub[a] = MF[m, MF_POINT + a] if k == 0 else MF[m, MF_AXES + 3 * (k - 1) + a]
    kind = MI[m, M_KIND]
    if kind == POINT:
        if k == 0:
            for a in range(3):
                Jv[a, a] = 1.0
        return
    if kind != FRAME:
        return
    s, n = MI[m, M_START], MI[m, M_ELASTIC]
    N = MN[MI[m, M_SHAPES]:MI[m, M_SHAPES] + VECTORS * 3 * n].reshape((VECTORS, 3, n))[k]
    B, omega = A[MI[m, M_BODY]], v[s + 3:s + 6]
    tangent_into(x[s + 3:s + 6], T)
    w[:] = 0.0  # w = omega x ub + N q'
    for j in range(n):
        for a in range(3):
            ub[a] += N[a, j] * x[s + 6 + j]
            w[a] += N[a, j] * v[s + 6 + j]
    w[0] += omega[1] * ub[2] - omega[2] * ub[1]
    w[1] += omega[2] * ub[0] - omega[0] * ub[2]
    w[2] += omega[0] * ub[1] - omega[1] * ub[0]
    for a in range(3):
        if k == 0:
            Jv[a, a] = 1.0
        for b in range(3):  # -A ub~ and -A w~ T(psi); column b of A c~ is B[:, b+1] c[b+2] - B[:, b+2] c[b+1]
            Jv[a, 3 + b] = B[a, (b + 2) % 3] * ub[(b + 1) % 3] - B[a, (b + 1) % 3] * ub[(b + 2) % 3]
            total = 0.0
            for r in range(3):
                total += (B[a, (r + 2) % 3] * w[(r + 1) % 3] - B[a, (r + 1) % 3] * w[(r + 2) % 3]) * T[r, b]
            Rv[a, 3 + b] = total
        for j in range(n):
            Jv[a, 6 + j] = B[a, 0] * N[0, j] + B[a, 1] * N[1, j] + B[a, 2] * N[2, j]
            # A omega~ N_j
            c0 = omega[1] * N[2, j] - omega[2] * N[1, j]
            c1 = omega[2] * N[0, j] - omega[0] * N[2, j]
            c2 = omega[0] * N[1, j] - omega[1] * N[0, j]
            Rv[a, 6 + j] = B[a, 0] * c0 + B[a, 1] * c1 + B[a, 2] * c2


@kernel
def load_derivative_into(MI, MN, m, k, A, ub, w, T, F, b):
    """F = d(Jv^T w)/dx (columns x columns) of marker m's vector k for a fixed w (inertial): the
    moment rows u x A^T w over psi, ub~ b~ T, and over q, N_j x b; the elastic rows N^T A^T w
    over psi, (N_j x b)^T T; b = A^T w."""
    F[:] = 0.0
    if MI[m, M_KIND] != FRAME:
        return
    n = MI[m, M_ELASTIC]
    N = MN[MI[m, M_SHAPES]:MI[m, M_SHAPES] + VECTORS * 3 * n].reshape((VECTORS, 3, n))[k]
    B = A[MI[m, M_BODY]]
    for a in range(3):
        b[a] = B[0, a] * w[0] + B[1, a] * w[1] + B[2, a] * w[2]
    ub_b = ub[0] * b[0] + ub[1] * b[1] + ub[2] * b[2]
    for p in range(3):  # ub~ b~ = b ub^T - (ub . b) I, times T
        for q in range(3):
            total = 0.0
            for r in range(3):
                total += (b[p] * ub[r] - (ub_b if p == r else 0.0)) * T[r, q]
            F[3 + p, 3 + q] = total
    for j in range(n):
        c0 = N[1, j] * b[2] - N[2, j] * b[1]
        c1 = N[2, j] * b[0] - N[0, j] * b[2]
        c2 = N[0, j] * b[1] - N[1, j] * b[0]
        F[3, 6 + j], F[4, 6 + j], F[5, 6 + j] = c0, c1, c2
        for q in range(3):
            F[6 + j, 3 + q] = c0 * T[0, q] + c1 * T[1, q] + c2 * T[2, q]


@kernel
def scalar_rows_into(MI, MF, MN, K, vm, vk, x, v, A, views):
    """The scalar's rows over the unknowns (gv: G_f, gx: C_f, dsx: df'/dx) for its K vectors
    (markers vm, vectors vk) with g and H in views (scalar_views), and its rate f'."""
    values, velocities, jacobians, u, g, H, grad_s, grad_c, ub, T, b, t3, Jv, Rv, F, gv, gx, dsx = views
    gv[:] = 0.0
    gx[:] = 0.0
    dsx[:] = 0.0
    rate = 0.0
    for kk in range(K):
        m, k = vm[kk], vk[kk]
        vector_terms_into(MI, MF, MN, m, k, x, v, A, ub[kk], Jv[kk], Rv[kk], T, b)
        s = MI[m, M_START]
        for a in range(3):
            rate += g[kk, a] * velocities[m, k, a]
        for c in range(marker_columns(MI, m)):
            for a in range(3):
                gv[s + c] += g[kk, a] * Jv[kk, a, c]
                gx[s + c] += g[kk, a] * jacobians[m, k, a, c]
                dsx[s + c] += g[kk, a] * Rv[kk, a, c]
    for ll in range(K):  # the Hessian's part of df'/dx: sum_k u_k'^T H_kl C_l
        ml, kl = vm[ll], vk[ll]
        for q in range(3):
            t3[q] = 0.0
            for kk in range(K):
                for p in range(3):
                    t3[q] += velocities[vm[kk], vk[kk], p] * H[kk, ll, p, q]
        s = MI[ml, M_START]
        for c in range(marker_columns(MI, ml)):
            dsx[s + c] += t3[0] * jacobians[ml, kl, 0, c] + t3[1] * jacobians[ml, kl, 1, c] + \
                t3[2] * jacobians[ml, kl, 2, c]
    return rate


@kernel
def scalar_load_into(MI, MN, K, vm, vk, x, A, P, P_e, P_rate, views, Q, Q_x, Q_v):
    """Add the load of P on the scalar (scalar_rows_into's rows in views) into Q, Q_x and Q_v."""
    values, velocities, jacobians, u, g, H, grad_s, grad_c, ub, T, b, t3, Jv, Rv, F, gv, gx, dsx = views
    N_all = x.size
    for r in range(N_all):
        if gv[r] == 0.0:
            continue
        Q[r] -= P * gv[r]
        if P_rate != 0.0 or P_e != 0.0:
            for c in range(N_all):
                Q_v[r, c] -= P_rate * gv[r] * gv[c]
                Q_x[r, c] -= P_e * gv[r] * gx[c] + P_rate * gv[r] * dsx[c]
    for kk in range(K):  # -P (sum_kl J_k^T H_kl C_l + d(J_k^T g_k)/dx)
        mk, k = vm[kk], vk[kk]
        sk, ck = MI[mk, M_START], marker_columns(MI, mk)
        for ll in range(K):
            ml, kl = vm[ll], vk[ll]
            sl, cl = MI[ml, M_START], marker_columns(MI, ml)
            for r in range(ck):
                for q in range(3):
                    t3[q] = 0.0
                    for p in range(3):
                        t3[q] += Jv[kk, p, r] * H[kk, ll, p, q]
                for c in range(cl):
                    Q_x[sk + r, sl + c] -= P * (t3[0] * jacobians[ml, kl, 0, c] + t3[1] * jacobians[ml, kl, 1, c] +
                                                t3[2] * jacobians[ml, kl, 2, c])
        if MI[mk, M_KIND] == FRAME:
            tangent_into(x[sk + 3:sk + 6], T)
            load_derivative_into(MI, MN, mk, k, A, ub[kk], g[kk], T, F[kk], b)
            for r in range(ck):
                for c in range(ck):
                    Q_x[sk + r, sk + c] -= P * F[kk, r, c]
