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
from stepper.tables import BORDER, O_INVERSE, SIZE, START


@kernel
def _eliminate(A, rhs, b0, b1, nf, inverse, J_be, J_eb, r_e, C_Q_e, C_x_e, scale):
    """Eliminate one body's elastic unknowns from the small system (A, rhs) in place: its
    frame unknowns are positions b0:b1, the multipliers nf: on. Returns the elastic unknowns'
    responses inv [J_eb, scale C_Q,e^T, r_e] (to the frame unknowns, the multipliers, r_e)."""
    nb, m, ne = J_eb.shape[1], C_Q_e.shape[0], r_e.size
    columns = np.empty((ne, nb + m + 1))  # one product, one pass over the inverse
    columns[:, :nb] = J_eb
    columns[:, nb:nb + m] = scale * C_Q_e.T
    columns[:, nb + m] = r_e
    responses = inverse @ columns
    rows = np.empty((b1 - b0 + m, ne))  # [J_be; scale C_x,e]: the rows that couple to e
    rows[:b1 - b0] = J_be
    rows[b1 - b0:] = scale * C_x_e
    update = rows @ responses  # the Schur complement's part and the rhs's, in one product
    for i in range(b1 - b0 + m):
        ai = b0 + i if i < b1 - b0 else nf + i - (b1 - b0)
        for j in range(nb + m):
            A[ai, b0 + j if j < nb else nf + j - nb] -= update[i, j]
        rhs[ai] -= update[i, nb + m]
    return responses


@kernel
def bordered_solve(BI, F, r, J_bb, J_be, J_eb, C_Q, C_x, scale, responses):
    """The Newton increment dx for residual ``r`` (bodies' rows, then constraint rows) of the
    Problem in tables BI, F (stepper.tables; each body's frozen elastic inverse at O_INVERSE).
    ``J_bb``, ``J_be``, ``J_eb``: per body its frame-frame, frame-elastic and elastic-frame
    blocks; C_Q over coordinates and C_x over unknowns are the constraint Jacobians (rows and
    columns scaled by ``scale``). A body's elastic unknowns e couple to its own frame unknowns b
    and to the multipliers m only, so eliminating them subtracts [J_be; C_x,e] inv
    [J_eb, C_Q,e^T] from the (b, m) rows and columns. ``responses``: a list of one entry per
    body that receives each body's responses (given by the caller, which reuses it)."""
    nb, n, m = BI.shape[0], C_Q.shape[1], C_Q.shape[0]
    nf = 0
    for b in range(nb):
        nf += BI[b, BORDER]
    border = np.empty(nf, np.int64)  # the frame unknowns' indices, in the small system's order
    at = 0
    for b in range(nb):
        for i in range(BI[b, BORDER]):
            border[at + i] = BI[b, START] + i
        at += BI[b, BORDER]
    A = np.zeros((nf + m, nf + m))
    rhs = np.empty(nf + m)
    rhs[:nf] = r[border]
    rhs[nf:] = r[n:]
    for i in range(nf):
        A[i, nf:] = scale * C_Q[:, border[i]]
        A[nf:, i] = scale * C_x[:, border[i]]
    at = 0
    for b in range(nb):
        b0, b1 = at, at + BI[b, BORDER]
        A[b0:b1, b0:b1] = J_bb[b]
        e0, e1 = BI[b, START] + BI[b, BORDER], BI[b, START] + BI[b, SIZE]
        if e1 > e0:
            inverse = F[BI[b, O_INVERSE]:BI[b, O_INVERSE] + (e1 - e0) ** 2].reshape((e1 - e0, e1 - e0))
            responses[b] = _eliminate(A, rhs, b0, b1, nf, inverse, J_be[b], J_eb[b], r[e0:e1],
                                            np.ascontiguousarray(C_Q[:, e0:e1]), np.ascontiguousarray(C_x[:, e0:e1]),
                                            scale)
        at = b1
    small = np.linalg.solve(A, -rhs) if nf + m else np.zeros(0)
    dx = np.empty(n + m)
    dx[border] = small[:nf]
    dx[n:] = small[nf:]
    at = 0
    for b in range(nb):
        b0, b1 = at, at + BI[b, BORDER]
        e0, e1 = BI[b, START] + BI[b, BORDER], BI[b, START] + BI[b, SIZE]
        if e1 > e0:  # dx_e = -(y + X dx_b + X_m dx_m) = -responses [dx_b; dx_m; 1]
            weights = np.empty(b1 - b0 + m + 1)
            weights[:b1 - b0] = small[b0:b1]
            weights[b1 - b0:b1 - b0 + m] = small[nf:]
            weights[b1 - b0 + m] = 1.0
            dx[e0:e1] = -(responses[b] @ weights)
        at = b1
    return dx
