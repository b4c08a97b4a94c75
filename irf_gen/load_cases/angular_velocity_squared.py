"""``angular_velocity_squared``: the frame turning at a unit rate about z (omega_z^2 = 1 rad^2/s^2).
Its centrifugal field is rho (x, y) about the frame origin (-rho omega x (omega x r) in the plane);
the consistent nodal loads are M times the in-plane reference positions. In space the six
products omega_i omega_j are components of this kind."""
import numpy as np

from irf_gen.fe_model import FEModel
from stepper.io.load_case_layout import ANGULAR_VELOCITY_SQUARED, PLANAR_COMPONENTS


def loads(model: FEModel, points: np.ndarray) -> list:
    (component,) = PLANAR_COMPONENTS[ANGULAR_VELOCITY_SQUARED]
    return [(component, -1, model.M @ model.reference_positions())]
