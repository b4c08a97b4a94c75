"""The step loop of stepper.solve.spatial_integrator.run, compiled: for steps [first, last) of a
spatial Problem laid out as tables (stepper.model.spatial_tables), the Lie-group Newmark step of
stepper.model.frames.spatial with the planar loop's parts: Newmark's predictor and rates
(stepper.solve.newmark), the first iterate and the histories of floating IBS and the modified
Newton with its convergence test (stepper.solve.step_kernel), the bordered solve
(stepper.solve.bordered_newton); then the momentum balance, the orientation turned on the group,
p_{n+1} = p_n exp(psi), and the recorded state. Joints, drivers and force elements take their
part of each iteration and step from stepper.solve.spatial_constraints.
"""
import numpy as np

from stepper.model.frames import spatial as sf
from stepper.model.spatial_load_cases import STATE_WORK, state_coefficients_into, stiffening_terms_into, weights_into
from stepper.model.spatial_joints.markers import marker_work_size
from stepper.model.spatial_joints.reactions import marker_loads_into
from stepper.model.spatial_rigid import point_mass_terms_into
from stepper.model.spatial_tables import (G3, MARKER_ATTACHMENTS, O_MARKER_ATTACHMENTS, O_ORIENTATION, O_TORQUE_FRAME,
                                          O_TORQUE_SHAPES, TORQUES)
from stepper.model.tables import (ACTIVE, ATTACHMENTS, BALANCED, BORDER, CASES, CENTRIFUGAL, CONVOLUTION, CORIOLIS,
                                  FLOATING, FORCES, KIND, MASS, ORDER, O_ACTIVE, O_ATTACHED, O_ATTACHMENT_POINTS,
                                  O_BODY_FRAME, O_COEFFICIENTS, O_FORCE_ATTACHMENT, O_FORCE_TABLE, O_G, O_GEOMETRIC,
                                  O_INVERSE, O_MOMENTUM, O_POINTS, O_PRODUCTS, O_RATE, O_RATES, O_SHAPES,
                                  O_TORQUE_TABLE, O_WEIGHTS, O_WEIGHT_RATES, POINT_MASS, SIZE, START, STIFFENING)
from stepper.runtime.compiled import borrowed, kernel, shaped
from stepper.runtime.dense import matmul
from stepper.solve.bordered_newton import bordered_resolve, bordered_solve, bordered_work_size, newton_blocks
from stepper.solve.momentum_balance import impulse_correction
from stepper.solve.newmark import history_terms_into, new_rates_into, predictor_into
from stepper.solve.spatial_arrays import elastic, inertia, view
from stepper.solve.spatial_constraints import (ENERGY_COLUMNS, border_elements, constraint_work_size,
                                               element_energies, newton_constraint_terms, orientations_into, step_rows)
from stepper.solve.step_kernel import (C_DONE, C_ITERATIONS, C_MEASURED, C_REFRESHED, CONTRACTION_AGE, S_BETA, S_DT,
                                       S_GAMMA, S_MAX_ITERATIONS, S_REFRESH_AFTER, S_REFRESH_INTERVAL, S_SCALE,
                                       V_VIOLATION, commit_histories, first_iterate, newton_failed, newton_update)


@kernel
def body_work_size(BI):
    """Doubles of workspace a body's terms take (the largest body's)."""
    size = 0
    for b in range(BI.shape[0]):
        n = BI[b, SIZE]
        ne = n - BI[b, BORDER]  # elastic coordinates (a point mass: none)
        size = max(size, 16 + ne + 4 * n + 6 * ne + sf.SMALL_WORK + max(sf.newton_work_size(ne), 12 * n +
                                                                         sf.mass_work_size(ne) + 63,
                                                                         9 * n + 9 + STATE_WORK + sf.mass_work_size(ne)))
    return size


@kernel
def history_work_size(BI):
    size = 0
    for b in range(BI.shape[0]):
        size = max(size, 2 * (BI[b, SIZE] - BI[b, BORDER]) + BI[b, ORDER])
    return size


@kernel
def _configuration_into(BI, F, b, Qb, A, p, psi, q_frame):
    """The orientation (A, and its quaternion p), the step's rotation psi and the elastic
    coordinates at which body b's kinematics are evaluated: the iterate's, or without the floating
    frame the initial ones (psi = 0, q = 0)."""
    P = view(F, BI[b, O_ORIENTATION], 4)
    if BI[b, FLOATING]:
        psi[:] = Qb[3:6]
        sf.turn_quaternion_into(P, psi, p)
        q_frame[:] = Qb[6:]
    else:
        psi[:] = 0.0
        p[:] = P
        q_frame[:] = 0.0
    sf.quaternion_matrix_into(p, A)


@kernel
def _generalized_force_into(BI, BF, F, b, step, mass, I1, S_bar, A, q, Q_e, F_theta, F_q, small):
    """Q_e of body b (``mass``, ``I1``, ``S_bar``: its inertia arrays') at a step and its derivatives
    (stepper.model.frames.spatial.generalized_force_into)."""
    n, k, m = BI[b, SIZE] - 6, BI[b, FORCES], BI[b, TORQUES]
    forces = shaped(F, BI[b, O_FORCE_TABLE] + step * 3 * k, (k, 3))
    torques = shaped(F, BI[b, O_TORQUE_TABLE] + step * 3 * m, (m, 3))
    sf.generalized_force_into(Q_e, F_theta, F_q, small, mass, I1, S_bar, A, q,
                              shaped(F, BI[b, O_POINTS], (k, 3)),
                              shaped(F, BI[b, O_SHAPES], (k, 3, n)), forces,
                              view(F, BI[b, O_BODY_FRAME], k), torques,
                              shaped(F, BI[b, O_TORQUE_SHAPES], (m, 3, n)),
                              view(F, BI[b, O_TORQUE_FRAME], m), BF[b, G3:G3 + 3])


@kernel
def _carve(work, n):
    """A body's workspace: A (3 x 3), p (4), psi (3), q (n - 6), Q_e (n), F_theta (n x 3),
    F_q (6 x (n - 6)), the small kernels' and the rest."""
    ne = n - 6
    A, p, psi = shaped(work, 0, (3, 3)), work[9:13], work[13:16]
    at = 16
    q = work[at:at + ne]
    at += ne
    Q_e = work[at:at + n]
    at += n
    F_theta = shaped(work, at, (n, 3))
    at += 3 * n
    F_q = shaped(work, at, (6, ne))
    at += 6 * ne
    small = work[at:at + sf.SMALL_WORK]
    return A, p, psi, q, Q_e, F_theta, F_q, small, work[at + sf.SMALL_WORK:]


@kernel
def _point_mass_force_into(BI, F, b, step, force):
    """The sum of the forces (3, inertial, N) on point mass b at a step."""
    k = BI[b, FORCES]
    forces = shaped(F, BI[b, O_FORCE_TABLE] + step * 3 * k, (k, 3))
    force[:] = 0.0
    for i in range(k):
        for a in range(3):
            force[a] += forces[i, a]


@kernel
def _body_terms(BI, BF, F, b, step, Qb, dQb, ddQb, xb, c_a, c_v, r, J_bb, J_be, J_eb, border, work):
    """Residual of body b into r and, with ``border``, the frame border of Newton's matrix into the
    blocks (stepper.model.frames.spatial.newton_terms_into); in floating IBS the elastic rows are Eq. 20's.
    A point mass's (unknowns [R]): stepper.model.spatial_rigid.point_mass_terms_into of its forces' sum."""
    if BI[b, KIND] == POINT_MASS:
        force = work[:3]
        _point_mass_force_into(BI, F, b, step, force)
        point_mass_terms_into(r, J_bb, BF[b, MASS], BF[b, G3:G3 + 3], force, ddQb, c_a)
        return
    A, p, psi, q, Q_e, F_theta, F_q, small, rest = _carve(work, BI[b, SIZE])
    _configuration_into(BI, F, b, Qb, A, p, psi, q)
    mass, I1, X0, S_bar, s, S, J_rot, C_rot = inertia(BI, BF, F, b)
    _generalized_force_into(BI, BF, F, b, step, mass, I1, S_bar, A, q, Q_e, F_theta, F_q, small)
    M_ff, K_ff, C_ff = elastic(BI, F, b)
    coupling = xb[6:] if BI[b, CONVOLUTION] else F[0:0]
    sf.newton_terms_into(r, J_bb, J_be, J_eb, rest, mass, I1, X0, S_bar, s, S, J_rot, C_rot, M_ff, K_ff, C_ff,
                         BI[b, FLOATING] != 0, BF[b, CENTRIFUGAL], BF[b, CORIOLIS], A, psi, q, Qb[6:], dQb, ddQb,
                         coupling, Q_e, F_theta, F_q, c_a, c_v, border)
    if BI[b, FLOATING] and border:  # the border exact: a step that does not resolve a mode converges linearly otherwise
        sf.omitted_border_into(J_be, S, dQb[3:6], dQb[6:], ddQb[6:], BF[b, CORIOLIS], rest)
    if BI[b, STIFFENING]:  # K_G(c) q of the iterate's coefficients (_load_cases)
        a, ne = BI[b, ACTIVE], BI[b, SIZE] - 6
        rates = shaped(F, BI[b, O_WEIGHT_RATES], (a, 3)) if border else F[0:0].reshape((0, 3))
        stiffening_terms_into(r[6:], J_eb, shaped(F, BI[b, O_GEOMETRIC], (a * ne, ne)),
                              view(F, BI[b, O_WEIGHTS], a), rates, Qb[6:], view(F, BI[b, O_PRODUCTS], a * ne))


@kernel
def _load_cases(BI, BF, F, step, Q, dQ, c_v, marker_forces, marker_moments, work):
    """Geometric stiffening (stepper.model.spatial_load_cases): each stiffened body's load-case
    coefficients at a state (Q, dQ), from its mean angular velocity and the loads on its attachment
    points (the applied forces, each at its attachment, and the applied torques, all turned into
    the inertial frame; the joints' reactions on its markers, ``marker_forces`` and ``marker_moments``
    (markers x 3, inertial: stepper.model.spatial_joints.reactions)) into O_COEFFICIENTS and O_RATES,
    its active cases' into O_WEIGHTS and O_WEIGHT_RATES (over the rotation unknowns; c_v = dv/dx)."""
    for b in range(BI.shape[0]):
        if not BI[b, STIFFENING]:
            continue
        s, n = BI[b, START], BI[b, SIZE]
        k, m, p, cases = BI[b, FORCES], BI[b, TORQUES], BI[b, ATTACHMENTS], BI[b, CASES]
        A, quaternion, psi, q, Q_e, F_theta, F_q, small, rest = _carve(work, n)
        rows, d_omega = shaped(rest, 0, (6, n)), shaped(rest, 6 * n, (3, n))
        omega, torque, f = rest[9 * n:9 * n + 3], rest[9 * n + 3:9 * n + 6], rest[9 * n + 6:9 * n + 9]
        state_work = rest[9 * n + 9:9 * n + 9 + STATE_WORK]
        _configuration_into(BI, F, b, Q[s:s + n], A, quaternion, psi, q)
        mass, I1, X0, S_bar, s3, S, J_rot, C_rot = inertia(BI, BF, F, b)
        sf.mass_rows_into(rows, rest[9 * n + 9 + STATE_WORK:], mass, I1, X0, S_bar, s3, S, J_rot, C_rot, A, q)
        attached = shaped(F, BI[b, O_ATTACHED], (p, 3))
        attached[:] = 0.0
        forces = shaped(F, BI[b, O_FORCE_TABLE] + step * 3 * k, (k, 3))
        in_body, at = view(F, BI[b, O_BODY_FRAME], k), view(F, BI[b, O_FORCE_ATTACHMENT], k)
        for i in range(k):
            if in_body[i]:
                for a in range(3):
                    f[a] = A[a, 0] * forces[i, 0] + A[a, 1] * forces[i, 1] + A[a, 2] * forces[i, 2]
            else:
                f[:] = forces[i]
            for a in range(3):
                attached[int(at[i]), a] += f[a]
        torques = shaped(F, BI[b, O_TORQUE_TABLE] + step * 3 * m, (m, 3))
        torque_in_body = view(F, BI[b, O_TORQUE_FRAME], m)
        torque[:] = 0.0
        for i in range(m):
            for a in range(3):
                torque[a] += (A[a, 0] * torques[i, 0] + A[a, 1] * torques[i, 1] + A[a, 2] * torques[i, 2]
                              if torque_in_body[i] else torques[i, a])
        pairs = view(F, BI[b, O_MARKER_ATTACHMENTS], 2 * BI[b, MARKER_ATTACHMENTS])
        for i in range(BI[b, MARKER_ATTACHMENTS]):  # the joints' reactions
            marker, point = int(pairs[2 * i]), int(pairs[2 * i + 1])
            for a in range(3):
                attached[point, a] += marker_forces[marker, a]
                torque[a] += marker_moments[marker, a]
        c, dc = view(F, BI[b, O_COEFFICIENTS], cases), shaped(F, BI[b, O_RATES], (cases, 3))
        state_coefficients_into(c, dc, omega, d_omega, rows, A, mass, dQ[s:s + n],
                                shaped(F, BI[b, O_ATTACHMENT_POINTS], (p, 3)), attached, torque,
                                state_work)
        a = BI[b, ACTIVE]
        weights_into(view(F, BI[b, O_WEIGHTS], a), shaped(F, BI[b, O_WEIGHT_RATES], (a, 3)), c, dc,
                     d_omega, view(F, BI[b, O_ACTIVE], a), c_v)


@kernel
def _refresh_elastic_block(BI, BF, F, b, dQb, ddQb, c_a, c_v):
    """Body b's frozen block E^-1 (and G E^-1 in floating IBS: stepper.solve.bordered_newton) at O_INVERSE:
    E = c_a M_ff + c_v C_ff + K_ff with the spin terms (FFR), or their product with G plus I (IBS, Eq. 20)."""
    ne = BI[b, SIZE] - BI[b, BORDER]
    if ne == 0:
        return
    S = inertia(BI, BF, F, b)[5]
    M_ff, K_ff, C_ff = elastic(BI, F, b)
    J = np.empty((ne, ne))
    sf.elastic_block_into(J, S, M_ff, K_ff, C_ff, not BI[b, CONVOLUTION], BI[b, FLOATING] != 0, BF[b, CENTRIFUGAL],
                          BF[b, CORIOLIS], dQb[3:6], ddQb[3:6], c_a, c_v)
    if BI[b, STIFFENING]:  # K_G(c) of the latest coefficients (_load_cases)
        a = BI[b, ACTIVE]
        weights, stack = view(F, BI[b, O_WEIGHTS], a), shaped(F, BI[b, O_GEOMETRIC], (a * ne, ne))
        for i in range(a):
            for j in range(ne):
                for l in range(ne):
                    J[j, l] += weights[i] * stack[i * ne + j, l]
    o = BI[b, O_INVERSE]
    if BI[b, CONVOLUTION]:
        G = shaped(F, BI[b, O_G], (ne, ne))
        J = J @ G
        for i in range(ne):
            J[i, i] += 1.0
        inverse = np.linalg.inv(J)
        matmul(G, inverse, shaped(F, o + ne * ne, (ne, ne)))
    else:
        inverse = np.linalg.inv(J)
    F[o:o + ne * ne] = inverse.ravel()


@kernel
def _momentum_terms_into(BI, BF, F, b, step, Qb, A, Pi, own, work):
    """Body b's momenta [p; H about the origin] = Pi v (Pi: 6 x n) and the applied loads' rate of
    them (own, 6) at a step, its orientation into A. A point mass (unknowns [R]): Pi = [m I; m R~],
    the rate its forces' and gravity's sum F and R x F, A the identity."""
    R = Qb[:3]
    if BI[b, KIND] == POINT_MASS:
        m, force = BF[b, MASS], own[:3]
        _point_mass_force_into(BI, F, b, step, force)
        for a in range(3):
            a1, a2 = (a + 1) % 3, (a + 2) % 3
            own[a] += m * BF[b, G3 + a]
            for j in range(3):
                A[a, j] = 1.0 if a == j else 0.0
                Pi[a, j] = m if a == j else 0.0
                Pi[3 + a, j] = 0.0
            Pi[3 + a, a2], Pi[3 + a, a1] = m * R[a1], -m * R[a2]
        for a in range(3):
            a1, a2 = (a + 1) % 3, (a + 2) % 3
            own[3 + a] = R[a1] * own[a2] - R[a2] * own[a1]
        return
    _, p, psi, q, Q_e, F_theta, F_q, small, rest = _carve(work, BI[b, SIZE])
    rows = shaped(rest, 0, (6, BI[b, SIZE]))
    _configuration_into(BI, F, b, Qb, A, p, psi, q)
    mass, I1, X0, S_bar, s3, S, J_rot, C_rot = inertia(BI, BF, F, b)
    sf.mass_rows_into(rows, rest[6 * BI[b, SIZE]:], mass, I1, X0, S_bar, s3, S, J_rot, C_rot, A, q)
    sf.momentum_matrix_into(Pi, rows, A, R)
    _generalized_force_into(BI, BF, F, b, step, mass, I1, S_bar, A, q, Q_e, F_theta, F_q, small)
    sf.momentum_rate_into(Q_e, R, A, own)


@kernel
def _balance_momenta(BI, BF, F, step, Q, dQ, dt, work):
    """The balanced groups (stepper.solve.spatial_integrator.balanced_groups: free floating bodies,
    alone or joined among themselves only, with the point masses joined to them; BI[b, BALANCED] =
    1 + the group's first body, which keeps the group's last momenta and load rate): one rigid
    velocity (dv, dw) of the whole group, each body's R' += dv + dw x R and omega += A^T dw (omega
    in the body frame; the elastic rates as they are; a point mass's R' only), such that the
    group's linear momentum and angular momentum about the origin change by exactly the
    trapezoidal impulse of the applied loads (its joints' and elements' loads are internal and
    cancel). A rigid velocity of the group leaves the joints' velocity rows and the elements' rates
    between its bodies as they were. For a body alone it is the correction of its frame velocities
    (stepper.solve.momentum_balance), as stepper.solve.step_kernel's planar balance."""
    M6, current, rate, own = shaped(work, 0, (6, 6)), work[36:42], work[42:48], work[48:54]
    A = shaped(work, 54, (3, 3))
    body_work = work[63:]
    nb = BI.shape[0]
    for g in range(nb):
        if BI[g, BALANCED] != g + 1:
            continue
        M6[:] = 0.0
        current[:] = 0.0
        rate[:] = 0.0
        for b in range(g, nb):  # the group's momenta, their change per (dv, dw), the loads' rate
            if BI[b, BALANCED] != g + 1:
                continue
            s, n = BI[b, START], BI[b, SIZE]
            v, R = dQ[s:s + n], Q[s:s + 3]
            Pi = shaped(body_work, 0, (6, n))
            _momentum_terms_into(BI, BF, F, b, step, Q[s:s + n], A, Pi, own, body_work[6 * n:])
            turns = BI[b, KIND] != POINT_MASS
            for i in range(6):
                rate[i] += own[i]
                current[i] += Pi[i] @ v
                for k in range(3):  # dv_k: R' += e_k; dw_k: R' += e_k x R, omega += A^T e_k
                    k1, k2 = (k + 1) % 3, (k + 2) % 3
                    M6[i, k] += Pi[i, k]
                    M6[i, 3 + k] += Pi[i, k2] * R[k1] - Pi[i, k1] * R[k2]
                    if turns:
                        M6[i, 3 + k] += Pi[i, 3] * A[k, 0] + Pi[i, 4] * A[k, 1] + Pi[i, 5] * A[k, 2]
        impulse_correction(M6, current, rate, view(F, BI[g, O_MOMENTUM], 6), view(F, BI[g, O_RATE], 6), dt)
        for b in range(g, nb):  # (dv, dw) = current on every body of the group
            if BI[b, BALANCED] != g + 1:
                continue
            s, n = BI[b, START], BI[b, SIZE]
            v, R = dQ[s:s + n], Q[s:s + 3]
            for a in range(3):
                a1, a2 = (a + 1) % 3, (a + 2) % 3
                v[a] += current[a] + current[3 + a1] * R[a2] - current[3 + a2] * R[a1]
            if BI[b, KIND] != POINT_MASS:
                p, psi, q = _carve(body_work, n)[1:4]
                _configuration_into(BI, F, b, Q[s:s + n], A, p, psi, q)
                for a in range(3):
                    v[3 + a] += A[0, a] * current[3] + A[1, a] * current[4] + A[2, a] * current[5]


@kernel
def _turn_frames(BI, F, Q):
    """After a step: each floating body's orientation p exp(psi) (stepper.model.frames.spatial), and psi = 0."""
    p = np.empty(4)
    for b in range(BI.shape[0]):
        if not BI[b, FLOATING]:
            continue
        s = BI[b, START]
        P = view(F, BI[b, O_ORIENTATION], 4)
        sf.turn_quaternion_into(P, Q[s + 3:s + 6], p)
        P[:] = p
        Q[s + 3:s + 6] = 0.0


@kernel
def _record_positions(BI, F, Q, row):
    """The recorded positions (stepper.model.spatial_bodies): a floating body's rotation slots hold the
    rotation vector of its orientation."""
    row[:] = Q
    for b in range(BI.shape[0]):
        if not BI[b, FLOATING]:
            continue
        s, P = BI[b, START], view(F, BI[b, O_ORIENTATION], 4)
        sign = 1.0 if P[0] >= 0.0 else -1.0
        size = np.sqrt(P[1] ** 2 + P[2] ** 2 + P[3] ** 2)
        scale = 2.0 * np.arctan2(size, sign * P[0]) / size if size > 0.0 else 2.0
        for a in range(3):
            row[s + 3 + a] = sign * scale * P[1 + a]


@kernel
def step_work_size(BI, m):
    """Doubles of advance's workspace for m border rows (the joints' rows and the force elements
    between two bodies, stepper.solve.spatial_constraints.border_elements): the bodies', the
    histories', the bordered solve's and 10 vectors."""
    n = 0
    for b in range(BI.shape[0]):
        n += BI[b, SIZE]
    return body_work_size(BI) + history_work_size(BI) + bordered_work_size(BI, m) + 10 * n + 2 * m


@kernel
def advance(BI, BF, F, JM, JF, JN, CI, EM, EF_, EN, EI, EF, drives, settings, Q, dQ, ddQ, lam, first, last, out,
            counters, values, changes, workspace):
    """Steps first .. last - 1 from the state (Q, dQ, ddQ) of step first - 1, in place (Q's
    rotation slots 0: the orientations are in F). The joints' markers and rows (JM, JF, JN, CI:
    stepper.model.spatial_joints.table), the force elements' (EM, EF_, EN, EI, EF:
    stepper.model.spatial_force_elements.table), the drivers' (value, rate, acceleration) per
    step and joint, ``lam`` Newton's scaled multipliers (stepper.solve.spatial_constraints).
    ``out`` rows [positions as recorded, dQ, ddQ, the multipliers, the step's energy terms
    (ENERGY_COLUMNS)] per step done. ``workspace``: step_work_size doubles (its border's rows:
    the joints' and the border elements'). Returns at ``last``, at a failed step (counters[C_FAILED]) or after a
    step that completed a partitioned history's input block.

    A step's first iteration (and one that refreshes the frozen elastic blocks) makes Newton's
    border; without joints and force elements the later ones the residual only, against that border
    (a modified Newton: the residual is exact, so the answer is), re-solved with the factors of its
    Schur complement (stepper.solve.bordered_newton.bordered_resolve). The caller keeps its arguments
    alive for the call: the loop works on borrowed views of them (stepper.runtime.compiled.borrowed),
    none reference-counted."""
    BI, BF, F, settings, Q, dQ, ddQ = borrowed(BI), borrowed(BF), borrowed(F), borrowed(settings), borrowed(Q), \
        borrowed(dQ), borrowed(ddQ)
    out, counters, values, changes, W = borrowed(out), borrowed(counters), borrowed(values), borrowed(changes), \
        borrowed(workspace)
    dt, beta, gamma = settings[S_DT], settings[S_BETA], settings[S_GAMMA]
    c_a, c_v, scale = 1.0 / (beta * dt**2), gamma / (beta * dt), settings[S_SCALE]
    n, nb, m, ne = Q.size, BI.shape[0], lam.size, EI.shape[0]
    constrained, mb = m + ne > 0, m + border_elements(EM, EI)  # the border: joint rows, element rows
    at = body_work_size(BI)
    work, history_work = W[:at], W[at:at + history_work_size(BI)]
    at += history_work.size
    bordered = W[at:at + bordered_work_size(BI, mb)]
    at += bordered.size
    dx, r = W[at:at + n + mb], W[at + n + mb:at + 2 * (n + mb)]
    at += 2 * (n + mb)
    a_int, v_int, x, x_pred = W[at:at + n], W[at + n:at + 2 * n], W[at + 2 * n:at + 3 * n], W[at + 3 * n:at + 4 * n]
    Qn, dQn, ddQn, dq = W[at + 4 * n:at + 5 * n], W[at + 5 * n:at + 6 * n], W[at + 6 * n:at + 7 * n], \
        W[at + 7 * n:at + 8 * n]
    r[:] = 0.0
    constraint_work = np.empty(constraint_work_size(JM, EM, n, m, ne))
    A, p4, energy = np.empty((nb, 3, 3)), np.empty(4), np.zeros(ENERGY_COLUMNS)
    C_x, G, compliance = np.zeros((mb, n)), np.zeros((mb, n)), np.zeros(mb)
    compliance[m:] = scale * scale
    stiffened = False
    for b in range(nb):
        stiffened = stiffened or BI[b, STIFFENING] != 0
    # geometric stiffening: the joints' reactions on their markers (stepper.model.spatial_joints.reactions)
    multipliers, marker_forces, marker_moments = np.empty(m), np.zeros((JM.shape[0], 3)), np.zeros((JM.shape[0], 3))
    marker_work = np.empty(marker_work_size(JM) if stiffened and m else 0)
    for step in range(first, last):
        drive = drives[step]
        history_terms_into(Q, dQ, ddQ, dt, beta, gamma, a_int, v_int)
        predictor_into(Q, dQ, ddQ, dt, x_pred)
        first_iterate(BI, F, x_pred, x, Qn, dt, history_work)
        converged, threshold = False, 0.0
        for it in range(int(settings[S_MAX_ITERATIONS])):
            new_rates_into(Qn, a_int, v_int, dt, beta, gamma, ddQn, dQn)
            measuring = step - counters[C_MEASURED] >= CONTRACTION_AGE
            refresh = (step == 1 and it == 0) or (it == int(settings[S_REFRESH_AFTER]) and not measuring and
                                                  step - counters[C_REFRESHED] >= int(settings[S_REFRESH_INTERVAL]))
            border = it == 0 or refresh or constrained  # the constraints' terms add into the blocks
            if constrained:
                orientations_into(BI, F, Qn, A, p4)
            if stiffened:  # the loads of this iterate: the residual is exact, the border drops what weights_into says
                if m:
                    for j in range(m):
                        multipliers[j] = scale * lam[j]
                    marker_loads_into(JM, JF, JN, CI, Qn, A, multipliers, marker_forces, marker_moments, marker_work)
                _load_cases(BI, BF, F, step, Qn, dQn, c_v, marker_forces, marker_moments, work)
            for b in range(nb):
                s, size = BI[b, START], BI[b, SIZE]
                J_bb, J_be, J_eb = newton_blocks(BI, mb, bordered, b)  # in the bordered solve's workspace
                _body_terms(BI, BF, F, b, step, Qn[s:s + size], dQn[s:s + size], ddQn[s:s + size], x[s:s + size],
                            c_a, c_v, r[s:s + size], J_bb, J_be, J_eb, border, work)
            if constrained:
                C_x, G = newton_constraint_terms(BI, JM, JF, JN, CI, EM, EF_, EN, EI, EF, drive, Qn, dQn, lam, scale,
                                                 c_v, A, r, bordered, constraint_work)
            if refresh:  # slow convergence: refactor the frozen blocks
                for b in range(nb):
                    s, size = BI[b, START], BI[b, SIZE]
                    _refresh_elastic_block(BI, BF, F, b, dQn[s:s + size], ddQn[s:s + size], c_a, c_v)
                counters[C_REFRESHED] = step
            if border:
                bordered_solve(BI, F, r, C_x, G, compliance, scale, bordered, dx, dq)
            else:  # the step's first border and frozen blocks: re-solve with their Schur complement's factors
                bordered_resolve(BI, F, r, bordered, dx, dq)
            counters[C_ITERATIONS] += 1
            for i in range(n):  # entry by entry (an array's += makes a temporary)
                x[i] += dx[i]
            for j in range(m):
                lam[j] += dx[n + j]
            converged, threshold = newton_update(it, step, dq, Qn, settings, False, changes, counters, values)
            if converged:
                break
        if not converged:
            newton_failed(step, r, threshold, Qn, counters, values)
            return
        Q[:] = Qn
        new_rates_into(Q, a_int, v_int, dt, beta, gamma, ddQ, dQ)
        _balance_momenta(BI, BF, F, step, Q, dQ, dt, work)
        block_done = commit_histories(BI, F, x, dt, history_work)
        _turn_frames(BI, F, Q)
        if constrained:  # at psi = 0: the step's orientations
            orientations_into(BI, F, Q, A, p4)
            if m:
                values[V_VIOLATION] = max(values[V_VIOLATION], step_rows(JM, JF, JN, CI, EM, m, ne, drive, Q, dQ, A,
                                                                         lam, scale, constraint_work, energy))
            if ne:
                element_energies(JM, EM, EF_, EN, EI, EF, m, Q, dQ, A, constraint_work, energy)
        row = out[step - first]
        _record_positions(BI, F, Q, row[:n])
        row[n:2 * n], row[2 * n:3 * n] = dQ, ddQ
        for j in range(m):
            row[3 * n + j] = scale * lam[j]
        row[3 * n + m:3 * n + m + ENERGY_COLUMNS] = energy
        counters[C_DONE] = step
        if block_done:
            return
