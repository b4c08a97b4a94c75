"""``translation``: a unit acceleration of the floating frame along a body axis e_i (m/s^2): x, y
in the plane, x, y, z in space. Its d'Alembert field is -rho e_i; the consistent nodal loads are
-M times the rigid translation field. Gravity is the field of a frame acceleration -g
(stepper.model.load_cases)."""
import numpy as np

from irf_gen.fe_model import FEModel
from stepper.io.load_case_layout import TRANSLATION, components


def loads(model: FEModel, points: np.ndarray, spatial: bool = False) -> list:
    rigid = model.rigid_modes()  # columns 0, 1: x, y translation; 3: z (a solid's, a spatial beam's)
    column = {0: 0, 1: 1, 2: 3}
    return [(component, -1, -(model.M @ rigid[:, column[component]])) for component in components(spatial)[TRANSLATION]]
