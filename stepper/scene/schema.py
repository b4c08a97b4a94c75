"""The scene schema (docs/scenes.md): value types, the keys of every table with their
defaults, the keys each kind takes, magnitude limits, and the small checks every table uses.
A violation is one SceneError naming the file, the key and the fix.

The checker is written by hand rather than with a schema library (pydantic, jsonschema):
most rules depend on other keys, and the messages must name the scene key and the fix.
"""
import math

import numpy as np

from stepper.runtime.limits import outside
from stepper.runtime.resources import too_big


def scene_message(path, key, problem, fix) -> str:
    """``FILE: key 'KEY': PROBLEM. Fix: FIX``; a problem of the whole file (key None) names no key."""
    return f"{path}: {'' if key is None else f'key {key!r}: '}{problem}. Fix: {fix}"


class SceneError(ValueError):
    def __init__(self, path, key, problem, fix):
        super().__init__(scene_message(path, key, problem, fix))


class SceneWarning(UserWarning):
    """A scene that runs, but not as its author may think (an input that is not simulated, a
    load the time step resolves coarsely); said once, in SceneError's form."""


def scene_warning(path, key, problem, fix) -> None:
    import warnings

    warnings.warn(SceneWarning(scene_message(path, key, problem, fix)), stacklevel=3)


# each key has a type and, where it applies, a default
NUMBER, INT, TEXT, BOOL, TABLE = "number", "integer", "string", "boolean", "table"
REQUIRED = object()


def vector(n):
    return ("vector", n)


LIST_OF_TABLES = "list of tables"
LIST_OF_NUMBERS = "list of numbers"
LIST_OF_TEXT = "list of strings"
LIST_OF_VECTORS = "list of [x, y] pairs"


def check_type(value, kind):
    if kind == NUMBER:  # TOML integers are int64; bigger Python ints would not convert to float64
        return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) \
            and (isinstance(value, float) or abs(value) < 2**63)
    if kind == INT:
        return isinstance(value, int) and not isinstance(value, bool) and abs(value) < 2**63
    if kind == TEXT:
        return isinstance(value, str)
    if kind == BOOL:
        return isinstance(value, bool)
    if kind == TABLE:
        return isinstance(value, dict)
    if kind == LIST_OF_TABLES:
        return isinstance(value, list) and all(isinstance(v, dict) for v in value)
    if kind == LIST_OF_NUMBERS:
        return isinstance(value, list) and all(check_type(v, NUMBER) for v in value)
    if kind == LIST_OF_TEXT:
        return isinstance(value, list) and all(isinstance(v, str) for v in value)
    if kind == LIST_OF_VECTORS:
        return isinstance(value, list) and all(check_type(v, vector(2)) for v in value)
    if isinstance(kind, tuple) and kind[0] == "vector":
        return isinstance(value, list) and len(value) == kind[1] and all(check_type(v, NUMBER) for v in value)
    raise AssertionError(kind)


def describe_kind(kind):
    if isinstance(kind, tuple):
        return f"a vector of {kind[1]} numbers"
    return f"{'an' if kind[0] in 'aeiou' else 'a'} {kind}"


def table(path, where, data, spec):
    """Check ``data`` against ``spec`` {key: (kind, default)}; return it with defaults filled."""
    if not isinstance(data, dict):
        raise SceneError(path, where, "must be a table", "write it as [table] or { key = value }")
    unknown = sorted(set(data) - set(spec))
    if unknown:
        raise SceneError(path, f"{where}.{unknown[0]}" if where else unknown[0], "is not a known key",
                         f"use one of: {', '.join(sorted(spec))} (docs/scenes.md)")
    out = {}
    for key, (kind, default) in spec.items():
        name = f"{where}.{key}" if where else key
        if key not in data:
            if default is REQUIRED:
                raise SceneError(path, name, "is missing", f"give it as {describe_kind(kind)} (docs/scenes.md)")
            out[key] = default
            continue
        if not check_type(data[key], kind):
            raise SceneError(path, name, f"is {data[key]!r}, not {describe_kind(kind)}", f"give {describe_kind(kind)}")
        if key in MAGNITUDE_LIMITS:
            limit, why = MAGNITUDE_LIMITS[key]
            if np.max(np.abs(data[key]), initial=0.0) > limit:
                raise SceneError(path, name, f"is {data[key]!r}, beyond {limit:g} in magnitude ({why})",
                                 f"give values within +-{limit:g} (SI units)")
        out[key] = data[key]
    return out


# Coordinates beyond 1e6 m leave float64 a resolution coarser than 1e-10 m, so bodies of a
# machine's size lose their shape; nothing moves faster than light.
_GEOMETRY = (1e6, "float64 would resolve a body's shape to worse than 1e-10 m")
MAGNITUDE_LIMITS = {**{key: _GEOMETRY for key in ("position", "centre", "point", "ground", "origin", "chord",
                                                  "outline")},
                    "velocity": (2.99792458e8, "the speed of light, m/s"),
                    # the strongest surface gravity in nature; the effect or not, gravity is checked
                    "gravity": (1e12, "the surface gravity of a neutron star, m/s^2")}


def in_range(path, where, value, low=None, high=None, open_low=False, open_high=False, fix=None):
    """``value`` within [low, high] (or open ends), else a SceneError saying the range."""
    need = outside(value, low, high, open_low, open_high)
    if need:
        raise SceneError(path, where, f"is {value:g}; it must be {need}", fix or f"give a value {need} (SI units)")


def positive(path, where, value):
    in_range(path, where, value, 0.0, open_low=True)


def only_keys(path, where, data, allowed, kind):
    """Keys given that the ``kind`` (of body, joint, load, ...) does not use: an error, not ignored."""
    extra = sorted(set(data) - set(allowed))
    if extra:
        raise SceneError(path, f"{where}.{extra[0]}", f"does not apply to kind {kind!r}",
                         f"remove it; kind {kind!r} takes: {', '.join(sorted(allowed))} (docs/scenes.md)")


def nonzero_vector(path, where, v):
    if not np.linalg.norm(v) > 0:  # as the joints and loads compute it (it underflows below ~1e-154)
        raise SceneError(path, where, f"is {v}, a zero vector", "give a direction of non-zero length")


def unique_names(path, where, items):
    """Every entry has its own name, which is not empty (messages and result groups use it)."""
    names = [x["name"] for x in items]
    for i, name in enumerate(names):
        if not name.strip() or "/" in name:
            raise SceneError(path, f"{where}[{i}].name", f"is {name!r}", "give a name of at least one character "
                             "other than spaces, without '/' (it names the entry's group in the result file)")
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise SceneError(path, where, f"has the repeated name {repeated[0]!r}", "give each entry its own name")


SOLVER = {"method": (TEXT, "ffr"), "dt": (NUMBER, REQUIRED), "duration": (NUMBER, REQUIRED),
          "beta": (NUMBER, 0.25), "gamma": (NUMBER, 0.5), "newton_tolerance": (NUMBER, 1e-12),
          "newton_relative": (NUMBER, 1e-12),
          "newton_max_iterations": (INT, 25), "history": (TEXT, "auto"), "reduce": (INT, None),
          "conserve_momenta": (BOOL, True), "irf": (TEXT, "computed")}
GENERATE = {"model": (TEXT, "beam"), "length": (NUMBER, REQUIRED), "radius": (NUMBER, REQUIRED),
            "E": (NUMBER, REQUIRED), "rho": (NUMBER, REQUIRED), "nu": (NUMBER, 0.3), "elements": (INT, 41),
            "shear": (TEXT, "timoshenko"), "reference_conditions": (TEXT, "pinned-roller"),
            "basis": (TEXT, "lagrange"), "static_correction": (BOOL, False)}
STATE = {"position": (vector(2), [0.0, 0.0]), "angle": (NUMBER, 0.0), "velocity": (vector(2), [0.0, 0.0]),
         "angular_velocity": (NUMBER, 0.0)}
BODY = {"name": (TEXT, REQUIRED), "kind": (TEXT, REQUIRED), "body_file": (TEXT, None), "generate": (TABLE, None),
        "mass": (NUMBER, None), "inertia": (NUMBER, None), "centre": (vector(2), [0.0, 0.0]),
        "outline": (LIST_OF_VECTORS, None), "damping": (TABLE, None), "measured": (TABLE, None), **STATE}
MEASURED = {"snr_db": (NUMBER, 40.0), "lowpass_hz": (NUMBER, None), "seed": (INT, 0), "record_length": (NUMBER, None),
            "identify_order": (INT, None)}
DAMPING = {"kind": (TEXT, REQUIRED), "alpha": (NUMBER, 0.0), "beta": (NUMBER, 0.0), "ratio": (NUMBER, 0.0)}
POINT = {"body": (TEXT, REQUIRED), "point": (vector(2), [0.0, 0.0])}
JOINT = {"name": (TEXT, REQUIRED), "kind": (TEXT, REQUIRED), "a": (TABLE, None), "b": (TABLE, None),
         "ground": (vector(2), [0.0, 0.0]), "origin": (vector(2), [0.0, 0.0]), "direction": (vector(2), [1.0, 0.0]),
         "angle": (NUMBER, 0.0), "body": (TEXT, None), "function": (TABLE, None)}
LOAD = {"name": (TEXT, REQUIRED), "kind": (TEXT, "force"), "body": (TEXT, REQUIRED), "point": (vector(2), [0.0, 0.0]),
        "direction": (vector(2), [0.0, 1.0]), "frame": (TEXT, "inertial"), "magnitude": (TABLE, REQUIRED)}
SENSOR = {"name": (TEXT, REQUIRED), "body": (TEXT, REQUIRED), "point": (vector(2), [0.0, 0.0]),
          "chord": (LIST_OF_VECTORS, None)}
OUTPUT = {"configurations": (LIST_OF_NUMBERS, []), "xdmf": (BOOL, False), "csv": (BOOL, False)}
INITIAL = {"independent_velocities": (LIST_OF_TEXT, [])}
TOP = {"name": (TEXT, None), "description": (TEXT, ""), "units": (TEXT, "SI"), "effects": (LIST_OF_TEXT, None),
       "gravity": (vector(2), [0.0, 0.0]), "solver": (TABLE, REQUIRED), "bodies": (LIST_OF_TABLES, REQUIRED),
       "joints": (LIST_OF_TABLES, []), "loads": (LIST_OF_TABLES, []), "sensors": (LIST_OF_TABLES, []),
       "output": (TABLE, {}), "initial": (TABLE, {})}
VELOCITY_COORDINATE = {"x_velocity": 0, "y_velocity": 1, "angular_velocity": 2}
REDUCE_DEFAULT = 5
MIN_CHORD = 1e-6  # m
# an electron to five Earths (kg): outside, squares of masses under- or overflow float64
MASS_RANGE = (1e-30, 3e25)
MASS_FIX = "give a mass in kg within (1e-30, 3e25]"
# which keys each kind takes (the others are errors, not silently ignored)
_COMMON = {"name", "kind"}
BODY_KEYS = {"flexible": _COMMON | set(STATE) | {"body_file", "generate", "damping", "measured", "outline"},
             "rigid": _COMMON | set(STATE) | {"mass", "inertia", "centre", "outline"},
             "point_mass": _COMMON | {"mass", "position", "velocity"}}
JOINT_KEYS = {"revolute": _COMMON | {"a", "b", "ground"}, "slider": _COMMON | {"a", "origin", "direction"},
              "weld": _COMMON | {"a", "b", "angle"}, "angle_driver": _COMMON | {"body", "function"}}
LOAD_KEYS = {"force": _COMMON | {"body", "point", "direction", "frame", "magnitude"},
             "torque": _COMMON | {"body", "magnitude"}}
DAMPING_KEYS = {"rayleigh": {"kind", "alpha", "beta"}, "modal": {"kind", "ratio"}}


def check_memory(path, where, needed, what, fix):
    problem = too_big(needed)
    if problem:
        raise SceneError(path, where, f"{what} {problem}", fix)


def known_body(path, where, name, names):
    if name not in names:
        raise SceneError(path, where, f"names unknown body {name!r}",
                         f"use one of the bodies: {', '.join(repr(n) for n in names)}")
