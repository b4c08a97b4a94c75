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
    frame unknowns are positions b0:b1, the multipliers nf: on. Returns the elastic
    unknowns' response to the frame unknowns X, to the multipliers X_m, and to r_e, y."""
    nb, m = J_eb.shape[1], C_Q_e.shape[0]
    columns = np.empty((r_e.size, nb + m + 1))  # one product, one pass over the inverse
    columns[:, :nb] = J_eb
    columns[:, nb:nb + m] = scale * C_Q_e.T
    columns[:, nb + m] = r_e
    responses = inverse @ columns
    X, X_m, y = responses[:, :nb].copy(), responses[:, nb:nb + m].copy(), responses[:, nb + m].copy()
    if b1 > b0:
        A[b0:b1, b0:b1] -= J_be @ X
        rhs[b0:b1] -= J_be @ y
    if C_x_e.shape[0]:
        C_e = scale * C_x_e
        if b1 > b0:
            A[b0:b1, nf:] -= J_be @ X_m
            A[nf:, b0:b1] -= C_e @ X
        A[nf:, nf:] -= C_e @ X_m
        rhs[nf:] -= C_e @ y
    return X, X_m, y


@kernel
def bordered_solve(BI, F, r, J_bb, J_be, J_eb, C_Q, C_x, scale, X, X_m, y):
    """The Newton increment dx for residual ``r`` (bodies' rows, then constraint rows) of the
    Problem in tables BI, F (stepper.tables; each body's frozen elastic inverse at O_INVERSE).
    ``J_bb``, ``J_be``, ``J_eb``: per body its frame-frame, frame-elastic and elastic-frame
    blocks; C_Q over coordinates and C_x over unknowns are the constraint Jacobians (rows and
    columns scaled by ``scale``). A body's elastic unknowns e couple to its own frame unknowns b
    and to the multipliers m only, so eliminating them subtracts [J_be; C_x,e] inv
    [J_eb, C_Q,e^T] from the (b, m) rows and columns. ``X``, ``X_m``, ``y``: lists of one entry
    per body that receive each body's responses (given by the caller, which reuses them)."""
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
            X[b], X_m[b], y[b] = _eliminate(A, rhs, b0, b1, nf, inverse, J_be[b], J_eb[b], r[e0:e1],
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
        if e1 > e0:
            dx[e0:e1] = -(y[b] + X[b] @ small[b0:b1] + X_m[b] @ small[nf:])
        at = b1
    return dx
