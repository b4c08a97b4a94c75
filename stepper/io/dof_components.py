"""What each dof component of a body's nodes is: a translation along, or a rotation about, an
axis of the body frame (0 = x, 1 = y, 2 = z). One table for irf_gen's models and the body-file
reader (``/dofs/component`` indexes it, docs/file-format.md)."""
TRANSLATION, ROTATION = "translation", "rotation"
AXES = "xyz"

COMPONENTS = {
    # planar beam: u_x, u_y and the cross-section rotation about z
    "beam": ((TRANSLATION, 0), (TRANSLATION, 1), (ROTATION, 2)),
    # solid: the three translations
    "solid": ((TRANSLATION, 0), (TRANSLATION, 1), (TRANSLATION, 2)),
    # spatial beam: three translations, then the section's rotations about x (torsion), y, z
    "beam3d": ((TRANSLATION, 0), (TRANSLATION, 1), (TRANSLATION, 2), (ROTATION, 0), (ROTATION, 1), (ROTATION, 2)),
}
MAX_COMPONENTS = max(len(c) for c in COMPONENTS.values())


def describe_components(kind: str) -> str:
    """The components of ``kind`` in words, e.g. ``0 = u_x, 1 = u_y, 2 = theta_z``."""
    return ", ".join(f"{i} = {'u' if what == TRANSLATION else 'theta'}_{AXES[axis]}"
                     for i, (what, axis) in enumerate(COMPONENTS[kind]))


def axis_of(kind: str, what: str) -> tuple:
    """Per component of ``kind``: its axis if it is a ``what`` (translation or rotation), else -1."""
    return tuple(axis if w == what else -1 for w, axis in COMPONENTS[kind])
