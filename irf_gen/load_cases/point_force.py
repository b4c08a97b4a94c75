"""``point_force``: a unit force (N) along a body axis at an attachment point, where a joint or
an applied load acts: x, y in the plane, x, y, z in space. Its nodal loads are the point's
interpolation transposed. In the plane that is the map the stepper applies the force through
(stepper.model.material_points.nodal_interpolation); in space (``spatial_interpolation``) the same
rule in three components: a beam's two nodes along its axis, an off-axis point carried by the
section's rotation (u + theta x d), a face's area-weighted mean, else the nearest node."""
import numpy as np

from irf_gen.fe_model import FEModel
from stepper.io.load_case_layout import PLANAR_COMPONENTS, POINT_FORCE
from stepper.model.material_points import nodal_interpolation

FACE_TOLERANCE = 1e-6  # of the body's length: a point this close to a face's centroid acts on its mean


def loads(model: FEModel, points: np.ndarray, spatial: bool = False) -> list:
    faces = [(nodes, weights, centroid(model, nodes, weights)) for nodes, weights in model.interfaces.values()]
    out = []
    for p, point in enumerate(points):
        if spatial:
            W = spatial_interpolation(model, faces, point)
            out += [(component, p, W[component]) for component in range(3)]
            continue
        W = nodal_interpolation(model.kind, model.node_coords, model.dof_node, model.dof_component, faces,
                                model.length, point[0], point[1], "the FE model")[1]
        out += [(component, p, W[component].toarray().ravel()) for component in PLANAR_COMPONENTS[POINT_FORCE]]
    return out


def spatial_interpolation(model: FEModel, faces, point) -> np.ndarray:
    """The map W (3 x n_dofs) from the nodal dofs to the displacement of the body point ``point``
    (x, y, z, m) of a solid or a spatial beam: a unit force f there loads the nodes with W^T f."""
    point = np.asarray(point, float)
    W = np.zeros((3, model.n_dofs))

    def add(row, nodes, weights, component):
        np.add.at(W[row], model.dofs(nodes, component), weights)

    if model.kind == "beam3d":
        xs = model.node_coords[:, 0]  # nodes numbered by x (irf_gen.spatial_beam_model)
        if not xs[0] - 1e-12 <= point[0] <= xs[-1] + 1e-12:
            raise ValueError(f"load case point x = {point[0]:g} m: outside the beam [{xs[0]:g}, {xs[-1]:g}] m. "
                             "Fix: give a point on the beam")
        j = int(np.clip(np.searchsorted(xs, point[0]) - 1, 0, len(xs) - 2))
        nodes, y, z = [j, j + 1], point[1], point[2]
        w = (point[0] - xs[j]) / (xs[j + 1] - xs[j])
        weights = np.array([1 - w, w])
        for row, terms in enumerate((((0, 1.0), (4, z), (5, -y)), ((1, 1.0), (3, -z)), ((2, 1.0), (3, y)))):
            for component, factor in terms:  # u + theta x (0, y, z)
                add(row, nodes, factor * weights, component)
        return W
    for nodes, weights, middle in faces:
        if np.linalg.norm(middle - point) <= FACE_TOLERANCE * model.length:
            for row in range(3):
                add(row, nodes, np.asarray(weights, float) / np.sum(weights), row)
            return W
    node = int(np.argmin(np.linalg.norm(model.node_coords - point, axis=1)))
    for row in range(3):
        add(row, [node], np.ones(1), row)
    return W


def centroid(model: FEModel, nodes, weights) -> np.ndarray:
    """The area-weighted centroid of a face (m): where a point acts on its mean motion."""
    w = np.asarray(weights, float)
    return w @ model.node_coords[np.asarray(nodes)] / w.sum()
