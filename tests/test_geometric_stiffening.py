"""Geometric stiffening by load cases (issue 22, design notes section 10), each against an
independent result: the exact centrifugal tension of a free and of a hub-mounted beam and the
uniform force of a column, assembled here from the free-free FE layout; the bending frequencies
of the spinning free beam against a modal analysis of the rotating beam done here; the Euler
column's omega^2 = omega_0^2 (1 - P/P_cr) and its buckling; Kane's spin-up as the hub formula
gave it (data/reference/spin_up_tip.py); the slider-crank's energy; and one clear line for a
body file without the cases. SI units throughout."""
import copy
import shutil
import tomllib
import warnings
from pathlib import Path

import h5py
import numpy as np
import pytest
import scipy.linalg as sl

from stepper.io.body_file import BodyFileError, read_body
from stepper.io.h5io import seal, write_array
from fibs.metrics import r_squared
from stepper.scene.parse import SceneError, build, parse_scene
from stepper.simulate import simulate
from test_scenes import cache, generator  # noqa: F401  (generated bodies in a private cache, as the scenes' tests)

pytestmark = pytest.mark.dolfinx
ROOT = Path(__file__).parent.parent
SCENES = ROOT / "data" / "scenes"


def scene(name, change=lambda raw: None):
    raw = tomllib.loads((SCENES / name).read_text())
    change(raw)
    return parse_scene(raw, SCENES / name, generator)


def run(s, **options):
    problem, sensors = build(s)
    return simulate(problem, s.newmark, s.solver["duration"], sensors, newton=s.newton, show_progress=False, **options)


# --- the independent pre-stress: N(x) over each two-node element, on the transverse dofs -----

def tension_stiffness(node_x, dof_node, dof_component, integral) -> np.ndarray:
    """int N w' dw' dx of a two-node element mesh for the axial force N, given by
    ``integral(a, b)`` = int_a^b N dx (w linear in each element: w' = (w_b - w_a) / h)."""
    n = len(dof_node)
    K = np.zeros((n, n))
    y = np.flatnonzero(dof_component == 1)
    y = y[np.argsort(node_x[dof_node[y]])]
    for a, b in zip(y[:-1], y[1:]):
        xa, xb = node_x[dof_node[a]], node_x[dof_node[b]]
        K[np.ix_([a, b], [a, b])] += integral(xa, xb) / (xb - xa) ** 2 * np.array([[1.0, -1.0], [-1.0, 1.0]])
    return K


def beam_data(model_or_body):
    m = model_or_body
    material = m.material if hasattr(m, "material") else __import__("json").loads(m.attrs["material"])
    return m.node_coords[:, 0], m.dof_node, m.dof_component, material["rho"] * material["area"], float(m.length)


INERTIAL = {(0, 0, -1): "ax", (0, 1, -1): "ay", (1, 2, -1): "alpha", (2, 2, -1): "spin"}


def combined(stack, cases, **coefficients):
    """K_G(c) for coefficients named ax, ay (frame acceleration), alpha, spin (omega^2) and f<point><x|y>."""
    names = [INERTIAL[case] if case in INERTIAL else f"f{case[2]}{'xy'[case[1]]}" for case in map(tuple, cases)]
    return np.tensordot(np.array([coefficients.get(name, 0.0) for name in names]), stack, axes=1)


@pytest.mark.parametrize("kind", ["pinned-roller", "clamped", "mean-axis"])
def test_a_free_spin_gives_the_free_beam_tension_whatever_the_reference_conditions(paper_beam, kind):
    """Spinning freely at unit rate about its centre (no loads: the frame origin, L/2 from the
    centre, accelerates at omega^2 L/2 towards it), the cases sum to N(s) = rho A (L^2/4 - s^2)/2,
    zero at both free ends, for any held structure, in the full set and the reduction alike."""
    from irf_gen.body_builder import build_body

    body = build_body(paper_beam, kind, None, reduce_k=5)
    x, node, component, rhoA, L = beam_data(paper_beam)
    F = lambda s: rhoA / 2 * (L**2 / 4 * s - s**3 / 3)  # noqa: E731  (antiderivative of N)
    exact = tension_stiffness(x, node, component, lambda a, b: F(b - L / 2) - F(a - L / 2))
    for name in ("full", "reduction"):
        B = body[name]["basis"]
        B = B.toarray() if hasattr(B, "toarray") else B
        K_G = combined(body[name]["K_G"], body["load_cases"]["cases"], ax=L / 2, spin=1.0)
        reference = B.T @ exact @ B
        assert np.abs(K_G - reference).max() <= 1e-11 * np.abs(reference).max(), name


@pytest.mark.parametrize("kind", ["pinned-roller", "clamped"])
def test_a_hub_spin_and_an_end_force_give_the_cantilever_and_column_forces(paper_beam, kind):
    """Turned about end a, held there (the hub's reaction goes into the held point, and its
    centripetal part cancels the frame's acceleration), the beam carries N(x) = rho A (L^2 - x^2)/2,
    the hub-only formula's; a unit force along x at a free end b carries N = 1 over the length."""
    from irf_gen.body_builder import build_body

    body = build_body(paper_beam, kind, None)
    x, node, component, rhoA, L = beam_data(paper_beam)
    B, cases = body["full"]["basis"].toarray(), body["load_cases"]["cases"]
    hub = tension_stiffness(x, node, component, lambda a, b: rhoA / 2 * (L**2 * (b - a) - (b**3 - a**3) / 3))
    K_G = combined(body["full"]["K_G"], cases, spin=1.0)
    assert np.abs(K_G - B.T @ hub @ B).max() <= 1e-11 * np.abs(hub).max()
    if kind == "pinned-roller":
        uniform = tension_stiffness(x, node, component, lambda a, b: b - a)
        end_b = combined(body["full"]["K_G"], cases, f1x=1.0)
        assert np.abs(end_b - B.T @ uniform @ B).max() <= 1e-11 * np.abs(uniform).max()


# --- acceptance 1: the spinning free beam's bending frequencies -----------------------------

def matrix_pencil(y, dt, order):
    """Poles of y_k = sum_i a_i z_i^k (Hua & Sarkar's matrix pencil): frequencies (Hz) and |a_i|."""
    L = len(y) // 2
    Y = np.array([y[i:i + L + 1] for i in range(len(y) - L)])
    V = np.linalg.svd(Y, full_matrices=False)[2][:order].T
    z = np.linalg.eigvals(np.linalg.pinv(V[:-1]) @ V[1:])
    amplitude = np.abs(np.linalg.lstsq(np.vander(z, len(y), increasing=True).T, y.astype(complex), rcond=None)[0])
    return np.angle(z) / (2 * np.pi * dt), amplitude


def dominant_frequency(t, y, lowest, order=24):
    """The frequency (Hz) of the largest oscillation above ``lowest`` Hz in the samples y(t)."""
    f, amplitude = matrix_pencil(y - y.mean(), t[1] - t[0], order)
    keep = f > lowest
    return float(f[keep][np.argmax(amplitude[keep])])


def rotating_beam_frequencies(body, rate, stiffening=True):
    """In-plane frequencies (Hz, ascending) of the free-free FE beam in a frame turning at ``rate``
    about its centre, linearised: M u'' + G u' + (K + K_G - rate^2 M_t) u = 0, with the exact tension
    N(s) = rho A rate^2 (L^2/4 - s^2)/2, the centrifugal softening of the in-plane translations M_t
    and the Coriolis matrix G = 2 rate (M_t (x) I~), a quadratic (gyroscopic) eigenproblem. Its
    rigid modes sit at 0 or +-rate."""
    x, node, component, rhoA, L = beam_data(body)
    M, K = body.free_M.toarray(), body.free_K.toarray()
    F = lambda s: rhoA * rate**2 / 2 * (L**2 / 4 * s - s**3 / 3)  # noqa: E731
    K_G = tension_stiffness(x, node, component, lambda a, b: F(b - L / 2) - F(a - L / 2)) if stiffening else 0.0
    translation = (component < 2).astype(float)
    M_t = M * np.outer(translation, translation)
    ux, uy = (np.flatnonzero(component == c) for c in (0, 1))
    uy = uy[np.argsort(node[uy])][np.searchsorted(np.sort(node[uy]), node[ux])]  # u_y of each u_x's node
    G = np.zeros_like(M)
    G[np.ix_(ux, uy)] = M[np.ix_(ux, ux)]
    G = 2 * rate * (G - G.T)
    n = M.shape[0]
    stiffness = K + K_G - rate**2 * M_t
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, stiffness), -np.linalg.solve(M, G)]])
    lam = np.linalg.eigvals(A)
    return np.sort(lam.imag[lam.imag > 1e-6 * rate]) / (2 * np.pi)


def spinning_beam(rate, stiffening, duration=0.1):
    def change(raw):
        raw["solver"]["duration"] = duration
        raw["bodies"][0].update(angular_velocity=rate, velocity=[0.0, -rate / 2])
        if not stiffening:
            raw["effects"].remove("geometric_stiffening")
    s = scene("spinning-beam.toml", change)
    out = run(s)
    t = out.recorder.arrays()["time"]
    window = t > 0.03  # after the pulse (0.02 s)
    spin = float(np.mean(out.recorder.angle("beam")["angular_velocity"][window]))  # after the pulse
    # mode 1 is symmetric: the middle's deflection from the chord; mode 2 antisymmetric: it turns
    # the chord, the pinned-roller frame
    above_rigid = 1.5 * spin / (2 * np.pi)  # Hz
    f1 = dominant_frequency(t[window][::2], out.recorder.point("middle")["displacement"][window, 1][::2], above_rigid)
    f2 = dominant_frequency(t[window][::2], out.recorder.angle("beam")["angular_velocity"][window][::2], above_rigid)
    return s.body_files["beam"], spin, np.array([f1, f2]), s.solver["dt"]


@pytest.mark.parametrize("rate", [30.0, 60.0])
def test_the_spinning_beam_rings_at_the_rotating_beam_s_frequencies(rate):
    """Acceptance 1: the first two in-plane bending frequencies of the free beam spinning about its
    centre (the paper's pulse on top) equal the rotating beam's modal analysis to 0.1 %; without
    the effect they are the softened ones, further off than that."""
    body, spin, measured, dt = spinning_beam(rate, True)
    analysis = rotating_beam_frequencies(body, spin)
    expected = analysis[analysis > 1.5 * spin / (2 * np.pi)][:2]  # above the rigid modes at 0 and +-spin
    assert np.all((2 * np.pi * expected * dt) ** 2 / 12 < 1e-4)  # Newmark's period error: a tenth of the tolerance
    np.testing.assert_allclose(measured, expected, rtol=1e-3)
    _, spin_off, softened, _ = spinning_beam(rate, False)
    assert spin_off == pytest.approx(spin, rel=1e-4)
    assert np.all(softened / expected - 1 < -2e-3), (softened, expected)


# --- acceptance 2: Kane's hub spin-up ----------------------------------------------------

def test_on_a_hub_the_load_cases_follow_the_axial_force_closer_than_the_hub_formula():
    """Acceptance 2 (see docs/accuracy.md): on a hub the load cases reduce to the hub-only
    formula's one case while the beam is rigid (the revolute's force goes into the held root and
    balances the spin), and the tip deflection stays within R^2 0.9995 of the run at commit
    41a23a9 (data/reference/spin_up_tip.csv; 0.99964 measured, not the issue's 0.99999). What
    differs is physics the hub formula leaves out: the hub's reaction also carries the deflected
    beam's own motion in the turning frame, and the beam's mean rotation is not the root's. Against
    the FE model's own axial force EA u'(q) of the run the cases' pre-stress is off by 2.2e-4 rms,
    the hub formula's by 2.0e-3: the hub formula is the one further from the model."""
    import stepper.solve.integrator as integrator

    reference = np.loadtxt(ROOT / "data" / "reference" / "spin_up_tip.csv", delimiter=",", skiprows=1)
    s = scene("spin-up.toml")
    problem, _ = build(s)
    rows = []
    integrator.run(problem, s.newmark, s.solver["duration"], observe=lambda t, states: rows.append(states.copy()))
    states, n, beam = np.concatenate(rows), problem.n, problem.bodies[0]
    Q, dQ, c = states[:, :n], states[:, n:2 * n], states[:, problem.case_bodies[0][1]]
    assert r_squared(reference[:, 1], Q[:, 3:] @ beam.point(10.0).N[1]) >= 0.9995
    # axial forces per element (N) at every step: the model's, the hub formula's, the load cases'
    from fibs.presets import BeamSpec, build_fe_model
    from irf_gen.held import hold
    from irf_gen.load_cases import attachment_points, held_responses, unit_loads

    g = s.bodies[0]["generate"]
    model = build_fe_model(BeamSpec(g["length"], g["radius"], g["E"], g["rho"], g["nu"], g["shear"],
                                    g["reference_conditions"], g["elements"]))
    full = s.body_files["beam"].coordinates("full")
    ux = np.flatnonzero(model.dof_component == 0)
    x, EA, rhoA, L = model.node_coords[model.dof_node[ux], 0], g["E"] * np.pi * g["radius"]**2, \
        g["rho"] * np.pi * g["radius"]**2, g["length"]
    strain = lambda u: np.diff(u[ux], axis=0) / np.diff(x)[:, None]  # noqa: E731  (per element)
    model_force = EA * strain(full.basis @ Q[:, 3:].T)
    hub = rhoA / 2 * (L**2 - (x[:-1]**2 + x[:-1] * x[1:] + x[1:]**2) / 3)[:, None] * dQ[:, 2]**2  # element means
    loads, _ = unit_loads(model, attachment_points(model))
    cases = EA * strain(held_responses(hold(model, g["reference_conditions"]), loads)) @ c.T
    error = lambda N: np.sqrt(np.mean((N - model_force) ** 2) / np.mean(model_force**2))  # noqa: E731
    assert error(cases) < 0.25 * error(hub), (error(cases), error(hub))


# --- acceptance 3: the Euler column ---------------------------------------------------------

@pytest.fixture(scope="module")
def column():
    """The column scene's body, its first frequency omega_0 (rad/s, of the held structure: simply
    supported) and its critical load P_cr (N) from a uniform compression's K_G assembled here."""
    body = scene("column.toml").body_files["column"]
    full = body.coordinates("full")
    x, node, component, _, _ = beam_data(body)
    B = full.basis.toarray()
    uniform = B.T @ tension_stiffness(x, node, component, lambda a, b: b - a) @ B
    P_cr = 1.0 / sl.eigh(uniform, full.K_ff, eigvals_only=True)[-1]
    EI = 70e9 * np.pi * 5e-3**4 / 4
    # the mesh resolves the continuous column: within a tenth of the tolerance of Euler's load and frequency
    assert P_cr == pytest.approx(np.pi**2 * EI, rel=1e-3)
    assert full.frequencies_hz[0] == pytest.approx(np.pi / 2 * np.sqrt(EI / (2780.0 * np.pi * 5e-3**2)), rel=1e-3)
    return 2 * np.pi * full.frequencies_hz[0], P_cr


def pushed(load, duration=None):
    def change(raw):
        raw["loads"][0]["magnitude"]["value"] = load
        if duration:
            raw["solver"]["duration"] = duration
    return scene("column.toml", change)


@pytest.mark.parametrize("ratio", [0.25, 0.5, 0.75])
def test_the_column_s_bending_frequency_falls_with_the_axial_load(column, ratio):
    """Acceptance 3: omega^2 = omega_0^2 (1 - P/P_cr) to 0.5 %, from the middle's deflection after
    the tap (0.25 s, the load held since 0.2 s)."""
    w0, P_cr = column
    out = run(pushed(ratio * P_cr))
    t = out.recorder.arrays()["time"]
    window = t > 0.3
    f = dominant_frequency(t[window][::5], out.recorder.point("middle")["displacement"][window, 1][::5], 1.0, order=8)
    assert 2 * np.pi * f == pytest.approx(w0 * np.sqrt(1 - ratio), rel=5e-3)


def test_a_column_pushed_past_its_critical_load_stops_with_the_buckling_line(column, tmp_path):
    """Past P_cr the run stops where K_ff + K_G loses positive definiteness (the ramp reaches P_cr
    at 0.2 s / 1.2), with one line and a result file marked incomplete; no NaN."""
    _, P_cr = column
    out = run(pushed(1.2 * P_cr, 0.3), out=tmp_path / "r.h5", raise_on_failure=False)
    assert not out.complete
    message = out.error
    assert message.startswith("body 'column' buckled at t = ") and "\n" not in message and "Fix:" in message
    t_buckled = float(message.split("t = ")[1].split(" s")[0])
    assert 0.2 / 1.2 <= t_buckled <= 0.2 / 1.2 + 2 * 2e-4  # the first step past it, found by bisection
    ratio = float(message.split("reached ")[1].split(" times")[0])
    assert 1.0 < ratio < 1.01
    a = out.recorder.arrays()
    assert a["time"][-1] == pytest.approx(t_buckled) and all(np.all(np.isfinite(v)) for v in a.values())
    with h5py.File(tmp_path / "r.h5") as f:
        assert not f.attrs["complete"] and f.attrs["error"] == message


def test_the_command_line_says_buckled_in_one_line(column, tmp_path, capsys):
    from fibs.cli import main

    _, P_cr = column
    text = (SCENES / "column.toml").read_text().replace("value = 169.6", f"value = {1.2 * P_cr}")
    path = tmp_path / "column.toml"
    path.write_text(text.replace("duration = 1.2", "duration = 0.3"))
    assert main(["run", str(path), "--out", str(tmp_path / "r.h5")]) == 2
    errors = [line for line in capsys.readouterr().err.splitlines() if line.startswith("fibs: error")]
    assert len(errors) == 1 and "buckled at t = 0.16" in errors[0] and "Traceback" not in errors[0]


def test_the_advisor_warns_near_buckling_and_is_silent_where_stiffening_changes_nothing(column):
    _, P_cr = column
    with pytest.warns(UserWarning, match=r"compressive load reached 0\.85 of the critical one .* near buckling"):
        run(pushed(0.85 * P_cr, 0.25))
    with warnings.catch_warnings():  # the paper beam at 2.75 rad/s: load ratio about 2e-4
        warnings.simplefilter("error")
        run(scene("paper-beam.toml", lambda raw: raw["solver"].update(method="ffr-reduced")))


# --- acceptance 4: the slider-crank keeps its energy ----------------------------------------

def test_the_slider_crank_with_stiffening_keeps_its_energy():
    """Acceptance 4: no work in or out (no drive, no gravity): the total energy stays within 1e-3
    of its start, as without the effect (tests/test_multibody.py); the coupler's compression and
    tension every turn change its mid-point deflection a little (docs/accuracy.md)."""
    runs = {}
    for stiffening in (True, False):
        def change(raw, stiffening=stiffening):
            raw["solver"].update(method="ffr", duration=0.2)
            if stiffening:
                raw["effects"].append("geometric_stiffening")
        runs[stiffening] = out = run(scene("paper-slider-crank.toml", change))
        E = out.recorder.arrays()["total"]
        assert out.complete and np.ptp(E) / E[0] < 1e-3
    c = runs[True].recorder.load_case_coefficients("coupler")
    assert np.ptp(c[:, 6]) > 0.1  # the slider's force along the coupler (point b, x): compression and tension, N
    mid = {k: out.recorder.point("coupler_mid")["deflection"] for k, out in runs.items()}
    assert 0.99 < r_squared(mid[False], mid[True]) < 1 - 1e-9


# --- acceptance 7: body files without the cases ---------------------------------------------

@pytest.fixture(scope="module")
def small_file(tmp_path_factory, coupler_8):
    from irf_gen.body_builder import IRFSettings, build_body, write_body_file

    body = build_body(coupler_8, "pinned-roller", IRFSettings(dt=1e-4, duration=0.01), reduce_k=4)
    return write_body_file(tmp_path_factory.mktemp("body") / "coupler.h5", body)


def edited(small_file, tmp_path, change):
    path = tmp_path / "edited.h5"
    shutil.copyfile(small_file, path)
    with h5py.File(path, "r+") as f:
        change(f)
    seal(path)
    return path


def crank_scene(body_file, tmp_path, effects_extra=("geometric_stiffening",), force_at=None):
    raw = tomllib.loads((SCENES / "paper-slider-crank.toml").read_text())
    raw["bodies"][1] = {"name": "coupler", "kind": "flexible", "body_file": str(body_file), "position": [0.15, 0.0]}
    raw["solver"].update(method="ibs-reduced", duration=0.005)
    del raw["solver"]["reduce"]  # the file's
    raw["effects"] += list(effects_extra)
    if force_at is not None:
        raw["loads"] = [{"name": "push", "body": "coupler", "point": list(force_at), "direction": [0.0, 1.0],
                         "magnitude": {"kind": "constant", "value": 1.0}}]
    return raw


def refused(raw, tmp_path, key, *words):
    with pytest.raises(SceneError) as e:
        parse_scene(raw, tmp_path / "s.toml", generator)
    message = str(e.value)
    assert message.startswith(f"{tmp_path / 's.toml'}: key '{key}': ") and "\n" not in message, message
    for w in words:
        assert w in message, (w, message)
    return message


def test_a_file_with_the_hub_only_stiffness_is_refused_with_the_fix(tmp_path):
    old = ROOT / "tests" / "data" / "coupler-8el-k5-before-checksums.h5"  # before issue 22: matrices/K_geometric
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # it has no checksums either
        refused(crank_scene(old, tmp_path), tmp_path, "bodies[1].body_file", "matrices/K_geometric",
                "spun about its end x = 0", "regenerate the body file")
        parse_scene(crank_scene(old, tmp_path, effects_extra=()), tmp_path / "s.toml", generator)  # without: loads


def test_a_file_without_load_cases_is_refused_with_the_fix(small_file, tmp_path):
    path = edited(small_file, tmp_path, lambda f: f.__delitem__("load_cases"))
    refused(crank_scene(path, tmp_path), tmp_path, "bodies[1].body_file", "group /load_cases", "is missing",
            "regenerate the body file")
    with pytest.raises(BodyFileError, match=r"group /load_cases: is missing.*Fix: regenerate"):  # the Python API
        from stepper.solve.methods import flexible_body
        flexible_body("ffr", "coupler", read_body(path), 10, effects={"floating_frame", "geometric_stiffening"})


def test_a_load_where_the_file_has_no_case_is_refused_with_the_fix(small_file, tmp_path):
    refused(crank_scene(small_file, tmp_path, force_at=(0.15, 0.0)), tmp_path, "loads[0].point", "(0.15, 0) m",
            "no load case", "--load-point 0.15,0")
    with warnings.catch_warnings():  # by default the effect is left out where a load has no case
        warnings.simplefilter("error")
        raw = crank_scene(small_file, tmp_path, effects_extra=(), force_at=(0.15, 0.0))
        del raw["effects"]
        assert "geometric_stiffening" not in parse_scene(raw, tmp_path / "s.toml", generator).effects


@pytest.mark.parametrize("name,change,words", [
    ("matrices/K_G", lambda a: np.where(np.arange(a.size).reshape(a.shape) == 5, np.nan, a), ("NaN or Inf",)),
    ("reduction/matrices/K_G", lambda a: a + np.triu(np.ones(a.shape[1:]), 1), ("not symmetric",)),
    ("matrices/K_G", lambda a: a[:-1], ("shape",)),
    ("matrices/K_ff", lambda a: -a, ("positive definite",)),
    ("load_cases/component", lambda a: a + 5, ("not a planar load case's component",)),
    ("load_cases/kind", lambda a: a + 9, ("not a kind of load case",)),
    ("load_cases/point", lambda a: np.where(a >= 0, 7, a), ("load_cases/points",)),
])
def test_a_damaged_load_case_dataset_is_refused_in_one_line(small_file, tmp_path, name, change, words):
    def damage(f):
        data = change(f[name][()])
        del f[name]
        write_array(f, name, data)
    path = edited(small_file, tmp_path, damage)
    with pytest.raises(BodyFileError) as e:
        read_body(path)
    message = str(e.value)
    assert message.startswith(f"{path}: dataset {name}") and "Fix:" in message and "\n" not in message, message
    for w in words:
        assert w in message, (w, message)
