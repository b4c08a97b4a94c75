"""The unconstrained linear FE model of one body: the data every later step starts from."""
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from stepper.io.dof_components import COMPONENTS, ROTATION, TRANSLATION, axis_of
from stepper.model.material_points import dof_table

# dof components of the planar beam and the solid (the spatial beam's: irf_gen.spatial_beam_model)
X, Y, Z_OR_ROTATION = 0, 1, 2


@dataclass(frozen=True)
class FEModel:
    """Free-free consistent mass and stiffness of one body (SI: kg, N/m, m).

    The body axis runs along x from 0 to ``length``; planar motion is in the x-y plane. A solid
    and a spatial beam also move out of it (six rigid modes).
    """

    # "beam" (planar: u_x, u_y, rotation about z per node), "solid" (u_x, u_y, u_z) or "beam3d"
    # (u_x, u_y, u_z, rotations about x, y, z): stepper.io.dof_components
    kind: str
    M: sp.csr_matrix
    K: sp.csr_matrix
    dof_node: np.ndarray  # (n,) node of each dof
    dof_component: np.ndarray  # (n,) index into COMPONENTS[kind]
    node_coords: np.ndarray  # (n_nodes, 3) reference coordinates, m
    length: float
    material: dict = field(default_factory=dict)
    mesh_hash: str = ""
    end_a_nodes: np.ndarray = None  # nodes on the end x = 0
    end_b_nodes: np.ndarray = None  # nodes on the end x = length
    end_a_weights: np.ndarray = None  # area weights of end_a_nodes (solid), m^2
    end_b_weights: np.ndarray = None
    interfaces: dict = field(default_factory=dict)  # name -> (nodes, area weights m^2): faces joints act on
    interface_kinds: dict = field(default_factory=dict)  # name -> "rigid" | "averaged" (irf_gen.interfaces)
    cells: np.ndarray | None = None  # a solid's tetrahedra over the nodes, VTK order (irf_gen.mesh_fields), for output
    # X (n x c, dense) -> K X assembled cell by cell (a solid's, irf_gen.solid_model), or None
    stiffness_action: Callable | None = field(default=None, compare=False, repr=False)
    # u (n,) -> K_G (n x n, N/m, sparse): the geometric stiffness of the stress of the displacement
    # u (irf_gen.load_cases); collective for a distributed solid (rank 0 calls it, irf_gen.distributed)
    geometric_stiffness: Callable | None = field(default=None, compare=False, repr=False)

    @property
    def n_dofs(self) -> int:
        return self.M.shape[0]

    @property
    def components(self) -> tuple:
        """What each dof component is: (translation or rotation, axis) (stepper.io.dof_components)."""
        return COMPONENTS[self.kind]

    @property
    def translation_axis(self) -> np.ndarray:
        """Per dof: the axis (0 = x, 1 = y, 2 = z) it translates along, -1 for a rotation dof."""
        return np.asarray(axis_of(self.kind, TRANSLATION))[self.dof_component]

    @property
    def rotation_axis(self) -> np.ndarray:
        """Per dof: the axis a beam's cross-section rotation dof turns about, -1 for a translation."""
        return np.asarray(axis_of(self.kind, ROTATION))[self.dof_component]

    @property
    def planar_translation(self) -> np.ndarray:
        """Mask of the in-plane translation dofs: the ones that move material points in x-y."""
        return np.isin(self.translation_axis, (X, Y))

    @property
    def rotation_z(self) -> np.ndarray:
        """Mask of cross-section rotation dofs about z (beams): they carry rotary inertia."""
        return self.rotation_axis == 2

    def dofs(self, nodes: np.ndarray, component: int) -> np.ndarray:
        """Dof index of ``component`` at each of ``nodes`` (vectorised: faces have 10^3 nodes)."""
        table = self.__dict__.get("_dof_table")
        if table is None:
            table = dof_table(self.dof_node, self.dof_component, self.node_coords.shape[0])
            object.__setattr__(self, "_dof_table", table)
        found = table[np.asarray(nodes, dtype=np.int64), component]
        if np.any(found < 0):
            raise KeyError(f"no dof for node {np.asarray(nodes)[found < 0][0]}, component {component}")
        return found

    def stiffness_times(self, X):
        """K X (N/m times the fields' m). For a few dense fields of a solid (a reduction's T, mode
        shapes) by its element-wise action: smooth fields are nearly rigid on each cell, so the
        assembled K's rounding (1e-16 of its entries, summed in an order that depends on the MPI
        partition) reaches T^T K T amplified 10^6 times, while the action cancels the rigid part
        within each cell before summing (measured on the paper coupler: the lowest reduced
        frequency moved 2.9e-12 between 1 and 2 ranks through K X, 5e-15 through the action)."""
        if self.stiffness_action is None or sp.issparse(X):
            return self.K @ X
        return self.stiffness_action(X)

    def rigid_modes(self) -> np.ndarray:
        """Rigid-body motions (n x 3 for a planar beam, n x 6 for a solid or a spatial beam), in m
        per m or per rad: the in-plane ones first (x, y translation, rotation about z), then the
        out-of-plane ones (z translation, rotations about x and y). A rotation about axis e moves
        the translation dofs by e x x0 and turns the section rotation dofs about e by 1."""
        t, r = self.translation_axis, self.rotation_axis
        x0 = self.node_coords[self.dof_node]
        columns = []
        for what, axis in ((TRANSLATION, X), (TRANSLATION, Y), (ROTATION, 2), (TRANSLATION, 2), (ROTATION, X),
                           (ROTATION, Y)):
            if what == TRANSLATION:
                columns.append(t == axis)
                continue
            e = np.eye(3)[axis]
            moved = np.cross(e, x0)[np.arange(self.n_dofs), np.maximum(t, 0)]  # (e x x0) along each dof's axis
            columns.append(np.where(t >= 0, moved, 0.0) + (r == axis))
        R = np.column_stack(columns).astype(float)
        return R[:, np.any(R != 0, axis=0)]  # a planar beam has no out-of-plane motion

    def reference_positions(self) -> np.ndarray:
        """Nodal vector X0 of reference positions: x0 along each translation dof's axis, 0 in the
        rotation slots (planar inertia data use its x, y slots only)."""
        t = self.translation_axis
        X0 = np.zeros(self.n_dofs)
        X0[t >= 0] = self.node_coords[self.dof_node[t >= 0], t[t >= 0]]
        return X0


def check_rod(length, radius, E, rho, nu, model="beam"):
    """The generator's inputs within physical limits (stepper.runtime.limits), else a ValueError."""
    from stepper.runtime.limits import rod_problem

    bad = rod_problem(length, radius, E, rho, nu, model)
    if bad:
        raise ValueError(f"rod {bad[0]} {bad[1]}. Fix: {bad[2]}")
