"""Fixed joint (clamp, weld): the markers' points coincide and their triads agree (z_j across x_i
and y_i, y_j across x_i). 6 rows, no relative freedom."""
from stepper.model.spatial_joints.basic import dot1, spherical

AXIS = "its markers' z axes agree"
CONSTRAINTS = (spherical(), dot1("x", "z", AXIS), dot1("y", "z", AXIS), dot1("x", "y", "its markers' x axes agree"))
