"""Revolute joint (hinge): the markers' points coincide and their z axes stay parallel (z_j
across x_i and y_i), so the bodies turn about the common z only. 5 rows, 1 relative freedom.
Driven, the angle from marker i's x axis to marker j's about z_i follows its time function
(rad), atan2 form (stepper.model.spatial_joints.basic)."""
from stepper.model.spatial_joints.basic import angle, dot1, spherical

AXIS = "its markers' z axes (the hinge axis) agree"
CONSTRAINTS = (spherical(), dot1("x", "z", AXIS), dot1("y", "z", AXIS))
DRIVER = angle()
