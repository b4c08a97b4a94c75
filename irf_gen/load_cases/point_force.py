"""``point_force``: a unit force (N) along a body axis at an attachment point, where a joint or
an applied load acts. Its nodal loads are the point's interpolation transposed, the same map
the stepper applies the force through (stepper.model.material_points.nodal_interpolation)."""
import numpy as np

from irf_gen.fe_model import FEModel
from stepper.io.load_case_layout import PLANAR_COMPONENTS, POINT_FORCE
from stepper.model.material_points import nodal_interpolation


def loads(model: FEModel, points: np.ndarray) -> list:
    faces = [(nodes, weights, centroid(model, nodes, weights)) for nodes, weights in model.interfaces.values()]
    out = []
    for p, (x, y, _) in enumerate(points):
        W = nodal_interpolation(model.kind, model.node_coords, model.dof_node, model.dof_component, faces,
                                model.length, x, y, "the FE model")[1]
        out += [(component, p, W[component].toarray().ravel()) for component in PLANAR_COMPONENTS[POINT_FORCE]]
    return out


def centroid(model: FEModel, nodes, weights) -> np.ndarray:
    """The area-weighted centroid of a face (m): where a point acts on its mean motion."""
    w = np.asarray(weights, float)
    return w @ model.node_coords[np.asarray(nodes)] / w.sum()
