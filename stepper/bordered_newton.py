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


@kernel
def _eliminate(A, rhs, b0, b1, nf, inverse, J_be, J_eb, r_e, C_Q_e, C_x_e, scale):
    """Eliminate one body's elastic unknowns from the small system (A, rhs) in place: its
    frame unknowns are positions b0:b1, the multipliers nf: on. Returns the elastic
    unknowns' response to the frame unknowns X, to the multipliers X_m, and to r_e, y."""
    X = inverse @ J_eb
    y = inverse @ r_e
    X_m = inverse @ (scale * C_Q_e.T)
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


class BorderedNewton:
    def __init__(self, problem):
        self.problem = problem
        starts = [sl.start for sl in problem.slices]
        self.border = [slice(s, s + c.n_border) for s, c in zip(starts, problem.coordinates)]
        self.elastic = [slice(s + c.n_border, sl.stop) for s, c, sl in zip(starts, problem.coordinates, problem.slices)]
        offsets = np.concatenate([[0], np.cumsum([c.n_border for c in problem.coordinates])]).astype(int)
        self.border_pos = [slice(a, b) for a, b in zip(offsets[:-1], offsets[1:])]  # positions in the small system
        self.n_frame = int(offsets[-1])  # the small system: frame unknowns, then the multipliers
        self.n_small = self.n_frame + problem.n_constraints
        self.all_border = np.concatenate([np.arange(b.start, b.stop) for b in self.border]).astype(int)
        self.inverses = [None] * len(self.border)
        self._no_rows = [np.zeros((0, e.stop - e.start)) for e in self.elastic]  # constraint rows without joints

    def refresh(self, t, parts, nm):
        """Invert each body's elastic block at the given iterate (``parts`` as in solve)."""
        for i, (c, *state) in enumerate(parts):
            if self.elastic[i].start < self.elastic[i].stop:
                self.inverses[i] = np.linalg.inv(c.elastic_iteration_block(t, *state, nm))

    def solve(self, borders, r, C_Q=None, C_x=None, scale=1.0):
        """The Newton increment dx for residual ``r`` (bodies' rows, then constraint rows).
        ``borders``: per body (frame-frame, frame-elastic, elastic-frame) blocks; C_Q over
        coordinates and C_x over unknowns are the constraint Jacobians (rows and columns
        scaled by ``scale``). A body's elastic unknowns e couple to its own frame unknowns b
        and to the multipliers m only, so eliminating them subtracts [J_be; C_x,e] inv
        [J_eb, C_Q,e^T] from the (b, m) rows and columns."""
        nf, n = self.n_frame, self.problem.n
        m = self.n_small - nf
        A = np.zeros((self.n_small, self.n_small))
        rhs = np.empty(self.n_small)
        rhs[:nf] = r[self.all_border]
        rhs[nf:] = r[n:]
        if m:
            A[:nf, nf:] = scale * C_Q[:, self.all_border].T
            A[nf:, :nf] = scale * C_x[:, self.all_border]
        solutions = []
        for i, (J_bb, J_be, J_eb) in enumerate(borders):
            b, e = self.border_pos[i], self.elastic[i]
            A[b, b] = J_bb
            if e.start < e.stop:
                C_Q_e, C_x_e = (C_Q[:, e], C_x[:, e]) if m else (self._no_rows[i], self._no_rows[i])
                solutions.append((b, e, *_eliminate(A, rhs, b.start, b.stop, nf, self.inverses[i], J_be, J_eb, r[e],
                                                    C_Q_e, C_x_e, float(scale))))
        small = np.linalg.solve(A, -rhs)
        dx = np.empty(n + m)
        dx[self.all_border] = small[:nf]
        dx[n:] = small[nf:]
        for b, e, X, X_m, y in solutions:
            dx[e] = -(y + X @ small[b] + X_m @ small[nf:])
        return dx
