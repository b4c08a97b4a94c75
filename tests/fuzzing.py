"""Mutations and oracles of the property-based fuzz suite (tests/test_fuzz.py, and the longer
run of benchmarks/fuzz.py). Each oracle takes one mutated input and returns what happened
("refused", "ran", ...); anything else it meets (a traceback, a silently accepted invalid
input, a file left behind) fails the assertion or propagates as the test's failure."""
import copy
import math
import os
import shutil
import tempfile
from collections import Counter
from pathlib import Path

import numpy as np
from hypothesis import strategies as st

OUTCOMES = Counter()  # (suite, outcome) -> examples; benchmarks/fuzz.py reports it

# --- scenes ------------------------------------------------------------------------------
# A slider-crank of a rigid crank, a rigid coupler and a point-mass slider, with every kind of
# joint, load, function and sensor the checker knows: mutations of it reach every check.
STEP = {"kind": "step", "value": 1.0, "start": 0.001}
BASE_SCENE = {
    "name": "fuzz", "units": "SI", "gravity": [0.0, -9.81],
    "solver": {"method": "ffr", "dt": 1e-3, "duration": 0.01, "newton_max_iterations": 25,
               "newton_tolerance": 1e-10, "beta": 0.25, "gamma": 0.5},
    "bodies": [{"name": "crank", "kind": "rigid", "mass": 1.0, "inertia": 0.01, "centre": [0.1, 0.0],
                "angular_velocity": 1.0},
               {"name": "coupler", "kind": "rigid", "mass": 2.0, "inertia": 0.02, "centre": [0.1, 0.0],
                "position": [0.2, 0.0]},
               {"name": "slider", "kind": "point_mass", "mass": 0.5, "position": [0.4, 0.0]}],
    "joints": [{"name": "O", "kind": "revolute", "a": {"body": "crank"}, "ground": [0.0, 0.0]},
               {"name": "A", "kind": "revolute", "a": {"body": "crank", "point": [0.2, 0.0]},
                "b": {"body": "coupler", "point": [0.0, 0.0]}},
               {"name": "B", "kind": "revolute", "a": {"body": "coupler", "point": [0.2, 0.0]},
                "b": {"body": "slider"}},
               {"name": "line", "kind": "slider", "a": {"body": "slider"}, "origin": [0.0, 0.0],
                "direction": [1.0, 0.0]}],
    "loads": [{"name": "motor", "kind": "torque", "body": "crank",
               "magnitude": {"kind": "sine", "amplitude": 0.1, "frequency": 5.0, "phase": 0.0}},
              {"name": "push", "body": "coupler", "point": [0.1, 0.0], "direction": [0.0, 1.0], "frame": "body",
               "magnitude": {"kind": "triangle", "peak": 1.0, "rise": 0.005}},  # 10 steps: resolved
              {"name": "spring", "body": "slider", "magnitude": {"kind": "table", "times": [0.0, 0.01],
                                                               "values": [0.0, 1.0]}},
              {"name": "kick", "body": "slider", "direction": [1.0, 0.0], "magnitude": STEP}],
    "sensors": [{"name": "mid", "body": "coupler", "point": [0.1, 0.0], "chord": [[0.0, 0.0], [0.2, 0.0]]},
                {"name": "slide", "body": "slider"}],
    "output": {"configurations": [0.0, 0.005], "csv": False},
    "initial": {"independent_velocities": ["crank.angular_velocity"]},
}

SPECIAL_FLOATS = [0.0, -0.0, -1.0, 1e-300, -1e-300, 1e300, -1e300, math.nan, math.inf, -math.inf, 5e-324, 0.5, 2.0]
VALUES = st.one_of(
    st.none(), st.booleans(), st.integers(-3, 3), st.integers(-2**70, 2**70), st.sampled_from(SPECIAL_FLOATS),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=6),
    st.sampled_from(["ffr", "ibs", "rigid", "point_mass", "flexible", "revolute", "weld", "angle_driver", "torque",
                     "force", "body", "inertial", "sine", "step", "ramp", "crank", "coupler", "slider", "SI"]),
    st.lists(st.sampled_from(SPECIAL_FLOATS), max_size=3), st.lists(st.floats(-2, 2), min_size=2, max_size=2),
    st.dictionaries(st.sampled_from(["kind", "value", "body", "point", "x"]), st.integers(-2, 2), max_size=2))


def _paths(node, prefix=()):
    """Every path into a nested dict/list, containers included."""
    yield prefix
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, value in items:
        yield from _paths(value, prefix + (key,))


def _at(node, path):
    for key in path:
        node = node[key]
    return node


def flexible_scene():
    """BASE_SCENE with a flexible coupler from the small body file (0.3 m), IBS-ready."""
    raw = copy.deepcopy(BASE_SCENE)
    raw["solver"].update(method="ibs", dt=1e-4, duration=0.003)
    raw["bodies"][1] = {"name": "coupler", "kind": "flexible", "body_file": str(small_body_file()),
                        "position": [0.2, 0.0]}
    raw["bodies"][2]["position"] = [0.5, 0.0]
    raw["joints"][2]["a"]["point"] = [0.3, 0.0]
    raw["sensors"][0]["chord"] = [[0.0, 0.0], [0.3, 0.0]]
    raw["loads"][1]["point"] = [0.15, 0.0]
    return raw


@st.composite
def scene_mutations(draw, max_mutations=3, base=None):
    """A mutated copy of BASE_SCENE (or ``base()``): values replaced by any type, keys deleted
    or added, list entries duplicated (repeated names, redundant joints), numbers scaled to
    extremes."""
    raw = copy.deepcopy(BASE_SCENE) if base is None else base()
    for _ in range(draw(st.integers(1, max_mutations))):
        paths = [p for p in _paths(raw) if p]
        path = draw(st.sampled_from(paths))
        parent, key = _at(raw, path[:-1]), path[-1]
        action = draw(st.sampled_from(["set", "set", "set", "scale", "delete", "add", "duplicate"]))
        if action == "set":
            parent[key] = draw(VALUES)
        elif action == "scale" and isinstance(parent[key], (int, float)) and not isinstance(parent[key], bool):
            parent[key] = parent[key] * draw(st.sampled_from([-1.0, 0.0, 1e-12, 1e12, 1e300, math.nan, 3.0]))
        elif action == "delete":
            del parent[key]
        elif action == "add" and isinstance(parent[key], dict):
            parent[key][draw(st.sampled_from(["colour", "mass", "point", "b", "ground", "function", "chord"]))] = \
                draw(VALUES)
        elif action == "duplicate" and isinstance(parent[key], list) and parent[key]:
            parent[key].append(copy.deepcopy(parent[key][draw(st.integers(0, len(parent[key]) - 1))]))
    return raw


def changes(base, raw, path=""):
    """What a mutation changed, as 'path: old -> new' lines (for failure reports)."""
    if type(base) is not type(raw) or not isinstance(raw, (dict, list)):
        same = base == raw or (isinstance(raw, float) and isinstance(base, float) and raw != raw and base != base)
        return [] if same and type(base) is type(raw) else [f"{path}: {base!r} -> {raw!r}"]
    if isinstance(raw, list):
        if len(raw) != len(base):
            return [f"{path}: {len(base)} -> {len(raw)} entries"]
        return [line for i, (a, b) in enumerate(zip(base, raw)) for line in changes(a, b, f"{path}[{i}]")]
    out = [f"{path}.{k}: deleted" for k in base if k not in raw]
    out += [f"{path}.{k}: added {raw[k]!r}" for k in raw if k not in base]
    return out + [line for k in base if k in raw for line in changes(base[k], raw[k], f"{path}.{k}")]


def check_scene(raw, steps=3) -> str:
    """Refused with a SceneError naming file, key and fix, or accepted and then a few steps
    run to finite results: no other way out."""
    try:
        return _check_scene(raw, steps)
    except BaseException as exc:
        base = flexible_scene() if "body_file" in repr(raw) else BASE_SCENE
        exc.add_note("mutation: " + "; ".join(changes(base, raw)))
        raise


def _check_scene(raw, steps):
    import warnings

    from stepper.solve.integrator import NewtonFailure
    from stepper.scene.parse import SceneError, build, parse_scene
    from stepper.simulate import simulate

    try:
        scene = parse_scene(copy.deepcopy(raw), "/fuzz/scene.toml")
        problem, sensors = build(scene)
    except SceneError as exc:
        message = str(exc)
        assert message.startswith("/fuzz/scene.toml: key '") and "Fix: " in message, message
        return _count("scene", "refused")
    nm = scene.newmark
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # projection of initial positions onto the joints
        try:
            out = simulate(problem, nm, min(scene.solver["steps"], steps) * nm.dt, sensors, show_progress=False)
        except NewtonFailure:
            return _count("scene", "accepted, Newton failed")  # a physical outcome with its own message
    arrays = out.recorder.arrays()
    finite = all(np.all(np.isfinite(v)) for v in arrays.values())
    finite &= all(np.all(np.isfinite(v)) for s in sensors for v in out.recorder.point(s.name).values())
    assert finite, f"accepted scene ran to non-finite results: {raw}"
    return _count("scene", "ran")


def _count(suite, outcome):
    OUTCOMES[(suite, outcome)] += 1
    return outcome


# --- command-line arguments -------------------------------------------------------------
BAD_NUMBERS = ["0", "-1", "nan", "inf", "-inf", "1e400", "abc", "", "1,5", "0x10", "--", "1e-400"]
# option -> (commands, a valid value, bad values that must be refused)
OPTIONS = {
    "--dt": (("run", "irf", "compare"), "1e-3", BAD_NUMBERS),
    "--duration": (("run", "irf", "compare"), "0.01", BAD_NUMBERS),
    "--nodes": (("run", "compare"), "4", ["0", "1", "-3", "2.5", "nan", "x", "1000000"]),
    "--force-scale": (("run",), "1.5", ["nan", "inf", "-inf", "x", ""]),
    "--beta": (("run",), "0.25", ["nan", "inf", "x", "-1"]),
    "--reduce": (("irf",), "4", ["0", "1", "-2", "2.5", "x", "100"]),
    "--elements": (("irf",), "6", ["0", "-1", "1.5", "x"]),
    "--damping": (("irf",), "0.01", ["-0.1", "1", "2", "nan", "x"]),
    "--measured-rate": (("irf",), "1000", ["0", "-1", "nan", "x"]),
    "--sweep": (("compare",), "3,4", ["0", "3,1", "x", "3,nan"]),
}
COMMANDS = {"run": ["run", "paper-beam"], "irf": ["irf", "paper-beam"],
            "compare": ["compare", "paper-beam", "--json", "{tmp}/s.json", "--plots", "{tmp}/plots"]}


@st.composite
def cli_mutations(draw):
    """A command line with one option given a bad value and others valid ones."""
    bad = draw(st.sampled_from(sorted(OPTIONS)))
    commands, _, bad_values = OPTIONS[bad]
    command = draw(st.sampled_from(commands))
    argv = list(COMMANDS[command]) + [bad, draw(st.sampled_from(bad_values))]
    for option in draw(st.lists(st.sampled_from(sorted(OPTIONS)), max_size=3, unique=True)):
        if option != bad and command in OPTIONS[option][0]:
            argv += [option, OPTIONS[option][1]]
    if command != "compare":
        argv += ["--out", "{tmp}/out.h5"]
    return bad, argv


def check_cli(bad, argv, capsys_err) -> str:
    """Refused (exit 2) with one message naming the option, nothing written, no traceback."""
    from fibs.cli import main

    with tempfile.TemporaryDirectory() as tmp, tempfile.TemporaryDirectory() as cache:
        args = [a.replace("{tmp}", tmp) for a in argv]
        before = os.environ.get("FIBS_CACHE")
        os.environ["FIBS_CACHE"] = cache  # nothing may be generated, and never into the real cache
        try:
            code = main(args)
        finally:
            os.environ.pop("FIBS_CACHE") if before is None else os.environ.__setitem__("FIBS_CACHE", before)
        err = capsys_err()
        assert code == 2, (args, code, err)
        assert "Traceback" not in err and (bad in err or "argument" in err), (args, err)
        assert os.listdir(tmp) == [] and os.listdir(cache) == [], (args, os.listdir(tmp), os.listdir(cache))
    return _count("cli", "refused")


# --- body files --------------------------------------------------------------------------
_SMALL = {}


def small_body_file() -> Path:
    """A sealed body file of the paper coupler on 4 elements (with a reduction and measured
    IRFs), generated once per process (DOLFINx) in a private temporary folder."""
    if "path" not in _SMALL:
        import dataclasses

        from fibs.presets import PAPER_COUPLER, build_fe_model
        from irf_gen.body_builder import IRFSettings, MeasuredSettings, build_body, write_body_file

        folder = Path(tempfile.mkdtemp(prefix="fibs-fuzz-"))
        model = build_fe_model(dataclasses.replace(PAPER_COUPLER, elements=4))
        body = build_body(model, "pinned-roller", IRFSettings(dt=1e-4, duration=0.003), reduce_k=3,
                          measured=MeasuredSettings(coordinates="reduction", snr_db=40.0, seed=1))
        _SMALL["path"] = write_body_file(folder / "small.h5", body)
        _SMALL["snapshot"] = snapshot(_SMALL["path"])
    return _SMALL["path"]


def snapshot(path):
    """Everything the stepper reads from a body file, IRFs included."""
    from stepper.io.body_file import load_irf, read_body

    b = read_body(path)
    try:
        out = [b.node_coords, b.dof_node, b.dof_component, b.free_M.toarray(), b.free_K.toarray()]
        for name, cs in b.sets.items():
            out += [cs.basis.toarray(), cs.M_ff, cs.K_ff, cs.frequencies_hz, load_irf(b, name)[0]]
            out += [np.asarray(getattr(cs.inertia, k)) for k in ("I0", "S1", "I02", "I03", "I04", "S2", "S3")]
        out.append(load_irf(b, "reduction", source="measured")[0])
        return out, {k: str(v) for k, v in b.attrs.items()}
    finally:
        b.close()


@st.composite
def byte_mutations(draw):
    """Flipped bits, zeroed runs or random bytes at random places of the file."""
    size = small_body_file().stat().st_size
    edits = []
    for _ in range(draw(st.integers(1, 4))):
        at = draw(st.integers(0, size - 1))
        kind = draw(st.sampled_from(["flip", "zero", "random"]))
        edits.append((kind, at, draw(st.integers(0, 7)) if kind == "flip" else draw(st.integers(1, 64))))
    return edits


def check_bytes(edits) -> str:
    """A damaged sealed file is refused; only an edit that changed nothing may load."""
    from stepper.io.body_file import BodyFileError

    good = small_body_file()
    data = bytearray(good.read_bytes())
    for kind, at, n in edits:
        if kind == "flip":
            data[at] ^= 1 << n
        else:
            end = min(at + n, len(data))
            data[at:end] = bytes(end - at) if kind == "zero" else os.urandom(end - at)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "damaged.h5"
        path.write_bytes(bytes(data))
        try:
            got = snapshot(path)
        except BodyFileError as exc:
            assert str(exc).startswith(f"{path}: ") and "Fix:" in str(exc), str(exc)
            return _count("body bytes", "refused")
    assert bytes(data) == good.read_bytes() or _same(got, _SMALL["snapshot"]), f"damaged file loaded: {edits}"
    return _count("body bytes", "unchanged")


def _same(a, b):
    return len(a[0]) == len(b[0]) and all(np.array_equal(x, y) for x, y in zip(a[0], b[0])) and a[1] == b[1]


# Structural edits that make a file invalid by docs/file-format.md (resealed, so the content
# checks, not the seal, must find them): (dataset or attribute, change).
def _datasets():
    import h5py

    names = []
    with h5py.File(small_body_file(), "r") as f:
        f.visititems(lambda name, obj: names.append(name) if isinstance(obj, h5py.Dataset) else None)
    return sorted(names)


INVALID_DATA = ["nan", "inf", "complex", "text", "shape+1", "shape-1", "flat", "negate-definite", "index-range",
                "delete"]
ROOT_ATTRS = {"mass": [0.0, -1.0, math.nan, "1", math.inf], "length": [0.0, -0.3, math.nan, math.inf],
              "model": ["shell", "", 3], "reference_conditions": ["free", "clamped ", 0],
              "units": ["mm", "si"], "version": [0, 3, 1.5, "1"], "format": ["floating-ibs result"]}
OPTIONAL_ATTRS = ["name", "material", "mesh_hash", "code_version", "command", "created", "stages"]


@st.composite
def structure_mutations(draw):
    if draw(st.booleans()):
        key = draw(st.sampled_from(sorted(ROOT_ATTRS) + OPTIONAL_ATTRS))
        value = draw(st.sampled_from(ROOT_ATTRS[key])) if key in ROOT_ATTRS else None
        return ("attr", key, value)
    return ("data", draw(st.sampled_from(_datasets())), draw(st.sampled_from(INVALID_DATA)))


def _invalid(name, data, how):
    """``data`` of dataset ``name`` made invalid in the way ``how``; None where it does not apply."""
    data = np.asarray(data)
    integer = data.dtype.kind in "iu"
    if how == "nan" or how == "inf":
        if integer or data.size == 0:
            return None
        out = data.astype(float).copy()
        out.flat[data.size // 2] = np.nan if how == "nan" else np.inf
        return out
    if how == "complex":
        return data.astype(complex) + 1j
    if how == "text":
        return np.array(b"not a number")
    if how in ("shape+1", "shape-1", "flat"):
        if data.ndim == 0:
            return np.full(2, data)
        if how == "flat":
            return data.reshape(-1) if data.ndim > 1 else data[None, :]
        if how == "shape+1":
            return np.concatenate([data, data[-1:]])
        return data[:-1] if data.shape[0] > 1 else np.zeros((0,) + data.shape[1:], data.dtype)
    if how == "negate-definite" and name.endswith(("M_ff", "K_ff")):
        return -data
    if how == "index-range" and integer and data.size:
        out = data.copy()
        out.flat[-1] = min(10**6, np.iinfo(out.dtype).max)  # beyond every count (an int8 index: its largest)
        return out
    return None


def check_structure(mutation) -> str:
    import h5py

    from stepper.io.body_file import BodyFileError
    from stepper.io.h5io import seal, write_array

    kind, name, how = mutation
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "edited.h5"
        shutil.copyfile(small_body_file(), path)
        with h5py.File(path, "r+") as f:
            if kind == "attr":
                if how is None:
                    del f.attrs[name]
                else:
                    f.attrs[name] = how
            elif how == "delete":
                del f[name]
            else:
                new = _invalid(name, f[name][()], how)
                if new is None:
                    return _count("body structure", "not applicable")
                attrs = {k: v for k, v in f[name].attrs.items() if k != "crc32"}
                del f[name]
                write_array(f, name, new, **attrs)
        seal(path)
        optional = kind == "attr" and name in OPTIONAL_ATTRS
        try:
            snapshot(path)
        except BodyFileError as exc:
            assert not optional, f"an optional attribute's absence was refused: {exc}"
            assert str(exc).startswith(f"{path}: ") and "Fix:" in str(exc), str(exc)
            return _count("body structure", "refused")
        assert optional or (kind == "data" and how == "delete" and _optional_dataset(name)), \
            f"invalid body file loaded: {mutation}"
        return _count("body structure", "loaded (optional part)")


def _optional_dataset(name):
    """Datasets a body file may lack (docs/file-format.md)."""
    return name.endswith(("irf/H", "matrices/K_G")) or name.startswith("measured/")


# --- issue 26's classes: inputs that ran without a word ----------------------------------
# Each mutator makes an input of one class; its oracle decides from the input alone, by its
# own means (the time function sampled at every step, the body's known section, the velocities
# the run started from, the effects given, the attribute against the original file), whether
# it must be refused, said (a SceneWarning naming the key) or may pass quietly.
def _scene_outcome(raw, steps=0):
    """(SceneError message or None, SceneWarning messages, the built problem or None)."""
    import warnings

    from stepper.scene.parse import SceneError, build, parse_scene
    from stepper.scene.schema import SceneWarning

    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        try:
            scene = parse_scene(copy.deepcopy(raw), "/fuzz/scene.toml")
            problem, sensors = build(scene)
        except SceneError as exc:
            message = str(exc)
            assert message.startswith("/fuzz/scene.toml: key '") and message.count("Fix: ") == 1, message
            return message, [], None
    said = [str(w.message) for w in record if issubclass(w.category, SceneWarning)]
    for message in said:
        assert message.startswith("/fuzz/scene.toml: key '") and message.count("Fix: ") == 1, message
    return None, said, (scene, problem, sensors)


def _named(messages, key):
    return [m for m in messages if m.startswith(f"/fuzz/scene.toml: key '{key}'")]


PULSE_KINDS = ["triangle", "half_sine", "table", "ramp"]


@st.composite
def pulse_mutations(draw):
    """A load of BASE_SCENE (dt = 1e-3 s, 0.01 s) given a pulse or a ramp from a hundredth of a
    step to twenty steps long, on or off the step grid, inside or beyond the run."""
    raw = copy.deepcopy(BASE_SCENE)
    i = draw(st.integers(0, len(raw["loads"]) - 1))
    dt = raw["solver"]["dt"]
    length = dt * draw(st.one_of(st.sampled_from([0.01, 0.3, 0.5, 0.99, 1.0, 1.5, 2.0, 4.0, 9.99, 10.0, 20.0]),
                                 st.floats(1e-3, 30.0)))
    start = dt * draw(st.one_of(st.sampled_from([0.0, 0.1, 0.5, 0.999, 1.0, 3.7, 9.5, 10.0, 12.0]),
                                st.floats(-5.0, 15.0)))
    kind = draw(st.sampled_from(PULSE_KINDS))
    f = {"triangle": {"kind": "triangle", "peak": 1.0, "rise": length / 2, "start": start},
         "half_sine": {"kind": "half_sine", "peak": 1.0, "duration": length, "start": start},
         "table": {"kind": "table", "times": [start, start + length / 2, start + length], "values": [0.0, 1.0, 0.0]},
         "ramp": {"kind": "ramp", "value": 1.0, "start": start, "end": start + length}}[kind]
    raw["loads"][i]["magnitude"] = f
    return i, raw


def check_pulse(case) -> str:
    """A pulse no step sees must be refused; one of fewer than 10 steps, one outside the run
    and a ramp shorter than a step must be said; the others pass quietly."""
    from stepper.model.time_functions import TimeFunction

    i, raw = case
    key = f"loads[{i}].magnitude"
    spec = dict(raw["loads"][i]["magnitude"])
    kind = spec.pop("kind")
    f = TimeFunction(kind, spec)
    dt, n = raw["solver"]["dt"], int(round(raw["solver"]["duration"] / raw["solver"]["dt"]))
    steps = np.arange(n + 1) * dt
    a, b = (spec["times"][0], spec["times"][-1]) if kind == "table" else (spec["start"], spec.get("end", spec[
        "start"] + 2 * spec.get("rise", 0.0) + spec.get("duration", 0.0)))
    outside = kind != "ramp" and (b <= 0.0 or a >= n * dt)
    within = np.linspace(max(a, 0.0), min(b, n * dt), 1001)  # where it acts during the run, finely
    lost = kind != "ramp" and not outside and np.any(f.value(within)) and not np.any(f.value(steps))
    coarse = (b - a < 10 * dt) if kind != "ramp" else (b - a < dt and a < n * dt)
    error, said, _ = _scene_outcome(raw)
    if lost:
        assert error and f"key '{key}'" in error and "solver.dt <=" in error, (case, error)
        return _count("pulses", "lost: refused")
    assert error is None, (case, error)
    if outside or coarse:
        assert _named(said, key), (case, said)
        return _count("pulses", "said")
    assert not _named(said, key), (case, said)
    return _count("pulses", "resolved: quiet")


SECTION = 3e-3  # m: the small body file's radius (fibs.presets.PAPER_COUPLER), its length 0.3 m
# keys of flexible_scene() that put a point on the flexible coupler
COUPLER_POINTS = [("sensors", 0, "point"), ("loads", 1, "point"), ("joints", 2, "b")]


@st.composite
def point_mutations(draw):
    """A point of flexible_scene() on its coupler moved along and across the beam: on the axis,
    within, on and just off the section, far off it (the issue's [0.5, 5.0]), past the ends."""
    raw = flexible_scene()
    table, i, key = draw(st.sampled_from(COUPLER_POINTS))
    x = draw(st.one_of(st.sampled_from([0.0, 0.1, 0.15, 0.3, 0.3000001, -1e-4, 0.31]), st.floats(-0.05, 0.35)))
    y = SECTION * draw(st.one_of(st.sampled_from([0.0, 0.5, -1.0, 1.0, 1.01, -1.5, 10.0, 5.0 / SECTION]),
                                 st.floats(-3.0, 3.0)))
    if key == "b":  # a joint's side: the slider hinge B on the coupler's end
        raw[table][i]["a"] = {"body": "coupler", "point": [x, y]}
        where = f"{table}[{i}].a.point"
    else:
        raw[table][i][key] = [x, y]
        where = f"{table}[{i}].point"
    return where, (x, y), raw


def check_point(case) -> str:
    where, (x, y), raw = case
    off = not (-3e-13 <= x <= 0.3 * (1 + 1e-12) and abs(y) <= SECTION * (1 + 1e-12))  # round-off allowed
    error, said, _ = _scene_outcome(raw)
    if off:
        assert error and f"key '{where}'" in error, (case, error)
        return _count("points", "off the body: refused")
    assert error is None or f"key '{where}'" not in error, (case, error)
    return _count("points", "on the body: " + ("refused otherwise" if error else "accepted"))


VELOCITY_KEYS = [(1, "angular_velocity"), (1, "velocity"), (2, "velocity"), (0, "velocity")]


@st.composite
def velocity_mutations(draw):
    """An initial velocity of BASE_SCENE's coupler, slider or crank given: dependent on the
    crank's rate (the independent one) through the joints, or consistent with it by chance."""
    raw = copy.deepcopy(BASE_SCENE)
    i, key = draw(st.sampled_from(VELOCITY_KEYS))
    values = st.one_of(st.sampled_from([0.0, 1.0, -1.0, -2.5, 1e4, 1e-9, 3e6]), st.floats(-100.0, 100.0))
    raw["bodies"][i][key] = draw(values) if key == "angular_velocity" else [draw(values), draw(values)]
    return i, key, raw


def check_velocity(case) -> str:
    """A given velocity the run starts from another value must be said, naming it."""
    i, key, raw = case
    error, said, built = _scene_outcome(raw)
    if error:
        return _count("velocities", "refused")
    scene, problem, sensors = built
    from stepper.solve.integrator import consistent_initial_state
    from stepper.scene.preflight import initial_coordinates

    Q0 = initial_coordinates(problem)
    dQ0 = np.concatenate([b.initial_state()[1] for b in problem.bodies])
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, dQ = consistent_initial_state(problem, 0.0, Q0, dQ0)  # what the run starts from (its own call)
    rows = [problem.index(raw["bodies"][i]["name"], c) for c in ((2,) if key == "angular_velocity" else (0, 1))]
    scale = np.maximum(1.0, np.maximum(np.abs(dQ0[rows]), np.abs(dQ[rows])))
    replaced = np.any(np.abs(dQ[rows] - dQ0[rows]) > 1e-9 * scale)
    named = _named(said, f"bodies[{i}].{key}")
    assert bool(named) == bool(replaced), (case, said, dQ0[rows], dQ[rows])
    return _count("velocities", "replaced: said" if replaced else "kept: quiet")


@st.composite
def gravity_mutations(draw):
    """BASE_SCENE's gravity, ordinary to beyond any planet's, with effects that do or do not
    simulate it (the default list, or an explicit one)."""
    raw = copy.deepcopy(BASE_SCENE)
    g = st.one_of(st.sampled_from([0.0, -9.81, 1.62, 1e3, 1e12, -1.01e12, 1e300, -1e300]),
                  st.floats(-1e13, 1e13), st.floats(-100.0, 100.0))
    raw["gravity"] = [draw(g), draw(g)]
    effects = draw(st.sampled_from([None, [], ["gravity"], ["floating_frame", "elasticity"]]))
    if effects is not None:
        raw["effects"] = effects
    return raw


def check_gravity(raw) -> str:
    error, said, _ = _scene_outcome(raw)
    g = raw["gravity"]
    if max(abs(v) for v in g) > 1e12:
        assert error and "key 'gravity'" in error, (raw, error)
        return _count("gravity", "beyond physics: refused")
    assert error is None or "key 'gravity'" not in error, (raw, error)
    unsimulated = any(g) and raw.get("effects") is not None and "gravity" not in raw["effects"]
    if error:
        return _count("gravity", "refused otherwise")
    assert bool(_named(said, "gravity")) == unsimulated, (raw, said)
    return _count("gravity", "not simulated: said" if unsimulated else "simulated or none: quiet")


# attribute -> plausible wrong values (of the right type and range: only the data contradict them)
# (the first value of each is the file's own)
SEMANTIC_ATTRS = {("/", "version"): [1, 2], ("/", "model"): ["beam", "solid"], ("/", "length"): [0.3, 0.15, 0.6, 3.0],
                  ("/", "mass"): [1.0, 0.5, 2.0], ("reduction/irf/H", "dt"): [1e-4, 5e-5, 2e-4],
                  ("reduction/irf/H", "newmark_beta"): [0.25, 0.3, 0.2], ("irf/H", "newmark_gamma"): [0.5, 0.6],
                  ("irf/H", "duration"): [0.003, 0.0031, 0.006], ("measured/irf/H", "dt"): [1e-4, 2e-4]}


@st.composite
def attribute_mutations(draw):
    """An attribute of the small body file set to a value of the right type and range, which
    its data may contradict; resealed (so, to the reader, the file of a writer that lied)."""
    where, key = draw(st.sampled_from(sorted(SEMANTIC_ATTRS)))
    value = draw(st.sampled_from(SEMANTIC_ATTRS[(where, key)]))
    if isinstance(value, float) and draw(st.booleans()):  # or a number near the true one, beyond round-off
        factor = draw(st.floats(0.5, 2.0).filter(lambda f: abs(f - 1.0) > 1e-3))
        value = SEMANTIC_ATTRS[(where, key)][0] * factor
    return where, key, value


def check_attribute(mutation) -> str:
    """A changed attribute must be refused by read_body or, for IRF samples, by `fibs info`'s
    checks (check_body_file); one left at its value loads."""
    import h5py

    from stepper.io.body_file import BodyFileError, check_body_file
    from stepper.io.h5io import seal

    where, key, value = mutation
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "edited.h5"
        shutil.copyfile(small_body_file(), path)
        with h5py.File(path, "r+") as f:
            old = f[where].attrs[key]
            new = value * f.attrs["mass"] if key == "mass" else value  # masses: multiples of the true one
            f[where].attrs[key] = new
        seal(path)
        changed = not (old == new if isinstance(new, str) else np.isclose(float(old), float(new), rtol=1e-12, atol=0))
        try:
            check_body_file(path)
        except BodyFileError as exc:
            assert changed, f"an unchanged attribute was refused: {mutation}: {exc}"
            assert str(exc).startswith(f"{path}: ") and str(exc).count("Fix:") == 1, str(exc)
            return _count("body attributes", "contradicted: refused")
        assert not changed, f"an attribute the data contradict was accepted: {mutation} ({old!r} -> {new!r})"
        return _count("body attributes", "unchanged: loaded")
