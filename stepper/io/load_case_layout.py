"""The load cases of geometric stiffening as the body file names them (docs/file-format.md):
the kinds, their component codes and the canonical order of the coefficient vector c, planar
and spatial. Plain Python, so that reading a body file (stepper.io.body_file, ``fibs info``)
loads no compiler; what the cases mean and how c is weighed online is in stepper.model.load_cases
(planar) and stepper.model.spatial_load_cases (spatial)."""

KINDS = ("translation", "angular_acceleration", "angular_velocity_squared", "point_force")
TRANSLATION, ANGULAR_ACCELERATION, ANGULAR_VELOCITY_SQUARED, POINT_FORCE = range(4)
# the components per kind: axes 0 = x, 1 = y, 2 = z; the products omega_a omega_b in Voigt order
VOIGT = ((0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1))  # component k of angular_velocity_squared: (a, b)
PLANAR_COMPONENTS = ((0, 1), (2,), (2,), (0, 1))  # a planar body's: the subset in its x-y plane
SPATIAL_COMPONENTS = ((0, 1, 2), (0, 1, 2), tuple(range(len(VOIGT))), (0, 1, 2))


def components(spatial: bool = False) -> tuple:
    """The components of each kind of a planar (default) or a spatial body."""
    return SPATIAL_COMPONENTS if spatial else PLANAR_COMPONENTS


def canonical_cases(points: int, spatial: bool = False) -> list:
    """(kind, component, point) of every case of a body with ``points`` attachment points, in the
    order of the coefficient vector c: the inertial cases (translation, angular acceleration,
    angular velocity products; point -1: none), then each point's force components. Planar:
    x, y, alpha_z, omega_z^2, then x, y per point (4 + 2p); spatial: x, y, z, alpha_x, alpha_y,
    alpha_z, the six products, then x, y, z per point (12 + 3p)."""
    of = components(spatial)
    cases = [(kind, component, -1) for kind in range(POINT_FORCE) for component in of[kind]]
    return cases + [(POINT_FORCE, component, p) for p in range(points) for component in of[POINT_FORCE]]


def case_count(points: int, spatial: bool = False) -> int:
    of = components(spatial)
    return sum(len(of[kind]) for kind in range(POINT_FORCE)) + len(of[POINT_FORCE]) * points
