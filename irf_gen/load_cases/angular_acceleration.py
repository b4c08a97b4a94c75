"""``angular_acceleration``: a unit angular acceleration of the frame about z (rad/s^2). Its
d'Alembert field is -rho e_z x r about the frame origin; the consistent nodal loads are -M times
the rigid rotation field, which turns a beam's sections too (their rotary inertia)."""
import numpy as np

from irf_gen.fe_model import FEModel
from stepper.io.load_case_layout import ANGULAR_ACCELERATION, PLANAR_COMPONENTS


def loads(model: FEModel, points: np.ndarray) -> list:
    (component,) = PLANAR_COMPONENTS[ANGULAR_ACCELERATION]
    return [(component, -1, -(model.M @ model.rigid_modes()[:, 2]))]  # column 2: rotation about z
