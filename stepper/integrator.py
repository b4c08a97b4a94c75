"""Newmark time stepping with Newton iterations, shared by every method.

A ``Problem`` is a list of bodies and, per body, how its unknowns map to coordinates:
``direct`` (the unknowns are Q, as in FFR and the linear model) or ``convolution``
(floating IBS: the unknowns are [q_t, lambda] and q_f comes from the IRFs, Eq. 17).
"""
import time as _time
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import block_diag

from stepper.blas import serial_blas
from stepper.bordered_newton import BorderedNewton
from stepper.history import HISTORIES, first_sample, samples_held
from stepper.newmark import Newmark


@dataclass(frozen=True)
class NewtonSettings:
    """A step has converged when no coordinate changes by more than
    tolerance + relative * (the largest coordinate magnitude of the step): the absolute floor
    (m or rad) for bodies near the origin, the relative part for round-off at large motions."""

    tolerance: float = 1e-12  # m or rad
    max_iterations: int = 25
    refresh_after: int = 2  # iterations of a step after which the frozen elastic blocks are refactored,
    refresh_interval: int = 10  # if they are at least this many steps old (an inverse costs more than an iteration)
    relative: float = 1e-12  # of the largest |coordinate|

    def threshold(self, Q) -> float:
        return self.tolerance + self.relative * float(np.max(np.abs(Q), initial=0.0))


class NewtonFailure(RuntimeError):
    def __init__(self, step, t, residual_norm, iterations, changes=(), threshold=None, scale=0.0):
        self.step, self.t, self.residual_norm = step, t, residual_norm
        super().__init__(f"Newton did not converge at step {step} (t = {t:.6g} s) after {iterations} iterations: "
                         f"residual norm {residual_norm:.3e}. {diagnosis(changes, threshold, scale)} (a partial "
                         "result file is kept, marked incomplete)")


ROUND_OFF_ULPS = 1e4  # increments below this many ulps of the coordinates are round-off


def diagnosis(changes, threshold, scale) -> str:
    """The likely cause, from the increments the failing step saw."""
    if len(changes) < 3 or threshold is None:
        return "Fix: reduce dt, or check the loads and initial conditions"
    first, last = changes[-3], changes[-1]
    if last <= ROUND_OFF_ULPS * np.finfo(float).eps * max(scale, 1.0) and last <= first:
        return (f"The increments stalled at {last:.2e}, round-off of coordinates of {scale:.3g}, above the "
                f"convergence threshold {threshold:.2e} (m or rad). Fix: raise solver.newton_tolerance")
    trend = "grew" if last > first else "stopped shrinking"
    return (f"The increments {trend} ({first:.2e} -> {last:.2e}, threshold {threshold:.2e}): the step is too "
            "large for the motion, or the coupling is unstable. Fix: reduce dt, or check the loads, initial "
            "conditions and IRFs")


class DirectCoordinates:
    """The unknowns are the body's coordinates Q themselves."""

    def __init__(self, body):
        self.body = body

    def start(self, Q0, dQ0, ddQ0, nm, n_steps):
        pass

    def guess(self, Q_pred):
        return Q_pred

    def coordinates(self, x):
        return x

    def residual(self, t, x, Q, dQ, ddQ):
        return self.body.residual(t, Q, dQ, ddQ)

    @property
    def n_border(self):
        return self.body.n_border

    def newton_terms(self, t, x, Q, dQ, ddQ, nm):
        """Residual and Newton's matrix in the frame rows and columns (the body's)."""
        return self.body.newton_terms(t, Q, dQ, ddQ, nm)

    def elastic_iteration_block(self, t, x, Q, dQ, ddQ, nm):
        return self.body.elastic_iteration_block(t, Q, dQ, ddQ, nm)

    def change(self, dx):
        return dx

    def in_unknowns(self, A):
        """Columns over Q re-expressed over the unknowns: A dQ/dx."""
        return A

    def commit(self, x, Q):
        pass


class ConvolutionCoordinates:
    """Floating IBS (Eq. 14, 17, 18): q_f = history + H_1 dt/2 (lambda_n + lambda_{n+1}).
    ``kernel``: the IRF H[n, n, n_t] (array or StoredIRF) or a Realization; ``history`` names
    the way Eq. 18's history sum is evaluated (stepper.history.HISTORIES)."""

    def __init__(self, body, kernel, dt: float, history="partitioned"):
        if history not in HISTORIES:
            raise ValueError(f"unknown history {history!r}; use one of {', '.join(HISTORIES)}")
        first = first_sample(kernel)
        if first.shape != (body.coords.n, body.coords.n):
            raise ValueError(f"{body.name}: IRF size {first.shape} does not match the body's {body.coords.n} "
                             "elastic coordinates")
        self.body, self.kernel, self.dt, self.kind = body, kernel, dt, history
        self.G = first * dt / 2  # Eq. 17: q_{f,n+1} = q_hist + G lambda_{n+1}
        # for the guess; a pseudo-inverse where H_1 is singular (a realization in fewer modes than coordinates)
        self.G_inverse = np.linalg.pinv(self.G, rcond=1e-12)

    def start(self, Q0, dQ0, ddQ0, nm, n_steps):
        if abs(nm.dt - self.dt) > 1e-12 * self.dt:
            raise ValueError(f"{self.body.name}: the IRFs were made with dt = {self.dt} s but the run uses "
                             f"dt = {nm.dt} s. Fix: regenerate the body file with `fibs irf --dt {nm.dt}`")
        if (nm.beta, nm.gamma) != (0.25, 0.5):
            raise ValueError("floating IBS is consistent with Newmark's average acceleration rule only: "
                             "use beta = 1/4, gamma = 1/2")
        if np.any(Q0[3:]) or np.any(dQ0[3:]):
            raise ValueError("floating IBS starts from an undeformed body at rest in its frame (q_f = 0)")
        if samples_held(self.kernel) < n_steps + 1:
            raise ValueError(f"{self.body.name}: the IRFs cover {(self.kernel.shape[2] - 1) * self.dt:g} s, the "
                             f"run {n_steps * nm.dt:g} s. Fix: regenerate with a longer `fibs irf --duration`, "
                             "or use the recursive history")
        self.history = HISTORIES[self.kind](self.kernel, n_steps + 1)
        self.kernel = None  # the history keeps what it needs (the IRF itself stays in the file)
        self.lam = self.body.M_ff @ ddQ0[3:]  # lambda_0: q_f0 = 0, so M_ff q_f'' = lambda
        self._prepare()

    def _prepare(self):
        self.q_known = self.history.history() + self.G @ self.lam  # Eq. 18, q underline

    def guess(self, Q_pred):
        """The lambda that puts q_f at Newmark's predictor, as FFR's first iterate (Eq. 17
        solved for lambda, least squares where H_1 is singular)."""
        return np.concatenate([Q_pred[:3], self.G_inverse @ (Q_pred[3:] - self.q_known)])

    def coordinates(self, x):
        return np.concatenate([x[:3], self.q_known + self.G @ x[3:]])  # Eq. 17

    def residual(self, t, x, Q, dQ, ddQ):
        return self.body.residual(t, Q, dQ, ddQ, coupling=x[3:])

    n_border = 3

    def newton_terms(self, t, x, Q, dQ, ddQ, nm):
        """Residual with lambda = x[3:] and Eq. 20's matrix (scaled by 1/(beta dt^2)),
        d residual / d(q_t, lambda), in the frame rows and columns."""
        r, J_bb, J_be, J_eb = self.body.newton_terms(t, Q, dQ, ddQ, nm, coupling=x[3:])
        return r, J_bb, J_be @ self.G, J_eb

    def elastic_iteration_block(self, t, x, Q, dQ, ddQ, nm):
        """Eq. 20's lambda block. For Newmark-consistent IRFs (M_ff/(beta dt^2) + K_ff) H_1 dt/2
        = I, the identity, plus the spin terms through G."""
        J = self.body.elastic_iteration_block(t, Q, dQ, ddQ, nm, coupling=True) @ self.G
        J[np.diag_indices_from(J)] += 1.0
        return J

    def change(self, dx):
        return np.concatenate([dx[:3], self.G @ dx[3:]])

    def in_unknowns(self, A):
        return np.hstack([A[:, :3], A[:, 3:] @ self.G])

    def commit(self, x, Q):
        lam_new = x[3:]
        self.history.push((self.lam + lam_new) * self.dt / 2)
        self.lam = lam_new
        self._prepare()


@dataclass
class Problem:
    """Bodies, their coordinate strategies and the joints between them (Eq. 23)."""

    bodies: list
    coordinates: list  # one coordinate strategy per body
    joints: list = field(default_factory=list)
    independent_velocities: tuple = ()  # (body name, coordinate index) kept as given at t = 0
    conserve_momenta: bool = True  # free floating bodies: see conserve_momenta()

    def __post_init__(self):
        sizes = [b.n for b in self.bodies]
        names = [b.name for b in self.bodies]
        if len(set(names)) != len(names):
            raise ValueError(f"body names must be unique, got {names}")
        self.slices = [slice(int(s - n), int(s)) for s, n in zip(np.cumsum(sizes), sizes)]
        self.n = int(sum(sizes))
        for j in self.joints:
            j.bind(self)
        self.n_constraints = sum(j.n_eq for j in self.joints)
        ends = np.cumsum([j.n_eq for j in self.joints], dtype=int)
        self.joint_rows = [slice(int(e - j.n_eq), int(e)) for j, e in zip(self.joints, ends)]
        self.multipliers = np.zeros(self.n_constraints)

    def split(self, v):
        return [v[s] for s in self.slices]

    def constraints(self, t, Q):
        return np.concatenate([j.value(t, Q) for j in self.joints]) if self.joints else np.zeros(0)

    def constraint_jacobian(self, t, Q):
        C_Q = np.zeros((self.n_constraints, self.n))
        for j, rows in zip(self.joints, self.joint_rows):
            j.add_jacobian(C_Q[rows], t, Q)
        return C_Q

    def constraint_time_derivatives(self, t):
        if not self.joints:
            return np.zeros(0), np.zeros(0)
        parts = [j.time_derivatives(t) for j in self.joints]
        return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])

    def constraint_acceleration_rhs(self, t, Q, dQ):
        """tau of Eq. 26: C_Q Qdd = tau = -C_tt - (d C_Q/dt) Qdot, the Jacobian's rate by
        central differences along Qdot."""
        _, C_tt = self.constraint_time_derivatives(t)
        h = 1e-7 / max(1.0, np.max(np.abs(dQ)))
        dC_dt = (self.constraint_jacobian(t, Q + h * dQ) - self.constraint_jacobian(t, Q - h * dQ)) / (2 * h)
        return -C_tt - dC_dt @ dQ

    def mass_matrix(self, Q):
        return block_diag(*[b.mass_matrix(Qb) for b, Qb in zip(self.bodies, self.split(Q))])

    def frame_mass_matrix(self, Q):
        """The mass matrix's rows and columns of the frame coordinates (rigid_mask)."""
        return block_diag(*[b.frame_mass_matrix(Qb) for b, Qb in zip(self.bodies, self.split(Q))])

    def rigid_mask(self):
        """The frame coordinates (R, theta, or a point mass's R), not the elastic ones."""
        mask = np.zeros(self.n, dtype=bool)
        for b, sl in zip(self.bodies, self.slices):
            mask[sl.start:sl.start + b.n_frame] = True
        return mask

    def index(self, body: str, coordinate: int) -> int:
        names = [b.name for b in self.bodies]
        if body not in names:
            raise ValueError(f"unknown body {body!r} in independent velocities; bodies: {names}")
        return self.slices[names.index(body)].start + coordinate



def consistent_initial_state(problem: Problem, t0, Q, dQ, tolerance=1e-10, project=True):
    """Positions on the constraint manifold (projected with a warning, or an error) and
    dependent velocities from C_Q Qdot + C_t = 0 (Eq. 24), the independent ones as given."""
    if not problem.joints:
        return Q, dQ
    free = problem.rigid_mask()
    C = problem.constraints(t0, Q)
    if np.max(np.abs(C)) > tolerance:
        if not project:
            raise ValueError(f"initial positions violate the joints by {np.max(np.abs(C)):.3e} m; "
                             "fix the initial positions or allow projection")
        violation = np.max(np.abs(C))
        for _ in range(50):
            J = problem.constraint_jacobian(t0, Q)[:, free]
            Q = Q.copy()
            Q[free] -= np.linalg.lstsq(J, C, rcond=None)[0]
            C = problem.constraints(t0, Q)
            if np.max(np.abs(C)) <= tolerance:
                break
        else:
            raise ValueError(f"initial positions violate the joints by {violation:.3e} m and projection failed")
        warnings.warn(f"initial positions violated the joints by {violation:.3e} m; projected onto them")
    fixed = np.zeros(problem.n, dtype=bool)
    for body, coordinate in problem.independent_velocities:
        fixed[problem.index(body, coordinate)] = True
    unknown = free & ~fixed
    C_Q = problem.constraint_jacobian(t0, Q)
    C_t, _ = problem.constraint_time_derivatives(t0)
    rhs = -C_t - C_Q[:, ~unknown] @ dQ[~unknown]
    sol, *_ = np.linalg.lstsq(C_Q[:, unknown], rhs, rcond=None)
    if np.max(np.abs(C_Q[:, unknown] @ sol - rhs), initial=0.0) > 1e-9 * max(1.0, np.max(np.abs(rhs))):
        raise ValueError("the given initial velocities are incompatible with the joints; "
                         "prescribe fewer independent velocities")
    dQ = dQ.copy()
    dQ[unknown] = sol
    return Q, dQ


def initial_accelerations(problem: Problem, t0, Q, dQ):
    """Eq. 26 at t0: [M C_Q^T; C_Q 0] [Qdd; lambda_c] = [Q_v + F - K Q; tau]."""
    r0 = np.concatenate([b.residual(t0, Qb, dQb, np.zeros(b.n))
                         for b, Qb, dQb in zip(problem.bodies, problem.split(Q), problem.split(dQ))])
    M = problem.mass_matrix(Q)
    if not problem.joints:
        return np.linalg.solve(M, -r0)
    C_Q = problem.constraint_jacobian(t0, Q)
    tau = problem.constraint_acceleration_rhs(t0, Q, dQ)
    m = problem.n_constraints
    K = np.block([[M, C_Q.T], [C_Q, np.zeros((m, m))]])
    sol = np.linalg.solve(K, np.concatenate([-r0, tau]))
    problem.multipliers = sol[problem.n:]
    return sol[: problem.n]


def project_rates(problem: Problem, t, Q, dQ, ddQ, C_Q):
    """Mass-orthogonal projection of the frame velocities and accelerations onto the
    constraints' first and second derivatives (Eq. 24, 25), after each step (Bayo & Ledesma
    1996). Index-3 Newmark with gamma = 1/2 leaves the velocity constraint violated by an
    undamped, sign-flipping error that shows as energy error; this removes it. Elastic
    rates are left alone: in floating IBS they belong to the convolution. ``C_Q``: the
    constraint Jacobian at (t, Q)."""
    f = problem.rigid_mask()
    M = problem.frame_mass_matrix(Q)
    C_t, _ = problem.constraint_time_derivatives(t)
    Cf = C_Q[:, f]
    MinvCT = np.linalg.solve(M, Cf.T)
    S = Cf @ MinvCT
    dQ, ddQ = dQ.copy(), ddQ.copy()
    dQ[f] -= MinvCT @ np.linalg.solve(S, C_Q @ dQ + C_t)
    ddQ[f] -= MinvCT @ np.linalg.solve(S, C_Q @ ddQ - problem.constraint_acceleration_rhs(t, Q, dQ))
    return dQ, ddQ


class MomentumBalance:
    """Free floating bodies (no joints): correct the frame velocities so that linear and
    angular momentum change by exactly the trapezoidal impulse of the external loads.
    Newmark's rule conserves neither on Eq. 12 (the error is O(dt^2), 6e-6 relative on
    the paper beam); this projection onto the momentum balance (Hairer, Lubich & Wanner,
    IV.4) removes it. Elastic rates are left alone, so IBS and FFR stay identical. Each
    body's momentum and load rate at the last step are kept for the next."""

    def __init__(self, problem: Problem, nm: Newmark, t, Q, dQ):
        self.dt = nm.dt
        self.bodies = [(b, sl) for b, sl in zip(problem.bodies, problem.slices)
                       if hasattr(b, "momentum_matrix") and b.floating]
        self.last = [(b.momentum_matrix(Q[sl]) @ dQ[sl], b.momentum_rate(t, Q[sl])) for b, sl in self.bodies]

    def correct(self, t, Q, dQ):
        dQ = dQ.copy()
        for i, (body, sl) in enumerate(self.bodies):
            momentum, rate = self.last[i]
            new_rate = body.momentum_rate(t, Q[sl])
            Pi = body.momentum_matrix(Q[sl])
            dQ[sl.start:sl.start + 3] += np.linalg.solve(Pi[:, :3], momentum + self.dt / 2 * (rate + new_rate)
                                                         - Pi @ dQ[sl])
            self.last[i] = (Pi @ dQ[sl], new_rate)
        return dQ


@serial_blas()
def run(problem: Problem, nm: Newmark, duration: float, newton=NewtonSettings(), observe=None,
        progress=None):
    """Integrate from t = 0 to ``duration``; ``observe(step, t, Q, dQ, ddQ)`` after each step.

    Joints are enforced at position level (index-3 Newmark, Eq. 27 with C(Q_{n+1}) = 0 in
    place of its acceleration form), so constraints do not drift. Returns statistics;
    raises NewtonFailure (after observing the steps done) if a step fails.
    """
    n_steps = int(round(duration / nm.dt))
    if n_steps < 1:
        raise ValueError(f"duration {duration} s is shorter than one step dt = {nm.dt} s")
    started = _time.perf_counter()
    Q = np.concatenate([b.initial_state()[0] for b in problem.bodies])
    dQ = np.concatenate([b.initial_state()[1] for b in problem.bodies])
    Q, dQ = consistent_initial_state(problem, 0.0, Q, dQ)
    ddQ = initial_accelerations(problem, 0.0, Q, dQ)
    for c, Qb, dQb, ddQb in zip(problem.coordinates, problem.split(Q), problem.split(dQ), problem.split(ddQ)):
        c.start(Qb, dQb, ddQb, nm, n_steps)
    if observe:
        observe(0, 0.0, Q, dQ, ddQ)
    m = problem.n_constraints
    # constraint rows and multipliers scaled like the inertia terms (conditioning)
    scale = nm.c_a * max(np.max(np.abs(np.diag(b.mass_matrix(Qb)))) for b, Qb in zip(problem.bodies, problem.split(Q)))
    lam = problem.multipliers / scale
    iterations, max_violation = 0, 0.0
    newton_system = BorderedNewton(problem)
    refreshed = 1  # the step whose iterate the frozen blocks are from
    balance = MomentumBalance(problem, nm, 0.0, Q, dQ) if problem.conserve_momenta and not m else None
    for step in range(1, n_steps + 1):
        t = step * nm.dt
        a_int, v_int = nm.history_terms(Q, dQ, ddQ)
        Q_pred = nm.predictor(Q, dQ, ddQ)
        x = [c.guess(Qp) for c, Qp in zip(problem.coordinates, problem.split(Q_pred))]
        changes = []
        for it in range(newton.max_iterations):
            Qn = np.concatenate([c.coordinates(xb) for c, xb in zip(problem.coordinates, x)])
            ddQn, dQn = nm.new_rates(Qn, a_int, v_int)
            parts = list(zip(problem.coordinates, x, problem.split(Qn), problem.split(dQn), problem.split(ddQn)))
            terms = [c.newton_terms(t, *p, nm) for c, *p in parts]
            r = np.concatenate([tb[0] for tb in terms])
            if (step == 1 and it == 0) or (it == newton.refresh_after and step - refreshed >= newton.refresh_interval):
                newton_system.refresh(t, parts, nm)  # slow: refactor the frozen blocks
                refreshed = step
            C_Q = C_x = None
            if m:
                C_Q = problem.constraint_jacobian(t, Qn)
                C_x = np.hstack([c.in_unknowns(C_Q[:, sl]) for c, sl in zip(problem.coordinates, problem.slices)])
                r = np.concatenate([r + scale * C_Q.T @ lam, scale * problem.constraints(t, Qn)])
            dx = newton_system.solve([tb[1:] for tb in terms], r, C_Q, C_x, scale)
            iterations += 1
            dxs = problem.split(dx[: problem.n])
            x = [xb + d for xb, d in zip(x, dxs)]
            lam = lam + dx[problem.n:]
            change = max(np.max(np.abs(c.change(d)), initial=0.0) for c, d in zip(problem.coordinates, dxs))
            changes.append(change)
            if change <= newton.threshold(Qn):
                break
        else:
            raise NewtonFailure(step, t, float(np.linalg.norm(r)), newton.max_iterations, changes,
                                newton.threshold(Qn), float(np.max(np.abs(Qn))))
        Q = np.concatenate([c.coordinates(xb) for c, xb in zip(problem.coordinates, x)])
        ddQ, dQ = nm.new_rates(Q, a_int, v_int)
        if balance:
            dQ = balance.correct(t, Q, dQ)
        if m:
            C_Q = problem.constraint_jacobian(t, Q)
            dQ, ddQ = project_rates(problem, t, Q, dQ, ddQ, C_Q)
            # reactions consistent with the projected accelerations (second order in dt)
            r = np.concatenate([c.residual(t, xb, *p) for c, xb, p in
                                zip(problem.coordinates, x, zip(problem.split(Q), problem.split(dQ), problem.split(ddQ)))])
            problem.multipliers = np.linalg.lstsq(C_Q.T, -r, rcond=None)[0]
        for c, xb, Qb in zip(problem.coordinates, x, problem.split(Q)):
            c.commit(xb, Qb)
        if m:
            max_violation = max(max_violation, float(np.max(np.abs(problem.constraints(t, Q)))))
        if observe:
            observe(step, t, Q, dQ, ddQ)
        if progress:
            progress(step, n_steps)
    wall = _time.perf_counter() - started
    return {"steps": n_steps, "newton_iterations": iterations, "wall_s": wall,
            "mean_iterations": iterations / n_steps, "max_constraint_violation": max_violation}
