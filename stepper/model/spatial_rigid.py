"""Rigid bodies and point masses in space (issue 23 item 5), for the spatial step loop beside
the flexible bodies of stepper.model.frames.spatial.

A rigid body is a spatial floating-frame body without elastic coordinates: unknowns [R, psi]
(6; psi the step's incremental rotation), velocities [R', omega] (omega in the body frame).
Its data are that module's inertia arrays with n = 0 (``arrays``, ``elastic_matrices``; and as
stepper.io.spatial_data.SpatialInertia, ``spatial``), so the loop evaluates it with the flexible
body's kernels (mass_matrix, quadratic_velocity,
newton_terms_into, generalized_force_into, energies_momenta), where they reduce to
    M = [[m I, -A c~], [c~ A^T, J_O]],   h = [A omega x (omega x c), omega x J_O omega]
(the centrifugal force of an offset centre and the gyroscopic moment), c = m x_c the first
moment and J_O = J_c + m (|x_c|^2 I - x_c x_c^T) the inertia tensor about the frame origin
(parallel axes) from the one about the centre of mass J_c.

A point mass has unknowns [R] (3), M = m I and no h: point_mass_terms_into gives its residual
m (R'' - g) - F and Newton block c_a m I; it has no orientation, so it takes no torque, no force
in a body frame, and no joint or element that reads a marker's axes (markers.MarkerTable). Both kinds give joint markers
(stepper.model.spatial_joints.markers): ``point(x, y, z)`` (p0, N, N_rot) and ``marker_kind``.
"""
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from stepper.io.spatial_data import SPATIAL_KEYS, SpatialInertia
from stepper.model.frames.spatial import quaternion_matrix
from stepper.model.spatial_joints.table import POINT
from stepper.model.spatial_loads import vector_table
from stepper.model.tables import POINT_MASS
from stepper.runtime.compiled import kernel

SYMMETRIC_TO = 1e-12  # relative asymmetry of an inertia tensor taken as round-off
UNIT_TO = 1e-9  # |1 - |p|| of a unit quaternion


def _three(value, where: str) -> np.ndarray:
    v = np.asarray(value, float)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ValueError(f"{where} is {value!r}; give 3 finite components")
    return v


@dataclass
class SpatialRigidBody:
    """Mass (kg), inertia tensor about the centre of mass (3 x 3, body frame, kg m^2), centre of
    mass (body frame, m); initial frame origin R0 (m), orientation (unit quaternion [w, x, y, z]),
    velocity dR0 (m/s) and angular velocity omega0 (rad/s, body frame)."""

    name: str
    mass: float
    inertia: tuple
    centre: tuple = (0.0, 0.0, 0.0)
    R0: tuple = (0.0, 0.0, 0.0)
    orientation: tuple = (1.0, 0.0, 0.0, 0.0)
    dR0: tuple = (0.0, 0.0, 0.0)
    omega0: tuple = (0.0, 0.0, 0.0)

    n = 6

    def __post_init__(self):
        where = f"rigid body {self.name!r}"
        if not (np.isfinite(self.mass) and self.mass > 0):
            raise ValueError(f"{where}: mass {self.mass!r} kg; give a positive mass")
        J_c = np.asarray(self.inertia, float)
        if J_c.shape != (3, 3) or not np.all(np.isfinite(J_c)):
            raise ValueError(f"{where}: inertia {self.inertia!r}; give a 3 x 3 tensor (kg m^2)")
        if np.abs(J_c - J_c.T).max() > SYMMETRIC_TO * np.abs(J_c).max():
            raise ValueError(f"{where}: inertia {J_c.tolist()} is not symmetric; give J_xy = J_yx, J_xz = J_zx, "
                             "J_yz = J_zy")
        moments = np.linalg.eigvalsh(0.5 * (J_c + J_c.T))
        if not moments[0] > 0 or moments[2] > (moments[0] + moments[1]) * (1 + SYMMETRIC_TO):
            raise ValueError(f"{where}: inertia's principal moments {moments.tolist()} kg m^2 are not a body's (each "
                             "positive and none above the sum of the others); check the tensor (about the centre of "
                             "mass, kg m^2)")
        x_c = _three(self.centre, f"{where}: centre")
        p = np.asarray(self.orientation, float)
        if p.shape != (4,) or not abs(np.linalg.norm(p) - 1.0) <= UNIT_TO:
            raise ValueError(f"{where}: orientation {self.orientation!r} is not a unit quaternion [w, x, y, z] "
                             f"(norm {np.linalg.norm(p):.6g}); give one of norm 1")
        for key in ("R0", "dR0", "omega0"):
            _three(getattr(self, key), f"{where}: {key}")
        J_O = J_c + self.mass * (x_c @ x_c * np.eye(3) - np.outer(x_c, x_c))
        X0 = 0.5 * np.trace(J_O) * np.eye(3) - J_O  # int rho x x^T about the origin, as J_O = tr(X0) I - X0
        empty = np.zeros((3, 0))
        self.spatial = SpatialInertia(float(self.mass), self.mass * x_c, X0, empty, np.zeros((3, 3, 0)),
                                      np.zeros((3, 3, 0, 0)), np.zeros((3, 3)), empty)
        # frames.spatial's inertia arrays (mass, I1, X0, S_bar, s, S, J_rot, C_rot), and M_ff, K_ff, C_ff
        self.arrays = tuple(getattr(self.spatial, key) for key in SPATIAL_KEYS)
        self.elastic_matrices = (np.zeros((0, 0)), np.zeros((0, 0)), np.zeros((0, 0)))
        self.p0 = p / np.linalg.norm(p)
        self.A0 = quaternion_matrix(self.p0)

    def initial_state(self):
        """x = [R, psi = 0] and v = [R', omega] (the orientation is p0)."""
        return np.concatenate([self.R0, np.zeros(3)]), np.concatenate([self.dR0, self.omega0])

    def point(self, x: float, y: float = 0.0, z: float = 0.0):
        """The body point (x, y, z) (body frame, m): p0, fixed in the body (N, N_rot: no columns)."""
        return SimpleNamespace(p0=_three((x, y, z), f"rigid body {self.name!r}: point"), N=np.zeros((3, 0)),
                               N_rot=np.zeros((3, 0)))


@dataclass
class SpatialPointMass:
    """Mass (kg) at R0 (m) with velocity dR0 (m/s), under gravity (m/s^2, inertial); the step
    loop's body (stepper.solve.spatial_integrator) with unknowns [R], the forces on it inertial."""

    name: str
    mass: float
    R0: tuple = (0.0, 0.0, 0.0)
    dR0: tuple = (0.0, 0.0, 0.0)
    gravity: tuple = (0.0, 0.0, 0.0)

    marker_kind = POINT
    table_kind = POINT_MASS
    n = n_frame = n_border = 3
    floating = stiffening = False  # no orientation to turn, no elastic coordinates
    terms = {"centrifugal": False, "coriolis": False}

    def __post_init__(self):
        if not (np.isfinite(self.mass) and self.mass > 0):
            raise ValueError(f"point mass {self.name!r}: mass {self.mass!r} kg; give a positive mass")
        for key in ("R0", "dR0", "gravity"):
            _three(getattr(self, key), f"point mass {self.name!r}: {key}")
        self.g = np.asarray(self.gravity, float)
        # the loop's tables take a body's inertia arrays: a point mass's, about itself, are m and zeros
        empty = np.zeros((3, 0))
        inertia = SpatialInertia(float(self.mass), np.zeros(3), np.zeros((3, 3)), empty, np.zeros((3, 3, 0)),
                                 np.zeros((3, 3, 0, 0)), np.zeros((3, 3)), empty)
        self.arrays = tuple(getattr(inertia, key) for key in SPATIAL_KEYS)
        self.elastic_matrices = (np.zeros((0, 0)), np.zeros((0, 0)), np.zeros((0, 0)))
        self.p0, self.A0 = np.array([1.0, 0.0, 0.0, 0.0]), np.eye(3)
        self.forces, self.torques = [], []
        self.force_points, self.force_shapes, self.force_in_body = np.zeros((0, 3)), np.zeros((0, 3, 0)), np.zeros(0, bool)
        self.torque_shapes, self.torque_in_body = np.zeros((0, 3, 0)), np.zeros(0, bool)

    def initial_state(self):
        return np.asarray(self.R0, float), np.asarray(self.dR0, float)

    def point(self, x: float = 0.0, y: float = 0.0, z: float = 0.0):
        """The mass itself, the only point a marker or a force may take (its offset p0 is zero)."""
        if np.any(_three((x, y, z), f"point mass {self.name!r}: point")):
            raise ValueError(f"point mass {self.name!r}: a point at {(x, y, z)} m off the mass; a point mass's "
                             "markers and loads are at the mass: give the point (0, 0, 0)")
        return SimpleNamespace(p0=np.zeros(3), N=np.zeros((3, 0)), N_rot=np.zeros((3, 0)))

    def add_force(self, force) -> None:
        """A force at the mass (stepper.model.spatial_loads.SpatialForce), its direction inertial."""
        self.point(*force.point)
        if force.frame != "inertial":
            raise ValueError(f"point mass {self.name!r}: a force in the {force.frame} frame, which a point mass has "
                             "not (it has no orientation); give frame = \"inertial\"")
        self.forces.append(force)
        self.force_points = np.zeros((len(self.forces), 3))
        self.force_shapes, self.force_in_body = np.zeros((len(self.forces), 3, 0)), np.zeros(len(self.forces), bool)

    def add_torque(self, torque) -> None:
        raise ValueError(f"point mass {self.name!r}: a torque, which a point mass does not take (it has no "
                         "orientation); apply it to a rigid or flexible body, or give a force")

    def recorded_state(self, Q) -> np.ndarray:
        return np.array(Q, float)

    def mass_matrix(self, Q) -> np.ndarray:
        return self.mass * np.eye(3)

    def residual(self, t, Q, dQ, ddQ) -> np.ndarray:
        """m (R'' - g) - F at time t (point_mass_terms_into)."""
        force = vector_table(self.forces, [t])[0].sum(axis=0)
        r, J = np.empty(3), np.empty((3, 3))
        point_mass_terms_into(r, J, float(self.mass), self.g, force, np.ascontiguousarray(ddQ, float), 0.0)
        return r

    def momenta(self, Q, dQ) -> np.ndarray:
        """[linear momentum m R' (3, N s), angular momentum R x m R' about the origin (3, N m s)]."""
        p = self.mass * np.asarray(dQ, float)
        return np.concatenate([p, np.cross(Q, p)])

    def momentum_rate(self, t, Q) -> np.ndarray:
        """d/dt [p, H] from the loads at time t: the forces' sum and gravity's, and their moment
        about the origin at the mass."""
        force = vector_table(self.forces, [t])[0].sum(axis=0) + self.mass * self.g
        return np.concatenate([force, np.cross(Q, force)])

    def observables(self, Qs, dQs) -> np.ndarray:
        """Per state: kinetic and gravity's potential energy (J), linear momentum (3), angular
        momentum about the origin (3), then the frame's columns (stepper.model.spatial_bodies.
        FRAME_COLUMNS): the identity orientation and no angular velocity."""
        p = self.mass * dQs
        return np.column_stack([0.5 * np.einsum("ti,ti->t", p, dQs), -self.mass * Qs @ self.g, p, np.cross(Qs, p),
                                np.broadcast_to(self.p0, (len(Qs), 4)), np.zeros((len(Qs), 3))])

    def point_states(self, h, Qs, dQs, ddQs) -> np.ndarray:
        """Positions, velocities and accelerations (3, rows, 3) of the mass (the only point, h); no
        angular velocity, which a mass without an orientation does not have."""
        return np.stack([Qs, dQs, ddQs])

    def nodal_positions(self, Q) -> np.ndarray:
        return np.asarray(Q, float)[None, :3]


@kernel
def point_mass_terms_into(r, J, mass, g, force, ddR, c_a):
    """A point mass's residual r = m (R'' - g) - F (3, N) and Newton block J = c_a m I (3 x 3)
    for the force F (3, inertial, N) and gravity g (m/s^2)."""
    for a in range(3):
        r[a] = mass * (ddR[a] - g[a]) - force[a]
        for b in range(3):
            J[a, b] = c_a * mass if a == b else 0.0
