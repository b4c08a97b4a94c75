"""Cylindrical joint: marker j's point stays on marker i's z axis and the z axes stay parallel:
the bodies slide along and turn about the common axis. 4 rows, 2 relative freedoms."""
from stepper.model.spatial_joints.basic import dot1, dot2

AXIS, LINE = "its markers' z axes (the joint axis) agree", "marker j's point lies on marker i's z axis"
CONSTRAINTS = (dot1("x", "z", AXIS), dot1("y", "z", AXIS), dot2("x", LINE), dot2("y", LINE))
