"""``clamped``: end a fixed in position and rotation: the frame is tangent to the body at end a.
A beam holds its section rotation; a solid its end face's mean rotations about all three axes."""
from irf_gen.fe_model import FEModel, X, Y, Z_OR_ROTATION
from irf_gen.reference_conditions._faces import face_mean, mean_rotation_about_x

HELD_FACES = ("frame",)  # a mesh's group for end a (irf_gen.user_mesh)


def constraints(model: FEModel) -> list:
    rows = [face_mean(model, "a", X), face_mean(model, "a", Y)]
    if model.kind == "beam":
        return rows + [face_mean(model, "a", Z_OR_ROTATION)]
    ya, za = model.node_coords[model.end_a_nodes, 1], model.node_coords[model.end_a_nodes, 2]
    return rows + [-face_mean(model, "a", X, ya), face_mean(model, "a", Z_OR_ROTATION),
                   face_mean(model, "a", X, za), mean_rotation_about_x(model, "a")]
