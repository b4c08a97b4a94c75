"""Force elements as rows of the element table (stepper.model.spatial_force_elements.table)
over their own markers (the joints' marker table): errors name the element and the fix."""
from typing import NamedTuple

import numpy as np

from stepper.model.spatial_force_elements.table import ANGLE, EF_COLUMNS, EI_COLUMNS
from stepper.model.spatial_force_elements.terms import element_work_size
from stepper.model.spatial_joints.markers import MarkerTable

USES = {ANGLE: (0b110, 0b10)}  # the marker vectors a coordinate reads (M_USES): an angle x_i, y_i and x_j
POINTS = (0b1, 0b1)  # a distance: the points


class ElementTables(NamedTuple):
    """MI, MF, MN of the elements' markers, and EI, EF."""

    MI: np.ndarray
    MF: np.ndarray
    MN: np.ndarray
    EI: np.ndarray
    EF: np.ndarray

    def work_size(self, unknowns: int) -> int:
        """Doubles of workspace element_terms_into takes for x of ``unknowns`` entries."""
        return int(element_work_size(self.MI, unknowns))


def element_tables(elements, bodies, starts) -> ElementTables:
    """The tables of ``elements`` on ``bodies`` (as for the joints, stepper.model.spatial_joints.joint)
    whose unknowns start at ``starts``."""
    markers, EI, EF = MarkerTable(bodies, starts), [], []
    for element in elements:
        for what in ("stiffness", "damping"):
            value = getattr(element, what)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"{type(element).__name__} {element.name!r}: {what} {value!r}; give a value >= 0 "
                                 "(a negative one would feed energy in)")
        uses = USES.get(element.coordinate, POINTS)
        axes_for = f"element {element.name!r}'s angle; put it between rigid or flexible bodies" \
            if element.coordinate == ANGLE else None
        pair = [markers.add(marker, f"element {element.name!r}, marker {label}", used, axes_for)
                for label, marker, used in (("i", element.i, uses[0]), ("j", element.j, uses[1]))]
        EI.append([element.law, element.coordinate, *pair])
        EF.append(element.constants())
    return ElementTables(*markers.arrays(), np.array(EI, dtype=np.int64).reshape(-1, EI_COLUMNS),
                         np.array(EF, float).reshape(-1, EF_COLUMNS))
