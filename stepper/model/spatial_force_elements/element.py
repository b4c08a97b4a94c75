"""What every force element has: its name, its markers i and j (the joints' markers,
stepper.model.spatial_joints.markers), stiffness and damping (SI, per its coordinate)."""
from dataclasses import dataclass

from stepper.model.spatial_joints.markers import Marker


@dataclass(frozen=True)
class Element:
    name: str
    i: Marker
    j: Marker
    stiffness: float
    damping: float = 0.0
