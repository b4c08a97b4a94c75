"""The load cases of geometric stiffening as the body file names them (docs/file-format.md):
the kinds, their component codes and the canonical order of the coefficient vector c. Plain
Python, so that reading a body file (stepper.io.body_file, ``fibs info``) loads no compiler; what
the cases mean and how c is weighed online is in stepper.model.load_cases."""

KINDS = ("translation", "angular_acceleration", "angular_velocity_squared", "point_force")
TRANSLATION, ANGULAR_ACCELERATION, ANGULAR_VELOCITY_SQUARED, POINT_FORCE = range(4)
# the components a planar body has, per kind: axes 0 = x, 1 = y, 2 = z; products in Voigt order (2 = zz)
PLANAR_COMPONENTS = ((0, 1), (2,), (2,), (0, 1))
INERTIAL_CASES = 4  # translation x, y, angular acceleration, angular velocity squared: then 2 per point


def canonical_cases(points: int) -> list:
    """(kind, component, point) of every case of a planar body with ``points`` attachment points,
    in the order of the coefficient vector c: the inertial cases, then x and y of each point
    (point -1: none)."""
    cases = [(kind, component, -1) for kind in range(POINT_FORCE) for component in PLANAR_COMPONENTS[kind]]
    return cases + [(POINT_FORCE, component, p) for p in range(points) for component in PLANAR_COMPONENTS[POINT_FORCE]]


def case_count(points: int) -> int:
    return INERTIAL_CASES + 2 * points
