"""The spatial joints as flat tables, the form the compiled step loop reads (the spatial
counterpart of stepper.model.tables' JI / JF / PI / PF / JN; the columns are named here once).

Markers: one row per marker in ``MI`` (int) and ``MF`` (float), its shapes in the flat ``MN``.
Basic constraints: one row per basic constraint in ``CI`` (int), each joint a run of them.
"""

# marker kinds: fixed in space; on a body with unknowns [R, psi, q] (6 + n, rigid: n = 0); on a
# point mass, unknowns [R] (3)
GROUND, FRAME, POINT = range(3)
# MI columns: kind, the body's index (its row of the orientations A), the first of its unknowns
# in x (and velocities in v), its elastic coordinates n, the offset of its shapes in MN, and the
# vectors its basic constraints use (bit k: vector k of VECTORS; the others are not evaluated)
M_KIND, M_BODY, M_START, M_ELASTIC, M_SHAPES, M_USES = range(6)
MI_COLUMNS = 6
# MF columns: the marker's point u0 (body frame, m; inertial on the ground) and its triad's
# axes x, y, z (rows; body frame), 12 in all. MN at M_SHAPES: N_u (3 x n) and the axes' N_e
# (3 x 3 x n, stepper.model.frames.spatial.direction_shape), 4 x 3 x n in all
MF_POINT, MF_AXES = 0, 3
MF_COLUMNS = 12
VECTORS = 4  # a marker's vectors: its point, then its x, y, z axes
ALL_VECTORS = (1 << VECTORS) - 1  # M_USES of a marker whose every vector is evaluated

# basic constraints (stepper.model.spatial_joints.basic) and CI columns: kind, first row, markers
# i and j, the axis of i and of j (0, 1, 2: x, y, z), driven (the joint's drive subtracted), joint
SPHERICAL, DOT1, DOT2, ANGLE = range(4)
C_KIND, C_ROW, C_I, C_J, C_AXIS_I, C_AXIS_J, C_DRIVEN, C_JOINT = range(8)
CI_COLUMNS = 8
