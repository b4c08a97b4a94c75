"""Universal joint (Hooke, Cardan): the markers' points coincide and marker i's x axis stays
perpendicular to marker j's y axis: the cross's arms are x_i (in body i) and y_j (in body j),
the shafts along the markers' z. 4 rows, 2 relative freedoms (turns about x_i and about y_j)."""
from stepper.model.spatial_joints.basic import dot1, spherical

CONSTRAINTS = (spherical(), dot1("x", "y", "marker i's x axis is perpendicular to marker j's y axis (the cross's "
                                           "arms)"))
