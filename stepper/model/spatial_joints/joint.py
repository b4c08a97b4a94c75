"""A spatial joint: a kind (registry.KINDS) between two markers, optionally driven, and its rows
in the tables the compiled step loop reads (stepper.model.spatial_joints.table). Errors name the
joint and the fix in one line, as does the check that a joint holds at t = 0 (check_assembly)."""
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from stepper.model.spatial_joints.basic import AXES, constraint_terms_into, wrap_angle
from stepper.model.spatial_joints.markers import Marker, MarkerTable, marker_views, marker_work_size
from stepper.model.spatial_joints.registry import KINDS
from stepper.model.spatial_joints.table import (ALL_VECTORS, ANGLE, C_AXIS_I, C_AXIS_J, C_JOINT, C_ROW, CI_COLUMNS,
                                                DOT1, DOT2, M_USES, SPHERICAL)
from stepper.model.time_functions import series

ASSEMBLED_TO = 1e-9  # a joint holds at t = 0 to this: rad, or m per m of its points' distance from the origin
DRIVEN_KINDS = tuple(kind for kind, module in KINDS.items() if hasattr(module, "DRIVER"))


@dataclass(frozen=True)
class SpatialJoint:
    """A joint of ``kind`` between marker ``i`` and marker ``j`` (a marker whose body is None is
    on the ground). ``driver``: a time function (stepper.model.time_functions) of the kinds that
    have one: a revolute's angle (rad), a prismatic's translation (m)."""

    name: str
    kind: str
    i: Marker
    j: Marker
    driver: object = None

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"joint {self.name!r}: unknown kind {self.kind!r}; known: {', '.join(KINDS)}")
        if self.driver is not None and self.kind not in DRIVEN_KINDS:
            raise ValueError(f"joint {self.name!r} ({self.kind}) has a driver, but only {' and '.join(DRIVEN_KINDS)} "
                             "joints are driven (an angle about, a translation along the axis); remove the driver or "
                             "change the kind")
        if self.i.body is None and self.j.body is None:
            raise ValueError(f"joint {self.name!r}: both markers are on the ground; put marker i or j on a body")

    @property
    def constraints(self) -> tuple:
        module = KINDS[self.kind]
        return module.CONSTRAINTS + ((module.DRIVER,) if self.driver is not None else ())

    @property
    def rows(self) -> int:
        return sum(basic.rows for basic in self.constraints)


class JointTables(NamedTuple):
    """MI, MF, MN and CI of stepper.model.spatial_joints.table, and the number of rows."""

    MI: np.ndarray
    MF: np.ndarray
    MN: np.ndarray
    CI: np.ndarray
    rows: int

    @property
    def work_size(self) -> int:
        """Doubles of workspace the constraint kernels take."""
        return int(marker_work_size(self.MI))

    def every_vector(self) -> "JointTables":
        """The same tables with every marker vector evaluated (for messages that show them)."""
        MI = self.MI.copy()
        MI[:, M_USES] = ALL_VECTORS
        return self._replace(MI=MI)


def joint_tables(joints, bodies, starts) -> JointTables:
    """The tables of ``joints`` on ``bodies`` (each with ``name`` and ``point``,
    stepper.model.spatial_joints.markers.marker_rows), whose unknowns start at ``starts`` in x;
    each joint's markers i and j, then its basic constraints' rows in order."""
    markers, CI, row = MarkerTable(bodies, starts), [], 0
    for index, joint in enumerate(joints):
        axes_for = None if joint.kind == "spherical" else f"a {joint.kind} joint's axes; join it with a spherical " \
            "joint, or make it a rigid body"
        pair = [markers.add(marker, f"joint {joint.name!r}, marker {label}",
                            np.bitwise_or.reduce([basic.uses()[label == "j"] for basic in joint.constraints]), axes_for)
                for label, marker in (("i", joint.i), ("j", joint.j))]
        for basic in joint.constraints:
            CI.append([basic.kind, row, pair[0], pair[1], basic.axis_i, basic.axis_j, int(basic.driven), index])
            row += basic.rows
    return JointTables(*markers.arrays(), np.array(CI, dtype=np.int64).reshape(-1, CI_COLUMNS), row)


def drives(joints, t) -> np.ndarray:
    """Per joint, its driver's (value, rate, acceleration) at t, zero for an undriven joint
    (joints x 3); for an array of times (times x joints x 3)."""
    times = np.atleast_1d(np.asarray(t, float))
    out = np.zeros((times.size, len(joints), 3))
    for j, joint in enumerate(joints):
        if joint.driver is not None:
            f = joint.driver
            out[:, j] = np.column_stack([series(g, times) for g in (f.value, f.rate, f.acceleration)])
    return out if np.ndim(t) else out[0]


def _vector(v) -> str:
    return "(" + ", ".join(f"{c:.4g}" for c in v) + ")"


def _mismatch(entries, joint, values, C, drive):
    """How far a group of a joint's basic constraints that keep one thing (their CI rows) is
    off (rad, or m per m of distance from the origin), what is off, and the fix."""
    kind, row, i, j, ai, aj, driven, index = entries[0]
    on = {i: "the ground" if joint.i.body is None else f"body {joint.i.body!r}",
          j: "the ground" if joint.j.body is None else f"body {joint.j.body!r}"}
    p_i, p_j = values[i, 0], values[j, 0]
    scale = 1.0 + np.linalg.norm(p_i) + np.linalg.norm(p_j)
    if kind == SPHERICAL:
        apart = np.linalg.norm(C[row:row + 3])
        return apart / scale, f"{apart:.3g} m apart: marker i at {_vector(p_i)} m on {on[i]}, marker j at " \
            f"{_vector(p_j)} m on {on[j]}", "put both markers at the same inertial point at t = 0 (their points, and " \
            "their bodies' initial positions and orientations)"
    fix = "give both markers the same inertial axes at t = 0 (their axes, and their bodies' initial orientations)"
    if kind == DOT1:  # one axis of j across two of i: the angle between the two markers' third axes
        norm = np.linalg.norm
        sines = [C[e[C_ROW]] / (norm(values[i, 1 + e[C_AXIS_I]]) * norm(values[j, 1 + e[C_AXIS_J]])) for e in entries]
        off = np.arcsin(min(1.0, np.linalg.norm(sines)))
        if len(entries) == 2:
            return off, f"the {AXES[aj]} axes {_vector(values[i, 1 + aj])} of marker i on {on[i]} and " \
                f"{_vector(values[j, 1 + aj])} of marker j on {on[j]} are {np.degrees(off):.3g} deg apart", fix
        return off, f"the {AXES[ai]} axis {_vector(values[i, 1 + ai])} of marker i on {on[i]} and the {AXES[aj]} " \
            f"axis {_vector(values[j, 1 + aj])} of marker j on {on[j]} are {np.degrees(off):.3g} deg off " \
            "perpendicular", fix
    if kind == DOT2 and not driven:
        off = np.linalg.norm([C[e[C_ROW]] / np.linalg.norm(values[i, 1 + e[C_AXIS_I]]) for e in entries])
        return off / scale, f"marker j's point {_vector(p_j)} m on {on[j]} is {off:.3g} m off marker i's z axis " \
            f"through {_vector(p_i)} m on {on[i]}", "put marker j's point on marker i's z axis at t = 0"
    unit = "m" if kind == DOT2 else "rad"
    return abs(C[row]) / (scale if kind == DOT2 else 1.0), \
        f"the markers are {wrap_angle(C[row] + drive[index, 0]) if kind == ANGLE else C[row] + drive[index, 0]:.6g} " \
        f"{unit} apart, the driver prescribes {drive[index, 0]:.6g} {unit}", \
        f"start the driver's time function at the markers' {'angle' if kind == ANGLE else 'distance'} at t = 0, or " \
        "move a body to it"


def check_assembly(joints, tables: JointTables, x, A, t: float = 0.0) -> None:
    """Refuse, in one line naming the joint and the fix, a joint that does not hold at the state
    (x, A) and time t (the initial one): its markers' points apart, its axes disagreeing (e.g. a
    revolute whose axes differ between its two bodies), a driver that does not start at the
    markers' angle or distance."""
    drive = drives(joints, t)
    tables = tables.every_vector()
    C = np.empty(tables.rows)
    work = np.empty(tables.work_size)
    constraint_terms_into(*tables[:4], drive, x, A, C, np.empty((tables.rows, len(x))), work)
    values = marker_views(tables.MI, work)[0]  # the markers as the rows saw them
    groups = {}  # (joint, what its basic constraints keep): their CI rows
    for basic, entry in zip([basic for joint in joints for basic in joint.constraints], tables.CI):
        groups.setdefault((entry[C_JOINT], basic.keeps), []).append(entry)
    for (index, keeps), entries in groups.items():
        joint = joints[index]
        off, detail, fix = _mismatch(entries, joint, values, C, drive)
        if off > ASSEMBLED_TO:
            raise ValueError(f"joint {joint.name!r} ({joint.kind}) does not hold at t = {t:g} s (it needs: {keeps}): "
                             f"{detail}; {fix}")
