"""Spatial scenes (issue 23, docs/scenes.md "Spatial scenes"): bodies that turn in three
dimensions. A scene is spatial when a flexible body's model or body file serves spatial
kinematics only (the spatial beam, `beam3d`); stepper.scene.parse hands such a scene here.

The keys are the planar scene's with three components: points, directions and axes [x, y, z],
gravity [gx, gy, gz], a body's position and velocity, its angular velocity [wx, wy, wz] (rad/s,
inertial frame, at t = 0) and its initial orientation as a unit quaternion [w, x, y, z] or as
an axis [x, y, z] and angle (rad). Loads are forces (point, direction) and torques (point,
axis; on a beam's section there), each with frame = "inertial" or "body". A load or sensor on a
solid's face gives ``face = "NAME"`` instead of a point: the interface point of the body file's
/interfaces/NAME (its mean translation and rotation; `fibs irf MESH --interfaces NAME=rigid`).
Joints, force elements and rigid bodies: stepper.scene.spatial_connections. A point mass
(kind = "point_mass": mass, position, velocity) has no orientation: it takes forces (inertial) at
itself, spherical joints and translational elements (stepper.model.spatial_rigid). A planar key or
value (two components, a scalar angular velocity, a chord sensor) is refused in one line.
"""
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

from stepper.io.body_file import BodyFileError
from stepper.io.spatial_data import PLANAR, SPATIAL
from stepper.model.frames.spatial import exp_rotation, matrix_quaternion, quaternion_matrix
from stepper.model.spatial_loads import FRAMES, SpatialForce, SpatialTorque
from stepper.model.spatial_rigid import SpatialPointMass
from stepper.runtime.limits import BASES, REFERENCE_CONDITIONS, SECTIONS, rod_problem
from stepper.scene.body_files import read_scene_body
from stepper.scene.checks import check_damping, check_solver, time_function
from stepper.scene.spatial_connections import (RIGID_KEYS, check_elements, check_joints, check_mechanism, check_rigid,
                                               model_elements, model_joints)
from stepper.scene.parsed import Scene
from stepper.scene.schema import (GENERATE, LIST_OF_TABLES, LIST_OF_TEXT, MASS_FIX, MASS_RANGE, NUMBER, OUTPUT,
                                  REDUCE_DEFAULT, REQUIRED, SOLVER, TABLE, TEXT, SceneError, in_range, known_body,
                                  nonzero_vector, only_keys, positive, table, unique_names, vector)
from stepper.io.results import PointSensor
from stepper.solve.integrator import DirectCoordinates
from stepper.solve.spatial_integrator import SpatialProblem
from stepper.solve.spatial_methods import rigid_body, spatial_flexible_body, spatial_rigid_body
from stepper.solve.coupling import EXACT, coordinate_set_of, couple, plan

SPATIAL_EFFECTS = ("floating_frame", "elasticity", "centrifugal", "coriolis", "geometric_stiffening", "gravity",
                   "damping")
SPATIAL_MODELS = ("beam3d",)  # the generator's models whose files serve spatial kinematics only
UNIT_QUATERNION = 1e-9  # |p| - 1 allowed of a given orientation (round-off of printed digits)
ZERO3 = [0.0, 0.0, 0.0]
BODY_KINDS = ("flexible", "rigid", "point_mass")
POINT_MASS_KEYS = {"name", "kind", "mass", "position", "velocity"}

GENERATE3 = {**GENERATE, "model": (TEXT, "beam3d"), "radius": (NUMBER, None), "section": (TEXT, "circular"),
             "width": (NUMBER, None), "height": (NUMBER, None)}
BODY3 = {"name": (TEXT, REQUIRED), "kind": (TEXT, REQUIRED), "body_file": (TEXT, None), "generate": (TABLE, None),
         "damping": (TABLE, None), "position": (vector(3), ZERO3), "velocity": (vector(3), ZERO3),
         "angular_velocity": (vector(3), ZERO3), "quaternion": (vector(4), None), "axis": (vector(3), None),
         "angle": (NUMBER, None), "mass": (NUMBER, None), "centre": (vector(3), ZERO3),  # a rigid one's inertia: _body
         "made_by": (TEXT, None)}  # the commands that make body_file (the fix when it is missing)
LOAD3 = {"name": (TEXT, REQUIRED), "kind": (TEXT, "force"), "body": (TEXT, REQUIRED), "point": (vector(3), None),
         "face": (TEXT, None), "direction": (vector(3), None), "axis": (vector(3), None), "frame": (TEXT, "inertial"),
         "magnitude": (TABLE, REQUIRED)}
SENSOR3 = {"name": (TEXT, REQUIRED), "body": (TEXT, REQUIRED), "point": (vector(3), None), "face": (TEXT, None)}
TOP3 = {"name": (TEXT, None), "description": (TEXT, ""), "units": (TEXT, "SI"), "effects": (LIST_OF_TEXT, None),
        "gravity": (vector(3), ZERO3), "solver": (TABLE, REQUIRED), "bodies": (LIST_OF_TABLES, REQUIRED),
        "loads": (LIST_OF_TABLES, []), "sensors": (LIST_OF_TABLES, []), "output": (TABLE, {}),
        "joints": (LIST_OF_TABLES, []), "elements": (LIST_OF_TABLES, [])}
# planar keys a spatial scene has no use for, and what replaces them
PLANAR_KEYS = {"initial": "the given velocities are projected onto the joints' velocity equations (G v = nu)",
               "chord": "a spatial sensor records position, velocity and acceleration (N x 3)",
               "measured": "measured IRFs of spatial bodies are not in this version",
               "outline": "a spatial body draws its nodes"}


@dataclass
class SpatialScene(Scene):
    """A scene whose bodies turn in space (no independent velocities to choose: the given ones
    are projected onto the joints'); build_spatial builds it."""

    elements: list = field(default_factory=list)  # the [[elements]] tables, checked


def is_spatial(raw: dict, path) -> str:
    """Why a scene's bodies turn in space, or "" if they do not: a flexible body generated by a
    spatial model or read from a file that serves spatial kinematics only, a rigid body with an
    inertia tensor (or three principal moments), a point mass at a 3-component position, a joint
    with markers i and j, force elements (a body file serving both kinematics leaves the choice
    to these). Anything unreadable is the planar parse's to say."""
    bodies = raw.get("bodies") if isinstance(raw, dict) else None
    if isinstance(raw, dict) and "elements" in raw:
        return "it has [[elements]], spatial force elements"
    joints = raw.get("joints") if isinstance(raw, dict) else None
    for k, j in enumerate(joints if isinstance(joints, list) else ()):
        if isinstance(j, dict) and ("i" in j or "j" in j):
            return f"joints[{k}] has markers i and j, a spatial joint's"
    for i, b in enumerate(bodies if isinstance(bodies, list) else ()):
        if not isinstance(b, dict):
            continue
        if isinstance(b.get("inertia"), list):
            return f"bodies[{i}].inertia is a tensor, a spatial rigid body's"
        if b.get("kind") == "point_mass" and isinstance(b.get("position"), list) and len(b["position"]) == 3:
            return f"bodies[{i}].position has 3 components, a spatial point mass's"
        generate, file = b.get("generate"), b.get("body_file")
        if isinstance(generate, dict) and generate.get("model") in SPATIAL_MODELS:
            return f"bodies[{i}].generate.model is {generate['model']!r}"
        if isinstance(file, str):
            try:
                with h5py.File(Path(path).parent / file, "r", locking=False) as f:
                    kinematics = str(f.attrs.get("kinematics", PLANAR)).split(",")
            except (OSError, ValueError):
                continue
            if PLANAR not in kinematics:
                return f"bodies[{i}].body_file {file} serves spatial kinematics only"
    return ""


def _planar_values(path, where, data, spec, why):
    """A planar key, or a value with the planar number of components, in one line (``why``: what
    makes the scene spatial)."""
    for key in data:
        if key in PLANAR_KEYS and key not in spec:
            raise SceneError(path, f"{where}.{key}" if where else key, f"is a planar scene's key; this scene is "
                             f"spatial ({why})", f"remove it: {PLANAR_KEYS[key]}")
        kind = spec.get(key, (None,))[0]
        value = data[key]
        if isinstance(kind, tuple) and kind[0] == "vector" and (isinstance(value, (int, float)) or (
                isinstance(value, list) and len(value) == 2)):
            raise SceneError(path, f"{where}.{key}" if where else key, f"is {value!r}, a planar value; this scene is "
                             f"spatial ({why})", f"give {kind[1]} components, e.g. {[0.0] * kind[1]}"
                             + (" (x, y, z; an angular velocity about each axis, rad/s)" if key == "angular_velocity"
                                else "") + ", or a planar body file for a planar scene")


def _tables3(path, where, data, spec, why):
    """table() of a spatial scene's table, planar keys and values refused first."""
    if isinstance(data, dict):
        _planar_values(path, where, data, spec, why)
    return table(path, where, data, spec)


def _body(path, where, given, why) -> dict:
    """A body's table (BODY3) and, where given, a rigid body's inertia (a 3 x 3 tensor or three
    principal moments, checked by stepper.scene.spatial_connections.check_rigid)."""
    if not isinstance(given, dict):
        return table(path, where, given, BODY3)
    rest = {key: value for key, value in given.items() if key != "inertia"}
    return {**_tables3(path, where, rest, BODY3, why), "inertia": given.get("inertia")}


def orientation(path, where, b) -> np.ndarray:
    """The body's initial orientation as a unit quaternion: given, or from axis and angle (identity by
    default)."""
    if b["quaternion"] is not None and (b["axis"] is not None or b["angle"] is not None):
        raise SceneError(path, where, "gives both quaternion and axis/angle", "give one initial orientation")
    if (b["axis"] is None) != (b["angle"] is None):
        given = "axis" if b["axis"] is not None else "angle"
        raise SceneError(path, f"{where}.{given}", f"is given without {'angle' if given == 'axis' else 'axis'}"
                         + ("; a scalar angle alone is a planar scene's key" if given == "angle" else ""),
                         "give axis = [x, y, z] and angle (rad) together, or quaternion = [w, x, y, z]")
    if b["quaternion"] is not None:
        p = np.asarray(b["quaternion"], float)
        size = float(np.linalg.norm(p))
        if not abs(size - 1.0) <= UNIT_QUATERNION:
            raise SceneError(path, f"{where}.quaternion", f"is {b['quaternion']} with norm {size:.12g}, not a unit "
                             "quaternion (an orientation is one of norm 1)",
                             f"give [w, x, y, z] with w^2 + x^2 + y^2 + z^2 = 1, e.g. {list(np.round(p / size, 12))}"
                             if size > 0 else "give [w, x, y, z] with w^2 + x^2 + y^2 + z^2 = 1, e.g. [1, 0, 0, 0]")
        return p / size
    if b["axis"] is None:
        return np.array([1.0, 0.0, 0.0, 0.0])
    axis = np.asarray(b["axis"], float)
    if not np.linalg.norm(axis) > 0:
        raise SceneError(path, f"{where}.axis", f"is {b['axis']}, a zero axis (it names no direction to turn about)",
                         "give an axis of non-zero length, e.g. [0, 0, 1]")
    return matrix_quaternion(exp_rotation(axis / np.linalg.norm(axis) * b["angle"]))


def _check_generate(path, where, given, why):
    g = _tables3(path, where, given, GENERATE3, why)
    for key, choices in (("model", SPATIAL_MODELS), ("shear", ("timoshenko", "euler-bernoulli")),
                         ("reference_conditions", REFERENCE_CONDITIONS), ("basis", BASES), ("section", SECTIONS)):
        if g[key] not in choices:
            raise SceneError(path, f"{where}.{key}", f"is {g[key]!r}", f"use one of: {', '.join(choices)}")
    need = ("radius",) if g["section"] == "circular" else ("width", "height")
    for key in need:
        if g[key] is None:
            raise SceneError(path, f"{where}.{key}", f"is missing for the {g['section']} section",
                             f"give {' and '.join(need)} (m)")
        positive(path, f"{where}.{key}", g[key])
    size = g["radius"] if g["section"] == "circular" else max(g["width"], g["height"]) / 2
    bad = rod_problem(g["length"], size, g["E"], g["rho"], g["nu"], "beam")
    if bad:
        raise SceneError(path, f"{where}.{bad[0] if bad[0] != 'radius' else need[0]}", *bad[1:])
    in_range(path, f"{where}.elements", g["elements"], 1, fix="give at least 1 element")
    g["radius"] = size  # a rectangle's: half its larger side (the generator's spec carries a radius beside it)
    return g


def _check_body(path, where, b, why, given):
    if b["kind"] not in BODY_KINDS:
        raise SceneError(path, f"{where}.kind", f"is {b['kind']!r}; a spatial scene's bodies are flexible, rigid or "
                         "point masses", "give kind = \"flexible\" with a body_file or a [bodies.generate] table, "
                         "kind = \"rigid\" with mass, inertia and centre, or kind = \"point_mass\" with mass")
    if b["kind"] == "point_mass":  # no orientation, no angular velocity: a mass, its position and velocity
        only_keys(path, where, given, POINT_MASS_KEYS, "point_mass")
        if b["mass"] is None:
            raise SceneError(path, f"{where}.mass", "is missing", "give the point mass's mass (kg)")
        in_range(path, f"{where}.mass", b["mass"], *MASS_RANGE, open_low=True, fix=MASS_FIX)
        return
    b["orientation"] = orientation(path, where, b)
    if b["kind"] == "rigid":
        check_rigid(path, where, b, given)
        return
    only_keys(path, where, given, set(BODY3) - RIGID_KEYS, "flexible")
    if (b["body_file"] is None) == (b["generate"] is None):
        raise SceneError(path, where, "needs exactly one of body_file and generate",
                         "give body_file = \"FILE.h5\" or a [bodies.generate] table with model = \"beam3d\"")
    if b["generate"] is not None:
        b["generate"] = _check_generate(path, f"{where}.generate", b["generate"], why)
    if b["damping"] is not None:
        b["damping"] = check_damping(path, f"{where}.damping", b["damping"])


def _check_load(path, where, ld, names, solver):
    known_body(path, f"{where}.body", ld["body"], names)
    if ld["kind"] not in ("force", "torque"):
        raise SceneError(path, f"{where}.kind", f"is {ld['kind']!r}", "use 'force' or 'torque'")
    vector_key, other = ("direction", "axis") if ld["kind"] == "force" else ("axis", "direction")
    if ld[other] is not None:
        raise SceneError(path, f"{where}.{other}", f"does not apply to a {ld['kind']}",
                         f"give the {ld['kind']}'s {vector_key} = [x, y, z]")
    if ld[vector_key] is None:
        raise SceneError(path, f"{where}.{vector_key}", "is missing", f"give the {ld['kind']}'s {vector_key} = [x, y, z]")
    nonzero_vector(path, f"{where}.{vector_key}", ld[vector_key])
    if ld["frame"] not in FRAMES:
        raise SceneError(path, f"{where}.frame", f"is {ld['frame']!r}", "use 'inertial' or 'body'")
    ld["magnitude"] = time_function(path, f"{where}.magnitude", ld["magnitude"], solver, f"load {ld['name']!r}")


def parse_spatial_scene(raw: dict, path, generate_body=None, open_bodies=True) -> SpatialScene:
    """stepper.scene.parse.parse_scene for a spatial scene (module docstring)."""
    path = Path(path)
    why = is_spatial(raw, path)
    top = _tables3(path, "", raw, TOP3, why)
    if top["units"] != "SI":
        raise SceneError(path, "units", f"is {top['units']!r}", "scenes are in SI units: write units = \"SI\"")
    solver = check_solver(path, table(path, "solver", top["solver"], SOLVER))
    raw_bodies = top["bodies"]
    bodies = [_body(path, f"bodies[{i}]", b, why) for i, b in enumerate(raw_bodies)]
    if not bodies:
        raise SceneError(path, "bodies", "is empty", "describe at least one body with [[bodies]]")
    unique_names(path, "bodies", bodies)
    for i, b in enumerate(bodies):
        _check_body(path, f"bodies[{i}]", b, why, raw_bodies[i])
    names = [b["name"] for b in bodies]
    effects = top["effects"]
    if effects is None:  # geometric stiffening where the body files weigh every load (checked below), as planar
        effects = {"floating_frame", "elasticity", "centrifugal", "coriolis", "geometric_stiffening"} | (
            {"gravity"} if any(top["gravity"]) else set()) | ({"damping"} if any(b["damping"] for b in bodies) else set())
    bad = sorted(set(effects) - set(SPATIAL_EFFECTS))
    if bad:
        raise SceneError(path, "effects", f"names {bad[0]!r}, which spatial scenes do not simulate",
                         f"use any of: {', '.join(SPATIAL_EFFECTS)}")
    loads = [_tables3(path, f"loads[{i}]", ld, LOAD3, why) for i, ld in enumerate(top["loads"])]
    unique_names(path, "loads", loads)
    for i, ld in enumerate(loads):
        _check_load(path, f"loads[{i}]", ld, names, solver)
    sensors = [_tables3(path, f"sensors[{i}]", s, SENSOR3, why) for i, s in enumerate(top["sensors"])]
    unique_names(path, "sensors", sensors)
    for i, s in enumerate(sensors):
        known_body(path, f"sensors[{i}].body", s["body"], names)
    output = table(path, "output", top["output"], OUTPUT)
    if solver["reduce"] is None:
        solver["reduce"] = REDUCE_DEFAULT
    def tables3(path, where, data, spec):
        return _tables3(path, where, data, spec, why)

    joints = check_joints(path, top["joints"], names, solver, tables3, why)
    elements = check_elements(path, top["elements"], names, tables3)
    if (joints or elements) and (solver["method"] == "linear" or "floating_frame" not in effects):
        key = "solver.method" if solver["method"] == "linear" else "effects"
        raise SceneError(path, key, "freezes the bodies' kinematics at their initial frame, which spatial joints and "
                         "force elements do not take (they turn the bodies)",
                         "use method ffr, ffr-reduced, ibs or ibs-reduced with the floating_frame effect")
    scene = SpatialScene(path, top["name"] or path.stem, frozenset(effects), tuple(top["gravity"]), solver, bodies,
                         joints, loads, sensors, output, (), elements=elements)
    if open_bodies:
        for i, b in enumerate(bodies):
            if b["kind"] == "flexible":
                scene.body_files[b["name"]] = _open_body_file(scene, i, b, generate_body)
    for group, items in (("loads", loads), ("sensors", sensors)):
        for i, item in enumerate(items):
            _place(scene, f"{group}[{i}]", item)
    if open_bodies and {"geometric_stiffening", "elasticity"} <= scene.effects:
        problem = _load_case_problem(scene)
        if problem is not None and top["effects"] is None:
            scene.effects -= {"geometric_stiffening"}  # by default only where the body files weigh every load
        elif problem is not None:
            raise problem
    return scene


def _load_points(scene: SpatialScene, name) -> list:
    """(key, [x, y, z]) of every point of body ``name`` where a joint acts (joints[j].i.point, ...), then
    where a force does (loads[j].point): where geometric stiffening weighs the loads, so where a
    generated body gets load cases and a given file must have them."""
    joints = [(f"joints[{j}].{side}.point", joint[side]["point"]) for j, joint in enumerate(scene.joints)
              for side in ("i", "j") if joint[side].get("body") == name and joint[side].get("point") is not None]
    forces = [(f"loads[{j}].point", ld["point"] or ZERO3) for j, ld in enumerate(scene.loads)
              if ld["body"] == name and ld["kind"] == "force"]
    return joints + forces


def _load_case_problem(scene: SpatialScene) -> SceneError | None:
    """geometric_stiffening weighs the spatial load cases of each body's file (stepper.model.spatial_load_cases):
    the file must have them for the method's coordinate set, with an attachment point at every
    force. What is missing, as the SceneError to raise, or None."""
    cs_name = coordinate_set_of(scene.solver["method"])
    for i, b in enumerate(scene.bodies):
        if b["name"] not in scene.body_files:  # a rigid body: nothing to stiffen
            continue
        body = scene.body_files[b["name"]]
        for j, item in enumerate(scene.elements):
            if b["name"] in (item["i"].get("body"), item["j"].get("body")):
                return SceneError(scene.path, f"elements[{j}]", f"acts on body {b['name']!r}, whose geometric "
                                  "stiffening would leave its loads out (a force element's are not yet weighed in "
                                  "space)", "leave geometric_stiffening out of the scene's effects")
        unweighed = [(key, point) for key, point in _load_points(scene, b["name"])
                     if key.startswith("joints") and body.load_cases.attachment(*point[:2], body.length, point[2]) < 0]
        if unweighed:  # a joint's point first, then the file's cases, then a force's
            key, point = unweighed[0]
            return SceneError(scene.path, key, f"is {point} m on body {b['name']!r}, where {body.path} has no load "
                              "case (geometric_stiffening weighs the joint's reaction there)", "regenerate the body "
                              "file with a load point there, or leave geometric_stiffening out of the scene's effects")
        try:
            body.geometric_stiffness(cs_name, SPATIAL)
        except BodyFileError as exc:
            return SceneError(scene.path, f"bodies[{i}].body_file", exc.what,
                              f"{exc.fix}; or leave geometric_stiffening out of the scene's effects")
        unweighed = [(key, point) for key, point in _load_points(scene, b["name"])
                     if body.load_cases.attachment(*point[:2], body.length, point[2]) < 0]
        if unweighed:  # a force's (the joints' all have cases)
            key, point = unweighed[0]
            stored = ", ".join(f"({p[0]:g}, {p[1]:g}, {p[2]:g})" for p in body.load_cases.points)
            return SceneError(scene.path, key, f"is {point} m on body {b['name']!r}, where {body.path} has no load "
                              f"case (geometric_stiffening weighs the loads there; its points: {stored} m)",
                              "regenerate the body file with a load point there, or leave geometric_stiffening out "
                              "of the scene's effects")
    return None


def _place(scene: SpatialScene, where, item):
    """A load's or sensor's point: given, the origin, or its face's interface point (module docstring)."""
    if item["face"] is None:
        item["point"] = item["point"] or ZERO3
        return
    if item["point"] is not None:
        raise SceneError(scene.path, f"{where}.point", f"is given beside face = {item['face']!r}",
                         "give one of point and face (a face acts at its interface point)")
    body = scene.body_files.get(item["body"])
    if body is None:  # not opened (a scene checked without its bodies): placed when they are
        return
    faces = {name: face for name, face in body.interfaces.items() if face.map is not None}
    if item["face"] not in faces:
        raise SceneError(scene.path, f"{where}.face", f"is {item['face']!r}, not an interface point of body "
                         f"{item['body']!r} ({body.path.name}: {', '.join(faces) or 'none'})",
                         f"name one of them, or regenerate the solid with `fibs irf MESH --interfaces "
                         f"{item['face']}=rigid` (or =averaged)" if body.kind == "solid" else
                         f"give point = [x, y, z]: a {body.kind} model has no faces")
    item["point"] = [float(c) for c in faces[item["face"]].point]


def _open_body_file(scene: SpatialScene, i, b, generate_body):
    """The body file of body i: generated (cached by the caller's generator) or read, serving
    spatial kinematics, with the coordinate set, reduction size and IRFs the method needs."""
    where, solver = f"bodies[{i}]", scene.solver
    method = solver["method"]
    cs_name = coordinate_set_of(method)
    damping = b["damping"] if "damping" in scene.effects else None
    # the IRFs convolved as stored (a generated body's are Newmark's: not through their realization)
    stored_needed = "elasticity" in scene.effects and \
        plan(method, solver["history"], solver["irf"]).kernel not in (None, EXACT)
    if b["generate"] is not None:
        if generate_body is None:
            raise SceneError(scene.path, f"{where}.generate", "needs the offline generator (DOLFINx)",
                             "run the scene with `fibs run`, or give a body_file")
        reduce_k = solver["reduce"] if cs_name == "reduction" else None
        # the load cases of geometric stiffening get forces where the scene's forces and joints act (the ends
        # are always among them: irf_gen.load_cases.default_points)
        length = b["generate"]["length"]
        extra = sorted({tuple(point) for _, point in _load_points(scene, b["name"])
                        if tuple(point) not in ((0.0, 0.0, 0.0), (length, 0.0, 0.0))})
        if extra:
            b["generate"]["load_points"] = [list(point) for point in extra]
        try:
            body = generate_body(b["generate"], solver["dt"], solver["duration"], reduce_k,
                                 method == "ibs" and stored_needed, damping, None)
        except (np.linalg.LinAlgError, BodyFileError, ValueError) as exc:
            raise SceneError(scene.path, f"{where}.generate", f"gives no usable spatial beam ({exc})",
                             "give a beam of physical size and material data (SI units)") from None
    else:
        body = read_scene_body(scene.path, where, (scene.path.parent / b["body_file"]).resolve(), SPATIAL,
                               b["made_by"])
    if cs_name not in body.sets:
        raise SceneError(scene.path, f"{where}.body_file", f"{body.path} has no reduction, which method {method!r} "
                         "needs", "regenerate it with `fibs irf ... --reduce K`")
    if cs_name == "reduction":
        solver["reduce"] = body.sets["reduction"].size
    if "elasticity" in scene.effects:  # coordinates, IRF source and history decided and checked once
        try:
            scene.couplings[b["name"]] = couple(body, method, solver["history"], solver["irf"], solver["dt"], damping,
                                                solver["steps"])
        except BodyFileError as exc:  # a CouplingError names the setting to change
            setting = getattr(exc, "setting", "body_file")
            key = f"solver.{setting}" if setting in ("dt", "duration", "history") else f"{where}.{setting}"
            raise SceneError(scene.path, key, exc.what, exc.fix) from None
    return body


def build_spatial(scene: SpatialScene):
    """The SpatialProblem and sensors of a spatial scene, honouring its effects."""
    eff, solver = scene.effects, scene.solver
    n_steps = solver["steps"]
    gravity = scene.gravity if "gravity" in eff else (0.0, 0.0, 0.0)
    body_effects = frozenset(eff & {"floating_frame", "centrifugal", "coriolis", "geometric_stiffening"})
    bodies, coords = [], []
    for b in scene.bodies:
        p = b.get("orientation", (1.0, 0.0, 0.0, 0.0))  # a point mass's: none, the identity
        omega0 = quaternion_matrix(p).T @ np.asarray(b["angular_velocity"], float)  # to the body frame
        state = {"R0": tuple(b["position"]), "orientation": tuple(p), "dR0": tuple(b["velocity"]),
                 "omega0": tuple(omega0), "gravity": tuple(gravity)}
        if b["kind"] == "point_mass":
            body = SpatialPointMass(b["name"], b["mass"], state["R0"], state["dR0"], state["gravity"])
            bodies.append(body)
            coords.append(DirectCoordinates(body))
            continue
        if b["kind"] == "rigid":
            body = rigid_body(b["name"], b["mass"], b["inertia"], tuple(b["centre"]), effects=body_effects, **state)
            bodies.append(body)
            coords.append(DirectCoordinates(body))
            continue
        file = scene.body_files[b["name"]]
        if "elasticity" not in eff:
            body = spatial_rigid_body(b["name"], file, effects=body_effects, **state)
            coord = DirectCoordinates(body)
        else:
            body, coord = spatial_flexible_body(solver["method"], b["name"], file, n_steps, history=solver["history"],
                                                effects=body_effects, damping=b["damping"] if "damping" in eff else None,
                                                irf_source=solver["irf"], dt=solver["dt"],
                                                coupling=scene.couplings[b["name"]], **state)
        bodies.append(body)
        coords.append(coord)
    by_name = {b.name: b for b in bodies}
    for i, ld in enumerate(scene.loads):
        body = by_name[ld["body"]]
        # magnitude(t) times the direction or axis as given (the planar scenes' forces: the same)
        try:
            if ld["kind"] == "force":
                body.add_force(SpatialForce(ld["body"], tuple(ld["point"]), tuple(ld["direction"]), ld["magnitude"],
                                            ld["frame"]))
            else:
                body.add_torque(SpatialTorque(ld["body"], tuple(ld["point"]), tuple(ld["axis"]), ld["magnitude"],
                                              ld["frame"]))
        except ValueError as exc:  # a load its body does not take (a torque, or a body frame, on a point mass)
            problem_text, _, fix = str(exc).rpartition("; ")
            raise SceneError(scene.path, f"loads[{i}]", problem_text, fix) from None
    try:
        problem = SpatialProblem(bodies, coords, conserve_momenta=solver["conserve_momenta"],
                                 joints=model_joints(scene), elements=model_elements(scene))
    except ValueError as exc:  # a marker the tables refuse (a point off the body, a face a body has not)
        problem_text, _, fix = str(exc).rpartition("; ")
        raise SceneError(scene.path, "joints" if scene.joints else "elements", problem_text, fix) from None
    check_mechanism(scene.path, problem)
    for i, s in enumerate(scene.sensors):
        if isinstance(by_name[s["body"]], SpatialPointMass):  # a point mass has one point, itself
            try:
                by_name[s["body"]].point(*s["point"])
            except ValueError as exc:
                problem_text, _, fix = str(exc).rpartition("; ")
                raise SceneError(scene.path, f"sensors[{i}].point", problem_text, fix) from None
    sensors = [PointSensor(s["name"], s["body"], tuple(s["point"])) for s in scene.sensors]
    return problem, sensors

