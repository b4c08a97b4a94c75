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

from stepper.model import joints as joint_equations
from stepper.runtime.blas import serial_blas
from stepper.model.bodies import load_table
from stepper.solve.bordered_newton import frozen_size
from stepper.solve.history import HISTORIES, RecursiveHistory, first_sample, samples_held
from stepper.model.joints import drives, joint_table
from stepper.solve.newmark import Newmark
from stepper.model.load_cases import buckled, compressive_ratio
from stepper.solve.step_kernel import (ALL, C_DONE, C_FAILED, C_ITERATIONS, C_REFRESHED, S_BETA, S_DT, S_GAMMA,
                                 S_MAX_ITERATIONS, S_REFRESH_AFTER, S_REFRESH_INTERVAL, S_RELATIVE, S_SCALE,
                                 S_TOLERANCE, V_CONTRACTION, V_RESIDUAL, V_SCALE, V_THRESHOLD, V_VIOLATION, _load_cases,
                                 advance, step_work_size)
from stepper.model.tables import (ACTIVE, ATTACHMENTS, BALANCED, CAPACITY, CASES, CENTRIFUGAL, CONVOLUTION, CORIOLIS, COUNT,
                            FIR, FORCES, FRAME_BODY, GX, GY, G_INVERTIBLE, HAS_DAMPING, HISTORY, I02, LINEAR_FE, MASS,
                            MODAL_STATE_SPACE, NEAR, ORDER, O_A, O_ACC, O_ACTIVE, O_ATTACHED, O_ATTACHMENT_POINTS, O_B,
                            O_BODY_FRAME, O_C, O_CA, O_CASE_WORK, O_COEFFICIENTS, O_FORCE_ATTACHMENT, O_FORCE_TABLE,
                            O_G, O_GEOMETRIC, O_GINV, O_I0, O_I03, O_I04, O_INPUT_SHAPES, O_INVERSE, O_K, O_KNOWN,
                            O_LAM, O_M, O_MODAL_LOAD, O_MOMENTUM, O_MU, O_NEAR, O_POINTS, O_PRODUCTS, O_RATE, O_RATES,
                            O_S1, O_S2, O_S3, O_SHAPES, O_STATE, O_TORQUE_TABLE, O_WEIGHT_RATES, O_WEIGHTS, SEGMENTED,
                            STATE_SPACE, STIFFENING, Buffer, body_rows)


@dataclass(frozen=True)
class NewtonSettings:
    """A step has converged when no coordinate changes by more than the threshold
    tolerance + relative * (the largest coordinate magnitude of the step): the absolute floor
    (m or rad) for bodies near the origin, the relative part for round-off at large motions; or,
    from the second iteration, when the frozen matrix's contraction measured on a recent step
    bounds the remaining error a hundredth of the threshold (stepper.solve.step_kernel)."""

    tolerance: float = 1e-12  # m or rad
    max_iterations: int = 25
    refresh_after: int = 2  # iterations of a step after which the frozen elastic blocks are refactored,
    refresh_interval: int = 10  # if they are at least this many steps old (an inverse costs more than an iteration)
    relative: float = 1e-12  # of the largest |coordinate|


class NewtonFailure(RuntimeError):
    def __init__(self, step, t, residual_norm, iterations, changes=(), threshold=None, scale=0.0):
        self.step, self.t, self.residual_norm = step, t, residual_norm
        super().__init__(f"Newton did not converge at step {step} (t = {t:.6g} s) after {iterations} iterations: "
                         f"residual norm {residual_norm:.3e}. {diagnosis(changes, threshold, scale)} (a partial "
                         "result file is kept, marked incomplete)")


class Buckling(NewtonFailure):
    """A body's K_ff + K_G(c) lost positive definiteness: its compressive pre-stress passed the
    critical load (stepper.model.load_cases). The steps done are kept, the result marked incomplete."""

    def __init__(self, step, t, body, ratio):
        self.step, self.t, self.residual_norm, self.body, self.ratio = step, t, float("nan"), body, ratio
        RuntimeError.__init__(self, f"body {body!r} buckled at t = {t:.6g} s: its compressive load reached {ratio:.4f} "
                              "times the critical one (P/P_cr, the largest eigenvalue of -K_G against K_ff), so "
                              "K_ff + K_G is no longer positive definite and the linear-elastic body cannot carry it. "
                              "Fix: keep the axial load below the critical one (the advisor warns from 0.8 of it), or "
                              "stiffen the body (a partial result file is kept, marked incomplete)")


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

    convolution = False

    def __init__(self, body):
        self.body = body

    def start(self, Q0, dQ0, ddQ0, nm, n_steps):
        pass


class ConvolutionCoordinates:
    """Floating IBS (Eq. 14, 17, 18): q_f = history + H_1 dt/2 (lambda_n + lambda_{n+1}).
    ``kernel``: the IRF H[n, n, n_t] (array or StoredIRF) or a Realization; ``history`` names
    the way Eq. 18's history sum is evaluated (stepper.solve.history.HISTORIES). The unknowns are
    [R, theta, lambda]; the step loop (stepper.solve.step_kernel) evaluates Eq. 17-20 over G."""

    convolution = True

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
        singular_values = np.linalg.svd(self.G, compute_uv=False)
        self.G_invertible = bool(singular_values.min(initial=np.inf) > 1e-12 * singular_values.max(initial=0.0))

    def start(self, Q0, dQ0, ddQ0, nm, n_steps):
        if abs(nm.dt - self.dt) > 1e-12 * self.dt:
            raise ValueError(f"{self.body.name}: the IRFs were made with dt = {self.dt} s but the run uses "
                             f"dt = {nm.dt} s. Fix: regenerate the body file with `fibs irf --dt {nm.dt}`")
        if (nm.beta, nm.gamma) != (0.25, 0.5):
            raise ValueError("floating IBS is consistent with Newmark's average acceleration rule only: "
                             "use beta = 1/4, gamma = 1/2")
        frame = self.body.n_border  # the elastic coordinates follow the frame's (planar 3, spatial 6)
        if np.any(Q0[frame:]) or np.any(dQ0[frame:]):
            raise ValueError("floating IBS starts from an undeformed body at rest in its frame (q_f = 0)")
        if samples_held(self.kernel) < n_steps + 1:
            raise ValueError(f"{self.body.name}: the IRFs cover {(self.kernel.shape[2] - 1) * self.dt:g} s, the "
                             f"run {n_steps * nm.dt:g} s. Fix: regenerate with a longer `fibs irf --duration`, "
                             "or use the recursive history")
        self.history = HISTORIES[self.kind](self.kernel, n_steps + 1)
        self.kernel = None  # the history keeps what it needs (the IRF itself stays in the file)
        self.lam = self.body.M_ff @ ddQ0[frame:]  # lambda_0: q_f0 = 0, so M_ff q_f'' = lambda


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
        self.body_table = body_rows(self.bodies, [sl.start for sl in self.slices])
        self.joint_table = joint_table(self.joints, self.bodies, [sl.start for sl in self.slices])
        self.n_constraints = sum(j.n_eq for j in self.joints)
        ends = np.cumsum([j.n_eq for j in self.joints], dtype=int)
        self.joint_rows = [slice(int(e - j.n_eq), int(e)) for j, e in zip(self.joints, ends)]
        self.multipliers = np.zeros(self.n_constraints)

    @property
    def case_bodies(self) -> list:
        """(body index, slice of the coefficients in a recorded row's tail) of the bodies whose
        load cases are weighed (stepper.model.load_cases): a file with cases, every point attached."""
        out, at = [], 3 * self.n + self.n_constraints
        for i, b in enumerate(self.bodies):
            cases = b.n_cases if getattr(b, "cases_usable", False) else 0
            if cases:
                out.append((i, slice(at, at + cases)))
                at += cases
        return out

    @property
    def n_coefficients(self) -> int:
        return sum(sl.stop - sl.start for _, sl in self.case_bodies)

    def split(self, v):
        return [v[s] for s in self.slices]

    def _tables(self):
        return (*self.body_table, *self.joint_table)

    def constraint_terms(self, t, Q):
        """C(Q, t) and C_Q."""
        C, C_Q = np.zeros(self.n_constraints), np.zeros((self.n_constraints, self.n))
        joint_equations.constraint_terms(*self._tables(), drives(self.joints, t), np.ascontiguousarray(Q, float), C, C_Q)
        return C, C_Q

    def constraints(self, t, Q):
        return self.constraint_terms(t, Q)[0]

    def constraint_jacobian(self, t, Q):
        return self.constraint_terms(t, Q)[1]

    def constraint_time_derivatives(self, t):
        return joint_equations.constraint_time_derivatives(self.joint_table[0], drives(self.joints, t),
                                                           self.n_constraints)

    def constraint_acceleration_rhs(self, t, Q, dQ):
        return joint_equations.constraint_acceleration_rhs(*self._tables(), drives(self.joints, t),
                                                           np.ascontiguousarray(Q, float),
                                                           np.ascontiguousarray(dQ, float), self.n_constraints)

    def mass_matrix(self, Q):
        return block_diag(*[b.mass_matrix(Qb) for b, Qb in zip(self.bodies, self.split(Q))])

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
    C, C_Q = problem.constraint_terms(t0, Q)
    if np.max(np.abs(C)) > tolerance:
        if not project:
            raise ValueError(f"initial positions violate the joints by {np.max(np.abs(C)):.3e} m; "
                             "fix the initial positions or allow projection")
        violation = np.max(np.abs(C))
        for _ in range(50):
            Q = Q.copy()
            Q[free] -= np.linalg.lstsq(C_Q[:, free], C, rcond=None)[0]
            C, C_Q = problem.constraint_terms(t0, Q)
            if np.max(np.abs(C)) <= tolerance:
                break
        else:
            raise ValueError(f"initial positions violate the joints by {violation:.3e} m and projection failed")
        warnings.warn(f"initial positions violated the joints by {violation:.3e} m; projected onto them")
    fixed = np.zeros(problem.n, dtype=bool)
    for body, coordinate in problem.independent_velocities:
        fixed[problem.index(body, coordinate)] = True
    unknown = free & ~fixed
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


CHUNK_SECONDS = 0.05  # wall time per call of the compiled loop: progress, flushes and signals in between
MAX_CHUNK = 4096  # steps per call at most (the buffer of their states)


def steps_of(nm: Newmark, duration: float) -> int:
    """The steps of a run of ``duration`` (s), at least one."""
    n_steps = int(round(duration / nm.dt))
    if n_steps < 1:
        raise ValueError(f"duration {duration} s is shorter than one step dt = {nm.dt} s")
    return n_steps


def given_initial_state(problem):
    """Q and dQ at t = 0 as the bodies give them, stacked."""
    return tuple(np.concatenate([b.initial_state()[k] for b in problem.bodies]) for k in (0, 1))


def loop_arrays(nm: Newmark, newton: NewtonSettings, scale: float):
    """What a compiled step loop (planar or spatial) reads and writes besides the state: its
    settings, counters, values and Newton's increments (stepper.solve.step_kernel's layout)."""
    settings = np.zeros(9)
    settings[[S_DT, S_BETA, S_GAMMA, S_TOLERANCE, S_RELATIVE, S_SCALE, S_MAX_ITERATIONS, S_REFRESH_AFTER,
              S_REFRESH_INTERVAL]] = (nm.dt, nm.beta, nm.gamma, newton.tolerance, newton.relative, scale,
                                      newton.max_iterations, newton.refresh_after, newton.refresh_interval)
    counters, values = np.zeros(5, dtype=np.int64), np.zeros(5)
    counters[C_REFRESHED] = 1
    values[V_CONTRACTION] = 1.0  # none measured yet
    return settings, counters, values, np.zeros(newton.max_iterations)


def between_calls(BI, histories, nm, newton, arrays, step, n_steps, called, progress) -> int:
    """After a call of a compiled step loop that began at ``step`` (wall time ``called``): its
    Newton failure raised, the partitioned histories' far parts, progress; returns the next call's
    steps (CHUNK_SECONDS of wall time at the last call's rate)."""
    _, counters, values, changes = arrays
    if counters[C_FAILED]:
        failed = int(counters[C_FAILED])
        raise NewtonFailure(failed, failed * nm.dt, float(values[V_RESIDUAL]), newton.max_iterations,
                            list(changes), float(values[V_THRESHOLD]), float(values[V_SCALE]))
    for i, h in histories:
        h.count = int(BI[i, COUNT])
        h.far_update()
    done = int(counters[C_DONE])
    if progress:
        progress(done, n_steps)
    per_step = (_time.perf_counter() - called) / max(done + 1 - step, 1)
    return int(np.clip(CHUNK_SECONDS / max(per_step, 1e-9), 16, MAX_CHUNK))


def _pack(problem: Problem, nm: Newmark, n_steps: int, Q, dQ):
    """BI, BF, F (stepper.model.tables) of the problem for a run of ``n_steps`` from (Q, dQ): the
    bodies' constant arrays, load tables on the time grid, history buffers. The histories'
    buffers are views into F afterwards, so their far parts (Python) and the step loop share them."""
    BI, BF = (a.copy() for a in problem.body_table)
    buf, views = Buffer(), []
    times = np.arange(n_steps + 1) * nm.dt
    balance = problem.conserve_momenta and not problem.n_constraints
    for i, (body, coords, sl) in enumerate(zip(problem.bodies, problem.coordinates, problem.slices)):
        kind = body.table_kind
        if kind == FRAME_BODY:
            inertia = body.inertia
            BF[i, MASS], BF[i, I02] = inertia.mass, inertia.I02
            for column, a in zip((O_I0, O_S1, O_I03, O_I04, O_S2, O_S3), (inertia.I0, inertia.S1, inertia.I03,
                                                                         inertia.I04, inertia.S2, inertia.S3)):
                BI[i, column] = buf.add(a)
            M_ff, K_ff, C_ff = body.elastic_matrices
            BI[i, O_M], BI[i, O_K], BI[i, O_C] = (buf.add(a) for a in (M_ff, K_ff, C_ff))
            BI[i, HAS_DAMPING] = C_ff.size > 0
            _pack_load_cases(BI, buf, i, body)
            BF[i, CENTRIFUGAL], BF[i, CORIOLIS] = body.terms["centrifugal"], body.terms["coriolis"]
            BF[i, GX], BF[i, GY] = body.g
            BI[i, O_POINTS], BI[i, O_SHAPES] = buf.add(body.force_points), buf.add(body.force_shapes)
            frame_flags, torques = body.force_in_body_frame, body.torques
            if balance and body.floating:
                BI[i, BALANCED] = True
                BI[i, O_MOMENTUM] = buf.add(body.momentum_matrix(Q[sl]) @ dQ[sl])
                BI[i, O_RATE] = buf.add(body.momentum_rate(0.0, Q[sl]))
        elif kind == LINEAR_FE:
            BI[i, O_M], BI[i, O_K], BI[i, O_SHAPES] = buf.add(body.M), buf.add(body.K), buf.add(body.force_shapes)
            frame_flags, torques = np.zeros(len(body.forces)), []
        else:
            BF[i, MASS], (BF[i, GX], BF[i, GY]) = body.mass, body.gravity
            frame_flags, torques = np.zeros(len(body.forces)), []
        forces, torque = load_table(body.forces, torques, times)
        BI[i, FORCES] = len(body.forces)
        BI[i, O_BODY_FRAME], BI[i, O_FORCE_TABLE], BI[i, O_TORQUE_TABLE] = (buf.add(a) for a in (frame_flags, forces,
                                                                                              torque))
        pack_coupling(BI, buf, i, coords, views)
    F = buf.array()
    share_histories(BI, F, views)
    return BI, BF, F, views


def pack_coupling(BI, buf, i, coords, views):
    """Body i's coordinate strategy into the tables (stepper.model.tables), for the planar and the
    spatial step loop alike: its frozen block's room, and for floating IBS G, lambda_n and the
    history's arrays; a partitioned history is appended to ``views`` (share_histories)."""
    BI[i, CONVOLUTION] = coords.convolution
    BI[i, O_INVERSE] = buf.add(np.zeros(frozen_size(BI, i)))  # E^-1 (and G E^-1): stepper.solve.bordered_newton
    if not coords.convolution:
        return
    BI[i, O_G], BI[i, O_GINV] = buf.add(coords.G), buf.add(coords.G_inverse)
    BI[i, G_INVERTIBLE] = coords.G_invertible
    BI[i, O_LAM], BI[i, O_KNOWN] = buf.add(coords.lam), buf.add(np.zeros(coords.lam.size))
    h = coords.history
    if isinstance(h, RecursiveHistory) and h.modal is not None:
        BI[i, HISTORY], BI[i, ORDER] = MODAL_STATE_SPACE, h.state.size
        BI[i, O_A], BI[i, O_B], BI[i, O_CA], BI[i, O_STATE] = (
            buf.add(a) for a in (h.modal.transition, h.modal.gains, h.modal.output_shapes, h.state))
        # collocated (the exact realization): one copy of the shapes, half the memory traffic
        same = h.modal.input_shapes is h.modal.output_shapes
        BI[i, O_INPUT_SHAPES] = BI[i, O_CA] if same else buf.add(h.modal.input_shapes)
        BI[i, O_MODAL_LOAD] = buf.add(h.modal.input_shapes.T @ coords.lam)
    elif isinstance(h, RecursiveHistory):
        BI[i, HISTORY], BI[i, ORDER] = STATE_SPACE, h.state.size
        BI[i, O_A], BI[i, O_B], BI[i, O_CA], BI[i, O_STATE] = (buf.add(a) for a in (h.A, h.B, h.CA, h.state))
    else:
        BI[i, HISTORY], BI[i, NEAR], BI[i, CAPACITY] = FIR, h.block, h.mu.shape[0]
        BI[i, SEGMENTED] = bool(h.segments)
        BI[i, O_NEAR], BI[i, O_MU], BI[i, O_ACC] = buf.add(h.window), buf.add(h.mu), buf.add(h.acc)
        views.append((i, h))


def share_histories(BI, F, views):
    """The partitioned histories' buffers made views into F, so that their far parts (Python) and
    the step loop share them."""
    for i, h in views:
        h.mu = F[BI[i, O_MU]:BI[i, O_MU] + h.mu.size].reshape(h.mu.shape)
        h.acc = F[BI[i, O_ACC]:BI[i, O_ACC] + h.acc.size].reshape(h.acc.shape)


def _pack_load_cases(BI, buf, i, body):
    """A frame body's load cases (stepper.model.tables): their coefficients' workspace where they are
    weighed, and with the effect the active cases' stacked K_G."""
    cases = body.n_cases if body.cases_usable else 0
    if not cases:
        return
    points = (cases - 4) // 2
    BI[i, CASES], BI[i, ATTACHMENTS] = cases, points
    BI[i, O_COEFFICIENTS], BI[i, O_RATES], BI[i, O_ATTACHED] = (buf.add(np.zeros(size)) for size in
                                                                (cases, 3 * cases, 2 * points))
    BI[i, O_FORCE_ATTACHMENT] = buf.add(body.force_attachments)
    BI[i, O_ATTACHMENT_POINTS] = buf.add(body.body.load_cases.points[:, :2])
    BI[i, O_CASE_WORK] = buf.add(np.zeros((len(body.forces), 2)))
    if body.stiffening:
        active = len(body.active)
        BI[i, STIFFENING], BI[i, ACTIVE] = True, active
        BI[i, O_ACTIVE], BI[i, O_GEOMETRIC] = buf.add(body.active), buf.add(body.geometric)
        BI[i, O_WEIGHTS], BI[i, O_WEIGHT_RATES], BI[i, O_PRODUCTS] = (buf.add(np.zeros(size)) for size in (
            active, 3 * active, active * body.coords.n))


def _first_buckled(problem: Problem, rows) -> tuple | None:
    """(row index, body name, load ratio) of the first of the recorded ``rows`` (a call's steps,
    the state before them unbuckled) at which a body with geometric stiffening has buckled, its
    K_ff + K_G(c) no longer positive definite (stepper.model.load_cases), or None: a Cholesky of the
    last row, and where that fails a bisection for the first (the loads rise within a call)."""
    for i, sl in problem.case_bodies:
        body = problem.bodies[i]
        if not (body.stiffening and len(rows) and buckled(body.K_ff, body.K_G, rows[-1, sl])):
            continue
        good, bad = -1, len(rows) - 1
        while bad - good > 1:
            middle = (good + bad) // 2
            good, bad = (good, middle) if buckled(body.K_ff, body.K_G, rows[middle, sl]) else (middle, bad)
        return bad, body.name, compressive_ratio(body.K_ff, body.K_G, rows[bad, sl])
    return None


@serial_blas()
def run(problem: Problem, nm: Newmark, duration: float, newton=NewtonSettings(), observe=None,
        progress=None):
    """Integrate from t = 0 to ``duration``; ``observe(times, states)`` after the steps of each
    call of the compiled loop (stepper.solve.step_kernel), rows [Q, dQ, ddQ, multipliers].

    Joints are enforced at position level (index-3 Newmark, Eq. 27 with C(Q_{n+1}) = 0 in
    place of its acceleration form), so constraints do not drift. Returns statistics;
    raises NewtonFailure (after observing the steps done) if a step fails.
    """
    n_steps, started, (Q, dQ) = steps_of(nm, duration), _time.perf_counter(), given_initial_state(problem)
    Q, dQ = consistent_initial_state(problem, 0.0, Q, dQ)
    ddQ = initial_accelerations(problem, 0.0, Q, dQ)
    for c, Qb, dQb, ddQb in zip(problem.coordinates, problem.split(Q), problem.split(dQ), problem.split(ddQ)):
        c.start(Qb, dQb, ddQb, nm, n_steps)
    # constraint rows and multipliers scaled like the inertia terms (conditioning)
    scale = nm.c_a * max(np.max(np.abs(np.diag(b.mass_matrix(Qb)))) for b, Qb in zip(problem.bodies, problem.split(Q)))
    BI, BF, F, histories = _pack(problem, nm, n_steps, Q, dQ)
    first_row = np.concatenate([Q, dQ, ddQ, problem.multipliers, np.zeros(problem.n_coefficients)])
    if problem.n_coefficients:  # the initial load-case coefficients, by the step loop's function
        _load_cases(BI, BF, F, *problem.joint_table[:3], 0, *(np.ascontiguousarray(a, float) for a in (
            Q, dQ, problem.multipliers)), np.empty((problem.joint_table[2].shape[0], 2)), np.empty(problem.n), 0.0,
            ALL)
        for i, sl in problem.case_bodies:
            first_row[sl] = F[BI[i, O_COEFFICIENTS]:BI[i, O_COEFFICIENTS] + sl.stop - sl.start]
    if observe:
        observe(np.zeros(1), first_row[None])
    drive = drives(problem.joints, np.arange(n_steps + 1) * nm.dt)
    settings, counters, values, changes = loop_arrays(nm, newton, scale)
    Q, dQ, ddQ, lam = (np.ascontiguousarray(a, float).copy() for a in (Q, dQ, ddQ, problem.multipliers / scale))
    reactions = problem.multipliers.astype(float).copy()
    out = np.empty((min(MAX_CHUNK, n_steps), first_row.size))
    workspace = np.zeros(step_work_size(BI, problem.n_constraints, problem.joint_table[2].shape[0]))
    step, chunk = 1, 16
    while step <= n_steps:
        called = _time.perf_counter()
        try:
            advance(BI, BF, F, *problem.joint_table, drive, settings, Q, dQ, ddQ, lam, reactions, step,
                    min(step + chunk, n_steps + 1), out, counters, values, changes, workspace)
        finally:  # the steps done, also before a singular matrix's LinAlgError
            done = int(counters[C_DONE])
            problem.multipliers = reactions.copy()
            rows = out[:max(done + 1 - step, 0)]
            # buckling, checked between the calls, also where Newton fails (in place of its
            # failure): never a NaN or a Newton traceback; the steps are kept up to it
            buckling = _first_buckled(problem, rows)
            if buckling is not None:
                rows = rows[:buckling[0] + 1]
            if len(rows) and observe:
                observe(np.arange(step, step + len(rows)) * nm.dt, rows)
            if buckling is not None:
                raise Buckling(step + buckling[0] + 1, (step + buckling[0]) * nm.dt, *buckling[1:])
        chunk = between_calls(BI, histories, nm, newton, (settings, counters, values, changes), step, n_steps, called,
                              progress)
        step = done + 1
    wall = _time.perf_counter() - started
    return {"steps": n_steps, "newton_iterations": int(counters[C_ITERATIONS]), "wall_s": wall,
            "mean_iterations": int(counters[C_ITERATIONS]) / n_steps,
            "max_constraint_violation": float(values[V_VIOLATION])}
