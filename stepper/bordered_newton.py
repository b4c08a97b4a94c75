"""Newton's linear system of a Problem solved by block elimination (design notes, section 7).

Unknowns are ordered [body 1, body 2, ..., constraint multipliers]; each body's unknowns
start with its ``n_border`` frame unknowns (R, theta; a point mass's R), whose rows and
columns change from iteration to iteration, followed by its elastic unknowns (q_f in FFR,
lambda in IBS), whose block c_a M_ff + K_ff (FFR) or I (IBS, Eq. 20) is constant up to
the small spin terms. That block is inverted once and kept (a modified Newton: exact
residuals, so the answer is exact; the iteration matrix is refreshed when a step needs many
iterations), and per iteration only the small system over the frame unknowns and the
multipliers is formed (its Schur complement) and solved.
"""
import numpy as np

from stepper.compiled import kernel
from stepper.dense import matmul, solve_in_place
from stepper.tables import BORDER, O_INVERSE, SIZE, START


@kernel
def bordered_work(BI, m):
    """The arrays bordered_solve fills, made once per run: the small system (A, rhs), its frame
    unknowns' indices, and per body the columns [J_eb, scale C_Q,e^T, r_e], their responses
    inv [...] (ne x (nb + m + 1) each), the coupling rows [J_be; scale C_x,e] and their product
    with the responses (nb + m rows)."""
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
    for b in range(BI.shape[0]):
        nb, ne = BI[b, BORDER], BI[b, SIZE] - BI[b, BORDER]
        columns.append(np.zeros((ne, nb + m + 1)))
        responses.append(np.zeros((ne, nb + m + 1)))
        rows.append(np.zeros((nb + m, ne)))
        update.append(np.zeros((nb + m, nb + m + 1)))
    return np.zeros((nf + m, nf + m)), np.zeros(nf + m), border, columns, responses, rows, update


@kernel
def _eliminate(A, rhs, b0, b1, nf, inverse, J_be, J_eb, r_e, C_Q_e, C_x_e, scale, columns, responses, rows,
               update):
    """Eliminate one body's elastic unknowns from the small system (A, rhs) in place: its
    frame unknowns are positions b0:b1, the multipliers nf: on. Fills ``responses`` with the
    elastic unknowns' responses inv [J_eb, scale C_Q,e^T, r_e] (to the frame unknowns, the
    multipliers, r_e); ``columns``, ``rows``, ``update``: workspace (bordered_work)."""
    nb, m, ne = J_eb.shape[1], C_Q_e.shape[0], r_e.size
    for i in range(ne):  # one product, one pass over the inverse
        for j in range(nb):
            columns[i, j] = J_eb[i, j]
        for j in range(m):
            columns[i, nb + j] = scale * C_Q_e[j, i]
        columns[i, nb + m] = r_e[i]
    matmul(inverse, columns, responses)
    for i in range(b1 - b0):  # [J_be; scale C_x,e]: the rows that couple to e
        for j in range(ne):
            rows[i, j] = J_be[i, j]
    for i in range(m):
        for j in range(ne):
            rows[b1 - b0 + i, j] = scale * C_x_e[i, j]
    matmul(rows, responses, update)  # the Schur complement's part and the rhs's, in one product
    for i in range(b1 - b0 + m):
        ai = b0 + i if i < b1 - b0 else nf + i - (b1 - b0)
        for j in range(nb + m):
            A[ai, b0 + j if j < nb else nf + j - nb] -= update[i, j]
        rhs[ai] -= update[i, nb + m]


@kernel
def bordered_solve(BI, F, r, J_bb, J_be, J_eb, C_Q, C_x, scale, work, dx):
    """The Newton increment dx for residual ``r`` (bodies' rows, then constraint rows) of the
    Problem in tables BI, F (stepper.tables; each body's frozen elastic inverse at O_INVERSE).
    ``J_bb``, ``J_be``, ``J_eb``: per body its frame-frame, frame-elastic and elastic-frame
    blocks; C_Q over coordinates and C_x over unknowns are the constraint Jacobians (rows and
    columns scaled by ``scale``). A body's elastic unknowns e couple to its own frame unknowns b
    and to the multipliers m only, so eliminating them subtracts [J_be; C_x,e] inv
    [J_eb, C_Q,e^T] from the (b, m) rows and columns. ``work``: bordered_work(BI, m)."""
    A, rhs, border, columns, responses, rows, update = work
    nb, n, m, nf = BI.shape[0], C_Q.shape[1], C_Q.shape[0], border.size
    A[:] = 0.0
    for i in range(nf):
        rhs[i] = r[border[i]]
        for j in range(m):
            A[i, nf + j] = scale * C_Q[j, border[i]]
            A[nf + j, i] = scale * C_x[j, border[i]]
    for j in range(m):
        rhs[nf + j] = r[n + j]
    at = 0
    for b in range(nb):
        b0, b1 = at, at + BI[b, BORDER]
        A[b0:b1, b0:b1] = J_bb[b]
        e0, e1 = BI[b, START] + BI[b, BORDER], BI[b, START] + BI[b, SIZE]
        if e1 > e0:
            inverse = F[BI[b, O_INVERSE]:BI[b, O_INVERSE] + (e1 - e0) ** 2].reshape((e1 - e0, e1 - e0))
            _eliminate(A, rhs, b0, b1, nf, inverse, J_be[b], J_eb[b], r[e0:e1], C_Q[:, e0:e1], C_x[:, e0:e1], scale,
                       columns[b], responses[b], rows[b], update[b])
        at = b1
    for i in range(nf + m):
        rhs[i] = -rhs[i]
    solve_in_place(A, rhs)  # rhs is now the small system's solution
    for i in range(nf):
        dx[border[i]] = rhs[i]
    for j in range(m):
        dx[n + j] = rhs[nf + j]
    at = 0
    for b in range(nb):
        b0, b1 = at, at + BI[b, BORDER]
        e0, e1 = BI[b, START] + BI[b, BORDER], BI[b, START] + BI[b, SIZE]
        R = responses[b]
        for i in range(e1 - e0):  # dx_e = -(y + X dx_b + X_m dx_m) = -responses [dx_b; dx_m; 1]
            total = R[i, b1 - b0 + m]
            for j in range(b1 - b0):
                total += R[i, j] * rhs[b0 + j]
            for j in range(m):
                total += R[i, b1 - b0 + j] * rhs[nf + j]
            dx[e0 + i] = -total
        at = b1
