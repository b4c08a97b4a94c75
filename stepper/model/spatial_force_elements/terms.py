"""The force elements' loads and their exact Newton terms, compiled over the element table
(stepper.model.spatial_force_elements.table), for the step loop beside the joints.

An element acts on a scalar coordinate f of its markers' vectors u_k (coordinates.py) with a law
P(e, f'), e = f - reference (an angle's wrapped to [-pi, pi)): its generalised load is
Q = -P G_f^T over the body-frame variations [dR, dtheta, dq] (the form of frames.spatial's
loads: the residual reads r = ... - Q), G_f = sum_k g_k^T J_k the coordinate's velocity row
(J_k = [I or 0, -A u_k~, A N_k] the vector's velocity matrix, f' = G_f v). Newton's terms over
the unknowns x = [R, psi, q] (psi columns through T(psi)) and over v:
    dQ/dv = -P_f' G_f^T G_f,
    dQ/dx = -P_e G_f^T C_f - P_f' G_f^T df'/dx - P (sum_kl J_k^T H_kl C_l + sum_k d(J_k^T g_k)/dx),
C_l the vector's Jacobian over x (stepper.model.spatial_joints.markers), H the coordinate's
Hessian, df'/dx = sum_l (sum_k u_k'^T H_kl) C_l + g_l^T d(J_l v)/dx. Per element also its
potential energy V (J) and its dissipated power D = P_f' f'^2 (W): the energy balance's terms.
"""
import numpy as np

from stepper.model.frames.spatial import tangent_into
from stepper.model.spatial_force_elements.coordinates import coordinate_into, vector_count
from stepper.model.spatial_force_elements.table import (ANGLE, DISTANCE, E_COORDINATE, E_DAMPING, E_I, E_J, E_LAW,
                                                        E_REFERENCE, E_SIDE, E_STIFFNESS, STOP)
from stepper.model.spatial_joints.basic import wrap_angle
from stepper.model.spatial_joints.markers import _widest, marker_columns, marker_views, marker_work_size, markers_into
from stepper.model.spatial_joints.table import FRAME, M_BODY, M_ELASTIC, M_KIND, M_SHAPES, M_START, MF_AXES, \
    MF_POINT, POINT, VECTORS
from stepper.runtime.compiled import kernel

FIXED_WORK = 141  # doubles of an element's small arrays


@kernel
def element_work_size(MI, unknowns):
    """Doubles of workspace element_terms_into takes, for ``unknowns`` entries of x."""
    widest = _widest(MI)
    return marker_work_size(MI) + FIXED_WORK + 18 * widest + 3 * widest * widest + 3 * unknowns


@kernel
def element_vector(coordinate, i, j, kk):
    """The marker and vector (0: point, 1 + k: axis k) of an element's vector kk: a distance's
    points p_i, p_j; an angle's axes x_i, y_i, x_j."""
    if coordinate == DISTANCE:
        return (i, 0) if kk == 0 else (j, 0)
    return (i, 1 + kk) if kk < 2 else (j, 1)


@kernel
def law(kind, stiffness, damping, side, e, rate):
    """P, dP/de, dP/drate, the potential energy V and the dissipated power D of a spring-damper
    P = k e + c e', or of a stop: the same where side e > 0, nothing elsewhere."""
    if kind == STOP and not side * e > 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0
    return stiffness * e + damping * rate, stiffness, damping, 0.5 * stiffness * e * e, damping * rate * rate


@kernel
def _vector_terms_into(MI, MF, MN, m, k, x, v, A, ub, Jv, Rv, T, w):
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
def _load_derivative_into(MI, MN, m, k, A, ub, w, T, F, b):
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
def element_terms_into(MI, MF, MN, EI, EF, x, v, A, Q, Q_x, Q_v, energies, work):
    """The elements' load Q (x.size), its Jacobians Q_x over x and Q_v over v (x.size squared),
    all overwritten, and per element its potential energy and dissipated power (energies,
    elements x 2) at the unknowns x, velocities v and the bodies' orientations A (bodies x 3 x 3,
    at their psi). ``work``: element_work_size(MI, x.size) doubles."""
    markers_into(MI, MF, MN, x, v, A, True, work)
    values, velocities, _, jacobians, scratch = marker_views(MI, work)
    W, N_all = jacobians.shape[3], x.size
    u, g = scratch[0:9].reshape((3, 3)), scratch[9:18].reshape((3, 3))
    H = scratch[18:99].reshape((3, 3, 3, 3))
    grad_s, grad_c, ub = scratch[99:108].reshape((3, 3)), scratch[108:117].reshape((3, 3)), \
        scratch[117:126].reshape((3, 3))
    T, b, t3 = scratch[126:135].reshape((3, 3)), scratch[135:138], scratch[138:141]
    at = FIXED_WORK
    Jv = scratch[at:at + 9 * W].reshape((3, 3, W))
    Rv = scratch[at + 9 * W:at + 18 * W].reshape((3, 3, W))
    F = scratch[at + 18 * W:at + 18 * W + 3 * W * W].reshape((3, W, W))
    at += 18 * W + 3 * W * W
    gv, gx, dsx = scratch[at:at + N_all], scratch[at + N_all:at + 2 * N_all], scratch[at + 2 * N_all:at + 3 * N_all]
    Q[:] = 0.0
    Q_x[:] = 0.0
    Q_v[:] = 0.0
    for e in range(EI.shape[0]):
        coordinate, i, j = EI[e, E_COORDINATE], EI[e, E_I], EI[e, E_J]
        K = vector_count(coordinate)
        for kk in range(K):
            m, k = element_vector(coordinate, i, j, kk)
            for a in range(3):
                u[kk, a] = values[m, k, a]
        f = coordinate_into(coordinate, u[:K], g[:K], H[:K, :K], grad_s, grad_c)
        gv[:] = 0.0
        gx[:] = 0.0
        dsx[:] = 0.0
        rate = 0.0
        for kk in range(K):
            m, k = element_vector(coordinate, i, j, kk)
            _vector_terms_into(MI, MF, MN, m, k, x, v, A, ub[kk], Jv[kk], Rv[kk], T, b)
            s = MI[m, M_START]
            for a in range(3):
                rate += g[kk, a] * velocities[m, k, a]
            for c in range(marker_columns(MI, m)):
                for a in range(3):
                    gv[s + c] += g[kk, a] * Jv[kk, a, c]
                    gx[s + c] += g[kk, a] * jacobians[m, k, a, c]
                    dsx[s + c] += g[kk, a] * Rv[kk, a, c]
        for ll in range(K):  # the Hessian's part of df'/dx: sum_k u_k'^T H_kl C_l
            ml, kl = element_vector(coordinate, i, j, ll)
            for q in range(3):
                t3[q] = 0.0
                for kk in range(K):
                    mk, kk_ = element_vector(coordinate, i, j, kk)
                    for p in range(3):
                        t3[q] += velocities[mk, kk_, p] * H[kk, ll, p, q]
            s = MI[ml, M_START]
            for c in range(marker_columns(MI, ml)):
                dsx[s + c] += t3[0] * jacobians[ml, kl, 0, c] + t3[1] * jacobians[ml, kl, 1, c] + \
                    t3[2] * jacobians[ml, kl, 2, c]
        deviation = f - EF[e, E_REFERENCE]
        if coordinate == ANGLE:
            deviation = wrap_angle(deviation)
        P, P_e, P_rate, energy, power = law(EI[e, E_LAW], EF[e, E_STIFFNESS], EF[e, E_DAMPING], EF[e, E_SIDE],
                                            deviation, rate)
        energies[e, 0], energies[e, 1] = energy, power
        if P == 0.0 and P_e == 0.0 and P_rate == 0.0:
            continue
        for r in range(N_all):
            if gv[r] == 0.0:
                continue
            Q[r] -= P * gv[r]
            for c in range(N_all):
                Q_v[r, c] -= P_rate * gv[r] * gv[c]
                Q_x[r, c] -= P_e * gv[r] * gx[c] + P_rate * gv[r] * dsx[c]
        for kk in range(K):  # -P (sum_kl J_k^T H_kl C_l + d(J_k^T g_k)/dx)
            mk, k = element_vector(coordinate, i, j, kk)
            sk, ck = MI[mk, M_START], marker_columns(MI, mk)
            for ll in range(K):
                ml, kl = element_vector(coordinate, i, j, ll)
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
                _load_derivative_into(MI, MN, mk, k, A, ub[kk], g[kk], T, F[kk], b)
                for r in range(ck):
                    for c in range(ck):
                        Q_x[sk + r, sk + c] -= P * F[kk, r, c]
