"""The spatial joint kinds, one line each: a module whose CONSTRAINTS are its basic constraints
(stepper.model.spatial_joints.basic) and whose DRIVER, where it has one, is the driven row a
driver adds."""
from stepper.model.spatial_joints import cylindrical, fixed, prismatic, revolute, spherical, universal

KINDS = {
    "spherical": spherical,
    "revolute": revolute,
    "prismatic": prismatic,
    "universal": universal,
    "cylindrical": cylindrical,
    "fixed": fixed,
}
