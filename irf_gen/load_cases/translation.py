"""``translation``: a unit acceleration of the floating frame along a body axis e_i (m/s^2).
Its d'Alembert field is -rho e_i; the consistent nodal loads are -M times the rigid translation
field. Gravity is the field of a frame acceleration -g (stepper.model.load_cases)."""
import numpy as np

from irf_gen.fe_model import FEModel
from stepper.io.load_case_layout import PLANAR_COMPONENTS, TRANSLATION


def loads(model: FEModel, points: np.ndarray) -> list:
    rigid = model.rigid_modes()  # columns 0, 1: x, y translation
    return [(component, -1, -(model.M @ rigid[:, component])) for component in PLANAR_COMPONENTS[TRANSLATION]]
