"""Bodies as dynamic systems: residual of their equations of motion and its derivatives.

- ``FloatingBody``: a flexible body in the floating frame (paper Eq. 12), Q = [R, theta, q_f].
- ``LinearFEBody``: the same body as a linear free-free FE model (Eq. 28), Q = nodal dofs.
- ``rigid_body``: a FloatingBody without elastic coordinates, Q = [R, theta].
- ``PointMass``: Q = R.
Residuals read r = M(Q) Qdd + K Q - Q_v - F(t, Q); the integrators drive them to zero.
"""
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np

from stepper.model.frames import planar as ff
from stepper.io.body_file import Body, BodyFileError, CoordinateSet, Inertia
from stepper.runtime.compiled import kernel
from stepper.runtime.dense import matvec
from stepper.io.load_case_layout import case_count
from stepper.model.load_cases import coefficients_into
from stepper.model.loads import PointForce
from stepper.model.material_points import material_point
from stepper.model.tables import FRAME_BODY, LINEAR_FE, POINT_MASS
from stepper.model.time_functions import series


BODY_EFFECTS = frozenset({"floating_frame", "centrifugal", "coriolis", "geometric_stiffening"})
RESIDUAL_ONLY = SimpleNamespace(c_a=0.0, c_v=0.0)  # Newton coefficients that leave just the residual


@dataclass(frozen=True)
class PointHandle:
    p0: np.ndarray  # body-frame reference position (2,)
    N: np.ndarray  # displacement map (2, n_elastic)


@kernel
def point_position_jacobian_into(kind, floating, theta0, R0, p0, N, Q, position, J):
    """Inertial position (2,) of the body point p0 + N q of a body of ``kind`` (stepper.model.tables)
    and its Jacobian over the body's coordinates Q (2 x n), Eq. 9, into position and J. Without
    the floating frame the kinematics are linearised about the initial angle theta0 (Eq. 28)."""
    if kind == POINT_MASS:
        position[0], position[1] = Q[0], Q[1]
        J[0, 0], J[0, 1], J[1, 0], J[1, 1] = 1.0, 0.0, 0.0, 1.0
        return
    if kind == LINEAR_FE:
        c, s = np.cos(theta0), np.sin(theta0)
        A_p = ff._rotate(c, s, p0[0] + N[0] @ Q, p0[1] + N[1] @ Q)
        position[0], position[1] = R0[0] + A_p[0], R0[1] + A_p[1]
        ff._turn_rows(c, s, N, J)
        return
    theta = Q[2] if floating else theta0
    c, s = np.cos(theta), np.sin(theta)
    # the point p = p0 + N q; frozen, the undeformed p0 (r = A0 p0 - J_theta theta0 + J Q, linear in Q)
    p_0, p_1 = (p0[0] + N[0] @ Q[3:], p0[1] + N[1] @ Q[3:]) if floating else (p0[0], p0[1])
    A_p = ff._rotate(c, s, p_0, p_1)
    J[0, 0], J[0, 1], J[1, 0], J[1, 1] = 1.0, 0.0, 0.0, 1.0
    J[0, 2], J[1, 2] = ff._rotate(-s, c, p_0, p_1)  # A_theta p (Eq. 9)
    ff._turn_rows(c, s, N, J[:, 3:])
    for i in range(2):
        position[i] = Q[i] + A_p[i] if floating else A_p[i] - J[i, 2] * theta0 + J[i] @ Q


@kernel
def point_position_jacobian(kind, floating, theta0, R0, p0, N, Q):
    position, J = np.empty(2), np.empty((2, Q.size))
    point_position_jacobian_into(kind, floating, theta0, R0, p0, N, Q, position, J)
    return position, J


@kernel
def point_jacobian_rate(kind, floating, p0, N, Q, dQ):
    """(d/dt J) Qdot of point_position_jacobian's point: its acceleration at Qdd = 0
    (floating_frame.velocity_acceleration, m/s^2), as two scalars; zero where J is constant
    (point mass, linear FE model, a frozen frame)."""
    if kind == POINT_MASS or kind == LINEAR_FE or not floating:
        return 0.0, 0.0
    return ff._velocity_acceleration(np.cos(Q[2]), np.sin(Q[2]), dQ[2], p0[0] + N[0] @ Q[3:], p0[1] + N[1] @ Q[3:],
                                     N[0] @ dQ[3:], N[1] @ dQ[3:])


def _linear_point_states(body, h: PointHandle, Qs, dQs, ddQs):
    """Positions, velocities and accelerations (3, rows, 2) at each state (rows) of a point whose
    position is linear in Q, r = r0 + J Q (kinematics linearised about the initial frame)."""
    r0, J = point_position_jacobian(body.table_kind, False, float(getattr(body, "theta0", 0.0)),
                                    np.asarray(getattr(body, "R0", (0.0, 0.0)), float), h.p0,
                                    np.ascontiguousarray(h.N, float), np.zeros(body.n))
    return np.stack([r0 + Qs @ J.T, dQs @ J.T, ddQs @ J.T])


@kernel
def applied_forces_into(nominal, body_frame, theta, forces):
    """Point forces (k x 2, N) in the inertial frame into ``forces``: the rows fixed in the body
    turned by theta."""
    c, s = np.cos(theta), np.sin(theta)
    for i in range(forces.shape[0]):
        if body_frame[i]:
            forces[i, 0], forces[i, 1] = ff._rotate(c, s, nominal[i, 0], nominal[i, 1])
        else:
            forces[i, 0], forces[i, 1] = nominal[i, 0], nominal[i, 1]


@kernel
def applied_forces(nominal, body_frame, theta):
    """applied_forces_into, into a new array."""
    forces = np.empty_like(nominal)
    applied_forces_into(nominal, body_frame, theta, forces)
    return forces


@kernel
def linear_fe_residual_into(M, K, shapes, forces, Q, ddQ, r, temporary):
    """Eq. 28 into r: M Qdd + K Q minus the point forces' work, sum N_i^T f_i. ``temporary``:
    Q's size of doubles."""
    matvec(M, ddQ, r)
    matvec(K, Q, temporary)
    for j in range(r.size):
        r[j] += temporary[j]
    for i in range(forces.shape[0]):
        for j in range(r.size):
            r[j] -= shapes[i, 0, j] * forces[i, 0] + shapes[i, 1, j] * forces[i, 1]


@kernel
def linear_fe_residual(M, K, shapes, forces, Q, ddQ):
    r = np.empty(Q.size)
    linear_fe_residual_into(M, K, shapes, forces, Q, ddQ, r, np.empty(Q.size))
    return r


@kernel
def point_mass_residual_into(mass, g, forces, ddQ, r):
    """m (Qdd - g) minus the point forces, into r (2)."""
    for j in range(2):
        r[j] = mass * (ddQ[j] - g[j])
        for i in range(forces.shape[0]):
            r[j] -= forces[i, j]


@kernel
def point_mass_residual(mass, g, forces, ddQ):
    r = np.empty(2)
    point_mass_residual_into(mass, g, forces, ddQ, r)
    return r


def load_table(forces, torques, times):
    """Point forces as given (directions in their frames, N) at each time (T x k x 2), and the
    sum of the torques (T,) (N m): the step loop reads loads from this table."""
    table = np.zeros((len(times), len(forces), 2))
    for i, force in enumerate(forces):
        table[:, i] = series(force.magnitude, times)[:, None] * np.asarray(force.direction, float)
    torque = sum(series(q.magnitude, times) for q in torques) if torques else np.zeros(len(times))
    return table, torque


@dataclass
class FloatingBody:
    name: str
    body: Body
    coords: CoordinateSet
    R0: tuple = (0.0, 0.0)  # frame origin, m
    theta0: float = 0.0  # rad
    dR0: tuple = (0.0, 0.0)  # m/s
    dtheta0: float = 0.0  # rad/s
    forces: list = field(default_factory=list)
    gravity: tuple = (0.0, 0.0)  # m/s^2, inertial
    outline: tuple = ()  # body-frame points drawn for a rigid body (no nodes), m
    # which terms to evaluate (see docs/scenes.md): the physically complete set by default
    effects: frozenset = frozenset({"floating_frame", "centrifugal", "coriolis"})
    damping: np.ndarray | None = None  # C_ff of the elastic coordinates, N s/m

    def __post_init__(self):
        self.inertia = self.coords.inertia
        self.M_ff, self.K_ff = self.coords.M_ff, self.coords.K_ff
        self.torques = []
        self.g = np.asarray(self.gravity, float)
        unknown = set(self.effects) - BODY_EFFECTS
        if unknown:
            raise ValueError(f"body {self.name!r}: unknown effects {sorted(unknown)}; known: {sorted(BODY_EFFECTS)}")
        self.floating = "floating_frame" in self.effects
        self.terms = {"centrifugal": "centrifugal" in self.effects and self.floating,
                      "coriolis": "coriolis" in self.effects and self.floating}
        # geometric stiffening by load cases (stepper.model.load_cases): the K_G stack (cases, n, n) of the
        # file's cases, for the effect (refused with the fix where the file has none) and, without
        # it, for the advisor (stepper.scene.effect_checks); usable while every point a force or joint
        # acts on is an attachment point of the file's cases
        self.stiffening = "geometric_stiffening" in self.effects and self.body is not None
        self.K_G = self.body.geometric_stiffness(self.coords.name) if self.stiffening else self.coords.K_G
        self.cases_usable = self.K_G is not None
        points = self.body.load_cases.points if self.K_G is not None else np.zeros((0, 3))
        self.n_cases = case_count(len(points)) if self.K_G is not None else 0
        self.active = np.flatnonzero(np.abs(self.K_G).max(axis=(1, 2)) > 0) if self.stiffening else np.zeros(0, int)
        # the active cases' K_G stacked for one product (cases n x n); empty without the effect
        self.geometric = (np.ascontiguousarray(self.K_G[self.active].reshape(-1, self.coords.n)) if self.stiffening
                          else np.zeros((0, self.coords.n)))
        empty = np.zeros((0, 0))
        # the arrays the step loop's tables take (stepper.solve.integrator._pack): M_ff, K_ff, C_ff
        # (empty when absent); the applied forces' body points p0 (k x 2, m), their shape
        # rows N (k x 2 x n), which of them turn with the body and their attachment points
        self.elastic_matrices = tuple(np.ascontiguousarray(m, dtype=float) for m in (
            self.M_ff, self.K_ff, empty if self.damping is None else self.damping))
        self._no_coupling = np.zeros(0)
        self.force_points, self.force_shapes = np.zeros((0, 2)), np.zeros((0, 2, self.coords.n))
        self.force_in_body_frame = np.zeros(0, dtype=bool)
        self.force_attachments = np.zeros(0, dtype=np.int64)
        self._loads_at = (None,)  # (t, forces, torque) of the last evaluation

    n_frame = 3  # R, theta
    table_kind = FRAME_BODY

    @property
    def n(self) -> int:
        return 3 + self.coords.n

    def add_force(self, force: PointForce) -> None:
        self.forces.append(force)
        self.force_in_body_frame = np.append(self.force_in_body_frame, force.frame == "body")
        self.force_attachments = np.append(self.force_attachments, self.attachment(*force.point, "a force"))
        self._loads_at = (None,)
        h = self.point(*force.point)
        self.force_points = np.vstack([self.force_points, h.p0[None]])
        self.force_shapes = np.ascontiguousarray(np.concatenate([self.force_shapes, h.N[None]]))

    def add_torque(self, torque) -> None:
        self.torques.append(torque)
        self._loads_at = (None,)

    def attachment(self, x: float, y: float = 0.0, what: str = "a load") -> int:
        """The load cases' attachment point at (x, y) (stepper.model.load_cases), -1 if none. With the
        geometric_stiffening effect every force and joint point must be one; without it a point
        that is not leaves the cases unused (the advisor cannot weigh them)."""
        if self.K_G is None:
            return -1
        i = self.body.load_cases.attachment(x, y, self.body.length)
        if i < 0 and self.stiffening:
            raise BodyFileError(self.body.path, "group /load_cases", f"has no load case at the point ({x:g}, {y:g}) m "
                                f"where {what} acts on body {self.name!r} (geometric_stiffening weighs the loads "
                                "there)", f"regenerate the body file with `fibs irf ... --load-point {x:g},{y:g}` (a "
                                "scene's generated bodies get their points)")
        self.cases_usable = self.cases_usable and i >= 0
        return i

    def load_case_coefficients(self, t, Q, dQ, nm, joint_forces=None, joint_torque=0.0):
        """The load cases' coefficients c and their frame derivatives dc (stepper.model.load_cases) at a
        state, from its mean angular velocity, the applied loads and the joints' ``joint_forces`` (attachment points
        x 2, inertial, N) and ``joint_torque`` (N m; none by default: a body alone)."""
        c, dc = np.empty(self.n_cases), np.empty((self.n_cases, 3))
        points = self.body.load_cases.points[:, :2]
        attached = np.zeros((len(points), 2)) if joint_forces is None else np.array(joint_forces, float)
        forces, torque = self._loads(t, Q)
        np.add.at(attached, self.force_attachments, forces)
        theta, q = self._frame(Q)
        mass, I0, _, I02 = self.inertia.arrays[:4]
        omega = ff.mean_angular_velocity(*self.inertia.arrays, float(theta), q, np.ascontiguousarray(dQ, float))
        coefficients_into(c, dc, float(theta), omega, mass, I0, I02, np.ascontiguousarray(points), attached,
                          torque + joint_torque, nm.c_v)
        return c, dc

    def point(self, x: float, y: float = 0.0) -> PointHandle:
        if self.body is None:  # rigid
            return PointHandle(np.array([x, y], float), np.zeros((2, 0)))
        return PointHandle(*material_point(self.body, self.coords, x, y))

    def initial_state(self):
        Q = np.concatenate([self.R0, [self.theta0], np.zeros(self.coords.n)])
        dQ = np.concatenate([self.dR0, [self.dtheta0], np.zeros(self.coords.n)])
        return Q, dQ

    def mass_rows(self, Q):
        """Eq. 12's frame rows of M(Q) (3 x n); without the floating frame those of the initial state (Eq. 28)."""
        if not self.floating:
            if not hasattr(self, "_rows0"):
                self._rows0 = ff.mass_rows(self.inertia, self.theta0, np.zeros(self.coords.n))
            return self._rows0
        key = Q.tobytes()  # the end of a step asks again at the same Q (momentum balance, rates)
        if getattr(self, "_rows_key", None) != key:
            self._rows_key, self._rows = key, ff.mass_rows(self.inertia, Q[2], Q[3:])
        return self._rows

    def mass_matrix(self, Q):
        return ff.assemble_symmetric(self.mass_rows(Q), self.M_ff)

    def _frame(self, Q):
        """Angle and elastic coordinates at which the kinematics are evaluated (frozen if linear)."""
        return (Q[2], Q[3:]) if self.floating else (self.theta0, np.zeros(self.coords.n))

    def _loads(self, t, Q):
        """Point forces (inertial, N) at time t, and the torque (N m). The time functions are
        evaluated once per time (the Newton iterations and the momentum balance ask again)."""
        if self._loads_at[0] != t:
            forces, torque = load_table(self.forces, self.torques, [t])
            self._loads_at = (t, forces[0], float(torque[0]))
        _, forces, torque = self._loads_at
        return applied_forces(forces, self.force_in_body_frame, float(Q[2])), torque

    def generalized_force(self, t, Q):
        forces, torque = self._loads(t, Q)
        return ff._generalized_force(*self.inertia.arrays, *self._frame(Q), self.force_points, self.force_shapes,
                                     forces, torque, self.g)

    def newton_terms(self, t, Q, dQ, ddQ, nm, coupling=None):
        """Eq. 12 (or 15) as r = M Qdd + K Q - Q_v - F, and Newton's matrix c_a M + c_v D + K in
        the frame rows and columns: (r, frame-frame, frame-elastic, elastic-frame). Exact in the
        inertia-dominant terms; the neglected ones are O(theta_dot^2 beta dt^2) relative, so
        Newton converges in a few iterations. With ``coupling`` (floating IBS, Eq. 14) the
        elastic structure's own force is the coupling factor lambda, whose response the IRFs give.
        Geometric stiffening weighs the applied loads only here: a body alone has no joint
        reactions (the step loop adds them, stepper.solve.step_kernel._load_cases)."""
        theta, q = self._frame(Q)
        weights, rates = np.zeros(0), np.zeros((0, 3))
        if self.stiffening:
            c, dc = self.load_case_coefficients(t, Q, dQ, nm)
            weights, rates = c[self.active], np.ascontiguousarray(dc[self.active])
        return ff._newton_terms(*self.inertia.arrays, *self.elastic_matrices, self.geometric, weights, rates,
                                self.floating,
                                float(self.terms["centrifugal"]), float(self.terms["coriolis"]), float(theta), q,
                                Q, dQ, ddQ, self._no_coupling if coupling is None else coupling,
                                self.generalized_force(t, Q), nm.c_a, nm.c_v)

    def residual(self, t, Q, dQ, ddQ, coupling=None):
        return self.newton_terms(t, Q, dQ, ddQ, RESIDUAL_ONLY, coupling)[0]

    n_border = 3  # the iteration matrix's rows and columns that change from step to step

    def point_state(self, h: PointHandle, Q, dQ, ddQ):
        if not self.floating:  # kinematics linearised about the initial frame (Eq. 28)
            return tuple(_linear_point_states(self, h, Q[None], dQ[None], ddQ[None])[:, 0])
        p = h.p0 + h.N @ Q[3:]
        return ff.point_kinematics(Q[2], dQ[2], ddQ[2], Q[:2], dQ[:2], ddQ[:2], p, h.N, dQ[3:], ddQ[3:])

    def observables(self, Qs, dQs):
        """Per state (rows): kinetic and potential (strain + gravity) energy (J), linear (2) and
        angular momentum, frame angle and its rate (see OBSERVABLES)."""
        rows0 = np.zeros((0, 0)) if self.floating else self.mass_rows(None)
        em = ff.energies_momenta(*self.inertia.arrays, *self.elastic_matrices[:2], self.g, rows0, Qs, dQs)
        return np.column_stack([em, Qs[:, 2], dQs[:, 2]])

    def point_states(self, h: PointHandle, Qs, dQs, ddQs):
        """point_state at each state (rows): positions, velocities, accelerations (3, rows, 2)."""
        if not self.floating:
            return _linear_point_states(self, h, Qs, dQs, ddQs)
        return ff.point_kinematics_series(h.p0, np.ascontiguousarray(h.N), Qs, dQs, ddQs)

    def momentum_matrix(self, Q):
        return ff.momentum_matrix(self.mass_rows(Q), self.inertia, Q)

    def momentum_rate(self, t, Q):
        """d/dt [p, J] from the external loads: sum F and torque about the origin, R x F + F_theta."""
        return ff.momentum_rate(self.generalized_force(t, Q), Q)

    def nodal_positions(self, Q):
        """Inertial positions of all nodes (n_nodes x 2), m; a rigid body's outline points."""
        local = (np.asarray(self.outline, float).reshape(-1, 2) if self.body is None
                 else _nodal_positions(self.body, self.coords.basis @ Q[3:], np.eye(2), np.zeros(2)))
        if not self.floating:  # linearised rotation: the body "stretches" (paper Fig. 3)
            x0 = self.body.node_coords[:, :2] if self.body is not None else local
            A0, A_t = ff.rotation(self.theta0), ff.rotation_derivative(self.theta0)
            return Q[:2] + local @ A0.T + (Q[2] - self.theta0) * x0 @ A_t.T
        return Q[:2] + local @ ff.rotation(Q[2]).T


def rigid_body(name, mass, inertia_cm, centre=(0.0, 0.0), outline=None, **state) -> FloatingBody:
    """A planar rigid body: mass (kg), centroidal inertia (kg m^2), centre of mass in the
    body frame (m). The frame origin is the body's reference point."""
    if mass <= 0 or inertia_cm < 0:
        raise ValueError(f"rigid body {name!r}: mass must be > 0 kg and inertia >= 0 kg m^2")
    c = np.asarray(centre, float)
    empty = np.zeros((0, 0))
    inertia = Inertia(mass=float(mass), I0=mass * c, S1=np.zeros((2, 0)), I02=float(inertia_cm + mass * c @ c),
                      I03=np.zeros(0), I04=np.zeros(0), S2=empty, S3=empty)
    coords = CoordinateSet("rigid", None, empty, empty, inertia, np.zeros(0), None)
    outline = ((0.0, 0.0), tuple(2 * c)) if outline is None else outline
    return FloatingBody(name, None, coords, outline=tuple(outline), **state)


@dataclass
class PointMass:
    """A particle of mass ``mass`` (kg) at R (m)."""

    name: str
    mass: float
    R0: tuple = (0.0, 0.0)
    dR0: tuple = (0.0, 0.0)
    forces: list = field(default_factory=list)
    gravity: tuple = (0.0, 0.0)
    n = n_frame = 2
    table_kind = POINT_MASS

    def __post_init__(self):
        if self.mass <= 0:
            raise ValueError(f"point mass {self.name!r}: mass must be > 0 kg")
        self.M = self.mass * np.eye(2)

    def add_force(self, force: PointForce):
        self.forces.append(force)

    def point(self, x=0.0, y=0.0):
        if x or y:
            raise ValueError(f"point mass {self.name!r} has only the point (0, 0)")
        return PointHandle(np.zeros(2), np.zeros((2, 0)))

    def initial_state(self):
        return np.asarray(self.R0, float), np.asarray(self.dR0, float)

    def mass_matrix(self, Q):
        return self.M

    def residual(self, t, Q, dQ, ddQ):
        return point_mass_residual(float(self.mass), np.asarray(self.gravity, float),
                                   load_table(self.forces, [], [t])[0][0], ddQ)

    n_border = 2

    def point_state(self, h, Q, dQ, ddQ):
        return Q, dQ, ddQ

    def observables(self, Qs, dQs):
        """Per state (rows), OBSERVABLES: energies (J), momenta, and no angle (NaN)."""
        p = self.mass * dQs
        return np.column_stack([0.5 * self.mass * np.sum(dQs**2, axis=1), -self.mass * Qs @ np.asarray(self.gravity),
                                p, Qs[:, 0] * p[:, 1] - Qs[:, 1] * p[:, 0], np.full((len(Qs), 2), np.nan)])

    def point_states(self, h, Qs, dQs, ddQs):
        return np.stack([Qs, dQs, ddQs])

    def nodal_positions(self, Q):
        return Q[None, :].copy()


OBSERVABLES = ("kinetic", "potential", "linear_x", "linear_y", "angular", "angle", "angular_velocity")


def _nodal_positions(body: Body, u, A, R):
    """Inertial node positions (..., n_nodes, 2) for displacements u (..., n_dofs) of the body's dofs."""
    local = np.broadcast_to(body.node_coords[:, :2], u.shape[:-1] + (body.node_coords.shape[0], 2)).copy()
    for comp in (0, 1):
        sel = body.dof_component == comp
        local[..., body.dof_node[sel], comp] += u[..., sel]
    return R + local @ A.T


@dataclass
class LinearFEBody:
    """Eq. 28 on the free-free model: constant M and K, small displacements from the
    reference configuration (rotated by theta0 and placed at R0)."""

    name: str
    body: Body
    R0: tuple = (0.0, 0.0)
    theta0: float = 0.0
    forces: list = field(default_factory=list)

    table_kind = LINEAR_FE

    def __post_init__(self):
        self.M, self.K = self.body.free_M.toarray(), self.body.free_K.toarray()
        self._force_points = []
        self._full = CoordinateSet("free", _identity(self.M.shape[0]), self.M, self.K, None, np.zeros(0), None)

    @property
    def n(self):
        return self.M.shape[0]

    @property
    def n_frame(self):
        return self.n

    def add_force(self, force: PointForce):
        if force.frame != "inertial":
            raise ValueError("the linear FE model has no body frame: use inertial forces")
        self.forces.append(force)
        self._force_points.append(self.point(*force.point))

    def point(self, x, y=0.0):
        return PointHandle(*material_point(self.body, self._full, x, y))

    def initial_state(self):
        return np.zeros(self.n), np.zeros(self.n)

    def mass_matrix(self, Q):
        return self.M

    def residual(self, t, Q, dQ, ddQ):
        return linear_fe_residual(self.M, self.K, self.force_shapes, load_table(self.forces, [], [t])[0][0], Q, ddQ)

    @property
    def force_shapes(self):
        """The displacement maps of the forces' points (k x 2 x n), as FloatingBody's."""
        return np.ascontiguousarray(np.array([h.N for h in self._force_points], float).reshape(-1, 2, self.n))

    n_border = 0  # constant M and K: the whole iteration matrix is one constant block

    def point_state(self, h, Q, dQ, ddQ):
        return tuple(_linear_point_states(self, h, Q[None], dQ[None], ddQ[None])[:, 0])

    def observables(self, Qs, dQs):
        """Per state (rows), OBSERVABLES: energies (J), momenta about the inertial origin, and
        the chord angle of the deformed body, end a to end b (rad; no rate: NaN)."""
        pos = self.nodal_positions(Qs)
        d = pos[:, -1] - pos[:, 0]
        component, node = self.body.dof_component, self.body.dof_node
        p_nodal = dQs @ self.M
        p = np.column_stack([p_nodal[:, component == c].sum(axis=1) for c in (0, 1)])
        t = component < 2
        r = pos[:, node[t]] - np.asarray(self.R0)
        L = np.sum(np.where(component[t] == 0, -r[..., 1], r[..., 0]) * p_nodal[:, t], axis=1)
        L += p_nodal[:, component == 2].sum(axis=1) if self.body.kind == "beam" else 0.0
        L += self.R0[0] * p[:, 1] - self.R0[1] * p[:, 0]
        return np.column_stack([0.5 * np.sum(p_nodal * dQs, axis=1), 0.5 * np.sum((Qs @ self.K) * Qs, axis=1), p, L,
                                np.arctan2(d[:, 1], d[:, 0]), np.full(len(Qs), np.nan)])

    def point_states(self, h, Qs, dQs, ddQs):
        return _linear_point_states(self, h, Qs, dQs, ddQs)

    def nodal_positions(self, Q):
        return _nodal_positions(self.body, Q, ff.rotation(self.theta0), np.asarray(self.R0, float))


def _identity(n):
    import scipy.sparse as sp
    return sp.identity(n, format="csr")
