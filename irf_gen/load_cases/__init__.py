"""Load cases of geometric stiffening (design notes section 10): one module per kind.

Each kind (one module here) gives ``loads(model, points, spatial) -> [(component, point, f)]``,
the consistent nodal loads f (n_dofs) of its unit cases on the free-free FE model, the planar
components or (``spatial``) the spatial ones (stepper.io.load_case_layout); ``points`` are the
body's attachment points (p x 3, m). For each case the held structure (the reference
conditions) is solved statically, u = B (B^T K B)^-1 B^T f, and the geometric stiffness of
that stress is assembled by the model (``FEModel.geometric_stiffness``: a planar beam's
int N w' dw' dx, a spatial beam's int N (v' dv' + w' dw' + I_p / A phi' dphi') dx, a solid's
initial-stress form int sigma : (grad du^T grad u) dV), then projected onto every coordinate
set the file stores. What the coefficients are, and why their sum does not depend on the
reference conditions, is in stepper.model.load_cases (planar) and
stepper.model.spatial_load_cases (spatial). Adding a kind is a module, a line in ``KINDS`` and
its name and components in ``stepper.io.load_case_layout``.
"""
import numpy as np
import scipy.sparse as sp

from irf_gen.fe_model import FEModel
from irf_gen.load_cases import angular_acceleration, angular_velocity_squared, point_force, translation
from stepper.io.body_file import POINT_TOLERANCE
from stepper.io.load_case_layout import KINDS as KIND_NAMES
from stepper.io.load_case_layout import canonical_cases

KINDS = {"translation": translation, "angular_acceleration": angular_acceleration,
         "angular_velocity_squared": angular_velocity_squared, "point_force": point_force}
assert tuple(KINDS) == KIND_NAMES  # the stepper reads the cases without importing irf_gen


def default_points(model: FEModel) -> np.ndarray:
    """Where joints and loads attach unless told otherwise (p x 3, m): a beam's two ends; a
    solid's faces (interfaces: the preset's end faces, a mesh's groups) at their centroids."""
    if model.kind in ("beam", "beam3d"):
        return np.array([[0.0, 0.0, 0.0], [model.length, 0.0, 0.0]])
    return np.array([point_force.centroid(model, nodes, weights) for nodes, weights in model.interfaces.values()])


def attachment_points(model: FEModel, extra=(), spatial: bool = False) -> np.ndarray:
    """The default points and ``extra`` ones ((x, y) or (x, y, z), m) not already among them (in
    the plane: at the same x, y; in space, ``spatial``: at the same x, y, z)."""
    points = [tuple(p) for p in default_points(model)]
    axes = 3 if spatial else 2
    for p in extra:
        p = tuple(float(v) for v in p) + (0.0,) * (3 - len(p))
        if not any(np.linalg.norm(np.subtract(p, q)[:axes]) <= POINT_TOLERANCE * model.length for q in points):
            points.append(p)
    return np.array(points, float).reshape(-1, 3)


def unit_loads(model: FEModel, points: np.ndarray, spatial: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Nodal loads of every case (n_dofs x cases) and the cases (cases x 3: kind code, component,
    point), planar or (``spatial``) spatial, in the stepper's order
    (stepper.io.load_case_layout.canonical_cases)."""
    found = {}
    for code, module in enumerate(KINDS.values()):
        for component, point, f in module.loads(model, points, spatial):
            found[(code, component, point)] = f
    cases = canonical_cases(len(points), spatial)
    return np.column_stack([found[case] for case in cases]), np.array(cases, dtype=np.int64)


def held_responses(held, F: np.ndarray) -> np.ndarray:
    """Static displacements (n_dofs x cases) of the held structure ``held`` (irf_gen.held) under
    the nodal loads F: B K_ff^-1 B^T F."""
    return held.basis @ held.solve(held.basis.T @ F)


def geometric_stiffness(model: FEModel, U: np.ndarray, bases: dict) -> dict:
    """Per coordinate set (name -> basis), the stack (cases, n, n) of basis^T K_G(u_i) basis for
    the static displacements u_i (columns of U), N/m per unit case. One case's nodal K_G at a time."""
    stacks = {name: [] for name in bases}
    for i in range(U.shape[1]):
        K_G = model.geometric_stiffness(U[:, i])
        for name, basis in bases.items():
            projected = basis.T @ (K_G @ basis)
            projected = projected.toarray() if sp.issparse(projected) else np.asarray(projected)
            stacks[name].append((projected + projected.T) / 2)
    return {name: np.array(stack).reshape(U.shape[1], *(2 * (bases[name].shape[1],))) for name, stack in stacks.items()}
