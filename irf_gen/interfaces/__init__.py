"""Interfaces on a solid's named faces: where a joint, load or sensor attaches, as a point with
6 coordinates (its translation u_P and rotation theta, m and rad, in the body frame).

Every kind reads the point's coordinates off the nodal displacement by the same map D (6 x
n_dofs, ``point_map``): the face's area-weighted mean translation and its area-weighted
least-squares rotation about the face's weighted centroid P,
  u_P = sum w_i u_i / sum w_i,   theta = J^-1 sum w_i r_i x u_i,   J = sum w_i (|r_i|^2 I - r_i r_i^T),
r_i = x_i - P. D reproduces a rigid motion of the face exactly, and D^T carries a force and
moment at P onto the face's nodes with their resultants (the RBE3 distribution).
The kinds (one module each, ``KINDS``) differ in what they do to the face:

- ``rigid`` (RBE2-like): the face moves as one rigid piece with P, u_i = u_P + theta x r_i (a
  master-slave transformation of the face's dofs onto P's 6);
- ``averaged`` (RBE3-like): the face deforms freely; P follows its means (D u).

Each kind gives ``conditions(model, nodes, weights) -> (rows, targets)``: the rows R (sparse,
c x n_dofs) that fix the interface (R u = 0: the fixed-interface structure of Craig-Bampton)
and the values R u takes for each unit interface coordinate (targets, c x 6). Adding a kind is
one module and a line in ``KINDS`` (and its name in ``stepper.runtime.limits.INTERFACE_KINDS``,
which the stepper checks body files against without irf_gen).
"""
from irf_gen.fe_model import FEModel
from irf_gen.interfaces import averaged, rigid
from irf_gen.interfaces._common import face, face_point, point_map, point_translations, rigid_motion
from stepper.runtime.limits import INTERFACE_KINDS

KINDS = {"rigid": rigid, "averaged": averaged}
assert tuple(KINDS) == INTERFACE_KINDS  # the stepper validates names without importing irf_gen

__all__ = ["KINDS", "conditions", "face", "face_point", "parse_interfaces", "point_map", "point_translations",
           "rigid_motion"]


def parse_interfaces(items) -> tuple:
    """``["hinge=rigid", "tip"]`` -> (("hinge", "tip"), {"hinge": "rigid"}): the face groups, and the
    kinds of those named with one (an interface point; a bare name is a face whose mean joints act
    on, as before kinds); ValueError naming the item and the kinds."""
    names, kinds = [], {}
    for item in items:
        name, sep, kind = (part.strip() for part in item.partition("="))
        if not name or (sep and kind not in KINDS):
            raise ValueError(f"argument --interfaces: {item!r}: the kind {kind!r} is unknown. Fix: give NAME or "
                             f"NAME=KIND with KIND one of {', '.join(KINDS)}")
        names.append(name)
        if sep:
            kinds[name] = kind
    return tuple(names), kinds


def conditions(model: FEModel, name: str) -> tuple:
    """(rows, targets) of the interface ``name`` by its kind (module docstring)."""
    nodes, weights = face(model, name)
    return KINDS[model.interface_kinds[name]].conditions(model, nodes, weights)
