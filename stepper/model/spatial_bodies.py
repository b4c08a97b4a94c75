"""Flexible bodies that turn in space (issue 23): the body of a spatial body file (version 3,
stepper.io.spatial_data) in the floating frame of stepper.model.frames.spatial.

Coordinates per body [R (3, inertial), rotation (3), q (n)], velocities [R', omega (body frame),
q'] and their rates. In the step loop the rotation slots hold the step's incremental rotation
vector psi beside the orientation quaternion p (Lie-group Newmark, stepper.model.frames.spatial);
in a recorded state they hold the rotation vector phi of the orientation, p = exp(phi) (exact to
round-off at any angle, so the recorder keeps one layout for positions and velocities). Without
the floating frame (the linear method, Eq. 28) the kinematics stay at the initial orientation A0
and the rotation slots hold the small total rotation theta: a material point is at
R + A0 (u0 + theta x u0 + N q), linear in the coordinates. Without elastic coordinates (the
elasticity effect off) the body is rigid with the file's inertia. SI units.
"""
from dataclasses import dataclass, field

import numpy as np

from stepper.io.body_file import Body, CoordinateSet
from stepper.io.spatial_data import SpatialInertia
from stepper.model.frames import spatial as sf
from stepper.model.spatial_loads import SpatialForce, SpatialTorque, vector_table
from stepper.model.spatial_points import spatial_point
from stepper.model.spatial_tables import SPATIAL_BODY
from stepper.runtime.compiled import kernel

SPATIAL_BODY_EFFECTS = frozenset({"floating_frame", "centrifugal", "coriolis", "geometric_stiffening"})
# observables' columns per state: kinetic, potential (J), linear (3, N s) and angular momentum about
# the origin (3, N m s), then the frame: orientation quaternion (4) and angular velocity (3, body frame)
FRAME_COLUMNS = {"orientation": slice(0, 4), "angular_velocity": slice(4, 7)}


@dataclass(frozen=True)
class SpatialPoint:
    p0: np.ndarray  # (3,) body-frame reference position, m
    N: np.ndarray  # (3 x n) displacement map
    N_rot: np.ndarray  # (3 x n) the section's small rotation (zero on a solid)


def rotation_vectors(P) -> np.ndarray:
    """The rotation vectors phi (rows x 3, |phi| <= pi) of unit quaternions (rows x 4, scalar
    first): p = [cos(|phi|/2), sin(|phi|/2) phi/|phi|]."""
    P = np.atleast_2d(P) * np.where(np.atleast_2d(P)[:, :1] < 0, -1.0, 1.0)
    size = np.linalg.norm(P[:, 1:], axis=1)
    angle = 2 * np.arctan2(size, P[:, 0])
    scale = np.where(size > 0, angle / np.where(size > 0, size, 1.0), 2.0)
    return P[:, 1:] * scale[:, None]


def quaternions(phi) -> np.ndarray:
    """The unit quaternions (rows x 4) of rotation vectors phi (rows x 3)."""
    phi = np.atleast_2d(phi)
    angle = np.linalg.norm(phi, axis=1)
    half = np.where(angle > 1e-8, np.sin(angle / 2) / np.where(angle > 0, angle, 1.0), 0.5 - angle**2 / 48)
    return np.column_stack([np.cos(angle / 2), phi * half[:, None]])


@dataclass
class SpatialBody:
    """A flexible body (``coords``: a coordinate set with spatial data) or, with ``coords.n`` 0,
    a rigid one. ``orientation``: the initial unit quaternion; ``omega0``: the initial angular
    velocity in the body frame (rad/s)."""

    name: str
    body: Body | None
    coords: CoordinateSet
    spatial: SpatialInertia
    R0: tuple = (0.0, 0.0, 0.0)  # m
    orientation: tuple = (1.0, 0.0, 0.0, 0.0)
    dR0: tuple = (0.0, 0.0, 0.0)  # m/s
    omega0: tuple = (0.0, 0.0, 0.0)  # rad/s, body frame
    gravity: tuple = (0.0, 0.0, 0.0)  # m/s^2, inertial
    effects: frozenset = SPATIAL_BODY_EFFECTS
    damping: np.ndarray | None = None  # C_ff, N s/m
    forces: list = field(default_factory=list)
    torques: list = field(default_factory=list)

    n_frame = n_border = 6  # R, rotation: the iteration matrix's rows that change from step to step
    table_kind = SPATIAL_BODY

    def __post_init__(self):
        unknown = set(self.effects) - SPATIAL_BODY_EFFECTS
        if unknown:
            raise ValueError(f"body {self.name!r}: unknown effects {sorted(unknown)}; known: "
                             f"{sorted(SPATIAL_BODY_EFFECTS)}")
        self.floating = "floating_frame" in self.effects
        # geometric stiffening by the file's spatial load cases (stepper.model.spatial_load_cases)
        self.stiffening = "geometric_stiffening" in self.effects and self.body is not None and self.coords.n > 0
        self.terms = {key: key in self.effects and self.floating for key in ("centrifugal", "coriolis")}
        self.p0 = np.asarray(self.orientation, float)
        self.A0 = sf.quaternion_matrix(self.p0)
        self.g = np.asarray(self.gravity, float)
        d = self.spatial
        n = self.coords.n
        self.arrays = (float(d.mass), *(np.ascontiguousarray(a, float) for a in (
            d.I1, d.X0, d.S_bar.reshape(3, n), d.s.reshape(3, 3, n), d.S.reshape(3, 3, n, n), d.J_rot,
            d.C_rot.reshape(3, n))))
        self.M_ff, self.K_ff = self.coords.M_ff, self.coords.K_ff
        empty = np.zeros((0, 0))
        self.elastic_matrices = tuple(np.ascontiguousarray(m, float) for m in (
            self.M_ff, self.K_ff, empty if self.damping is None else self.damping))
        self.force_points, self.force_shapes = np.zeros((0, 3)), np.zeros((0, 3, n))
        self.torque_shapes = np.zeros((0, 3, n))
        self.force_in_body, self.torque_in_body = np.zeros(0, bool), np.zeros(0, bool)

    @property
    def n(self) -> int:
        return 6 + self.coords.n

    def point(self, x: float, y: float = 0.0, z: float = 0.0) -> SpatialPoint:
        n = self.coords.n
        if self.body is None or n == 0:
            return SpatialPoint(np.array([x, y, z], float), np.zeros((3, n)), np.zeros((3, n)))
        return SpatialPoint(*spatial_point(self.body, self.coords, x, y, z))

    def face(self, name: str) -> SpatialPoint:
        """The interface point of the solid's face ``name`` (its mean translation and rotation, the
        body file's /interfaces/NAME map): where markers, loads and sensors given ``face`` act."""
        faces = {} if self.body is None else {k: f for k, f in self.body.interfaces.items() if f.map is not None}
        if name not in faces:
            raise ValueError(f"body {self.name!r}: face {name!r} is not an interface point of its body file (it has "
                             f"{', '.join(faces) or 'none'}); name one of them, or regenerate the file with `fibs irf "
                             f"MESH --interfaces {name}=rigid` (or =averaged)")
        return self.point(*faces[name].point)

    def add_force(self, force: SpatialForce) -> None:
        h = self.point(*force.point)
        self.forces.append(force)
        self.force_points = np.vstack([self.force_points, h.p0[None]])
        self.force_shapes = np.ascontiguousarray(np.concatenate([self.force_shapes, h.N[None]]))
        self.force_in_body = np.append(self.force_in_body, force.frame == "body")

    def add_torque(self, torque: SpatialTorque) -> None:
        self.torques.append(torque)
        self.torque_shapes = np.ascontiguousarray(np.concatenate([self.torque_shapes,
                                                                  self.point(*torque.point).N_rot[None]]))
        self.torque_in_body = np.append(self.torque_in_body, torque.frame == "body")

    def initial_state(self):
        """The step loop's (Q, dQ) at t = 0: psi = 0 (floating) or theta = 0 (linear)."""
        zeros = np.zeros(self.coords.n)
        return np.concatenate([self.R0, np.zeros(3), zeros]), np.concatenate([self.dR0, self.omega0, zeros])

    def recorded_state(self, Q) -> np.ndarray:
        """A step-loop state at the initial orientation as the recorder keeps it (module docstring)."""
        Q = np.array(Q, float)
        if self.floating:
            Q[3:6] = rotation_vectors(self.p0)[0]
        return Q

    def _configuration(self, Q):
        """(A, psi, q) at which the kinematics of a step-loop state are evaluated."""
        if self.floating:
            p = np.empty(4)
            sf.turn_quaternion_into(self.p0, np.ascontiguousarray(Q[3:6]), p)
            return sf.quaternion_matrix(p), np.ascontiguousarray(Q[3:6]), np.ascontiguousarray(Q[6:])
        return self.A0, np.zeros(3), np.zeros(self.coords.n)

    def mass_matrix(self, Q):
        A, _, q = self._configuration(Q)
        return sf.mass_matrix(*self.arrays, self.elastic_matrices[0], A, q)

    def loads_at(self, t):
        """The forces (k x 3) and torques (l x 3) at time t, each in its frame."""
        return (np.ascontiguousarray(vector_table(self.forces, [t])[0]),
                np.ascontiguousarray(vector_table(self.torques, [t])[0]))

    def newton_terms(self, t, Q, dQ, ddQ, c_a, c_v, coupling=None):
        """(r, J_bb, J_be, J_eb) of a step-loop state (stepper.model.frames.spatial.newton_terms)."""
        A, psi, q_frame = self._configuration(Q)
        forces, torques = self.loads_at(t)
        Q_e, F_theta, F_q = sf.generalized_force(self.arrays[0], self.arrays[1], self.arrays[3], A, q_frame,
                                                 self.force_points, self.force_shapes, forces, self.force_in_body,
                                                 torques, self.torque_shapes, self.torque_in_body, self.g)
        return sf.newton_terms(*self.arrays, *self.elastic_matrices, self.floating, float(self.terms["centrifugal"]),
                               float(self.terms["coriolis"]), A, psi, q_frame, np.ascontiguousarray(Q[6:]),
                               np.ascontiguousarray(dQ, float), np.ascontiguousarray(ddQ, float),
                               np.zeros(0) if coupling is None else coupling, Q_e, F_theta, F_q, c_a, c_v)

    def momenta(self, Q, dQ) -> np.ndarray:
        """[linear momentum (3, N s), angular momentum about the origin (3, N m s)] of a step-loop state."""
        A, _, q = self._configuration(Q)
        rows, Pi = np.empty((6, self.n)), np.empty((6, self.n))
        sf.mass_rows_into(rows, np.empty(sf.mass_work_size(self.coords.n)), *self.arrays, A, q)
        sf.momentum_matrix_into(Pi, rows, A, np.ascontiguousarray(Q[:3], float))
        return Pi @ dQ

    def momentum_rate(self, t, Q) -> np.ndarray:
        """d/dt [p, H] from the loads at time t: their sum and moment about the origin."""
        A, psi, q = self._configuration(Q)
        forces, torques = self.loads_at(t)
        Q_e = sf.generalized_force(self.arrays[0], self.arrays[1], self.arrays[3], A, q, self.force_points,
                                   self.force_shapes, forces, self.force_in_body, torques, self.torque_shapes,
                                   self.torque_in_body, self.g)[0]
        out = np.empty(6)
        sf.momentum_rate_into(Q_e, np.ascontiguousarray(Q[:3], float), A, out)
        return out

    def residual(self, t, Q, dQ, ddQ):
        return self.newton_terms(t, Q, dQ, ddQ, 0.0, 0.0)[0]

    # -- the recorded states (module docstring) ------------------------------------------------------
    def _frozen_rows(self):
        if not hasattr(self, "_rows0"):
            self._rows0 = self.mass_matrix(np.zeros(self.n))[:6]
        return self._rows0

    def observables(self, Qs, dQs):
        """Per state (rows): kinetic and potential (strain + gravity) energy (J), linear (3) and
        angular momentum about the origin (3), orientation quaternion (4), angular velocity (3,
        body frame): FRAME_COLUMNS after the first 8."""
        if self.floating:
            P = quaternions(Qs[:, 3:6])
            Xs = np.ascontiguousarray(np.column_stack([Qs[:, :3], P, Qs[:, 6:]]))
            em = sf.energies_momenta(*self.arrays, *self.elastic_matrices[:2], self.g, Xs, np.ascontiguousarray(dQs))
            return np.column_stack([em, P, dQs[:, 3:6]])
        d, q = self.spatial, Qs[:, 6:]
        kinetic = 0.5 * np.einsum("ti,ij,tj->t", dQs, self.mass_matrix(np.zeros(self.n)), dQs)
        # int rho r, linearised: m R + A0 (I1 + theta x I1 + S_bar q)
        first = d.mass * Qs[:, :3] + (d.I1[None] + np.cross(Qs[:, 3:6], d.I1) + q @ self.arrays[3].T) @ self.A0.T
        potential = 0.5 * np.einsum("ti,ij,tj->t", q, self.K_ff, q) - first @ self.g
        rows = self._frozen_rows()
        p = dQs @ rows[:3].T
        H = np.cross(Qs[:, :3], p) + dQs @ (self.A0 @ rows[3:6]).T
        P = np.broadcast_to(self.p0, (len(Qs), 4))
        return np.column_stack([kinetic, potential, p, H, P, dQs[:, 3:6]])

    def point_jacobian(self, h: SpatialPoint) -> np.ndarray:
        """The linear kinematics' Jacobian of a point (3 x n) at the initial frame: r = A0 p0 + J Q."""
        J, value = np.empty((3, self.n)), np.empty(3)
        sf.body_vector_jacobian_into(True, np.zeros(3), self.A0, np.zeros(3), h.p0, np.ascontiguousarray(h.N),
                                     np.zeros(self.coords.n), value, J, np.empty(sf.SMALL_WORK))
        return J

    def point_states(self, h: SpatialPoint, Qs, dQs, ddQs):
        """Positions, velocities, accelerations and angular velocities (4, rows, 3) of a material
        point at each state, inertial (point_series)."""
        if not self.floating:  # at A0: theta and the section's N_rot q are small rotations
            J = self.point_jacobian(h)
            J_turn = self.A0 @ np.hstack([np.zeros((3, 3)), np.eye(3), h.N_rot])
            return np.stack([self.A0 @ h.p0 + Qs @ J.T, dQs @ J.T, ddQs @ J.T, dQs @ J_turn.T])
        return point_series(*(np.ascontiguousarray(a, float) for a in (h.p0, h.N, h.N_rot, Qs, dQs, ddQs)))

    def nodal_positions(self, Q):
        """Inertial positions of all nodes (n_nodes x 3), m, of a recorded state."""
        if self.body is None or self.coords.n == 0:
            return np.asarray(self.R0, float)[None] + 0.0 * Q[:3]
        u = np.asarray(self.coords.basis @ Q[6:]).ravel()
        local = self.body.node_coords.copy()
        translations = self.body.dof_component < 3
        local[self.body.dof_node[translations], self.body.dof_component[translations]] += u[translations]
        A = sf.quaternion_matrix(quaternions(Q[3:6])[0]) if self.floating else self.A0
        return Q[:3] + local @ A.T


@kernel
def point_series(p0, N, N_rot, Qs, dQs, ddQs):
    """A floating body's material point p0 + N q at recorded states (rows [R, phi, q] and the
    rates): positions, velocities, accelerations and the angular velocity of the material there
    (4, rows, 3, inertial): A (omega + N_rot q'), the frame's omega with the section's small
    rotation rate (a beam's rotational dofs, a solid face's mean rotation; none on a rigid body),
    as the kinetic energy's rotary term takes it (stepper.model.frames.spatial)."""
    out = np.empty((4, Qs.shape[0], 3))
    A, p, row, work = np.empty((3, 3)), np.empty(4), np.empty((3, 3)), np.empty(sf.SMALL_WORK)
    spin = np.empty(3)
    for i in range(Qs.shape[0]):
        X, V, W = Qs[i], dQs[i], ddQs[i]
        sf.exp_quaternion_into(X[3:6], p)
        sf.quaternion_matrix_into(p, A)
        sf.body_vector_kinematics_into(True, X[:3], V[:3], W[:3], A, V[3:6], W[3:6], p0, N, X[6:], V[6:], W[6:],
                                       row, work)
        for a in range(3):
            spin[a] = V[3 + a]
            for j in range(N_rot.shape[1]):
                spin[a] += N_rot[a, j] * V[6 + j]
        for k in range(3):
            out[k, i] = row[k]
        for a in range(3):
            out[3, i, a] = A[a, 0] * spin[0] + A[a, 1] * spin[1] + A[a, 2] * spin[2]
    return out
