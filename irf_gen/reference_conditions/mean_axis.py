"""``mean-axis`` (Buckens/Tisserand): the elastic motion carries no linear or angular momentum
relative to the frame, S1 q = 0 and I04^T q = 0. The frame follows the body's mean motion, the
frame-elastic inertia coupling vanishes to first order, and the held structure's modes are the
free-free elastic modes (its rigid modes M-orthogonally projected out). A spatial body's
out-of-plane rigid modes (u_z, rotations about x and y) are projected out the same way: six
conditions, S_bar q = 0 and no angular momentum about any axis."""
from irf_gen.fe_model import FEModel
from irf_gen.inertia import momentum_rows

HELD_FACES = ()  # no face: the body's mean motion
FREE_FREE_MODES = True  # the rows are M times the rigid modes: held modes = free-free elastic modes


def constraints(model: FEModel) -> list:
    # the in-plane rows, then u_z and the rotations about x and y (a planar beam has none)
    return list(momentum_rows(model)) + [model.M @ mode for mode in model.rigid_modes()[:, 3:].T]
