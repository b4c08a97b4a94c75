"""Compile the stepper's kernels once, so that a first ``fibs run`` is warm (``make setup``).

    python -m fibs.warm_up

Runs every method a few steps on the bundled body file (data/bodies/coupler-8el-k5.h5, no
DOLFINx needed), each history of the IBS methods, free (the paper beam's set-up: a point load)
and jointed (the slider-crank's: rigid crank, point mass, four joints); then the spatial loop's
scenes (SPATIAL_RUNS) on the bundled spatial beam (data/bodies/beam3d-4el-k3.h5, data/README.md):
free under a force and a torque, geometrically stiffened, and jointed (a rigid bus, a revolute
with a rotational spring and a stop, a point mass on a spherical joint and a translational
spring). Running the real code
compiles exactly the specialisations a run asks for, whatever the kernels' signatures are, and
numba caches them (stepper.runtime.compiled). A marker beside the cache, named by the digest of the
stepper's sources and the numba version, says they are current: then this returns at once.
First it writes the project's bytecode, which Python itself does not where PYTHONDONTWRITEBYTECODE is
set: every command would then compile the modules it imports from source (0.08 to 0.1 s of CPU).
"""
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
BODY = ROOT / "data" / "bodies" / "coupler-8el-k5.h5"
PACKAGES = ("fibs", "stepper", "irf_gen", "meshes")  # the project's code (pyproject.toml)
STEPS = 20
DT = 1e-4  # s
# (example, method, history) that between them call every kernel a run calls
RUNS = [("paper-beam", "linear", "auto"), ("paper-beam", "ffr", "auto"), ("paper-beam", "ffr-reduced", "auto"),
        ("paper-beam", "ibs", "auto"), ("paper-beam", "ibs-reduced", "auto"),
        ("paper-beam", "ibs-reduced", "partitioned"), ("paper-beam", "ibs-reduced", "direct"),
        ("paper-slider-crank", "ffr", "auto"), ("paper-slider-crank", "ibs", "auto"),
        ("paper-slider-crank", "ibs-reduced", "auto"), ("paper-slider-crank", "ibs-reduced", "partitioned")]
SPATIAL_BODY = ROOT / "data" / "bodies" / "beam3d-4el-k3.h5"
FREE_EFFECTS = ["floating_frame", "elasticity", "centrifugal", "coriolis"]
PULSE = {"kind": "triangle", "peak": 1.0, "rise": STEPS * DT / 2}
HINGE = {"point": [0.5, 0.0, 0.0], "axis": [0.0, 1.0, 0.0], "x_axis": [1.0, 0.0, 0.0]}


def _spatial_scene(method: str, history: str, effects, bodies, loads, joints=(), elements=()) -> dict:
    return {"units": "SI", "effects": effects, "solver": {"method": method, "history": history, "dt": DT,
                                                          "duration": STEPS * DT},
            "bodies": bodies, "loads": loads, "joints": list(joints), "elements": list(elements),
            "sensors": [{"name": "tip", "body": "beam", "point": [1.0, 0.0, 0.0]}]}


def free_beam(method: str, history: str, effects=FREE_EFFECTS) -> dict:
    """The spatial beam, free: a tip force (inertial) and a tip torque (body frame)."""
    beam = {"name": "beam", "kind": "flexible", "body_file": SPATIAL_BODY.name}
    loads = [{"name": "push", "body": "beam", "point": [1.0, 0.0, 0.0], "direction": [0.0, 1.0, 1.0],
              "magnitude": PULSE},
             {"name": "twist", "kind": "torque", "body": "beam", "point": [1.0, 0.0, 0.0], "axis": [1.0, 0.0, 0.0],
              "frame": "body", "magnitude": PULSE}]
    return _spatial_scene(method, history, effects, [beam], loads)


def stiffened_beam(method: str, history: str) -> dict:
    """The free beam with geometric stiffening (its file's load cases at both ends)."""
    return free_beam(method, history, FREE_EFFECTS + ["geometric_stiffening"])


def jointed_beam(method: str, history: str) -> dict:
    """A rigid bus, the beam on a revolute at its face with a rotational spring and a stop (the solar
    wing's hinge), a point mass on a spherical joint at the beam's tip, sprung to the bus."""
    bodies = [{"name": "bus", "kind": "rigid", "mass": 10.0, "inertia": [1.0, 1.2, 1.4]},
              {"name": "beam", "kind": "flexible", "body_file": SPATIAL_BODY.name, "position": [0.5, 0.0, 0.0]},
              {"name": "ball", "kind": "point_mass", "mass": 0.1, "position": [1.5, 0.0, 0.0]}]
    hinge_j = {**HINGE, "body": "beam", "point": [0.0, 0.0, 0.0]}
    joints = [{"name": "hinge", "kind": "revolute", "i": {**HINGE, "body": "bus"}, "j": hinge_j},
              {"name": "ball joint", "kind": "spherical", "i": {"body": "beam", "point": [1.0, 0.0, 0.0]},
               "j": {"body": "ball"}}]
    elements = [{"name": "spring", "kind": "rotational", "i": {**HINGE, "body": "bus"}, "j": hinge_j,
                 "stiffness": 10.0, "damping": 1.0},
                {"name": "latch", "kind": "stop", "i": {**HINGE, "body": "bus"}, "j": hinge_j, "stiffness": 1e3,
                 "damping": 10.0, "angle": 0.0, "side": -1},
                {"name": "tether", "kind": "translational", "i": {"body": "bus", "point": [0.5, 0.0, 0.5]},
                 "j": {"body": "ball"}, "stiffness": 100.0, "damping": 0.1, "length": float(np.hypot(1.0, 0.5))}]
    loads = [{"name": "push", "body": "bus", "direction": [0.0, 0.0, 10.0], "frame": "body", "magnitude": PULSE}]
    return _spatial_scene(method, history, FREE_EFFECTS, bodies, loads, joints, elements)


# (scene, method, history) of the spatial loop (stepper.scene.spatial_parse): every method free, the
# stiffened path, and the jointed scene (the IBS histories' kernels are the planar runs')
SPATIAL_RUNS = [(free_beam, "linear", "auto"), (free_beam, "ffr", "auto"), (free_beam, "ffr-reduced", "auto"),
                (free_beam, "ibs", "auto"), (free_beam, "ibs-reduced", "auto"),
                (free_beam, "ibs-reduced", "partitioned"), (stiffened_beam, "ibs-reduced", "auto"),
                (jointed_beam, "ffr", "auto"), (jointed_beam, "ibs-reduced", "auto")]


def marker() -> Path | None:
    """The file that says the kernels of these sources are compiled (None: numba is off)."""
    from stepper.runtime import compiled

    if not compiled.ENABLED:
        return None
    import numba

    return Path(numba.config.CACHE_DIR) / f"warm-{compiled.SOURCES_DIGEST}-numba{numba.__version__}"


def warm_up(log=lambda m: print(m, file=sys.stderr, flush=True)) -> float:
    """Compile (or load) every kernel a run uses; the wall time it took (s)."""
    from fibs.examples import EXAMPLES
    from stepper.io.body_file import read_body
    from stepper.solve.newmark import Newmark
    from stepper.simulate import simulate

    from stepper.scene.parse import build, parse_scene

    t0 = time.perf_counter()
    total = len(RUNS) + len(SPATIAL_RUNS)

    def progress(i, what, method, history):
        label = method + ("" if history == "auto" else f" ({history})")
        log(f"fibs: compiling the stepper's kernels, once per version of stepper/ (about two minutes of CPU): "
            f"{i}/{total} {what} {label}, {time.perf_counter() - t0:.0f} s so far")

    body = read_body(BODY)
    try:
        for i, (example, method, history) in enumerate(RUNS, 1):
            progress(i, example, method, history)
            ex = EXAMPLES[example].build(body, method, DT, STEPS * DT, history=history)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # the linear model's stretch, a stored IRF's make: not the point
                simulate(ex.problem, Newmark(DT), STEPS * DT, ex.sensors, method, show_progress=False)
    finally:
        body.close()
    for i, (make, method, history) in enumerate(SPATIAL_RUNS, len(RUNS) + 1):
        progress(i, f"spatial {make.__name__.replace('_', ' ')}", method, history)
        scene = parse_scene(make(method, history), SPATIAL_BODY.parent / "warm-up.toml")
        problem, sensors = build(scene)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            simulate(problem, scene.newmark, STEPS * DT, sensors, method, show_progress=False)
    return time.perf_counter() - t0


def compile_bytecode() -> None:
    """The project's modules compiled to bytecode (__pycache__), those already current left alone."""
    import compileall

    for package in PACKAGES:
        compileall.compile_dir(ROOT / package, quiet=1)


def main() -> int:
    compile_bytecode()
    done = marker()
    if done is None:
        print("fibs: numba is off (FIBS_NO_JIT or not installed): nothing to compile", file=sys.stderr)
        return 0
    if done.exists():
        return 0
    wall = warm_up()
    done.parent.mkdir(parents=True, exist_ok=True)
    done.write_text(f"{wall:.1f} s\n")
    print(f"fibs: the stepper's kernels are compiled ({wall:.0f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
