"""Spherical joint (ball): the markers' points coincide; the bodies turn freely about it. 3 rows,
3 relative freedoms; the triads play no part."""
from stepper.model.spatial_joints.basic import spherical

CONSTRAINTS = (spherical(),)
