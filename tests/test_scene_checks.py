"""Issue 13's and issue 26's scene reproducers: each bad scene stops before any step with one
SceneError that names the file, the key and the fix (no traceback from numpy, no silent
acceptance); a scene that runs other than its author may think gets one SceneWarning so."""
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest

from stepper.scene.parse import SceneError, build, load_scene, parse_scene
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
                                        ({"newton_relative": -1e-15}, "solver.newton_relative"),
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
    with pytest.raises(SceneError, match=f"{folder}: is a directory.*Fix:"):
        load_scene(folder)
    latin = tmp_path / "latin.toml"
    latin.write_bytes('name = "Müller"\n'.encode("latin-1"))
    with pytest.raises(SceneError, match=f"{latin}: is not UTF-8.*Fix:"):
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
    import stepper.runtime.resources as resources

    monkeypatch.setattr(resources, "available_bytes", lambda meminfo=None: 8 * 2**30)
    message = refused(scene(solver={"dt": 1e-12, "duration": 1e9}), "solver.duration", "EB of memory", "8.59 GB")
    assert "recorded time series" in message


def test_memory_estimate_of_the_ibs_history():
    from stepper.runtime.resources import irf_history_bytes, too_big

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
    import stepper.runtime.resources as resources

    monkeypatch.setattr(resources, "available_bytes", lambda meminfo=None: 70_000)  # the recorder (66 kB) fits
    message = refused(stored_body_scene(history="partitioned"), "solver.duration", "IBS history of bodies[0]",
                      "7 x 7 IRFs")
    records = resources.recorder_bytes(100, 1, 0, 0)
    assert f"{(records + 7 * 7 * 100 * 8) / 1000:.3g} kB" in message  # the records and the history


def test_generator_inputs_are_checked_by_the_generator_itself():
    """Python callers of irf_gen get the same limits as scenes (stepper.runtime.limits), before DOLFINx."""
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
    import stepper.solve.integrator as integrator
    from stepper.solve.bordered_newton import bordered_solve, bordered_work_size
    from stepper.solve.integrator import NewtonFailure
    from stepper.model.tables import BI_COLUMNS, BORDER, SIZE

    BI = np.zeros((1, BI_COLUMNS), dtype=np.int64)
    BI[0, SIZE] = BI[0, BORDER] = 3  # a rigid body whose frame block is singular
    with pytest.raises(np.linalg.LinAlgError):
        bordered_solve(BI, np.zeros(1), np.ones(3), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), 1.0,
                       np.zeros(bordered_work_size(BI, 0)), np.empty(3), np.empty(3))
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
    value = beta if key == "beta" else gamma
    assert f"argument --{key}: is {value:g}" in err and words in err and err.count("Fix:") == 1, err


# --- issue 26: what was accepted without a word -------------------------------------------
SCENES = Path(__file__).parent.parent / "data" / "scenes"


def warned(raw, key, *words, build_it=False):
    """The scene loads, with a SceneWarning naming the file, ``key`` and a fix (one line)."""
    from stepper.scene.schema import SceneWarning

    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        s = parse_scene(raw, "/scenes/w.toml", open_bodies=False)
        if build_it:
            build(s)
    messages = [str(w.message) for w in record if issubclass(w.category, SceneWarning)]
    hits = [m for m in messages if m.startswith(f"/scenes/w.toml: key '{key}': ")]
    assert len(hits) == 1 and hits[0].count("Fix: ") == 1 and "\n" not in hits[0], messages
    for w in words:
        assert w in hits[0], (w, hits[0])
    return hits[0]


def quiet(raw, build_it=True):
    """The scene loads (and builds) without any SceneWarning."""
    from stepper.scene.schema import SceneWarning

    with warnings.catch_warnings():
        warnings.simplefilter("error", SceneWarning)
        s = parse_scene(raw, "/scenes/ok.toml", open_bodies=False)
        return build(s) if build_it else s


def hub_with_torque(magnitude, dt=1e-3, duration=4.0):
    raw = tomllib.loads((SCENES / "hub-appendage.toml").read_text())
    raw["loads"][0]["magnitude"] = magnitude
    raw["solver"].update(dt=dt, duration=duration)
    return raw


def test_a_pulse_between_two_steps_is_refused_with_the_dt_it_needs():
    """The issue's hub-appendage: a triangle torque rising over 2e-4 s, sampled every 1e-3 s,
    is zero at every step (the run moved nothing): refused, naming the load and the dt."""
    lost = {"kind": "triangle", "peak": 2.0, "rise": 2e-4}
    refused(hub_with_torque(lost), "loads[0].magnitude", "load 'motor'", "0 to 0.0004 s", "dt = 0.001 s",
            "never apply it", "solver.dt <= 4e-05 s")
    spike = {"kind": "table", "times": [0.0, 0.0101, 0.0102, 0.0103, 1.0], "values": [0.0, 0.0, 5.0, 0.0, 0.0]}
    refused(hub_with_torque(spike), "loads[0].magnitude", "0.0101 to 0.0103 s")  # a table's spike too
    drive = {"name": "d", "kind": "angle_driver", "body": "block",
             "function": {"kind": "half_sine", "peak": 1.0, "duration": 5e-4, "start": 2e-3}}
    refused(scene(joints=[drive]), "joints[0].function", "driver 'd'", "solver.dt <= 5e-05 s")


def test_the_dt_the_message_asks_for_delivers_the_pulse():
    """Independent check of that dt: a free rigid block under the same torque pulse, started
    off the step grid, spins up by the pulse's impulse over the inertia (2 x 2e-4 / 0.1 N m s /
    kg m^2 = 4e-3 rad/s) to the trapezoidal rule's 1 % at 10 steps over the pulse."""
    pulse = {"kind": "triangle", "peak": 2.0, "rise": 2e-4, "start": 3e-5}
    raw = scene(solver={"dt": 4e-5, "duration": 1e-3}, loads=[{"name": "motor", "kind": "torque", "body": "block",
                                                              "magnitude": pulse}])
    problem, sensors = quiet(raw)
    out = simulate(problem, parse_scene(raw, "ok.toml").newmark, 1e-3, sensors, show_progress=False)
    assert out.recorder.angle("block")["angular_velocity"][-1] == pytest.approx(4e-3, rel=1e-2)


def test_coarse_ramps_and_pulses_outside_the_run_are_said():
    coarse = {"kind": "half_sine", "peak": 2.0, "duration": 4e-3}  # 4 steps
    warned(hub_with_torque(coarse), "loads[0].magnitude", "4 time steps", "solver.dt <= 0.0004 s")
    late = {"kind": "triangle", "peak": 2.0, "rise": 0.1, "start": 5.0}
    warned(hub_with_torque(late), "loads[0].magnitude", "outside the run (0 to 4 s)")
    jump = {"kind": "ramp", "value": 2.0, "start": 0.1, "end": 0.1005}
    warned(hub_with_torque(jump), "loads[0].magnitude", "shorter than a time step", "as a jump")
    spin = {"name": "d", "kind": "angle_driver", "body": "block", "function": {"kind": "spin_up", "rate": 1.0,
                                                                               "time": 5e-4}}
    warned(scene(joints=[spin]), "joints[0].function", "spin_up over 0 to 0.0005 s", "as a jump")
    quiet(hub_with_torque({"kind": "half_sine", "peak": 2.0, "duration": 0.5}), build_it=False)  # the scene's own


STORED_RADIUS = 3e-3  # the bundled coupler's section (data/bodies/README.md)


@pytest.mark.filterwarnings("ignore::stepper.io.body_file.BodyFileWarning")
@pytest.mark.parametrize("point,ok", [([0.15, 0.0], True), ([0.15, STORED_RADIUS], True), ([0.3, -STORED_RADIUS], True),
                                      ([0.15, 0.01], False), ([0.15, -1.0], False), ([0.31, 0.0], False)])
def test_points_off_a_beam_s_section_are_refused(point, ok):
    raw = stored_body_scene(method="ffr-reduced")
    raw["sensors"] = [{"name": "s", "body": "coupler", "point": point}]
    if ok:
        parse_scene(raw, "ok.toml")
    else:
        refused(raw, "sensors[0].point", "coupler", *(("radius 0.003 m", "|y| <= 0.003 m") if point[0] <= 0.3 else
                                                      ("length 0.3 m",)))


def rigid_slider_crank(**coupler):
    """The paper's slider-crank with its coupler rigid (the rod's mass and inertia)."""
    raw = tomllib.loads((SCENES / "paper-slider-crank.toml").read_text())
    m = 7870.0 * np.pi * 3e-3**2 * 0.3
    raw["bodies"][1] = {"name": "coupler", "kind": "rigid", "mass": m, "inertia": m * 0.3**2 / 12,
                        "centre": [0.15, 0.0], "position": [0.15, 0.0], **coupler}
    raw.pop("effects")
    raw["solver"].update(method="ffr", duration=0.01)
    return raw


def test_dependent_initial_velocities_that_are_replaced_are_said():
    """At the dead centre the joints give the coupler -r/l times the crank's rate (-0.15/0.3 x
    25 = -12.5 rad/s) and its end A the crank tip's speed r omega = 3.75 m/s: a given value the
    run replaces by them is said, with what replaces it; the run starts from them either way."""
    warned(rigid_slider_crank(angular_velocity=1e4), "bodies[1].angular_velocity", "is 10000 rad/s",
           "crank.angular_velocity", "at -12.5 rad/s instead", build_it=True)
    warned(rigid_slider_crank(velocity=[1.0, 1.0]), "bodies[1].velocity", "is [1, 1] m/s", "at [0, 3.75] m/s",
           build_it=True)
    quiet(rigid_slider_crank(angular_velocity=-12.5, velocity=[0.0, 3.75]))  # consistent: nothing to say
    runs = []
    for raw in (rigid_slider_crank(), rigid_slider_crank(angular_velocity=1e4)):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            s = parse_scene(raw, "ok.toml")
            problem, sensors = build(s)
            runs.append(simulate(problem, s.newmark, 0.01, sensors, show_progress=False).recorder)
    assert np.array_equal(runs[0].angle("coupler")["angular_velocity"], runs[1].angle("coupler")["angular_velocity"])


@pytest.mark.parametrize("effects", [None, ["gravity"], []])
def test_gravity_is_checked_whether_simulated_or_not(effects):
    raw = scene(gravity=[1e300, -1e300], **({} if effects is None else {"effects": effects}))
    refused(raw, "gravity", "1e+12", "neutron star")


def test_inputs_of_an_effect_left_out_are_said():
    warned(scene(gravity=[0.0, -9.81], effects=[]), "gravity", "leave out 'gravity'", "add 'gravity' to effects")
    raw = scene(effects=["floating_frame", "elasticity"])
    raw["bodies"].append({**DAMPED, "damping": {"kind": "modal", "ratio": 0.02}})
    warned(raw, "bodies[1].damping", "simulated undamped", "add 'damping' to effects")
    quiet(scene(gravity=[0.0, -9.81]))  # the default effects simulate it


@pytest.mark.parametrize("name", ["", "  ", "a/b"])
def test_names_that_name_nothing_are_refused(name):
    raw = scene(sensors=[{"name": "s", "body": name}])
    raw["bodies"][0]["name"] = name
    refused(raw, "bodies[0].name", repr(name))


def test_a_body_name_with_a_dot_takes_independent_velocities():
    raw = scene(joints=[{**PIN, "a": {"body": "block.1"}}], initial={"independent_velocities":
                                                                    ["block.1.angular_velocity"]})
    raw["bodies"][0]["name"] = "block.1"
    assert parse_scene(raw, "ok.toml").independent == (("block.1", 2),)


def test_wording_of_the_schema_and_of_file_errors(tmp_path):
    message = refused(scene(solver={"newton_max_iterations": 1.5}), "solver.newton_max_iterations", "not an integer")
    assert "a integer" not in message
    bom = tmp_path / "bom.toml"
    bom.write_bytes(b"\xef\xbb\xbf" + '[solver]\ndt = 1e-3\nduration = 0.01\n[[bodies]]\nname = "b"\nkind = '
                    '"point_mass"\nmass = 2.0\n'.encode())
    assert load_scene(bom).bodies[0]["name"] == "b"  # a byte-order mark carries no content
    bad = tmp_path / "bad.toml"
    bad.write_text("[solver\n")
    with pytest.raises(SceneError) as info:
        load_scene(bad)
    assert str(info.value).startswith(f"{bad}: is not valid TOML (")  # the file's problem names no key


def test_a_bad_body_file_gives_one_fix(tmp_path):
    raw = stored_body_scene()
    raw["bodies"][0]["body_file"] = str(tmp_path / "missing.h5")
    message = refused(raw, "bodies[0].body_file", "missing.h5: file: does not exist")
    assert message.count("Fix:") == 1


def test_generation_inputs_out_of_physical_range_are_refused_before_generating():
    """rho = 1e-308 gave a body file of NaNs, cached, and then an error blaming that file."""
    for change, key, words in (({"rho": 1e-308}, "rho", ("kg/m^3", "aerogels")), ({"E": 1e300}, "E", ("Pa",)),
                               ({"radius": 1e-150}, "radius", ("1e-08",)), ({"length": 1e7}, "length", ("1e+06",))):
        raw = scene()
        raw["bodies"].append({"name": "rod", "kind": "flexible", "generate": {**ROD, **change}})
        refused(raw, f"bodies[1].generate.{key}", *words)
