"""The checks of each scene table: solver, bodies, generator input, damping, joints, loads,
sensors, time functions and what the linear model cannot take (docs/scenes.md). Each stops
with one SceneError naming the file, the key and the fix."""
import math

import numpy as np

from stepper.io.body_file import REFERENCE_CONDITIONS
from stepper.solve.history import HISTORY_CHOICES
from stepper.runtime.limits import BASES, parameter_problem, rod_problem, size_problem
from stepper.solve.coupling import SOURCES
from stepper.solve.methods import METHODS
from stepper.scene.schema import (BODY_KEYS, DAMPING, DAMPING_KEYS, GENERATE, JOINT_KEYS, LIST_OF_NUMBERS,
                                  LOAD_KEYS, MASS_FIX, MASS_RANGE, MEASURED, MIN_CHORD, NUMBER, POINT,
                                  REDUCE_DEFAULT, REQUIRED, TEXT, SceneError, in_range, known_body,
                                  nonzero_vector, only_keys, positive, scene_warning, table)
from stepper.io.spatial_data import PLANAR_MODELS
from stepper.model.time_functions import PARAMETERS, TimeFunction, pulses, rise

# time steps over a pulse for its response to be resolved: the steps then deliver a half sine's
# impulse to 1 % (their trapezoidal sum; 5 % at 4 steps), the usual dt <= t_d / 10 of pulse loading
RESOLVED_STEPS = 10


def time_function(path, where, data, solver, what="it"):
    """A time function (docs/scenes.md), checked so that it is finite over the run and
    resolved by the time step (a sine above the Nyquist frequency 1/(2 dt) is aliased, a pulse
    between two steps is never applied); ``what`` names its load or driver in messages."""
    kind = data.get("kind") if isinstance(data, dict) else None
    if not isinstance(kind, str) or kind not in PARAMETERS:
        raise SceneError(path, f"{where}.kind", f"is {kind!r}",
                         f"use one of the strings: {', '.join(sorted(PARAMETERS))}")
    required, optional = PARAMETERS[kind]
    spec = {"kind": (TEXT, REQUIRED)}
    for key in required | optional:
        list_key = key in ("times", "values")
        spec[key] = (LIST_OF_NUMBERS if list_key else NUMBER, REQUIRED if key in required else 0.0)
    params = table(path, where, data, spec)
    params.pop("kind")
    if kind == "table" and (len(params["times"]) != len(params["values"]) or len(params["times"]) < 2
                            or np.any(np.diff(params["times"]) <= 0)):
        raise SceneError(path, f"{where}.times", "must increase, with one value per time (at least two)",
                         "give matching, increasing times (s) and values")
    for key in ("rise", "duration", "time", "end"):
        if key in params and key in required:
            positive(path, f"{where}.{key}", params[key] - (params.get("start", 0.0) if key == "end" else 0.0))
    if kind == "sine":
        in_range(path, f"{where}.frequency", params["frequency"], 0.0, 0.5 / solver["dt"],
               fix=f"give a frequency in Hz between 0 and the Nyquist frequency 1/(2 dt) = {0.5 / solver['dt']:g} Hz")
    f = TimeFunction(kind, params)
    finite_over_run(path, where, f, params, solver)
    sampled_by_steps(path, where, f, solver, what)
    return f


def sampled_by_steps(path, where, f, solver, what):
    """The run applies loads and drivers at its steps t = k dt only: a pulse no step falls in is
    lost (refused: the run would answer another question), one of fewer than RESOLVED_STEPS steps
    is coarse (a warning), a ramp or spin-up shorter than a step becomes a jump (a warning: the
    final value is still reached)."""
    dt, end = solver["dt"], solver["steps"] * solver["dt"]
    for a, b in pulses(f):
        if b <= 0.0 or a >= end:
            scene_warning(path, where, f"{what} acts over {a:g} to {b:g} s only, outside the run (0 to {end:g} s)",
                          "move it into the run (start, times) or lengthen solver.duration")
            continue
        need = f"give solver.dt <= {(b - a) / RESOLVED_STEPS:.3g} s ({RESOLVED_STEPS} steps over the pulse)"
        first, last = math.ceil(max(a, 0.0) / dt - 1e-9), math.floor(min(b, end) / dt + 1e-9)
        # at most two steps at its ends may see it at zero; from three on, one lies inside
        if last - first < 2 and not np.any(f.value(np.arange(first, last + 1) * dt)):
            raise SceneError(path, where, f"{what} is a pulse over {a:g} to {b:g} s, {(b - a) / dt:.3g} of a time step "
                             f"(dt = {dt:g} s): it falls between the steps, where the run applies loads and motions, "
                             "so the run would never apply it", f"{need}, or a longer pulse")
        if b - a < RESOLVED_STEPS * dt:
            scene_warning(path, where, f"{what} is a pulse over {a:g} to {b:g} s, {(b - a) / dt:.3g} time steps "
                          f"(dt = {dt:g} s): too few to resolve its impulse and the response to it", need)
    span = rise(f)
    if span and span[1] - span[0] < dt and span[0] < end:
        scene_warning(path, where, f"{what} is a {f.kind} over {span[0]:g} to {span[1]:g} s, shorter than a time step "
                      f"(dt = {dt:g} s), so the run applies it as a jump",
                      f"give solver.dt <= {(span[1] - span[0]) / RESOLVED_STEPS:.3g} s ({RESOLVED_STEPS} steps over "
                      "it), or a longer one")


def finite_over_run(path, where, f, params, solver):
    """Value, rate and acceleration finite at the instants where they peak or switch."""
    times = {0.0, solver["duration"], *(v for k, v in params.items() if k in ("start", "end", "time"))}
    times |= {params.get("start", 0.0) + params[k] * c for k in ("rise", "duration") if k in params
              for c in (0.5, 1.0)}
    times |= set(params.get("times", ()))
    if params.get("frequency"):  # a sine's rate and acceleration peak a quarter period in
        times |= {params.get("start", 0.0) + 0.25 / params["frequency"] * c for c in (0.0, 1.0)}
    for t in sorted(times):
        try:
            with np.errstate(all="ignore"):
                ok = all(math.isfinite(v) for v in (f.value(t), f.rate(t), f.acceleration(t)))
        except (OverflowError, ZeroDivisionError):
            ok = False
        if not ok:
            raise SceneError(path, where, f"is not finite at t = {t:g} s (value, rate or acceleration overflows)",
                             "give parameters of a physically sized load or motion (SI units)")


def check_solver(path, solver):
    for key, choices in (("method", METHODS), ("irf", tuple(SOURCES)), ("history", HISTORY_CHOICES)):
        if solver[key] not in choices:
            raise SceneError(path, f"solver.{key}", f"is {solver[key]!r}", f"use one of: {', '.join(choices)}")
    positive(path, "solver.dt", solver["dt"])
    if not math.isfinite(solver["duration"] / solver["dt"]):
        raise SceneError(path, "solver.dt", f"is {solver['dt']:g} s, too small to count the steps of "
                         f"{solver['duration']:g} s", "give a time step of a physical size (s)")
    if not solver["duration"] >= solver["dt"]:
        raise SceneError(path, "solver.duration", f"is {solver['duration']} s, shorter than one step "
                         f"(dt = {solver['dt']} s)", "give a duration of at least one time step")
    bad = parameter_problem(solver["dt"], solver["beta"], solver["gamma"], solver["method"])
    if bad:
        raise SceneError(path, f"solver.{bad[0]}", bad[1], bad[2])
    positive(path, "solver.newton_tolerance", solver["newton_tolerance"])
    positive(path, "solver.newton_relative", solver["newton_relative"])
    in_range(path, "solver.newton_max_iterations", solver["newton_max_iterations"], 1,
           fix="give at least 1 Newton iteration per step (default 25)")
    if solver["reduce"] is not None:
        in_range(path, "solver.reduce", solver["reduce"], 1,
                 fix="give k >= 2 stations (lagrange, hermite: both ends are stations) or modes >= 1 (modal)")
    solver["steps"] = int(round(solver["duration"] / solver["dt"]))
    return solver


def on_point_mass(path, where, kinds, body, point=(0.0, 0.0), needs_angle=False):
    """A point mass has one point, [0, 0], and no frame angle."""
    if kinds[body] != "point_mass":
        return
    if needs_angle:
        raise SceneError(path, where, f"acts on the frame angle of point mass {body!r}, which has none",
                         "make the body kind = \"rigid\" (with mass and inertia), or remove it")
    if any(point):
        raise SceneError(path, where, f"is {list(point)} on point mass {body!r}, whose only point is [0, 0]",
                         "give point = [0, 0], or make the body kind = \"rigid\"")


def check_body(path, where, b, given, solver):
    kind = b["kind"]
    if kind not in BODY_KEYS:
        raise SceneError(path, f"{where}.kind", f"is {kind!r}", "use 'flexible', 'rigid' or 'point_mass'")
    only_keys(path, where, given, BODY_KEYS[kind], kind)
    if kind == "flexible":
        if (b["body_file"] is None) == (b["generate"] is None):
            raise SceneError(path, where, "needs exactly one of body_file and generate",
                             "give body_file = \"FILE.h5\" or a [bodies.generate] table with mesh and material")
        if b["generate"] is not None:
            b["generate"] = check_generate(path, f"{where}.generate", b["generate"], solver)
        if b["measured"] is not None:
            b["measured"] = m = table(path, f"{where}.measured", b["measured"], MEASURED)
            in_range(path, f"{where}.measured.seed", m["seed"], 0, 2**63 - 1)
            if m["lowpass_hz"] is not None:
                in_range(path, f"{where}.measured.lowpass_hz", m["lowpass_hz"], 0.0, 0.5 / solver["dt"], open_low=True,
                       fix=f"give a corner above 0 and at most the Nyquist frequency {0.5 / solver['dt']:g} Hz")
            if m["record_length"] is not None:
                in_range(path, f"{where}.measured.record_length", m["record_length"], 2 * solver["dt"],
                         solver["duration"], fix="give a record of at least two steps and at most the duration (s)")
            if m["identify_order"] is not None:
                in_range(path, f"{where}.measured.identify_order", m["identify_order"], 2, 10_000,
                         fix="give the ERA order: twice the modes to identify, e.g. 26")
        if b["damping"] is not None:
            b["damping"] = check_damping(path, f"{where}.damping", b["damping"])
    else:
        if b["mass"] is None:
            raise SceneError(path, f"{where}.mass", "is missing", "give the mass in kg")
        in_range(path, f"{where}.mass", b["mass"], *MASS_RANGE, open_low=True, fix=MASS_FIX)
        if kind == "rigid":
            if b["inertia"] is None:
                raise SceneError(path, f"{where}.inertia", "is missing", "give the centroidal inertia in kg m^2")
            # inertia = 0 makes the 3 x 3 mass matrix singular (a particle has no angle)
            in_range(path, f"{where}.inertia", b["inertia"], 0.0, MASS_RANGE[1], open_low=True,
                   fix="give a centroidal inertia > 0 kg m^2, or make it kind = \"point_mass\"")


def check_generate(path, where, given, solver):
    g = table(path, where, given, GENERATE)
    for key, choices in (("model", PLANAR_MODELS), ("shear", ("timoshenko", "euler-bernoulli")),
                         ("reference_conditions", REFERENCE_CONDITIONS), ("basis", BASES)):
        if g[key] not in choices:
            raise SceneError(path, f"{where}.{key}", f"is {g[key]!r}", f"use one of: {', '.join(choices)}")
    bad = rod_problem(g["length"], g["radius"], g["E"], g["rho"], g["nu"], g["model"])
    if bad:
        raise SceneError(path, f"{where}.{bad[0]}", *bad[1:])
    in_range(path, f"{where}.elements", g["elements"], 1, fix="give at least 1 element")
    if g["static_correction"] and g["basis"] != "modal":
        raise SceneError(path, f"{where}.static_correction", f"applies to basis 'modal', not {g['basis']!r}",
                         "leave it out, or set basis = \"modal\"")
    bad = size_problem(g["basis"], solver["reduce"] or REDUCE_DEFAULT, g["elements"] + 1)
    if g["model"] == "beam" and (solver["method"].endswith("-reduced") or solver["reduce"] is not None) and bad:
        raise SceneError(path, f"{where}.basis" if bad[0] == "basis" else "solver.reduce", f"{bad[1]} ({where})", bad[2])
    return g


def check_damping(path, where, given):
    d = table(path, where, given, DAMPING)
    if d["kind"] not in DAMPING_KEYS:
        raise SceneError(path, f"{where}.kind", f"is {d['kind']!r}", "use 'rayleigh' or 'modal'")
    only_keys(path, where, given, DAMPING_KEYS[d["kind"]], d["kind"])
    for key in ("alpha", "beta"):
        in_range(path, f"{where}.{key}", d[key], 0.0, fix="damping removes energy: give a value >= 0")
    in_range(path, f"{where}.ratio", d["ratio"], 0.0, 1.0, open_high=True,
           fix="give a modal damping ratio 0 <= ratio < 1 (underdamped)")
    return d


def check_joint(path, where, j, given, kinds, solver):
    kind = j["kind"]
    if kind not in JOINT_KEYS:
        raise SceneError(path, f"{where}.kind", f"is {kind!r}", f"use one of: {', '.join(JOINT_KEYS)}")
    only_keys(path, where, given, JOINT_KEYS[kind], kind)
    names = list(kinds)
    if kind == "angle_driver":
        if j["body"] is None or j["function"] is None:
            raise SceneError(path, where, "an angle_driver needs body and function",
                             "give body = \"NAME\" and function = { kind = \"spin_up\", ... }")
        known_body(path, f"{where}.body", j["body"], names)
        on_point_mass(path, f"{where}.body", kinds, j["body"], needs_angle=True)
        j["function"] = time_function(path, f"{where}.function", j["function"], solver, f"driver {j['name']!r}")
        return
    if j["a"] is None:
        raise SceneError(path, f"{where}.a", "is missing", "give a = { body = \"NAME\", point = [x, y] }")
    if kind == "revolute" and "b" in given and "ground" in given:
        raise SceneError(path, where, "gives both b and ground", "a revolute joins point a to b or to the ground")
    for side in ("a", "b"):
        if j[side] is not None:
            j[side] = table(path, f"{where}.{side}", j[side], POINT)
            known_body(path, f"{where}.{side}.body", j[side]["body"], names)
            on_point_mass(path, f"{where}.{side}.point", kinds, j[side]["body"], j[side]["point"], kind == "weld")
    if kind == "weld" and j["b"] is None:
        raise SceneError(path, f"{where}.b", "is missing", "a weld joins two bodies: give b = { body, point }")
    if kind == "slider":
        nonzero_vector(path, f"{where}.direction", j["direction"])


def check_load(path, where, ld, given, kinds, solver):
    known_body(path, f"{where}.body", ld["body"], list(kinds))
    if ld["kind"] not in LOAD_KEYS:
        raise SceneError(path, f"{where}.kind", f"is {ld['kind']!r}", "use 'force' or 'torque'")
    only_keys(path, where, given, LOAD_KEYS[ld["kind"]], ld["kind"])
    if ld["frame"] not in ("inertial", "body"):
        raise SceneError(path, f"{where}.frame", f"is {ld['frame']!r}", "use 'inertial' or 'body'")
    nonzero_vector(path, f"{where}.direction", ld["direction"])
    on_point_mass(path, f"{where}.point" if ld["kind"] == "force" else f"{where}.kind", kinds, ld["body"],
                   ld["point"], ld["kind"] == "torque" or ld["frame"] == "body")
    ld["magnitude"] = time_function(path, f"{where}.magnitude", ld["magnitude"], solver, f"load {ld['name']!r}")


def check_sensor(path, where, s, kinds):
    known_body(path, f"{where}.body", s["body"], list(kinds))
    on_point_mass(path, f"{where}.point", kinds, s["body"], s["point"], s["chord"] is not None)
    if s["chord"] is not None:
        if len(s["chord"]) != 2:
            raise SceneError(path, f"{where}.chord", "needs exactly two points", "give [[x_a, y_a], [x_b, y_b]]")
        (xa, ya), (xb, yb) = s["chord"]
        # shorter than a micrometre, the round-off of the two points' motion swamps its direction
        if not math.hypot(xb - xa, yb - ya) >= MIN_CHORD:
            raise SceneError(path, f"{where}.chord", f"has points {math.hypot(xb - xa, yb - ya):g} m apart, so no "
                             "direction (the deflection would be NaN)",
                             f"give two points of the body at least {MIN_CHORD:g} m apart")


def check_linear(path, bodies, joints, loads):
    """The linear FE model (Eq. 28) has nodal coordinates only: no frame angle, no body frame."""
    flexible = {b["name"] for b in bodies if b["kind"] == "flexible"}
    fix = "use a floating method (ffr, ibs, ...) for this scene"
    for i, b in enumerate(bodies):
        if b["name"] in flexible and (any(b["velocity"]) or b["angular_velocity"]):
            raise SceneError(path, f"bodies[{i}].velocity", "is not zero: the linear model starts at rest", fix)
    for i, j in enumerate(joints):
        on = {j["body"]} if j["kind"] == "angle_driver" else {p["body"] for p in (j["a"], j["b"]) if p}
        if j["kind"] in ("weld", "angle_driver") and on & flexible:
            raise SceneError(path, f"joints[{i}].kind", f"is {j['kind']!r} on a flexible body, which has no frame "
                             "angle in the linear model", fix)
    for i, ld in enumerate(loads):
        if ld["body"] in flexible and (ld["kind"] == "torque" or ld["frame"] == "body"):
            raise SceneError(path, f"loads[{i}].kind", "is a torque or a body-frame force on a flexible body; the "
                             "linear model has no frame angle", fix)
