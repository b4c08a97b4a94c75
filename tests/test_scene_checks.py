"""Issue 13's scene reproducers: each bad scene stops before any step with one SceneError
that names the file, the key and the fix (no traceback from numpy, no silent acceptance)."""
import tomllib
from pathlib import Path

import numpy as np
import pytest

from stepper.scene import SceneError, build, load_scene, parse_scene
from stepper.simulate import simulate

BLOCK = {"name": "block", "kind": "rigid", "mass": 1.0, "inertia": 0.1, "centre": [0.5, 0.0]}
PIN = {"name": "pin", "kind": "revolute", "a": {"body": "block"}, "ground": [0.0, 0.0]}
STEP = {"kind": "step", "value": 1.0}


def scene(**parts):
    raw = {"solver": {"dt": 1e-3, "duration": 0.01}, "bodies": [dict(BLOCK)]}
    for key, value in parts.items():
        if key == "solver":
            raw["solver"].update(value)
        else:
            raw[key] = value
    return raw


def refused(raw, key, *words, build_it=False):
    """The scene is refused with a message naming the file, ``key`` and a fix."""
    with pytest.raises(SceneError) as info:
        s = parse_scene(raw, "/scenes/bad.toml")
        if build_it:
            build(s)
    message = str(info.value)
    assert message.startswith("/scenes/bad.toml: key ") and f"'{key}'" in message and "Fix:" in message, message
    for w in words:
        assert w in message, (w, message)
    return message


def test_a_valid_scene_still_runs():
    """The control case: the checks below do not refuse a good scene with a joint and a load."""
    raw = scene(joints=[PIN], loads=[{"name": "f", "body": "block", "point": [1.0, 0.0], "magnitude": STEP}])
    problem, sensors = build(parse_scene(raw, "ok.toml"))
    out = simulate(problem, parse_scene(raw, "ok.toml").newmark, 0.01, sensors, show_progress=False)
    assert out.complete and out.stats["steps"] == 10


@pytest.mark.parametrize("solver,key", [({"newton_max_iterations": 0}, "solver.newton_max_iterations"),
                                        ({"newton_tolerance": 0.0}, "solver.newton_tolerance"),
                                        ({"reduce": 0}, "solver.reduce"),
                                        ({"dt": 0.0}, "solver.dt")])
def test_solver_ranges(solver, key):
    refused(scene(solver=solver), key)


@pytest.mark.parametrize("centre", [[0.0, 0.0], [0.5, 0.0]])
def test_zero_inertia_on_a_revolute_is_refused_before_the_run(centre):
    """Zero centroidal inertia: the 3 x 3 mass matrix has rank 2 whatever the centre."""
    raw = scene(joints=[PIN])
    raw["bodies"][0].update(inertia=0.0, centre=centre)
    refused(raw, "bodies[0].inertia", "point_mass")


def test_a_singular_mass_matrix_is_found_through_the_problem():
    """The preflight check itself (here fed a body whose inertia bypassed the scene checks)."""
    s = parse_scene(scene(joints=[PIN]), "/scenes/bad.toml")
    s.bodies[0]["inertia"] = 0.0
    with pytest.raises(SceneError, match="bodies\\[0\\]'.*not positive definite.*Fix:"):
        build(s)


def test_the_same_revolute_twice_is_refused():
    refused(scene(joints=[PIN, {**PIN, "name": "pin2"}]), "joints[1]", "rank 2", build_it=True)


def test_two_angle_drivers_on_one_body_are_refused():
    drive = {"name": "d1", "kind": "angle_driver", "body": "block", "function": {"kind": "ramp", "value": 1.0, "end": 1.0}}
    refused(scene(joints=[drive, {**drive, "name": "d2"}]), "joints[1]", "redundant", build_it=True)


def test_torque_on_a_point_mass_is_refused():
    raw = scene(loads=[{"name": "m", "kind": "torque", "body": "p", "magnitude": STEP}])
    raw["bodies"] = [{"name": "p", "kind": "point_mass", "mass": 1.0}]
    refused(raw, "loads[0].kind", "point mass")


@pytest.mark.parametrize("part,key", [
    ({"joints": [{"name": "w", "kind": "weld", "a": {"body": "p"}, "b": {"body": "block"}}]}, "joints[0].a.point"),
    ({"joints": [{"name": "d", "kind": "angle_driver", "body": "p", "function": STEP}]}, "joints[0].body"),
    ({"loads": [{"name": "f", "body": "p", "point": [1.0, 0.0], "magnitude": STEP}]}, "loads[0].point"),
    ({"sensors": [{"name": "s", "body": "p", "point": [0.0, 1.0]}]}, "sensors[0].point"),
    ({"initial": {"independent_velocities": ["p.angular_velocity"]}}, "initial.independent_velocities"),
])
def test_what_a_point_mass_does_not_have(part, key):
    raw = scene(**part)
    raw["bodies"].append({"name": "p", "kind": "point_mass", "mass": 1.0})
    refused(raw, key)


def test_sine_beyond_nyquist_or_overflowing_is_refused():
    sine = {"kind": "sine", "amplitude": 1.0, "frequency": 1e300}
    refused(scene(loads=[{"name": "f", "body": "block", "magnitude": sine}]), "loads[0].magnitude.frequency", "Nyquist")
    huge = {"kind": "sine", "amplitude": 1e305, "frequency": 400.0}
    refused(scene(loads=[{"name": "f", "body": "block", "magnitude": huge}]), "loads[0].magnitude", "not finite")


def test_function_kind_that_is_not_a_string():
    refused(scene(loads=[{"name": "f", "body": "block", "magnitude": {"kind": ["step"], "value": 1.0}}]),
            "loads[0].magnitude.kind", "['step']")


def test_directory_and_non_utf8_scene_files(tmp_path):
    folder = tmp_path / "DIR.toml"
    folder.mkdir()
    with pytest.raises(SceneError, match=f"{folder}: key 'file': is a directory.*Fix:"):
        load_scene(folder)
    latin = tmp_path / "latin.toml"
    latin.write_bytes('name = "Müller"\n'.encode("latin-1"))
    with pytest.raises(SceneError, match=f"{latin}: key 'file': is not UTF-8.*Fix:"):
        load_scene(latin)


DAMPED = {"name": "beam", "kind": "flexible", "body_file": "b.h5"}


@pytest.mark.parametrize("damping,key", [({"kind": "rayleigh", "alpha": -1.0}, "bodies[1].damping.alpha"),
                                         ({"kind": "modal", "ratio": 1.0}, "bodies[1].damping.ratio"),
                                         ({"kind": "modal", "alpha": 1.0}, "bodies[1].damping.alpha")])
def test_negative_or_inapplicable_damping(damping, key):
    raw = scene()
    raw["bodies"].append({**DAMPED, "damping": damping})
    refused(raw, key)


ROD = {"length": 1.0, "radius": 5e-3, "E": 70e9, "rho": 2780.0}


@pytest.mark.parametrize("change,key", [({"nu": 2.0}, "nu"), ({"nu": -1.0}, "nu"), ({"length": 1e-9}, "length"),
                                        ({"length": float("nan")}, "length"), ({"length": -1.0}, "length"),
                                        ({"model": "shell"}, "model"), ({"reference_conditions": "free"},
                                                                        "reference_conditions"),
                                        ({"elements": 0}, "elements"), ({"basis": "bezier"}, "basis"),
                                        ({"static_correction": True}, "static_correction")])
def test_generator_input_ranges(change, key):
    raw = scene()
    raw["bodies"].append({"name": "rod", "kind": "flexible", "generate": {**ROD, **change}})
    refused(raw, f"bodies[1].generate.{key}")


def test_clamped_rod_with_more_stations_than_nodes():
    raw = scene(solver={"method": "ffr-reduced", "reduce": 5})
    raw["bodies"].append({"name": "rod", "kind": "flexible",
                          "generate": {**ROD, "elements": 2, "reference_conditions": "clamped"}})
    refused(raw, "solver.reduce", "3 nodes")


@pytest.mark.parametrize("basis,reduce,words", [("lagrange", 1, "at least 2 stations"), ("hermite", 4, "3 nodes"),
                                                ("modal", 7, "1 <= modes <= 6")])
def test_reduction_size_per_basis(basis, reduce, words):
    """solver.reduce counts stations (lagrange, hermite) or modes (modal): each basis its own range."""
    raw = scene(solver={"method": "ffr-reduced", "reduce": reduce})
    raw["bodies"].append({"name": "rod", "kind": "flexible", "generate": {**ROD, "elements": 2, "basis": basis}})
    refused(raw, "solver.reduce", words)
    raw["solver"]["reduce"] = 1 if basis == "modal" else 2
    assert parse_scene(raw, "ok.toml", open_bodies=False).solver["reduce"] == raw["solver"]["reduce"]


@pytest.mark.parametrize("part,key", [
    ({"loads": [{"name": "f", "body": "block", "direction": [0.0, 0.0], "magnitude": STEP}]}, "loads[0].direction"),
    ({"joints": [{"name": "s", "kind": "slider", "a": {"body": "block"}, "direction": [0.0, 0.0]}]},
     "joints[0].direction"),
    ({"sensors": [{"name": "s", "body": "block", "chord": [[0.0, 0.0], [0.0, 0.0]]}]}, "sensors[0].chord"),
    ({"sensors": [{"name": "s", "body": "block"}, {"name": "s", "body": "block"}]}, "sensors"),
    ({"loads": [{"name": "f", "kind": "torque", "body": "block", "point": [1.0, 0.0], "magnitude": STEP}]},
     "loads[0].point"),
    ({"joints": [{**PIN, "b": {"body": "block"}}]}, "joints[0]"),
])
def test_degenerate_directions_names_and_keys(part, key):
    refused(scene(**part), key)


def test_keys_that_do_not_apply_to_the_kind():
    raw = scene()
    raw["bodies"][0]["body_file"] = "x.h5"
    refused(raw, "bodies[0].body_file", "does not apply to kind 'rigid'")


def test_sizes_that_cannot_fit_are_refused_with_the_number(monkeypatch):
    import stepper.resources as resources

    monkeypatch.setattr(resources, "available_bytes", lambda meminfo=None: 8 * 2**30)
    message = refused(scene(solver={"dt": 1e-12, "duration": 1e9}), "solver.duration", "EB of memory", "8.59 GB")
    assert "recorded time series" in message


def test_memory_estimate_of_the_ibs_history():
    from stepper.resources import irf_history_bytes, too_big

    assert irf_history_bytes(123, 123, 8000) == 123 * 123 * 8000 * 8
    assert too_big(10, available=20) is None
    assert "1.21 GB" in too_big(irf_history_bytes(123, 123, 10000), available=10**9)


def test_minimal_toml_round_trip(tmp_path):
    """load_scene and parse_scene agree (the file path only labels messages)."""
    text = '[solver]\ndt = 1e-3\nduration = 0.01\n[[bodies]]\nname = "b"\nkind = "point_mass"\nmass = 2.0\n'
    path = tmp_path / "pm.toml"
    path.write_text(text)
    a, b = load_scene(path), parse_scene(tomllib.loads(text), path)
    assert a.bodies == b.bodies and a.solver == b.solver and np.isclose(a.bodies[0]["mass"], 2.0)


STORED = Path(__file__).parent.parent / "data" / "bodies" / "coupler-8el-k5.h5"  # k = 5, reduced IRFs


def stored_body_scene(**solver):
    raw = scene(solver={"method": "ibs-reduced", "dt": 1e-4, "duration": 0.01, **solver})
    raw["bodies"] = [{"name": "coupler", "kind": "flexible", "body_file": str(STORED)}]
    return raw


def test_solver_reduce_is_not_ignored_with_a_body_file():
    refused(stored_body_scene(reduce=4), "solver.reduce", "k = 5")
    s = parse_scene(stored_body_scene(), "ok.toml")  # left out: the file's k
    assert s.solver["reduce"] == 5
    assert parse_scene(stored_body_scene(reduce=5), "ok.toml").solver["reduce"] == 5


def test_the_ibs_history_that_cannot_fit_is_refused(monkeypatch):
    import stepper.resources as resources

    monkeypatch.setattr(resources, "available_bytes", lambda meminfo=None: 70_000)  # the recorder (66 kB) fits
    message = refused(stored_body_scene(history="partitioned"), "solver.duration", "IBS history of bodies[0]",
                      "7 x 7 IRFs")
    records = resources.recorder_bytes(100, 1, 0, 0)
    assert f"{(records + 7 * 7 * 100 * 8) / 1000:.3g} kB" in message  # the records and the history


def test_generator_inputs_are_checked_by_the_generator_itself():
    """Python callers of irf_gen get the same limits as scenes (stepper.limits), before DOLFINx."""
    from irf_gen.beam_model import planar_beam_model

    for kwargs, key in (({"nu": -1.0}, "nu"), ({"length": 1e-9}, "length"), ({"E": 0.0}, "E")):
        args = {"length": 1.0, "radius": 5e-3, "E": 70e9, "rho": 2780.0, "nu": 0.3, **kwargs}
        with pytest.raises(ValueError, match=f"rod {key} is .*Fix:"):
            planar_beam_model(args["length"], args["radius"], args["E"], args["rho"], args["nu"], 4)


@pytest.mark.dolfinx
def test_the_reduction_refuses_more_stations_than_nodes():
    import dataclasses

    from fibs.presets import PAPER_COUPLER, build_fe_model
    from irf_gen.held import hold
    from irf_gen.reduction import reduction

    model = build_fe_model(dataclasses.replace(PAPER_COUPLER, elements=2, reference_conditions="clamped"))
    with pytest.raises(ValueError, match="more stations than the model's 3 nodes"):
        reduction(hold(model, "clamped"), 5)
    assert reduction(hold(model, "clamped"), 3).T.shape == (9, 3)


def test_a_singular_newton_matrix_during_the_run_is_a_newton_failure(monkeypatch):
    """A singular matrix in the compiled step loop raises numpy's LinAlgError; from a step it
    becomes a NewtonFailure with the step: the steps done are kept and the run is marked
    incomplete (what the CLI reports in one line)."""
    import stepper.integrator as integrator
    from stepper.bordered_newton import bordered_solve, bordered_work
    from stepper.integrator import NewtonFailure
    from stepper.tables import BI_COLUMNS, BORDER, SIZE

    BI = np.zeros((1, BI_COLUMNS), dtype=np.int64)
    BI[0, SIZE] = BI[0, BORDER] = 3  # a rigid body whose frame block is singular
    with pytest.raises(np.linalg.LinAlgError):
        bordered_solve(BI, np.zeros(1), np.ones(3), [np.zeros((3, 3))], [np.zeros((3, 0))], [np.zeros((0, 3))],
                       np.zeros((0, 3)), 1.0, bordered_work(BI, 0), np.empty(3), np.empty(3))
    s = parse_scene(scene(), "ok.toml")
    problem, sensors = build(s)
    advance = integrator.advance

    def failing(*args):  # the third step's solve fails
        last, counters = args[16], args[18]
        advance(*args[:16], min(last, 3), *args[17:])
        if counters[0] == 2:
            raise np.linalg.LinAlgError("Singular matrix")

    monkeypatch.setattr(integrator, "advance", failing)
    out = simulate(problem, s.newmark, 0.01, sensors, show_progress=False, raise_on_failure=False)
    assert not out.complete and "singular at step" in out.error and "Fix:" in out.error
    assert out.stats["failed_step"] == 3 and out.recorder.arrays()["time"].size == 3
    with pytest.raises(NewtonFailure, match="singular"):
        simulate(problem, s.newmark, 0.01, sensors, show_progress=False)


@pytest.mark.parametrize("method, beta, gamma, key, words", [
    ("ffr", 1.5, 0.5, "beta", "above 1"),
    ("ffr", 0.1, 0.5, "beta", "not unconditionally stable"),
    ("ffr", 0.5, 1.2, "gamma", "above 1"),
    ("ibs", 0.31, 0.6, "beta", "IBS convolves IRFs")])
def test_scenes_and_presets_refuse_the_same_newmark_parameters(capsys, method, beta, gamma, key, words):
    """One rule for both: a scene's solver table and `fibs run PRESET --beta --gamma`."""
    from fibs.cli import main

    refused(scene(solver={"method": method, "beta": beta, "gamma": gamma}), f"solver.{key}", words)
    assert main(["run", "paper-beam", "--method", method, "--beta", str(beta), "--gamma", str(gamma),
                 "--out", "/nonexistent/r.h5"]) == 2
    err = capsys.readouterr().err
    assert f"argument --{key}: {key} " in err and words in err and "Fix:" in err, err
