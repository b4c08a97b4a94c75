"""``pinned-roller`` (paper Fig. 5): end a pinned (u_x = u_y = 0), end b held transversally
(u_y = 0): the frame's x axis is the chord a-b. In space (a solid, a spatial beam) it is the
statically determinate 3-2-1 support: end a pinned (u_x, u_y, u_z), end b held in y and z, and
the torsion held at end a (a solid's end face mean rotation about x, a beam's theta_x)."""
from irf_gen.fe_model import FEModel, X, Y, Z_OR_ROTATION
from irf_gen.reference_conditions._faces import face_mean, mean_rotation
from irf_gen.spatial_beam_model import RX

HELD_FACES = ("frame", "roller")  # a mesh's groups for end a and end b (irf_gen.user_mesh)


def constraints(model: FEModel) -> list:
    rows = [face_mean(model, "a", X), face_mean(model, "a", Y), face_mean(model, "b", Y)]
    if model.kind == "beam":
        return rows
    torsion = face_mean(model, "a", RX) if model.kind == "beam3d" else mean_rotation(model, "a", X)
    return rows + [face_mean(model, "a", Z_OR_ROTATION), face_mean(model, "b", Z_OR_ROTATION), torsion]
