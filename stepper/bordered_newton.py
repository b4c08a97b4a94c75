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


class BorderedNewton:
    def __init__(self, problem):
        self.problem = problem
        starts = [sl.start for sl in problem.slices]
        self.border = [np.arange(s, s + c.n_border) for s, c in zip(starts, problem.coordinates)]
        self.elastic = [np.arange(s + c.n_border, sl.stop)
                        for s, c, sl in zip(starts, problem.coordinates, problem.slices)]
        m = problem.n_constraints
        nb = [b.size for b in self.border]
        offsets = np.concatenate([[0], np.cumsum(nb)])
        self.border_pos = [np.arange(offsets[i], offsets[i + 1]) for i in range(len(nb))]  # positions in the small system
        self.n_small = int(offsets[-1]) + m
        self.multiplier_pos = np.arange(offsets[-1], self.n_small)
        self.all_border = np.concatenate(self.border).astype(int)
        self.inverses = [None] * len(self.border)

    def refresh(self, t, parts, nm):
        """Invert each body's elastic block at the given iterate (``parts`` as in solve)."""
        for i, (c, *state) in enumerate(parts):
            if self.elastic[i].size:
                self.inverses[i] = np.linalg.inv(c.elastic_iteration_block(t, *state, nm))

    def solve(self, borders, r, C_Q=None, C_x=None, scale=1.0):
        """The Newton increment dx for residual ``r`` (bodies' rows, then constraint rows).
        ``borders``: per body (frame-frame, frame-elastic, elastic-frame) blocks; C_Q over
        coordinates and C_x over unknowns are the constraint Jacobians (rows and columns
        scaled by ``scale``)."""
        mp = self.multiplier_pos
        A = np.zeros((self.n_small, self.n_small))
        rhs = np.empty(self.n_small)
        rhs[: self.all_border.size] = r[self.all_border]
        rhs[mp] = r[self.problem.n:]
        blocks = []
        for i, (J_bb, J_be, J_eb) in enumerate(borders):
            bp = self.border_pos[i]
            A[np.ix_(bp, bp)] = J_bb
            e = self.elastic[i]
            if e.size:
                blocks.append((i, J_be, J_eb))
        if mp.size:
            A[:mp[0], mp] = scale * C_Q[:, self.all_border].T
            A[mp, :mp[0]] = scale * C_x[:, self.all_border]
        solutions = []
        for i, J_be, J_eb in blocks:
            e, bp = self.elastic[i], self.border_pos[i]
            A_es = np.zeros((e.size, self.n_small))  # elastic rows, small-system columns
            A_es[:, bp] = J_eb
            A_se = np.zeros((self.n_small, e.size))
            A_se[bp] = J_be
            if mp.size:
                A_es[:, mp] = scale * C_Q[:, e].T
                A_se[mp] = scale * C_x[:, e]
            X = self.inverses[i] @ A_es
            y = self.inverses[i] @ r[e]
            A -= A_se @ X
            rhs -= A_se @ y
            solutions.append((e, X, y))
        small = np.linalg.solve(A, -rhs)
        dx = np.empty(self.problem.n + mp.size)
        dx[self.all_border] = small[: self.all_border.size]
        dx[self.problem.n:] = small[mp]
        for e, X, y in solutions:
            dx[e] = -(y + X @ small)
        return dx
