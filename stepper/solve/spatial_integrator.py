"""Newmark time stepping of bodies that turn in space (issue 23): the spatial counterpart of
stepper.solve.integrator, with its Newton settings, failures, coordinate strategies (direct, or
floating IBS's convolution) and chunked calls of the compiled loop
(stepper.solve.spatial_step_kernel). Joints, drivers and force elements between the bodies and
to the ground (stepper.model.spatial_joints, stepper.model.spatial_force_elements)."""
import time as _time
from dataclasses import dataclass, field

import numpy as np

from stepper.io.body_file import BodyFileError
from stepper.io.spatial_data import SPATIAL
from stepper.model.frames.spatial import quaternion_matrix
from stepper.model.spatial_bodies import FRAME_COLUMNS, SpatialBody, quaternions
from stepper.model.spatial_joints.reactions import marker_loads_into
from stepper.model.spatial_loads import vector_table
from stepper.model.spatial_tables import (G3, O_C_ROT, O_I1, O_J_ROT, O_ORIENTATION, O_S_BAR, O_SHAPE_MOMENTS,
                                          O_SHAPE_PRODUCTS, O_TORQUE_FRAME, O_TORQUE_SHAPES, O_X0, MARKER_ATTACHMENTS,
                                          O_MARKER_ATTACHMENTS, SPATIAL_BF_COLUMNS, SPATIAL_BI_COLUMNS, TORQUES)
from stepper.model.tables import (ACTIVE, ATTACHMENTS, BALANCED, BORDER, CASES, CENTRIFUGAL, CORIOLIS, FLOATING,
                                  FORCES, FRAME, HAS_DAMPING, KIND, MASS, O_ACTIVE, O_ATTACHED, O_ATTACHMENT_POINTS,
                                  O_BODY_FRAME, O_C, O_COEFFICIENTS, O_FORCE_ATTACHMENT, O_FORCE_TABLE, O_GEOMETRIC, O_K,
                                  O_M, O_MOMENTUM, O_POINTS, O_PRODUCTS, O_RATE, O_RATES, O_SHAPES, O_TORQUE_TABLE,
                                  O_WEIGHT_RATES, O_WEIGHTS, POINT_MASS, SIZE, START, STIFFENING, Buffer)
from stepper.runtime.blas import serial_blas
from stepper.solve.integrator import (MAX_CHUNK, NewtonSettings, between_calls, given_initial_state, loop_arrays,
                                     pack_coupling, share_histories, steps_of)
from stepper.solve.newmark import Newmark
from stepper.model.spatial_force_elements.elements import element_tables
from stepper.model.spatial_joints.joint import drives, joint_tables
from stepper.model.spatial_joints.table import C_JOINT, C_ROW, GROUND, M_BODY, M_KIND, MF_POINT
from stepper.solve.spatial_constraints import ENERGY_COLUMNS, border_elements
from stepper.solve.spatial_initial import consistent_velocities, initial_accelerations, initial_energy_terms
from stepper.solve.spatial_step_kernel import advance, step_work_size
from stepper.solve.step_kernel import C_DONE, C_ITERATIONS, V_VIOLATION

# the recorded series beside the state and the multipliers (stepper.io.results.Recorder): the
# step loop's energy terms (stepper.solve.spatial_constraints)
ENERGY_SERIES = ("energy/elements_potential", "energy/dissipated_power", "energy/driver_power",
                 "constraints/violation")


@dataclass
class SpatialProblem:
    """Spatial bodies (stepper.model.spatial_bodies) and their coordinate strategies."""

    bodies: list
    coordinates: list
    conserve_momenta: bool = True  # free floating bodies: momenta change by the loads' impulse exactly
    joints: list = field(default_factory=list)  # stepper.model.spatial_joints.joint.SpatialJoint
    elements: list = field(default_factory=list)  # stepper.model.spatial_force_elements' elements

    n_coefficients = len(ENERGY_SERIES)  # the recorder's columns after the multipliers
    series_columns = {name: k for k, name in enumerate(ENERGY_SERIES)}
    case_bodies = ()
    momentum_components = (3, 3)  # linear, angular (the planar Problem's: 2, 1)
    frame_columns = FRAME_COLUMNS  # a body's recorded frame: orientation, angular velocity

    def __post_init__(self):
        names = [b.name for b in self.bodies]
        if len(set(names)) != len(names):
            raise ValueError(f"body names must be unique, got {names}")
        sizes = [b.n for b in self.bodies]
        self.slices = [slice(int(s - n), int(s)) for s, n in zip(np.cumsum(sizes), sizes)]
        self.n = int(sum(sizes))
        starts = [sl.start for sl in self.slices]
        self.joint_table = joint_tables(self.joints, self.bodies, starts)
        self.element_table = element_tables(self.elements, self.bodies, starts)
        self.n_constraints = self.joint_table.rows
        first = {int(j): int(row) for row, j in reversed(list(zip(self.joint_table.CI[:, C_ROW],
                                                                  self.joint_table.CI[:, C_JOINT])))}
        self.joint_rows = [slice(first[k], first[k] + joint.rows) for k, joint in enumerate(self.joints)]

    def joint_loads(self, Qs, multipliers) -> dict:
        """Per joint, the load [force (3, N), moment (3, N m)] (inertial) its marker j's body takes
        at the marker's point from the joint, at recorded states (rows of positions as recorded,
        stepper.model.spatial_bodies, and multipliers)."""
        tables, out = self.joint_table, {joint.name: np.empty((len(Qs), 6)) for joint in self.joints}
        forces, moments = np.empty((tables.MI.shape[0], 3)), np.empty((tables.MI.shape[0], 3))
        work, A = np.empty(tables.work_size), np.empty((len(self.bodies), 3, 3))
        for row, (Q, lam) in enumerate(zip(Qs, multipliers)):
            x = np.array(Q, float)
            for b, (body, sl) in enumerate(zip(self.bodies, self.slices)):
                A[b] = quaternion_matrix(quaternions(x[sl][3:6])[0]) if body.floating else body.A0
                if body.floating:
                    x[sl.start + 3:sl.start + 6] = 0.0
            marker_loads_into(*tables[:4], x, A, np.ascontiguousarray(lam, float), forces, moments, work)
            for k, joint in enumerate(self.joints):  # markers 2k (i) and 2k + 1 (j)
                out[joint.name][row] = np.concatenate([forces[2 * k + 1], moments[2 * k + 1]])
        return out

    def split(self, v):
        return [v[s] for s in self.slices]


def _attachment(body: SpatialBody, point, what: str) -> int:
    """The load case attachment of ``point`` (m, body frame) on a stiffened body; a point where its
    file has no case in one line (geometric stiffening weighs ``what`` there)."""
    x, y, z = point
    i = body.body.load_cases.attachment(x, y, body.body.length, z)
    if i < 0:
        raise BodyFileError(body.body.path, "group /load_cases", f"has no load case at the point ({x:g}, {y:g}, "
                            f"{z:g}) m where {what} on body {body.name!r} (geometric_stiffening weighs it there)",
                            "regenerate the body file with that load point (a scene's generated bodies get their "
                            "points), or leave geometric_stiffening out of the effects")
    return i


def force_attachments(body: SpatialBody) -> np.ndarray:
    """The load cases' attachment point of each applied force of a stiffened body (its file's
    /load_cases points)."""
    return np.array([_attachment(body, force.point, "a force acts") for force in body.forces], np.int64)


def marker_attachments(body: SpatialBody, b: int, MI, MF) -> np.ndarray:
    """(marker, attachment point) of each joint marker on body b, a stiffened body (its reactions
    are among the loads its load cases weigh)."""
    pairs = [(k, _attachment(body, MF[k, MF_POINT:MF_POINT + 3], "a joint acts"))
             for k in range(MI.shape[0]) if MI[k, M_KIND] != GROUND and MI[k, M_BODY] == b]
    return np.array(pairs, float).reshape(-1, 2)


def _pack_load_cases(BI, buf, i, body: SpatialBody, joints):
    """A stiffened body's spatial load cases (stepper.model.tables' columns, stepper.model.spatial_load_cases):
    the coefficients' room, the attachment points (p x 3), each force's and each joint marker's
    (``joints``: the problem's joint tables), the active cases' stacked K_G."""
    if not body.stiffening:
        return
    pairs = marker_attachments(body, i, joints.MI, joints.MF)
    BI[i, MARKER_ATTACHMENTS], BI[i, O_MARKER_ATTACHMENTS] = len(pairs), buf.add(pairs)
    K_G = body.body.geometric_stiffness(body.coords.name, SPATIAL)
    points = np.ascontiguousarray(body.body.load_cases.points, float).reshape(-1, 3)
    active = np.flatnonzero(np.abs(K_G).max(axis=(1, 2)) > 0)
    cases, a, ne = K_G.shape[0], len(active), body.coords.n
    BI[i, STIFFENING], BI[i, CASES], BI[i, ATTACHMENTS], BI[i, ACTIVE] = True, cases, len(points), a
    BI[i, O_COEFFICIENTS], BI[i, O_RATES], BI[i, O_ATTACHED], BI[i, O_WEIGHTS], BI[i, O_WEIGHT_RATES], \
        BI[i, O_PRODUCTS] = (buf.add(np.zeros(size)) for size in (cases, 3 * cases, 3 * len(points), a, 3 * a, a * ne))
    BI[i, O_FORCE_ATTACHMENT], BI[i, O_ATTACHMENT_POINTS] = buf.add(force_attachments(body)), buf.add(points)
    BI[i, O_ACTIVE], BI[i, O_GEOMETRIC] = buf.add(active), buf.add(K_G[active].reshape(-1, ne))


def balanced_groups(problem: SpatialProblem) -> list:
    """The groups of bodies (lists of indices, ascending) whose momenta the step loop balances
    (stepper.solve.spatial_step_kernel._balance_momenta), with the problem's conserve_momenta: each
    set of floating bodies joined by joints and force elements among themselves only (a body on its
    own included), none of them to the ground, with the point masses joined to them (a point mass's
    momenta are m R' and R x m R'). A driver on a joint between two of them is internal too: the
    group's momenta change by the applied loads' impulse alone. A body without the floating frame
    (its kinematics at the initial orientation), a group with anything to the ground and one of
    point masses only (Newmark keeps their linear momentum; their angular has no rigid velocity of
    its own where they are in a line) are not balanced."""
    if not problem.conserve_momenta:
        return []
    index = {body.name: b for b, body in enumerate(problem.bodies)}
    root, grounded = list(range(len(problem.bodies))), set()

    def find(b):
        while root[b] != b:
            b = root[b]
        return b

    for item in (*problem.joints, *problem.elements):
        ends = [index[m.body] for m in (item.i, item.j) if m.body is not None]
        if len(ends) < 2:
            grounded.add(ends[0])
        else:
            root[max(find(ends[0]), find(ends[1]))] = min(find(ends[0]), find(ends[1]))
    groups = {}
    for b in range(len(problem.bodies)):
        groups.setdefault(find(b), []).append(b)
    point_mass = [body.table_kind == POINT_MASS for body in problem.bodies]
    return [group for group in groups.values()
            if all((problem.bodies[b].floating or point_mass[b]) and b not in grounded for b in group)
            and not all(point_mass[b] for b in group)]


def _pack(problem: SpatialProblem, n_steps: int, dt: float, Q, dQ):
    """BI, BF, F (stepper.model.spatial_tables) of the problem for a run of ``n_steps``."""
    nb = len(problem.bodies)
    BI, BF = np.zeros((nb, SPATIAL_BI_COLUMNS), np.int64), np.zeros((nb, SPATIAL_BF_COLUMNS))
    buf, views = Buffer(), []
    times = np.arange(n_steps + 1) * dt
    for i, (body, coords, sl) in enumerate(zip(problem.bodies, problem.coordinates, problem.slices)):
        body: SpatialBody
        BI[i, KIND], BI[i, START], BI[i, SIZE], BI[i, FRAME], BI[i, BORDER] = (body.table_kind, sl.start, body.n,
                                                                               body.n_frame, body.n_border)
        BI[i, FLOATING] = body.floating
        BF[i, MASS] = body.arrays[0]
        for column, a in zip((O_I1, O_X0, O_S_BAR, O_SHAPE_MOMENTS, O_SHAPE_PRODUCTS, O_J_ROT, O_C_ROT),
                             body.arrays[1:]):
            BI[i, column] = buf.add(a)
        M_ff, K_ff, C_ff = body.elastic_matrices
        BI[i, O_M], BI[i, O_K], BI[i, O_C] = (buf.add(a) for a in (M_ff, K_ff, C_ff))
        BI[i, HAS_DAMPING] = C_ff.size > 0
        BF[i, CENTRIFUGAL], BF[i, CORIOLIS] = body.terms["centrifugal"], body.terms["coriolis"]
        BF[i, G3:G3 + 3] = body.g
        BI[i, O_ORIENTATION] = buf.add(body.p0)
        BI[i, FORCES], BI[i, TORQUES] = len(body.forces), len(body.torques)
        BI[i, O_POINTS], BI[i, O_SHAPES], BI[i, O_BODY_FRAME] = (buf.add(a) for a in (
            body.force_points, body.force_shapes, body.force_in_body))
        BI[i, O_TORQUE_SHAPES], BI[i, O_TORQUE_FRAME] = buf.add(body.torque_shapes), buf.add(body.torque_in_body)
        BI[i, O_FORCE_TABLE] = buf.add(vector_table(body.forces, times))
        BI[i, O_TORQUE_TABLE] = buf.add(vector_table(body.torques, times))
        _pack_load_cases(BI, buf, i, body, problem.joint_table)
        pack_coupling(BI, buf, i, coords, views)
    for group in balanced_groups(problem):  # the first body keeps the group's momenta and their rate
        BI[group, BALANCED] = group[0] + 1
        BI[group[0], O_MOMENTUM] = buf.add(sum(problem.bodies[b].momenta(Q[problem.slices[b]], dQ[problem.slices[b]])
                                               for b in group))
        BI[group[0], O_RATE] = buf.add(sum(problem.bodies[b].momentum_rate(0.0, Q[problem.slices[b]]) for b in group))
    F = buf.array()
    share_histories(BI, F, views)
    return BI, BF, F, views


@serial_blas()
def run(problem: SpatialProblem, nm: Newmark, duration: float, newton=NewtonSettings(), observe=None,
        progress=None):
    """Integrate from t = 0 to ``duration``; ``observe(times, states)`` after each call of the
    compiled loop, rows [positions as recorded (stepper.model.spatial_bodies), velocities,
    accelerations]. Returns statistics; raises NewtonFailure (after observing the steps done)."""
    n_steps, started, (Q, dQ) = steps_of(nm, duration), _time.perf_counter(), given_initial_state(problem)
    dQ = consistent_velocities(problem, Q, dQ)
    ddQ, multipliers = initial_accelerations(problem, Q, dQ)
    for c, Qb, dQb, ddQb in zip(problem.coordinates, problem.split(Q), problem.split(dQ), problem.split(ddQ)):
        c.start(Qb, dQb, ddQb, nm, n_steps)
    BI, BF, F, histories = _pack(problem, n_steps, nm.dt, Q, dQ)
    if observe:
        recorded = np.concatenate([b.recorded_state(Qb) for b, Qb in zip(problem.bodies, problem.split(Q))])
        observe(np.zeros(1), np.concatenate([recorded, dQ, ddQ, multipliers,
                                             initial_energy_terms(problem, Q, dQ, multipliers)])[None])
    # constraint rows and multipliers scaled like the inertia terms (conditioning), as in the planar loop
    scale = nm.c_a * max(np.max(np.abs(np.diag(b.mass_matrix(Qb)))) for b, Qb in zip(problem.bodies, problem.split(Q)))
    arrays = settings, counters, values, changes = loop_arrays(nm, newton, scale)
    Q, dQ, ddQ, lam = (np.ascontiguousarray(a, float).copy() for a in (Q, dQ, ddQ, multipliers / scale))
    drive = np.ascontiguousarray(drives(problem.joints, np.arange(n_steps + 1) * nm.dt).reshape(
        n_steps + 1, len(problem.joints), 3))
    tables = (*problem.joint_table[:4], *problem.element_table)
    out = np.empty((min(MAX_CHUNK, n_steps), 3 * problem.n + problem.n_constraints + ENERGY_COLUMNS))
    workspace = np.empty(step_work_size(BI, problem.n_constraints + border_elements(problem.element_table.MI,
                                                                                   problem.element_table.EI)))
    step, chunk = 1, 16
    while step <= n_steps:
        called = _time.perf_counter()
        try:
            advance(BI, BF, F, *tables, drive, settings, Q, dQ, ddQ, lam, step, min(step + chunk, n_steps + 1), out,
                    counters, values, changes, workspace)
        finally:  # the steps done, also before a singular matrix's LinAlgError
            done = int(counters[C_DONE])
            rows = out[:max(done + 1 - step, 0)]
            if len(rows) and observe:
                observe(np.arange(step, step + len(rows)) * nm.dt, rows)
        chunk = between_calls(BI, histories, nm, newton, arrays, step, n_steps, called, progress)
        step = done + 1
    wall = _time.perf_counter() - started
    return {"steps": n_steps, "newton_iterations": int(counters[C_ITERATIONS]), "wall_s": wall,
            "mean_iterations": int(counters[C_ITERATIONS]) / n_steps,
            "max_constraint_violation": float(values[V_VIOLATION])}
