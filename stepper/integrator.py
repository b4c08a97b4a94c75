"""Newmark time stepping with Newton iterations, shared by every method.

A ``Problem`` is a list of bodies and, per body, how its unknowns map to coordinates:
``direct`` (the unknowns are Q, as in FFR and the linear model) or ``convolution``
(floating IBS: the unknowns are [q_t, lambda] and q_f comes from the IRFs, Eq. 17).
"""
import time as _time
from dataclasses import dataclass, field

import numpy as np

from stepper.history import DirectHistory, PartitionedHistory
from stepper.newmark import Newmark


@dataclass(frozen=True)
class NewtonSettings:
    tolerance: float = 1e-12  # on the coordinate increment, m or rad
    max_iterations: int = 25


class NewtonFailure(RuntimeError):
    def __init__(self, step, t, residual_norm, iterations):
        self.step, self.t, self.residual_norm = step, t, residual_norm
        super().__init__(f"Newton did not converge at step {step} (t = {t:.6g} s) after {iterations} iterations: "
                         f"residual norm {residual_norm:.3e}. Fix: reduce dt, or check the loads and initial "
                         "conditions (a partial result file is kept, marked incomplete)")


class DirectCoordinates:
    """The unknowns are the body's coordinates Q themselves."""

    def __init__(self, body):
        self.body = body
        self.n_unknowns = body.n

    def start(self, Q0, dQ0, ddQ0, nm, n_steps):
        pass

    def guess(self, Q_pred):
        return Q_pred

    def coordinates(self, x):
        return x

    def residual(self, t, x, Q, dQ, ddQ):
        return self.body.residual(t, Q, dQ, ddQ)

    def iteration_matrix(self, t, x, Q, dQ, ddQ, nm):
        return self.body.iteration_matrix(t, Q, dQ, ddQ, nm)

    def change(self, dx):
        return dx

    def commit(self, x, Q):
        pass


class ConvolutionCoordinates:
    """Floating IBS (Eq. 14, 17, 18): q_f = history + H_1 dt/2 (lambda_n + lambda_{n+1})."""

    def __init__(self, body, H: np.ndarray, dt: float, history="partitioned"):
        if body.coords.n != H.shape[0]:
            raise ValueError("IRF size does not match the body's elastic coordinates")
        self.body, self.H, self.dt = body, H, dt
        self.kind = history
        self.n_unknowns = body.n
        self.G = H[:, :, 1] * dt / 2  # Eq. 17: q_{f,n+1} = q_hist + G lambda_{n+1}

    def start(self, Q0, dQ0, ddQ0, nm, n_steps):
        if abs(nm.dt - self.dt) > 1e-12 * self.dt:
            raise ValueError(f"{self.body.name}: the IRFs were made with dt = {self.dt} s but the run uses "
                             f"dt = {nm.dt} s. Fix: regenerate the body file with `fibs irf --dt {nm.dt}`")
        if (nm.beta, nm.gamma) != (0.25, 0.5):
            raise ValueError("floating IBS is consistent with Newmark's average acceleration rule only: "
                             "use beta = 1/4, gamma = 1/2")
        if np.any(Q0[3:]) or np.any(dQ0[3:]):
            raise ValueError("floating IBS starts from an undeformed body at rest in its frame (q_f = 0)")
        if self.H.shape[2] < n_steps + 1:
            raise ValueError(f"{self.body.name}: the IRFs cover {(self.H.shape[2] - 1) * self.dt:g} s, the run "
                             f"{n_steps * nm.dt:g} s. Fix: regenerate with a longer `fibs irf --duration`")
        Hist = PartitionedHistory if self.kind == "partitioned" else DirectHistory
        self.history = Hist(self.H, n_steps + 1)
        self.lam = self.body.M_ff @ ddQ0[3:]  # lambda_0: q_f0 = 0, so M_ff q_f'' = lambda
        self._prepare()

    def _prepare(self):
        self.q_known = self.history.history() + self.G @ self.lam  # Eq. 18, q underline

    def guess(self, Q_pred):
        return np.concatenate([Q_pred[:3], self.lam])

    def coordinates(self, x):
        return np.concatenate([x[:3], self.q_known + self.G @ x[3:]])  # Eq. 17

    def residual(self, t, x, Q, dQ, ddQ):
        return self.body.residual(t, Q, dQ, ddQ, coupling=x[3:])

    def iteration_matrix(self, t, x, Q, dQ, ddQ, nm):
        """Eq. 20's matrix (scaled by 1/(beta dt^2)): d residual / d(q_t, lambda). For
        Newmark-consistent IRFs (M_ff/(beta dt^2) + K_ff) H_1 dt/2 = I, the identity block."""
        J = self.body.iteration_matrix(t, Q, dQ, ddQ, nm, coupling=True)
        J[:, 3:] = J[:, 3:] @ self.G
        J[3:, 3:] += np.eye(self.G.shape[0])
        return J

    def change(self, dx):
        return np.concatenate([dx[:3], self.G @ dx[3:]])

    def commit(self, x, Q):
        lam_new = x[3:]
        self.history.push((self.lam + lam_new) * self.dt / 2)
        self.lam = lam_new
        self._prepare()


@dataclass
class Problem:
    bodies: list
    coordinates: list  # one coordinate strategy per body
    sensors: list = field(default_factory=list)

    def __post_init__(self):
        sizes = [b.n for b in self.bodies]
        self.slices = [slice(s - n, s) for s, n in zip(np.cumsum(sizes), sizes)]
        self.n = int(sum(sizes))

    def split(self, v):
        return [v[s] for s in self.slices]


def _block_diag(blocks):
    n = sum(b.shape[0] for b in blocks)
    out = np.zeros((n, n))
    i = 0
    for b in blocks:
        out[i:i + b.shape[0], i:i + b.shape[0]] = b
        i += b.shape[0]
    return out


def initial_accelerations(problem: Problem, t0, Q, dQ):
    """M(Q0) Qdd0 = Q_v + F - K Q: consistent start for Newmark."""
    out = []
    for body, Qb, dQb in zip(problem.bodies, problem.split(Q), problem.split(dQ)):
        r0 = body.residual(t0, Qb, dQb, np.zeros(body.n))
        out.append(np.linalg.solve(body.mass(Qb), -r0))
    return np.concatenate(out)


def run(problem: Problem, nm: Newmark, duration: float, newton=NewtonSettings(), observe=None,
        progress=None):
    """Integrate from t = 0 to ``duration``; ``observe(step, t, Q, dQ, ddQ)`` after each step.

    Returns statistics. Raises NewtonFailure (after observing the steps done) if a step fails.
    """
    n_steps = int(round(duration / nm.dt))
    if n_steps < 1:
        raise ValueError(f"duration {duration} s is shorter than one step dt = {nm.dt} s")
    started = _time.perf_counter()
    Q = np.concatenate([b.initial_state()[0] for b in problem.bodies])
    dQ = np.concatenate([b.initial_state()[1] for b in problem.bodies])
    ddQ = initial_accelerations(problem, 0.0, Q, dQ)
    for c, Qb, dQb, ddQb in zip(problem.coordinates, problem.split(Q), problem.split(dQ), problem.split(ddQ)):
        c.start(Qb, dQb, ddQb, nm, n_steps)
    if observe:
        observe(0, 0.0, Q, dQ, ddQ)
    iterations = 0
    for step in range(1, n_steps + 1):
        t = step * nm.dt
        a_int, v_int = nm.history_terms(Q, dQ, ddQ)
        Q_pred = nm.predictor(Q, dQ, ddQ)
        x = [c.guess(Qp) for c, Qp in zip(problem.coordinates, problem.split(Q_pred))]
        for it in range(newton.max_iterations):
            Qn = np.concatenate([c.coordinates(xb) for c, xb in zip(problem.coordinates, x)])
            ddQn, dQn = nm.new_rates(Qn, a_int, v_int)
            parts = list(zip(problem.coordinates, x, problem.split(Qn), problem.split(dQn), problem.split(ddQn)))
            r = np.concatenate([c.residual(t, *p) for c, *p in parts])
            J = _block_diag([c.iteration_matrix(t, *p, nm) for c, *p in parts])
            dx = np.linalg.solve(J, -r)
            iterations += 1
            dxs = problem.split(dx)
            x = [xb + d for xb, d in zip(x, dxs)]
            change = max(np.max(np.abs(c.change(d))) for c, d in zip(problem.coordinates, dxs))
            if change <= newton.tolerance:
                break
        else:
            raise NewtonFailure(step, t, float(np.linalg.norm(r)), newton.max_iterations)
        Q = np.concatenate([c.coordinates(xb) for c, xb in zip(problem.coordinates, x)])
        ddQ, dQ = nm.new_rates(Q, a_int, v_int)
        for c, xb, Qb in zip(problem.coordinates, x, problem.split(Q)):
            c.commit(xb, Qb)
        if observe:
            observe(step, t, Q, dQ, ddQ)
        if progress:
            progress(step, n_steps)
    wall = _time.perf_counter() - started
    return {"steps": n_steps, "newton_iterations": iterations, "wall_s": wall,
            "mean_iterations": iterations / n_steps}
