"""``pinned-roller`` (paper Fig. 5): end a pinned (u_x = u_y = 0), end b held transversally
(u_y = 0): the frame's x axis is the chord a-b. A solid also loses u_z at both ends and its
torsion at end a."""
from irf_gen.fe_model import FEModel, X, Y, Z_OR_ROTATION
from irf_gen.reference_conditions._faces import face_mean, mean_rotation_about_x

HELD_FACES = ("frame", "roller")  # a mesh's groups for end a and end b (irf_gen.user_mesh)


def constraints(model: FEModel) -> list:
    rows = [face_mean(model, "a", X), face_mean(model, "a", Y), face_mean(model, "b", Y)]
    if model.kind == "solid":
        rows += [face_mean(model, "a", Z_OR_ROTATION), face_mean(model, "b", Z_OR_ROTATION),
                 mean_rotation_about_x(model, "a")]
    return rows
