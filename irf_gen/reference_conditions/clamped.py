"""``clamped``: end a fixed in position and rotation: the frame is tangent to the body at end a.
A beam holds its section rotation (a spatial beam all six dofs of its end node); a solid its
end face's mean rotations about all three axes."""
from irf_gen.fe_model import FEModel, X, Y, Z_OR_ROTATION
from irf_gen.reference_conditions._faces import face_mean, mean_rotation

HELD_FACES = ("frame",)  # a mesh's group for end a (irf_gen.user_mesh)


def constraints(model: FEModel) -> list:
    if model.kind == "beam3d":
        return [face_mean(model, "a", c) for c in range(len(model.components))]
    rows = [face_mean(model, "a", X), face_mean(model, "a", Y)]
    if model.kind == "beam":
        return rows + [face_mean(model, "a", Z_OR_ROTATION)]
    return rows + [mean_rotation(model, "a", 2), face_mean(model, "a", Z_OR_ROTATION), mean_rotation(model, "a", Y),
                   mean_rotation(model, "a", X)]
