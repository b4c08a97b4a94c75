"""Newton's linear system of a Problem solved by block elimination (design notes, section 7).

Unknowns are ordered [body 1, body 2, ..., constraint multipliers]; each body's unknowns
start with its ``n_border`` frame unknowns (R, theta; a point mass's R), whose rows and
columns change from iteration to iteration, followed by its elastic unknowns (q_f in FFR,
lambda in IBS), whose block c_a M_ff + K_ff (FFR) or I (IBS, Eq. 20) is constant up to
the small spin terms. That block is inverted once and kept (a modified Newton: exact
residuals, so the answer is exact; the iteration matrix is refreshed when a step needs many
iterations), and per iteration only the small system over the frame unknowns and the
multipliers is formed (its Schur complement) and solved.

The frame rows and the constraints depend on the elastic coordinates q_e, which are the
elastic unknowns e in FFR and G lambda (plus a known part) in IBS (Eq. 17): q_e = T e with
T = I or G. Their blocks are kept over q_e (J_be, C_Q), and a convolution body's frozen block
as [E^-1; G E^-1]: the Schur complement needs the coordinates' responses G E^-1 [...], and the
unknowns' increment is one product E^-1 v after the small solve. So an iteration makes no
product with G, and the increment comes back in the unknowns (dx) and the coordinates (dq).
"""
import numpy as np

from stepper.runtime.compiled import kernel
from stepper.runtime.dense import matmul, matvec, solve_in_place
from stepper.model.tables import BORDER, CONVOLUTION, O_INVERSE, SIZE, START


@kernel
def bordered_work(BI, m):
    """The arrays bordered_solve fills, made once per run: the small system (A, rhs), its frame
    unknowns' indices, and per body the columns [J_eb, scale C_Q,e^T, r_e], the coordinates'
    responses T E^-1 [...] (ne x (nb + m + 1) each), the coupling rows [J_be; scale C_Q,e],
    their product with the responses (nb + m rows) and the elastic unknowns' right-hand side (ne)."""
    nf = 0
    for b in range(BI.shape[0]):
        nf += BI[b, BORDER]
    border, at = np.empty(nf, np.int64), 0  # the frame unknowns' indices, in the small system's order
    for b in range(BI.shape[0]):
        for i in range(BI[b, BORDER]):
            border[at + i] = BI[b, START] + i
        at += BI[b, BORDER]
    columns, responses, rows, update = [np.zeros((0, 0)) for _ in range(0)], [np.zeros((0, 0)) for _ in range(0)], \
        [np.zeros((0, 0)) for _ in range(0)], [np.zeros((0, 0)) for _ in range(0)]
    right = [np.zeros(0) for _ in range(0)]
    for b in range(BI.shape[0]):
        nb, ne = BI[b, BORDER], BI[b, SIZE] - BI[b, BORDER]
        columns.append(np.zeros((ne, nb + m + 1)))
        responses.append(np.zeros((ne, nb + m + 1)))
        rows.append(np.zeros((nb + m, ne)))
        update.append(np.zeros((nb + m, nb + m + 1)))
        right.append(np.zeros(ne))
    return np.zeros((nf + m, nf + m)), np.zeros(nf + m), border, columns, responses, rows, update, right


@kernel
def frozen_size(BI, b):
    """Doubles of body b's frozen block: E^-1, and for a convolution body also G E^-1."""
    ne = BI[b, SIZE] - BI[b, BORDER]
    return (2 if BI[b, CONVOLUTION] else 1) * ne * ne


@kernel
def _eliminate(A, rhs, b0, b1, nf, frozen, J_be, J_eb, r_e, C_Q_e, scale, columns, responses, rows, update):
    """Eliminate one body's elastic unknowns from the small system (A, rhs) in place: its
    frame unknowns are positions b0:b1, the multipliers nf: on. Fills ``responses`` with the
    elastic coordinates' responses T E^-1 [J_eb, scale C_Q,e^T, r_e] (to the frame unknowns,
    the multipliers, r_e), ``frozen`` being E^-1 or [E^-1; G E^-1]; ``columns``, ``rows``,
    ``update``: workspace (bordered_work)."""
    nb, m, ne = J_eb.shape[1], C_Q_e.shape[0], r_e.size
    for i in range(ne):  # one product, one pass over the frozen block
        for j in range(nb):
            columns[i, j] = J_eb[i, j]
        for j in range(m):
            columns[i, nb + j] = scale * C_Q_e[j, i]
        columns[i, nb + m] = r_e[i]
    matmul(frozen[frozen.shape[0] - ne:], columns, responses)
    for i in range(b1 - b0):  # [J_be; scale C_Q,e]: the rows that couple to the coordinates q_e
        for j in range(ne):
            rows[i, j] = J_be[i, j]
    for i in range(m):
        for j in range(ne):
            rows[b1 - b0 + i, j] = scale * C_Q_e[i, j]
    matmul(rows, responses, update)  # the Schur complement's part and the rhs's, in one product
    for i in range(b1 - b0 + m):
        ai = b0 + i if i < b1 - b0 else nf + i - (b1 - b0)
        for j in range(nb + m):
            A[ai, b0 + j if j < nb else nf + j - nb] -= update[i, j]
        rhs[ai] -= update[i, nb + m]


@kernel
def _back_substitute(R, rhs, b0, b1, nf, out):
    """out = -R [dx_b; dx_m; 1] (R: responses or columns, ne x (nb + m + 1)) at the small
    system's solution ``rhs`` (this body's frame unknowns at b0:b1, the multipliers from nf)."""
    nb, m = b1 - b0, rhs.size - nf
    for i in range(out.size):
        total = R[i, nb + m]
        for j in range(nb):
            total += R[i, j] * rhs[b0 + j]
        for j in range(m):
            total += R[i, nb + j] * rhs[nf + j]
        out[i] = -total


@kernel
def bordered_solve(BI, F, r, J_bb, J_be, J_eb, C_Q, scale, work, dx, dq):
    """The Newton increment for residual ``r`` (bodies' rows, then constraint rows) of the
    Problem in tables BI, F (stepper.model.tables; each body's frozen block at O_INVERSE), in the
    unknowns into dx (bodies', then multipliers) and in the coordinates into dq. ``J_bb``,
    ``J_be``, ``J_eb``: per body its frame-frame, frame-elastic (over the coordinates) and
    elastic-frame blocks; C_Q the constraint Jacobian over the coordinates (rows and columns
    scaled by ``scale``). A body's elastic unknowns e couple to its own frame unknowns b and to
    the multipliers m only, so eliminating them subtracts [J_be; C_Q,e] T E^-1 [J_eb, C_Q,e^T]
    from the (b, m) rows and columns. ``work``: bordered_work(BI, m)."""
    A, rhs, border, columns, responses, rows, update, right = work
    nb, n, m, nf = BI.shape[0], C_Q.shape[1], C_Q.shape[0], border.size
    A[:] = 0.0
    for i in range(nf):
        rhs[i] = r[border[i]]
        for j in range(m):
            A[i, nf + j] = scale * C_Q[j, border[i]]
            A[nf + j, i] = scale * C_Q[j, border[i]]
    for j in range(m):
        rhs[nf + j] = r[n + j]
    at = 0
    for b in range(nb):
        b0, b1 = at, at + BI[b, BORDER]
        A[b0:b1, b0:b1] = J_bb[b]
        e0, e1 = BI[b, START] + BI[b, BORDER], BI[b, START] + BI[b, SIZE]
        if e1 > e0:
            frozen = F[BI[b, O_INVERSE]:BI[b, O_INVERSE] + frozen_size(BI, b)].reshape((-1, e1 - e0))
            _eliminate(A, rhs, b0, b1, nf, frozen, J_be[b], J_eb[b], r[e0:e1], C_Q[:, e0:e1], scale,
                       columns[b], responses[b], rows[b], update[b])
        at = b1
    for i in range(nf + m):
        rhs[i] = -rhs[i]
    solve_in_place(A, rhs)  # rhs is now the small system's solution
    for i in range(nf):
        dx[border[i]] = dq[border[i]] = rhs[i]
    for j in range(m):
        dx[n + j] = rhs[nf + j]
    at = 0
    for b in range(nb):
        b0, b1 = at, at + BI[b, BORDER]
        e0, e1 = BI[b, START] + BI[b, BORDER], BI[b, START] + BI[b, SIZE]
        _back_substitute(responses[b], rhs, b0, b1, nf, dq[e0:e1])  # dq_e = -T E^-1 [...][dx_b; dx_m; 1]
        if BI[b, CONVOLUTION]:  # dx_e = -E^-1 [...][dx_b; dx_m; 1], the right-hand side first
            _back_substitute(columns[b], rhs, b0, b1, nf, right[b])
            inverse = F[BI[b, O_INVERSE]:BI[b, O_INVERSE] + (e1 - e0) ** 2].reshape((e1 - e0, e1 - e0))
            matvec(inverse, right[b], dx[e0:e1])
        else:
            dx[e0:e1] = dq[e0:e1]
        at = b1
