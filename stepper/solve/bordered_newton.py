"""Newton's linear system of a Problem solved by block elimination (design notes, section 7).

Unknowns are ordered [body 1, body 2, ..., constraint multipliers]; each body's unknowns
start with its ``n_border`` frame unknowns (R, theta; a point mass's R), whose rows and
columns change from iteration to iteration, followed by its elastic unknowns (q_f in FFR,
lambda in IBS), whose block c_a M_ff + K_ff (FFR) or I (IBS, Eq. 20) is constant up to
the small spin terms. That block is inverted once and kept (a modified Newton: exact
residuals, so the answer is exact; the iteration matrix is refreshed when a step needs many
iterations), and per iteration only the small system over the frame unknowns and the
multipliers is formed (its Schur complement) and solved. An iteration whose blocks are the last
one's (the spatial loop's residual-only iterations) re-solves with that Schur complement's factors
and the kept responses (bordered_resolve): one product of the frozen block with r_e per body.

The frame rows and the constraints depend on the elastic coordinates q_e, which are the
elastic unknowns e in FFR and G lambda (plus a known part) in IBS (Eq. 17): q_e = T e with
T = I or G. Their blocks are kept over q_e (J_be, C_Q), and a convolution body's frozen block
as [E^-1; G E^-1]: the Schur complement needs the coordinates' responses G E^-1 [...], and the
unknowns' increment is one product E^-1 v after the small solve. So an iteration makes no
product with G, and the increment comes back in the unknowns (dx) and the coordinates (dq).
"""
import numpy as np

from stepper.runtime.compiled import kernel, shaped
from stepper.runtime.dense import factor_in_place, matmul, matvec, solve_factored, upper_solve
from stepper.model.tables import BORDER, CONVOLUTION, O_INVERSE, SIZE, START


@kernel
def _border_count(BI):
    """The frame unknowns of all bodies: the small system's rows, less the multipliers'."""
    nf = 0
    for b in range(BI.shape[0]):
        nf += BI[b, BORDER]
    return nf


@kernel
def _body_work_size(nb, ne, m):
    """Doubles of one body's part of the workspace (bordered_work_size): its Newton blocks (nb x nb, nb x ne, ne x nb),
    the columns [J_eb, scale C_Q,e^T, r_e] and the coordinates' responses T E^-1 [...] (ne x
    (nb + m + 1) each), the coupling rows [J_be; scale C_Q,e] (nb + m rows), their product with
    the responses (nb + m rows) and the elastic unknowns' right-hand side (ne)."""
    return nb * nb + 2 * nb * ne + 2 * ne * (nb + m + 1) + (nb + m) * ne + (nb + m) * (nb + m + 1) + ne


@kernel
def _small_size(BI, m):
    """Doubles of the small system's part of the workspace: A (its factors), rhs and the pivots."""
    nf = _border_count(BI)
    return (nf + m) * (nf + m) + 2 * (nf + m)


@kernel
def bordered_work_size(BI, m):
    """Doubles of the workspace bordered_solve fills (one flat array, made once per run): the
    small system (_small_size), then each body's part (_body_work_size)."""
    size = _small_size(BI, m)
    for b in range(BI.shape[0]):
        size += _body_work_size(BI[b, BORDER], BI[b, SIZE] - BI[b, BORDER], m)
    return size


@kernel
def _body_work(BI, m, b):
    """Body b's part of the workspace: its offset, frame and elastic unknowns' counts."""
    o = _small_size(BI, m)
    for c in range(b):
        o += _body_work_size(BI[c, BORDER], BI[c, SIZE] - BI[c, BORDER], m)
    return o, BI[b, BORDER], BI[b, SIZE] - BI[b, BORDER]


@kernel
def newton_blocks(BI, m, work, b):
    """Body b's Newton blocks in bordered_solve's workspace ``work``: frame-frame (nb x nb),
    frame-elastic over the coordinates (nb x ne) and elastic-frame (ne x nb), for the body's
    terms to fill."""
    o, nb, ne = _body_work(BI, m, b)
    return shaped(work, o, (nb, nb)), shaped(work, o + nb * nb, (nb, ne)), shaped(work, o + nb * (nb + ne), (ne, nb))


@kernel
def _elimination_work(BI, m, work, b):
    """Body b's columns, responses, rows, update and right-hand side (_body_work_size)."""
    o, nb, ne = _body_work(BI, m, b)
    o += nb * (nb + 2 * ne)
    k = nb + m + 1
    columns, responses = shaped(work, o, (ne, k)), shaped(work, o + ne * k, (ne, k))
    o += 2 * ne * k
    rows = shaped(work, o, (nb + m, ne))
    o += (nb + m) * ne
    update = shaped(work, o, (nb + m, k))
    o += (nb + m) * k
    return columns, responses, rows, update, work[o:o + ne]


@kernel
def frozen_size(BI, b):
    """Doubles of body b's frozen block: E^-1, and for a convolution body also G E^-1."""
    ne = BI[b, SIZE] - BI[b, BORDER]
    return (2 if BI[b, CONVOLUTION] else 1) * ne * ne


@kernel
def _eliminate(A, rhs, b0, b1, nf, frozen, J_be, J_eb, r_e, C_Q_e, G_e, scale, columns, responses, rows, update):
    """Eliminate one body's elastic unknowns from the small system (A, rhs) in place: its
    frame unknowns are positions b0:b1, the multipliers nf: on. Fills ``responses`` with the
    elastic coordinates' responses T E^-1 [J_eb, scale G_e^T, r_e] (to the frame unknowns,
    the multipliers, r_e), ``frozen`` being E^-1 or [E^-1; G E^-1]; the constraint rows are
    scale C_Q,e. ``columns``, ``rows``, ``update``: workspace (bordered_work_size)."""
    nb, m, ne = J_eb.shape[1], C_Q_e.shape[0], r_e.size
    for i in range(ne):  # one product, one pass over the frozen block
        for j in range(nb):
            columns[i, j] = J_eb[i, j]
        for j in range(m):
            columns[i, nb + j] = scale * G_e[j, i]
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
def _small_system(BI, m, work):
    """The small system's matrix (its factors after a solve), right-hand side and pivots in the workspace."""
    k = _border_count(BI) + m
    return shaped(work, 0, (k, k)), work[k * k:k * (k + 1)], work[k * (k + 1):k * (k + 2)]


@kernel
def bordered_solve(BI, F, r, C_Q, G, compliance, scale, work, dx, dq):
    """The Newton increment for residual ``r`` (bodies' rows, then constraint rows) of the
    Problem in tables BI, F (stepper.model.tables; each body's frozen block at O_INVERSE), in the
    unknowns into dx (bodies', then multipliers) and in the coordinates into dq. ``work``:
    bordered_work_size(BI, m) doubles, holding per body its frame-frame, frame-elastic (over the
    coordinates) and elastic-frame blocks (newton_blocks); C_Q the constraint Jacobian over the
    coordinates, the constraint rows' block, and G^T the multipliers' columns (both scaled by
    ``scale``): G = C_Q where the constraint force is C_Q^T lambda (the planar loop passes C_Q
    twice); the spatial loop's G is the rows' velocity matrix, its C_Q carries T(psi) in the
    rotation columns. ``compliance``: -compliance[j] on the diagonal of the first
    compliance.size multipliers' rows (the spatial loop's border rows of force elements between
    two bodies; empty: none). A body's elastic unknowns e couple to its own frame unknowns b and to
    the multipliers m only, so eliminating them subtracts [J_be; C_Q,e] T E^-1 [J_eb, G_e^T]
    from the (b, m) rows and columns. The small system's factors and the responses stay in ``work``
    for bordered_resolve."""
    nb, n, m, nf = BI.shape[0], C_Q.shape[1], C_Q.shape[0], _border_count(BI)
    A, rhs, pivots = _small_system(BI, m, work)
    A[:] = 0.0
    at = 0
    for b in range(nb):  # the frame unknowns, in the small system's order
        for i in range(BI[b, BORDER]):
            row = BI[b, START] + i
            rhs[at] = r[row]
            for j in range(m):
                A[at, nf + j] = scale * G[j, row]
                A[nf + j, at] = scale * C_Q[j, row]
            at += 1
    for j in range(m):
        rhs[nf + j] = r[n + j]
    for j in range(compliance.size):
        A[nf + j, nf + j] = -compliance[j]
    at = 0
    for b in range(nb):
        b0, b1 = at, at + BI[b, BORDER]
        J_bb, J_be, J_eb = newton_blocks(BI, m, work, b)
        A[b0:b1, b0:b1] = J_bb
        e0, e1 = BI[b, START] + BI[b, BORDER], BI[b, START] + BI[b, SIZE]
        if e1 > e0:
            columns, responses, rows, update, _ = _elimination_work(BI, m, work, b)
            frozen = shaped(F, BI[b, O_INVERSE], (frozen_size(BI, b) // (e1 - e0), e1 - e0))
            _eliminate(A, rhs, b0, b1, nf, frozen, J_be, J_eb, r[e0:e1], C_Q[:, e0:e1], G[:, e0:e1], scale, columns,
                       responses, rows, update)
        at = b1
    for i in range(nf + m):
        rhs[i] = -rhs[i]
    factor_in_place(A, pivots, rhs)
    upper_solve(A, rhs)  # rhs is now the small system's solution
    _increments(BI, F, n, m, work, dx, dq)


@kernel
def bordered_resolve(BI, F, r, work, dx, dq):
    """bordered_solve's increment for another residual ``r`` of the same blocks, constraint rows and
    frozen blocks as its last call on ``work``: the small system's factors and the responses to the
    frame unknowns and multipliers kept, only r_e's responses T E^-1 r_e and their part of the small
    right-hand side formed (the same arithmetic as bordered_solve's, without its products over them)."""
    nb, n, m = BI.shape[0], dq.size, dx.size - dq.size
    nf = _border_count(BI)
    A, rhs, pivots = _small_system(BI, m, work)
    at = 0
    for b in range(nb):
        for i in range(BI[b, BORDER]):
            rhs[at] = r[BI[b, START] + i]
            at += 1
    for j in range(m):
        rhs[nf + j] = r[n + j]
    at = 0
    for b in range(nb):
        b0, b1 = at, at + BI[b, BORDER]
        e0, e1 = BI[b, START] + BI[b, BORDER], BI[b, START] + BI[b, SIZE]
        if e1 > e0:
            columns, responses, rows, update, _ = _elimination_work(BI, m, work, b)
            k = columns.shape[1] - 1
            frozen = shaped(F, BI[b, O_INVERSE], (frozen_size(BI, b) // (e1 - e0), e1 - e0))
            columns[:, k] = r[e0:e1]
            matvec(frozen[frozen.shape[0] - (e1 - e0):], r[e0:e1], responses[:, k])
            matvec(rows, responses[:, k], update[:, k])
            for i in range(b1 - b0 + m):
                rhs[b0 + i if i < b1 - b0 else nf + i - (b1 - b0)] -= update[i, k]
        at = b1
    for i in range(nf + m):
        rhs[i] = -rhs[i]
    solve_factored(A, pivots, rhs)
    _increments(BI, F, n, m, work, dx, dq)


@kernel
def _increments(BI, F, n, m, work, dx, dq):
    """dx, dq from the small system's solution (its right-hand side's place in ``work``): the frame
    unknowns and multipliers, then each body's elastic ones by back-substitution."""
    nb, nf = BI.shape[0], _border_count(BI)
    rhs = _small_system(BI, m, work)[1]
    at = 0
    for b in range(nb):
        for i in range(BI[b, BORDER]):
            dx[BI[b, START] + i] = dq[BI[b, START] + i] = rhs[at]
            at += 1
    for j in range(m):
        dx[n + j] = rhs[nf + j]
    at = 0
    for b in range(nb):
        b0, b1 = at, at + BI[b, BORDER]
        e0, e1 = BI[b, START] + BI[b, BORDER], BI[b, START] + BI[b, SIZE]
        columns, responses, _, _, right = _elimination_work(BI, m, work, b)
        _back_substitute(responses, rhs, b0, b1, nf, dq[e0:e1])  # dq_e = -T E^-1 [...][dx_b; dx_m; 1]
        if BI[b, CONVOLUTION]:  # dx_e = -E^-1 [...][dx_b; dx_m; 1], the right-hand side first
            _back_substitute(columns, rhs, b0, b1, nf, right)
            inverse = shaped(F, BI[b, O_INVERSE], (e1 - e0, e1 - e0))
            matvec(inverse, right, dx[e0:e1])
        else:
            dx[e0:e1] = dq[e0:e1]
        at = b1
