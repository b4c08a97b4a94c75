"""Area-weighted means over a body's end faces: the rows most reference conditions are made of."""
import numpy as np

from irf_gen.fe_model import FEModel, X, Y, Z_OR_ROTATION


def face_mean(model: FEModel, end: str, component: int, factor=None) -> np.ndarray:
    """Row of the (weighted) mean of one displacement component over end ``"a"`` (x = 0) or
    ``"b"`` (x = length); ``factor`` multiplies each node's weight (e.g. by its y for a rotation)."""
    nodes = model.end_a_nodes if end == "a" else model.end_b_nodes
    weights = model.end_a_weights if end == "a" else model.end_b_weights
    w = np.ones(len(nodes)) if weights is None else np.asarray(weights, float)
    if factor is not None:
        w = w * factor
    row = np.zeros(model.n_dofs)
    np.add.at(row, model.dofs(nodes, component), w)
    return row


def mean_rotation(model: FEModel, end: str, axis: int) -> np.ndarray:
    """Row of a solid end face's mean rotation about ``axis`` from its translations: about x (the
    torsion) sum w (y u_z - z u_y), about y sum w z u_x, about z -sum w y u_x (the face's tilts,
    y and z measured from the body axis). As a load pattern it is a moment on the face."""
    nodes = model.end_a_nodes if end == "a" else model.end_b_nodes
    y, z = model.node_coords[nodes, 1], model.node_coords[nodes, 2]
    if axis == X:
        return face_mean(model, end, Z_OR_ROTATION, y) - face_mean(model, end, Y, z)
    return face_mean(model, end, X, z) if axis == Y else face_mean(model, end, X, -y)
