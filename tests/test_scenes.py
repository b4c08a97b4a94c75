"""Scene files: the paper presets as scenes, what each effect switch changes, bad input."""
import copy
import re
import shutil
import tomllib
import warnings
from pathlib import Path

import h5py
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fibs.cli import main as fibs_main
from fibs.examples import paper_beam
from stepper.io.body_file import BodyFileError
from stepper.io.h5io import seal
from fibs.metrics import r_squared
from stepper.solve.integrator import NewtonSettings
from stepper.solve.newmark import Newmark
from stepper.scene.parse import SceneError, build, load_scene, parse_scene
from stepper.simulate import simulate

pytestmark = pytest.mark.dolfinx
SCENES = Path(__file__).parent.parent / "data" / "scenes"
ROD = {"model": "beam", "length": 1.0, "radius": 5e-3, "E": 70e9, "rho": 2780.0, "nu": 0.33, "elements": 11,
       "shear": "euler-bernoulli", "reference_conditions": "pinned-roller"}


@pytest.fixture(scope="module", autouse=True)
def cache(tmp_path_factory):
    """Generated body files go to a private cache."""
    mp = pytest.MonkeyPatch()
    mp.setenv("FIBS_CACHE", str(tmp_path_factory.mktemp("cache")))
    yield
    mp.undo()


def generator(spec, dt, duration, reduce_k, full_irf, damping, measured=None):
    from fibs.presets import generated_body

    return generated_body(spec, dt, duration, reduce_k, full_irf, damping, measured, log=lambda m: None)


def beam_scene(method="ffr", effects=None, duration=0.2, dt=1e-4, direction=(0.0, 1.0), generate=None,
               damping=None, extra=None):
    raw = {"solver": {"method": method, "dt": dt, "duration": duration},
           "bodies": [{"name": "beam", "kind": "flexible", "generate": dict(generate or ROD)}],
           "loads": [{"name": "pulse", "body": "beam", "point": [1.0, 0.0], "direction": list(direction),
                      "magnitude": {"kind": "triangle", "peak": 10.0, "rise": 0.01}}],
           "sensors": [{"name": "tip", "body": "beam", "point": [1.0, 0.0]}]}
    if effects is not None:
        raw["effects"] = list(effects)
    if damping:
        raw["bodies"][0]["damping"] = damping
    for key, value in (extra or {}).items():
        raw[key] = value
    return raw


def run_raw(raw, path="scene.toml"):
    scene = parse_scene(copy.deepcopy(raw), path, generator)
    problem, sensors = build(scene)
    return simulate(problem, scene.newmark, scene.solver["duration"], sensors, scene.solver["method"],
                    newton=scene.newton, show_progress=False, configuration_times=(0.0,))


def tip(out, key="position"):
    return out.recorder.point("tip")[key]


ALL = ["floating_frame", "elasticity", "centrifugal", "coriolis"]


# --- the paper's examples as scenes ------------------------------------------------------

def test_paper_beam_scene_equals_preset(tmp_path):
    scene = load_scene(SCENES / "paper-beam.toml", generator, {"method": "ffr", "duration": 0.05})
    problem, sensors = build(scene)
    a = simulate(problem, scene.newmark, 0.05, sensors, show_progress=False)
    from fibs.presets import cached_body

    ex = paper_beam(cached_body("paper-beam", 1e-4, 0.05, None, False, log=lambda m: None), "ffr", 1e-4, 0.05)
    b = simulate(ex.problem, Newmark(1e-4), 0.05, ex.sensors, show_progress=False)
    assert np.array_equal(a.recorder.point("tip")["velocity"], b.recorder.point("tip")["velocity"])


def test_slider_crank_scene_runs_with_ibs_equal_to_ffr():
    ffr = load_scene(SCENES / "paper-slider-crank.toml", generator, {"method": "ffr", "duration": 0.03})
    ibs = load_scene(SCENES / "paper-slider-crank.toml", generator, {"method": "ibs", "duration": 0.03})
    runs = []
    for scene in (ffr, ibs):
        problem, sensors = build(scene)
        runs.append(simulate(problem, scene.newmark, 0.03, sensors, show_progress=False))
    w = [r.recorder.angle("crank")["angular_velocity"] for r in runs]
    assert r_squared(w[0], w[1]) >= 0.999999


# --- effects -----------------------------------------------------------------------------

def test_without_floating_frame_the_body_is_the_linear_fe_model():
    """Eq. 28 twice: the linearised floating-frame coordinates and the nodal linear model
    are the same linear system, so Newmark gives the same tip path."""
    frozen = run_raw(beam_scene("ffr", ["elasticity"], duration=0.3))
    linear = run_raw(beam_scene("linear", ALL, duration=0.3))
    assert np.max(np.abs(tip(frozen) - tip(linear))) < 1e-9
    assert np.max(np.abs(tip(frozen)[:, 1])) > 0.05  # it moved: the comparison is not trivial


def test_without_rotation_centrifugal_and_coriolis_change_nothing():
    """An axial pulse does not turn the beam: theta_dot = 0, the terms vanish identically."""
    on = run_raw(beam_scene("ffr", ALL, direction=(1.0, 0.0)))
    off = run_raw(beam_scene("ffr", ["floating_frame", "elasticity"], direction=(1.0, 0.0)))
    # equal to the Newton tolerance: the iteration matrices differ, the equations do not
    assert np.max(np.abs(tip(on) - tip(off))) <= 10 * NewtonSettings().tolerance
    assert np.max(np.abs(on.recorder.angle("beam")["angular_velocity"])) == 0.0


def test_coriolis_and_centrifugal_matter_when_it_turns():
    full = run_raw(beam_scene("ffr", ALL))
    no_coriolis = run_raw(beam_scene("ffr", ["floating_frame", "elasticity", "centrifugal"]))
    diff = np.max(np.abs(tip(full, "velocity") - tip(no_coriolis, "velocity")))
    assert diff > 1e-6


def test_without_elasticity_the_irfs_are_never_read(tmp_path):
    """A body file whose IRFs are NaN still runs rigidly; the same file fails with elasticity,
    convolved (at the run's read) or (the default history) stood in for by their exact
    realization (up front: the scene checks read the lags the realization is checked on)."""
    convolved = {"solver": {"method": "ibs", "dt": 1e-4, "duration": 0.1, "history": "partitioned"}}
    scene = parse_scene(beam_scene("ibs", ALL, duration=0.1, extra=convolved), tmp_path / "s.toml", generator)
    good = scene.body_files["beam"].path
    bad = tmp_path / "nan-irf.h5"
    shutil.copy(good, bad)
    with h5py.File(bad, "r+") as f:
        f["irf/H"][0, 0, 5] = np.nan
    seal(bad)  # an intended edit: the IRF's content, not the file's checksum, is what is tested
    raw = beam_scene("ibs", ["floating_frame", "centrifugal", "coriolis"], duration=0.1)
    raw["bodies"][0] = {"name": "beam", "kind": "flexible", "body_file": str(bad)}
    rigid = run_raw(raw, tmp_path / "s.toml")
    # the same beam as a rigid body: mass and inertia from the formulas
    m = ROD["rho"] * np.pi * ROD["radius"] ** 2 * ROD["length"]
    I_cm = m * ROD["length"] ** 2 / 12 + ROD["rho"] * np.pi * ROD["radius"] ** 4 / 4 * ROD["length"]
    raw_rigid = copy.deepcopy(raw)
    raw_rigid["bodies"][0] = {"name": "beam", "kind": "rigid", "mass": m, "inertia": I_cm, "centre": [0.5, 0.0]}
    reference = run_raw(raw_rigid, tmp_path / "s.toml")
    assert np.max(np.abs(tip(rigid) - tip(reference))) < 1e-10
    for history in ("partitioned", "auto"):
        raw_flex = beam_scene("ibs", ALL, duration=0.1, extra={"solver": {**convolved["solver"], "history": history}})
        raw_flex["bodies"][0] = raw["bodies"][0]
        with pytest.raises(BodyFileError if history == "partitioned" else SceneError, match="NaN"):
            run_raw(raw_flex, tmp_path / "s.toml")


def test_the_default_history_stands_the_realization_in_only_for_the_irf_it_is(tmp_path):
    """history auto couples stored computed Newmark IRFs through their exact realization, after
    reading windows of them: the run is the FFT convolution's to round-off. A stored IRF that
    is not the realization's (its last lag 1e-5 of itself off, as another dt, damping or beta
    would leave it) is refused, naming the dataset and the history that convolves it as stored,
    which then runs: up front, by the scene checks. Measured and modal IRFs are convolved as they are."""
    from stepper.solve.coupling import plan

    convolved = {"solver": {"method": "ibs", "dt": 1e-4, "duration": 0.05, "history": "partitioned"}}
    good = parse_scene(beam_scene("ibs", ALL, duration=0.05, extra=convolved), tmp_path / "s.toml",
                       generator).body_files["beam"].path
    edited = tmp_path / "edited-irf.h5"
    shutil.copy(good, edited)
    with h5py.File(edited, "r+") as f:
        f["irf/H"][:, :, -1] *= 1 + 1e-5
    seal(edited)

    def run(file, history):
        raw = beam_scene("ibs", ALL, duration=0.05, extra={"solver": {**convolved["solver"], "history": history}})
        raw["bodies"][0] = {"name": "beam", "kind": "flexible", "body_file": str(file)}
        scene = parse_scene(copy.deepcopy(raw), tmp_path / "s.toml", generator)
        problem, sensors = build(scene)
        assert problem.coordinates[0].kind == ("recursive" if history == "auto" else history)
        return simulate(problem, scene.newmark, 0.05, sensors, "ibs", show_progress=False, configuration_times=(0.0,))

    auto, fft = tip(run(good, "auto"), "velocity"), tip(run(good, "partitioned"), "velocity")
    assert np.abs(auto - fft).max() <= 1e-9 * np.abs(fft).max()
    with pytest.raises(SceneError, match=r"solver.history.*dataset /irf/H: is not the exact Newmark realization.*"
                       "partitioned"):
        run(edited, "auto")
    run(edited, "partitioned")
    for source, made in (("measured", "newmark"), ("computed", "modal")):
        assert plan("ibs", "auto", source, made).history == "partitioned"


def test_gravity_switch():
    raw = {"gravity": [0.0, -9.81], "solver": {"method": "ffr", "dt": 1e-3, "duration": 0.5},
           "bodies": [{"name": "block", "kind": "rigid", "mass": 2.0, "inertia": 0.1}],
           "sensors": [{"name": "c", "body": "block"}]}
    falling = run_raw(raw)
    t = falling.recorder.arrays()["time"]
    y = falling.recorder.point("c")["position"][:, 1]
    assert np.allclose(y, -0.5 * 9.81 * t**2, rtol=0, atol=1e-10)  # Newmark is exact for constant g
    from stepper.scene.schema import SceneWarning

    with pytest.warns(SceneWarning, match="key 'gravity'.*leave out 'gravity'"):  # given, not simulated: said
        resting = run_raw({**raw, "effects": []})
    assert np.all(resting.recorder.point("c")["position"] == 0.0)


def test_damped_ibs_equals_damped_ffr():
    damping = {"kind": "rayleigh", "alpha": 2.0, "beta": 2e-5}
    ffr = run_raw(beam_scene("ffr", ALL + ["damping"], duration=0.2, damping=damping))
    ibs = run_raw(beam_scene("ibs", ALL + ["damping"], duration=0.2, damping=damping))
    for key in ("velocity", "acceleration"):
        assert r_squared(tip(ffr, key)[:, 1], tip(ibs, key)[:, 1]) >= 0.999999
    E = ffr.recorder.arrays()["total"][ffr.recorder.arrays()["time"] > 0.02 + 1e-9]
    undamped = run_raw(beam_scene("ffr", ALL, duration=0.2)).recorder.arrays()
    assert E[-1] < E[0] - 1e-6 and np.all(np.diff(E) < 1e-12)  # damping only removes energy
    assert abs(undamped["total"][-1] - undamped["total"][250]) < 1e-4 * undamped["total"][250]


def _spinning_cantilever(stiffening, rate):
    """A clamped rod turned at a constant rate about its root, flicked at the tip."""
    rod = {**ROD, "elements": 16, "reference_conditions": "clamped"}
    effects = ALL + (["geometric_stiffening"] if stiffening else [])
    raw = beam_scene("ffr", effects, duration=1.5, dt=5e-4, generate=rod)
    raw["bodies"][0]["angular_velocity"] = rate
    raw["joints"] = [{"name": "hub", "kind": "revolute", "a": {"body": "beam"}},
                     {"name": "spin", "kind": "angle_driver", "body": "beam",
                      "function": {"kind": "ramp", "value": rate * 10.0, "end": 10.0}}]
    raw["loads"][0]["frame"] = "body"
    raw["loads"][0]["magnitude"] = {"kind": "triangle", "peak": 0.5, "rise": 0.005}
    out = run_raw(raw)
    t = out.recorder.arrays()["time"]
    y = out.recorder.point("tip")["displacement"][:, 1]
    keep = t > 0.05
    t, y = t[keep], y[keep] - np.mean(y[keep])
    s = np.flatnonzero(np.sign(y[1:]) != np.sign(y[:-1]))
    crossings = t[s] - y[s] * (t[s + 1] - t[s]) / (y[s + 1] - y[s])
    return np.pi / np.mean(np.diff(crossings))  # rad/s


def test_geometric_stiffening_follows_southwell():
    """In-plane bending of a spinning cantilever: w^2 = w0^2 + (K - 1) W^2 with Southwell's
    K = 1.193 for the first mode; without the pre-stress w^2 = w0^2 - W^2."""
    c = np.sqrt(ROD["E"] * ROD["radius"] ** 2 / 4 / ROD["rho"])
    w0 = 1.8751041**2 * c / ROD["length"] ** 2
    W = 0.8 * w0
    assert _spinning_cantilever(True, W) == pytest.approx(w0 * np.sqrt(1 + 0.193 * 0.64), rel=0.02)
    assert _spinning_cantilever(False, W) == pytest.approx(w0 * np.sqrt(1 - 0.64), rel=0.02)


def test_noisy_measured_irfs_on_a_driven_hinge_stay_stable():
    """Hard case: a wing on a slewing hinge (frame motion prescribed) coupled through
    measured-style IRFs (30 dB SNR, 500 Hz anti-alias low-pass) stays stable and close to
    the computed-IRF run. (A free frame feeds the elastic acceleration back through the
    frame's inertia and is not stable with noisy IRFs: see the README.)"""
    rod = {**ROD, "elements": 20, "reference_conditions": "clamped"}
    runs = {}
    for source in ("computed", "measured"):
        raw = beam_scene("ibs-reduced", ALL, duration=2.0, dt=5e-4, generate=rod)
        raw["solver"].update(irf=source, reduce=6)
        raw["bodies"][0]["measured"] = {"snr_db": 30.0, "lowpass_hz": 500.0, "seed": 1}
        raw["joints"] = [{"name": "hub", "kind": "revolute", "a": {"body": "beam"}},
                         {"name": "slew", "kind": "angle_driver", "body": "beam",
                          "function": {"kind": "spin_up", "rate": 20.0, "time": 1.0}}]
        raw["loads"][0].update(frame="body", magnitude={"kind": "triangle", "peak": 0.5, "rise": 0.005})
        runs[source] = run_raw(raw)
    d = {s: runs[s].recorder.point("tip")["displacement"][:, 1] for s in runs}
    assert runs["measured"].complete and runs["measured"].stats["mean_iterations"] < 3
    r2 = r_squared(d["computed"], d["measured"])
    assert 0.995 <= r2 < 1 - 1e-6  # 3 % noise in the IRFs: close, and the measured ones were used


def test_spin_up_scenes_bounded_only_with_stiffening():
    """Kane, Ryan & Banerjee: bounded with geometric stiffening, runaway without."""
    def peak(name, duration):
        scene = load_scene(SCENES / name, generator, {"duration": duration})
        problem, sensors = build(scene)
        out = simulate(problem, scene.newmark, duration, sensors, show_progress=False, raise_on_failure=False)
        return np.max(np.abs(out.recorder.point("tip")["displacement"][:, 1]))

    assert peak("spin-up.toml", 11.0) < 1.0
    assert peak("spin-up-unstiffened.toml", 11.0) > 10.0


def test_double_pendulum_scene_conserves_energy():
    scene = load_scene(SCENES / "double-pendulum.toml", generator, {"duration": 0.5})
    problem, sensors = build(scene)
    out = simulate(problem, scene.newmark, 0.5, sensors, show_progress=False)
    a = out.recorder.arrays()
    assert np.ptp(a["total"]) < 1e-4 * np.max(a["kinetic"])
    assert out.stats["max_constraint_violation"] < 1e-10


def test_run_scene_from_the_command_line_writes_xdmf(tmp_path):
    text = (SCENES / "hub-appendage.toml").read_text().replace("duration = 4.0", "duration = 0.05")
    scene = tmp_path / "hub.toml"
    scene.write_text(text + "\n[output]\nxdmf = true\ncsv = true\nconfigurations = [0.0, 0.05]\n")
    assert fibs_main(["run", str(scene), "--out", str(tmp_path / "r.h5")]) == 0
    import meshio

    with meshio.xdmf.TimeSeriesReader(str(tmp_path / "r.wing.xdmf")) as reader:
        points, cells = reader.read_points_cells()
        assert reader.num_steps == 2 and points.shape[0] == 21
    assert (tmp_path / "r.csv").read_text().startswith("time_s,")


# --- bad input ---------------------------------------------------------------------------

def _bad(tmp_path, text, key):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(SceneError) as info:
        load_scene(path, generator)
    message = str(info.value)
    assert str(path) in message and f"'{key}'" in message and "Fix:" in message
    return message


MINIMAL = """
[solver]
dt = 1e-3
duration = 0.1
[[bodies]]
name = "block"
kind = "rigid"
mass = 1.0
inertia = 0.1
"""


def test_minimal_scene_is_valid(tmp_path):
    path = tmp_path / "ok.toml"
    path.write_text(MINIMAL)
    assert load_scene(path).bodies[0]["mass"] == 1.0


@pytest.mark.parametrize("edit,key", [
    (lambda s: s + "colour = 'red'\n", "colour"),
    (lambda s: s.replace("[solver]", "[solver]\nmethd = 'ffr'"), "solver.methd"),
    (lambda s: s.replace("mass = 1.0", "mass = 'heavy'"), "bodies[0].mass"),
    (lambda s: s.replace("mass = 1.0", "mass = -1.0"), "bodies[0].mass"),
    (lambda s: s.replace("duration = 0.1", "duration = 1e-4"), "solver.duration"),
    (lambda s: s.replace("dt = 1e-3", "dt = -1e-3"), "solver.dt"),
    (lambda s: s + "[[joints]]\nname = 'j'\nkind = 'revolute'\na = { body = 'nobody' }\n", "joints[0].a.body"),
    (lambda s: s + "[[joints]]\nname = 'j'\nkind = 'hinge'\na = { body = 'block' }\n", "joints[0].kind"),
    (lambda s: s + "[[loads]]\nname = 'f'\nbody = 'ghost'\nmagnitude = { kind = 'step', value = 1.0 }\n",
     "loads[0].body"),
    (lambda s: s + "[[loads]]\nname = 'f'\nbody = 'block'\nmagnitude = { kind = 'pulse' }\n", "loads[0].magnitude.kind"),
    (lambda s: s + "[[bodies]]\nname = 'b'\nkind = 'flexible'\nbody_file = 'missing.h5'\n", "bodies[1].body_file"),
    (lambda s: s + "effects = ['magic']\n", "effects"),
    (lambda s: s.replace("[solver]", "[solver]\nmethod = 'euler'"), "solver.method"),
])
def test_bad_input_names_file_key_and_fix(tmp_path, edit, key):
    text = edit(MINIMAL)
    if key in ("colour", "effects"):  # top-level keys must come before the tables
        line = text.strip().splitlines()[-1]
        text = line + "\n" + text.replace(line, "")
    _bad(tmp_path, text, key)


def test_dt_must_match_the_irfs(tmp_path):
    """Convolved, or stood in for by their exact realization (history auto), stored IRFs are
    the run's: at another dt they are refused."""
    made = {"solver": {"method": "ibs", "dt": 1e-4, "duration": 0.05, "history": "partitioned"}}
    scene = parse_scene(beam_scene("ibs", ALL, duration=0.05, extra=made), tmp_path / "s.toml", generator)
    for history in ("partitioned", "auto"):
        text = f"""
[solver]
method = "ibs"
dt = 2e-4
duration = 0.05
history = "{history}"
[[bodies]]
name = "beam"
kind = "flexible"
body_file = "{scene.body_files['beam'].path}"
"""
        message = _bad(tmp_path, text, "solver.dt")
        assert "0.0001" in message


VALID = tomllib.loads(MINIMAL)


def _mutations():
    values = st.one_of(st.none(), st.booleans(), st.integers(-5, 5), st.floats(allow_nan=True),
                       st.text(max_size=5), st.lists(st.floats(-1, 1), max_size=3),
                       st.dictionaries(st.text(max_size=3), st.integers(), max_size=2))
    paths = st.sampled_from([("solver", "dt"), ("solver", "duration"), ("solver", "method"), ("solver",),
                             ("bodies",), ("bodies", 0, "mass"), ("bodies", 0, "kind"), ("bodies", 0, "inertia"),
                             ("bodies", 0, "position"), ("effects",), ("gravity",), ("joints",), ("loads",),
                             ("sensors",), ("output",), ("initial",), ("bodies", 0, "outline"), ("units",)])
    return st.lists(st.tuples(paths, values), min_size=1, max_size=4)


@settings(max_examples=300, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])
@given(_mutations())
def test_fuzzed_scenes_give_scene_errors_only(mutations):
    raw = copy.deepcopy(VALID)
    for path, value in mutations:
        target = raw
        for key in path[:-1]:
            if isinstance(target, dict) and key in target:
                target = target[key]
            elif isinstance(target, list) and isinstance(key, int) and key < len(target):
                target = target[key]
            else:
                break
        else:
            if isinstance(target, dict):
                target[path[-1]] = value
            elif isinstance(target, list) and isinstance(path[-1], int) and path[-1] < len(target):
                target[path[-1]] = value
    try:
        parse_scene(raw, "fuzz.toml")
    except SceneError:
        pass


# --- effects a scene leaves out that the run shows to matter -----------------------------

def _spin_up(name, duration):
    scene = load_scene(SCENES / name, generator, {"duration": duration})
    problem, sensors = build(scene)
    return simulate(problem, scene.newmark, duration, sensors, show_progress=False)


def test_spin_without_geometric_stiffening_is_warned_with_the_numbers():
    """Kane's spin-up, w(t) = (W/T) (t - T/(2 pi) sin(2 pi t/T)), W = 6 rad/s, T = 15 s, at 6 s:
    1.839 rad/s. The hub's tension stiffens the cantilever's first mode by Southwell's
    coefficient, w^2 = w0^2 + 1.193 W^2 from the pre-stress alone, so its load ratio is about
    1.193 (W / w0)^2 = 0.28 with w0 = 3.79 rad/s (Kane's 3.8), shifting it by about half that."""
    w = 6.0 / 15.0 * (6.0 - 15.0 / (2 * np.pi) * np.sin(2 * np.pi * 6.0 / 15.0))
    with pytest.warns(UserWarning, match=r"load ratio of (0\.\d+) at t = 6 s.*shifts its lowest frequencies by about "
                                         r"\d+ %.*geometric_stiffening") as record:
        _spin_up("spin-up-unstiffened.toml", 6.0)
    ratio = next(float(m.group(1)) for r in record if (m := re.search(r"load ratio of (0\.\d+)", str(r.message))))
    assert ratio == pytest.approx(1.193 * (w / 3.79) ** 2, rel=0.03)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # with the effect in, nothing to say
        _spin_up("spin-up.toml", 6.0)


def test_large_rotation_of_the_linear_model_is_warned():
    with pytest.warns(UserWarning, match=r"turned by 1\.\d+ rad in the linear model .* stretches it by about"):
        run_raw(beam_scene("linear", ALL, duration=0.8, dt=4e-4))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        run_raw(beam_scene("ffr", ALL, duration=0.8, dt=4e-4))


# --- issue 26 -------------------------------------------------------------------------------
def refused_scene(raw, key, *words):
    with pytest.raises(SceneError) as info:
        build(parse_scene(copy.deepcopy(raw), "/scenes/bad.toml", generator))
    message = str(info.value)
    assert message.startswith(f"/scenes/bad.toml: key '{key}': ") and message.count("Fix: ") == 1, message
    for w in words:
        assert w in message, (w, message)
    return message


def test_the_issue_s_points_off_a_beam_s_axis():
    """A sensor at [9, 9] on a 10 m beam of radius 0.045 m, a load at [0.5, 5.0] on the 5 mm
    paper beam: only x was checked; the section's radius now bounds y."""
    wide = {**ROD, "length": 10.0, "radius": 0.045, "elements": 4}
    raw = beam_scene(generate=wide, duration=0.01, extra={"sensors": [{"name": "s", "body": "beam", "point": [9.0, 9.0]}]})
    raw["loads"] = []
    refused_scene(raw, "sensors[0].point", "radius 0.045 m", "|y| <= 0.045 m")
    raw = tomllib.loads((SCENES / "paper-beam.toml").read_text())
    raw["solver"].update(method="ffr", duration=0.01)
    raw["loads"][0]["point"] = [0.5, 5.0]
    refused_scene(raw, "loads[0].point", "[0.5, 5]", "radius 0.005 m")
    raw["loads"][0]["point"] = [0.5, 0.005]  # on the section's edge: a material point
    run_raw(raw)


def test_points_in_and_off_a_solid(tmp_path):
    """A solid's points lie in or on it, to its mesh's resolution (element size here = the
    3 mm radius): its axis and surface are in, a point a few radii off is out. (Read, not run:
    its full set is sparse, which ffr with elasticity refuses up front, naming the fix.)"""
    from irf_gen.body_builder import build_body, write_body_file
    from irf_gen.solid_model import solid_beam_model

    model = solid_beam_model(0.3, 3e-3, 200e9, 7870.0, 0.3, 3e-3, degree=1, order=1)
    path = write_body_file(tmp_path / "solid.h5", build_body(model, "pinned-roller", None))
    raw = {"solver": {"method": "ffr", "dt": 1e-4, "duration": 0.001},
           "bodies": [{"name": "rod", "kind": "flexible", "body_file": str(path)}]}
    refused_scene({**raw, "sensors": []}, "bodies[0].body_file", "sparse, too large for method 'ffr'", "reduction")
    raw["effects"] = ["floating_frame"]
    for point, ok in (([0.15, 0.0], True), ([0.15, 3e-3], True), ([0.0, 0.0], True), ([0.15, 0.01], False),
                      ([9.0, 9.0], False), ([0.5, 0.0], False)):
        raw["sensors"] = [{"name": "s", "body": "rod", "point": point}]
        if ok:
            parse_scene(copy.deepcopy(raw), "ok.toml", open_bodies=True)
        else:
            refused_scene(raw, "sensors[0].point", "from the nearest node of the solid", "in or on the solid")


def test_a_one_body_scene_of_a_million_metres_is_told_what_it_has():
    """Not "masses and inertias 6.56e+18 times apart" across bodies it does not have: the one
    body's mass matrix, from its elastic coordinates to its frame angle's inertia."""
    raw = beam_scene(generate={**ROD, "length": 1e6, "elements": 4}, duration=0.01)
    raw["loads"], raw["sensors"] = [], []
    message = refused_scene(raw, "bodies[0]", "mass matrix whose diagonal spans", "'beam' elastic coordinate",
                            "'beam' angle", "give body 'beam' a machine's proportions")
    assert "masses and inertias" not in message
