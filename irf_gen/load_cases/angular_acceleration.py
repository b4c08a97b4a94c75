"""``angular_acceleration``: a unit angular acceleration of the frame about a body axis e_a
(rad/s^2): about z in the plane, about x, y and z in space. Its d'Alembert field is
-rho e_a x r about the frame origin; the consistent nodal loads are -M times the rigid rotation
field, which turns a beam's sections too (their rotary inertia)."""
import numpy as np

from irf_gen.fe_model import FEModel
from stepper.io.load_case_layout import ANGULAR_ACCELERATION, components


def loads(model: FEModel, points: np.ndarray, spatial: bool = False) -> list:
    rigid = model.rigid_modes()  # column 2: rotation about z; 4, 5: about x, y (out of the plane)
    column = {0: 4, 1: 5, 2: 2}
    return [(component, -1, -(model.M @ rigid[:, column[component]]))
            for component in components(spatial)[ANGULAR_ACCELERATION]]
