"""Prismatic joint (slider): marker j's point stays on marker i's z axis, the z axes stay
parallel and the bodies do not turn about them (x_i across y_j): a translation along z only.
5 rows, 1 relative freedom. Driven, the distance z_i . (p_j - p_i) follows its time function (m)."""
from stepper.model.spatial_joints.basic import dot1, dot2

AXIS, LINE = "its markers' z axes (the sliding axis) agree", "marker j's point lies on marker i's z axis"
CONSTRAINTS = (dot1("x", "z", AXIS), dot1("y", "z", AXIS), dot1("x", "y", "its markers' x axes agree (no turn "
                                                                          "about the sliding axis)"),
               dot2("x", LINE), dot2("y", LINE))
DRIVER = dot2("z", "the distance along marker i's z axis to marker j's point follows its driver", driven=True)
