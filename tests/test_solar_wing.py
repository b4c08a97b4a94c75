"""The solar wing (issue 24's showcase, data/scenes/solar-wing.toml) on a coarse panel: the STEP
file and the `fibs irf` command the panel's `made_by` gives, at 0.2 m elements (2.6k dofs, the same
18 Craig-Bampton coordinates as the scene's 31k-dof panel).

- Acceptance 1: floating IBS against FFR on the same reduced panel, tip acceleration and bus
  rates R^2 >= 1 - 1e-9.
- Acceptance 2: the total angular momentum about the system's centre of mass is conserved to
  1e-9 of the bodies' own angular momenta; kinetic plus spring energy falls by the dampers' and
  the stop's work to 1e-6 (at ENERGY_DT, 2e-4 s: 1.8e-5 at the scene's 1e-3).
- Independent of this code's other paths: until the latch the deployment is that of two rigid
  bodies on a revolute (the panel's first mode is 4 Hz, the deployment 5 s), integrated here by
  scipy from the two bodies' Lagrangian.
- Acceptance 7: the panel's measured-style IRFs at 40 dB, identified by `fibs identify` and
  coupled through the identified realization: tip acceleration R^2 >= 0.95 against the
  computed-IRF run, momentum conserved, no divergence over 20 s. The measured panel has 0.5 %
  modal damping (the issue is silent; a real panel has some): undamped, its release rings at
  60-300 Hz for all 20 s, and noise-level model errors (a first-mode damping of 3e-5, shapes 1e-3
  off) dephase it and re-time the stop's impacts (R^2 0.80 / 0.89, docs/scenes.md).
- Acceptance 8 (the scene's part): a stop angle outside the revolute's range and a spring of
  negative stiffness are one line each.
SI units."""
import copy
import tomllib
from pathlib import Path

import numpy as np
import pytest

from stepper.scene.parse import build, parse_scene
from stepper.scene.schema import SceneError
from stepper.simulate import simulate

pytestmark = pytest.mark.dolfinx
SCENE = Path(__file__).parent.parent / "data" / "scenes" / "solar-wing.toml"
ELEMENT_SIZE = 0.2  # m: 2.6k dofs (the scene's made_by: 0.055 m, 31k dofs)
MEASURED = ["--measured", "--measured-on", "reduction", "--measured-snr", "40", "--measured-lowpass", "300"]
# twice the 16 modes below the record's 500 Hz Nyquist frequency, the 987 Hz mode's alias at 13.3 Hz, spare pairs
IDENTIFY_ORDER = 40
PANEL_DAMPING = 0.005  # modal damping ratio of acceptance 7's panel, every mode
BUS, PANEL = (500.0, 500.0 / 6), (108.0, 108.0 * (2.0**2 + 0.02**2) / 12)  # mass kg, inertia about y kg m^2
HINGE, PANEL_CENTRE = 0.5, 1.0  # m: the hinge from the bus centre, the panel's centre from the hinge
SPRING, DAMPER = 10.0, 1.0  # N m/rad, N m s/rad
ENERGY_DT = 2e-4  # s: acceptance 2's energy run (the scene's 1e-3 keeps it to 1.8e-5: O(dt^2), below)


def made_by_commands() -> list[str]:
    """The shell commands that make the panel's body file: the scene's ``made_by`` (joined by
    ``&&``), the one place the scene states them."""
    panel, = (b for b in tomllib.loads(SCENE.read_text())["bodies"] if b["name"] == "panel")
    return [command.strip() for command in panel["made_by"].split(" && ")]


def panel_file(folder, *options):
    """The panel's body file as the scene's made_by makes it (coarser), with ``options`` added to
    its `fibs irf` command; the scene's folder."""
    from fibs.cli import main
    from meshes.panel import SOLAR_WING, panel_step, solar_wing_irf

    step = panel_step(*SOLAR_WING, folder / "solar-wing-panel.step", thickness_axis="z")
    assert main([*solar_wing_irf(step, folder / "solar-wing-panel.h5", ELEMENT_SIZE), *options]) == 0
    return folder


def make_panel(folder, *options):
    """panel_file with measured-style IRFs (a 1 s hammer record at 1 kHz behind a 300 Hz
    anti-alias filter, 40 dB) and their identified realization; the scene's folder."""
    from fibs.cli import main

    panel_file(folder, *options, *MEASURED)
    assert main(["identify", str(folder / "solar-wing-panel.h5"), "--order", str(IDENTIFY_ORDER)]) == 0
    return folder


@pytest.fixture(scope="module")
def panel(tmp_path_factory):
    return make_panel(tmp_path_factory.mktemp("wing"))


@pytest.fixture(scope="module")
def measured_panel(tmp_path_factory):
    """Acceptance 7's panel: PANEL_DAMPING on every mode of its computed and its measured IRFs."""
    return make_panel(tmp_path_factory.mktemp("measured-wing"), "--damping", f"{PANEL_DAMPING:g}")


def test_made_by_makes_the_body_file():
    """The panel's ``made_by`` gives the commands meshes.panel holds (the ones the tests and
    benchmarks/mesh_size.py run): the STEP file, then `fibs irf`."""
    from meshes.panel import solar_wing_irf

    commands = made_by_commands()
    assert len(commands) == 2, commands
    assert "panel_step(*SOLAR_WING, 'data/scenes/solar-wing-panel.step', thickness_axis='z')" in commands[0]
    expected = solar_wing_irf("data/scenes/solar-wing-panel.step", "data/scenes/solar-wing-panel.h5")
    assert commands[1].split() == ["fibs", *expected]


def scene(folder, **solver):
    raw = tomllib.loads(SCENE.read_text())
    raw["solver"].update(solver)
    return raw


def run(folder, raw):
    parsed = parse_scene(copy.deepcopy(raw), folder / SCENE.name)
    problem, sensors = build(parsed)
    return simulate(problem, parsed.newmark, parsed.solver["duration"], sensors, parsed.solver["method"],
                    newton=parsed.newton, show_progress=False)


@pytest.fixture(scope="module")
def runs(panel):
    return {name: run(panel, scene(panel, **solver)) for name, solver in (("ibs", {}), ("ffr", {"method": "ffr-reduced"}))}


@pytest.fixture(scope="module")
def measured_runs(measured_panel):
    """The damped panel through its computed IRFs (the scene's method, the body damped as its
    IRFs are) and through the realization identified from its measured ones (which carries the
    identified damping)."""
    computed = scene(measured_panel)
    computed["effects"].append("damping")
    next(b for b in computed["bodies"] if b["name"] == "panel")["damping"] = {"kind": "modal", "ratio": PANEL_DAMPING}
    return {"computed": run(measured_panel, computed),
            "measured": run(measured_panel, scene(measured_panel, irf="measured", history="recursive"))}


@pytest.fixture(scope="module")
def fine_run(tmp_path_factory):
    """The scene at ENERGY_DT (ibs-reduced, 100,000 steps), its panel's IRFs at that step."""
    folder = panel_file(tmp_path_factory.mktemp("fine-wing"), "--dt", f"{ENERGY_DT:g}")
    return run(folder, scene(folder, dt=ENERGY_DT))


def r2(reference, y):
    return 1 - np.sum((y - reference) ** 2) / np.sum((reference - reference.mean()) ** 2)


def hinge_angle(out):
    """The panel frame's angle about the bus's y axis relative to the bus (the frame is the hinge
    face's interface point: the revolute's angle)."""
    from stepper.model.frames.spatial import quaternion_matrix

    bus, panel = (out.recorder.angle(name)["orientation"] for name in ("bus", "panel"))
    relative = np.array([quaternion_matrix(b).T @ quaternion_matrix(p) for b, p in zip(bus, panel)])
    return np.arctan2(relative[:, 0, 2], relative[:, 0, 0])


def signals(out):
    """Tip acceleration (inertial, N x 3) and bus rates (body frame, N x 3)."""
    return {"tip acceleration": out.recorder.point("tip")["acceleration"],
            "bus rates": out.recorder.angle("bus")["angular_velocity"]}


def ibs_ffr_misfit(runs, before=None):
    """1 - R^2 of IBS against FFR: each component in the plane the panel deploys in (x-z: the
    tip's x and z accelerations, the bus's rate about y) and each signal as a 3-vector (its
    residual over its spread, summed over the components: the unstructured mesh's asymmetry gives
    the tip 0.1 m/s^2 across the plane and the bus 6e-3 rad/s about x and z, which the vector
    counts); the states before time ``before`` (s) only, if given."""
    t = runs["ibs"].recorder.arrays()["time"]
    keep = slice(None) if before is None else t < before
    ibs, ffr = signals(runs["ibs"]), signals(runs["ffr"])
    misfit = {}
    for key in ibs:
        a, b = ffr[key][keep], ibs[key][keep]
        for c in (0, 2) if key == "tip acceleration" else (1,):
            misfit[key, c] = 1 - r2(a[:, c], b[:, c])
        misfit[key] = np.sum((b - a) ** 2) / np.sum((a - a.mean(axis=0)) ** 2)
    return misfit


def test_ibs_equals_ffr_until_the_latch(runs):
    """Acceptance 1 over the deployment, until the panel first reaches the stop (3.43 s):
    measured 1.1e-10 (i23j2 cb68136)."""
    misfit = ibs_ffr_misfit(runs, before=3.4)
    assert max(misfit.values()) <= 1e-9, misfit


def test_ibs_equals_ffr_over_the_run(runs):
    """Acceptance 1 over the 20 s, the latch's impacts included: each impact magnifies the
    converged states' last digits (the hinge angles differ by 1e-9 before the latch, 1.7e-7 after
    it at Newton's default threshold), so the scene converges Newton to 1e-14 + 1e-15 x the largest
    coordinate. Measured 7.8e-11 (tip z) over 20 s; 1.0e-8 at the defaults (i24m)."""
    misfit = ibs_ffr_misfit(runs)
    assert max(misfit.values()) <= 1e-9, misfit


def rigid_deployment(t_end):
    """The bus and a rigid panel on the revolute, in the x-z plane, from rest, stowed at pi/2 (the
    spring's torque -k a - c a' on the relative angle a): (t, a, bus angle) until a = 0, from the
    Lagrangian of the two bodies (q = bus x, z, bus angle b, a; rotations about +y)."""
    from scipy.integrate import solve_ivp

    (mb, Ib), (mp, Ip) = BUS, PANEL

    def e(angle):  # the body x axis after a rotation about +y, in (x, z)
        return np.array([np.cos(angle), -np.sin(angle)])

    def de(angle):
        return np.array([-np.sin(angle), -np.cos(angle)])

    def rhs(_, y):
        q, v = y[:4], y[4:]
        b, a = q[2], q[3]
        J = np.zeros((2, 4))  # the panel's centre: bus centre + HINGE e(b) + PANEL_CENTRE e(b + a)
        J[:, :2] = np.eye(2)
        J[:, 2] = HINGE * de(b) + PANEL_CENTRE * de(b + a)
        J[:, 3] = PANEL_CENTRE * de(b + a)
        quadratic = -HINGE * v[2] ** 2 * e(b) - PANEL_CENTRE * (v[2] + v[3]) ** 2 * e(b + a)
        M = mp * J.T @ J
        M[:2, :2] += mb * np.eye(2)
        M[2, 2] += Ib
        M[2:, 2:] += Ip
        Q = -mp * J.T @ quadratic
        Q[3] += -SPRING * a - DAMPER * v[3]
        return np.concatenate([v, np.linalg.solve(M, Q)])

    latch = lambda _, y: y[3]  # noqa: E731
    latch.terminal, latch.direction = True, -1
    sol = solve_ivp(rhs, (0.0, t_end), [0, 0, 0, np.pi / 2, 0, 0, 0, 0], rtol=1e-11, atol=1e-12, events=latch,
                    dense_output=True)
    return sol


def test_the_deployment_is_the_rigid_two_body_one_until_the_latch(runs):
    out = runs["ibs"]
    t, angle = out.recorder.arrays()["time"], hinge_angle(out)
    rigid = rigid_deployment(20.0)
    (t_latch,) = rigid.t_events[0]
    crossing = np.flatnonzero((angle[:-1] > 0) & (angle[1:] <= 0))[0]
    t_cross = t[crossing] + angle[crossing] * (t[crossing + 1] - t[crossing]) / (angle[crossing] - angle[crossing + 1])
    assert abs(t_cross / t_latch - 1) <= 1e-3, (t_cross, t_latch)
    before = t < 0.9 * t_latch
    assert np.abs(angle[before] - rigid.sol(t[before])[3]).max() <= 1e-3 * np.pi / 2
    bus = out.recorder.angle("bus")["angular_velocity"][before, 1]
    # the elastic panel's bending under the deployment moves the bus's rate by 1.2e-3 of it (be277f1)
    assert np.abs(bus - rigid.sol(t[before])[6]).max() <= 2e-3 * np.abs(bus).max()
    # the stop holds the panel out of the bus face's plane: no further past 0 than its give at the
    # first contact, about omega sqrt(I / k) ~ 0.8 rad/s sqrt(50 kg m^2 / 1e5 N m/rad) ~ 0.02 rad
    assert -0.03 <= angle.min() <= -0.005


def momentum_scale(out):
    """The bus's own angular momentum at its largest (N m s): the size of what the total's parts carry."""
    return BUS[1] * np.linalg.norm(out.recorder.angle("bus")["angular_velocity"], axis=1).max()


def momentum_drift(out):
    H = out.recorder.arrays()["angular"]  # about the origin; the linear momentum is zero: about any point
    return np.abs(H - H[0]).max() / momentum_scale(out)


def energy_balance(out):
    """(kinetic + elastic + hinge spring energy + the work of the damper and the stop) - its
    initial value, relative to it, at each state. A force element's work is summed as Newmark's
    rule does it, dtheta (T_n + T_n+1) / 2, from the recorded angles and rates; the stop's torque
    (stiffness and damping, where engaged: the damping grows over its first `depth` rad of
    penetration) counts as its work."""
    from stepper.model.frames.spatial import quaternion_matrix

    a, angle = out.recorder.arrays(), hinge_angle(out)
    R = {name: np.array([quaternion_matrix(p) for p in out.recorder.angle(name)["orientation"]])
         for name in ("bus", "panel")}
    omega = {name: np.einsum("nij,nj->ni", R[name], out.recorder.angle(name)["angular_velocity"]) for name in R}
    rate = np.einsum("ni,ni->n", omega["panel"] - omega["bus"], R["bus"][:, :, 1])  # about the bus's y axis
    raw = tomllib.loads(SCENE.read_text())
    spring, stop = raw["elements"]
    penetration = np.maximum(stop["angle"] - angle, 0.0)  # side -1
    torque = spring["damping"] * rate - stop["stiffness"] * penetration \
        + stop["damping"] * np.minimum(1.0, penetration / stop["depth"]) * rate
    work = np.concatenate([[0.0], np.cumsum(np.diff(angle) * (torque[1:] + torque[:-1]) / 2)])
    E = a["kinetic"] + a["potential"] + spring["stiffness"] * (angle - spring["neutral"]) ** 2 / 2
    return (E + work - E[0]) / E[0], a["time"]


def test_the_energy_balance_before_the_latch(runs):
    """Acceptance 2's energy until the panel first reaches the stop (3.43 s): measured 4.4e-7 at
    dt 1 ms (cb68136)."""
    balance, t = energy_balance(runs["ibs"])
    assert np.abs(balance[t < 3.4]).max() <= 1e-6


def test_the_angular_momentum_over_the_run(runs):
    """Acceptance 2's momentum over 20 s: the bus and the panel are one balanced group (free, their
    hinge, spring, damper and stop internal: stepper.solve.spatial_step_kernel._balance_momenta).
    Measured 2.2e-15 (5.8e-6 without the group's balance)."""
    assert momentum_drift(runs["ibs"]) <= 1e-9


def test_the_energy_balance_over_the_run(fine_run):
    """Acceptance 2's energy over 20 s: kinetic + elastic + spring energy + the work of the damper
    and the stop, to 1e-6 of the initial (the spring's stored) energy, at dt ENERGY_DT. Newmark
    keeps the energy of the elastic panel ringing in the turning frame to O(dt^2) (a rigid panel:
    6.6e-8 at 1 ms): measured 1.8e-5 at the scene's dt 1 ms (4.8e-6, 1.2e-6 at 0.5, 0.25 ms),
    7.8e-7 at 0.2 ms (6.4e-9 until the latch; ffr-reduced 7.7e-7)."""
    balance, _ = energy_balance(fine_run)
    assert np.abs(balance).max() <= 1e-6


def test_the_undamped_panel_s_modes_are_identified_to_their_noise(panel):
    """The identification itself, on the scene's undamped panel (1 s, 40 dB; docs/file-format.md):
    every identified mode is an FE mode of the reduction, the first (4.3 periods in the record)
    within 1e-4 (measured 1.8e-5; ERA alone gave 4.23 Hz, 2.2e-2), the others within 1e-5
    (measured 2.6e-6), undamped to 1e-5, shapes MAC >= 0.9999; 14 of the 15 modes below 400 Hz
    (the 180 Hz mode's residue is not rank one at this noise)."""
    import h5py

    from irf_gen.irf import normal_modes

    with h5py.File(panel / "solar-wing-panel.h5", "r", locking=False) as f:  # as the runs opened it
        w, phi = normal_modes(f["reduction/matrices/M_ff"][()], f["reduction/matrices/K_ff"][()])
        g = f["measured/realization"]
        hz, zeta, shapes = g["frequencies_hz"][()], g["damping_ratios"][()], g["mode_shapes"][()]
    fe = w / (2 * np.pi)
    match = np.array([np.argmin(np.abs(fe - f)) for f in hz])
    error = np.abs(hz / fe[match] - 1)
    assert match[0] == 0 and error[0] <= 1e-4 and error[1:].max() <= 1e-5, error
    assert np.unique(match).size == match.size >= 14 and np.all(fe[match] < 400)
    assert np.all((zeta >= 0) & (zeta <= 1e-5))
    mac = np.sum(phi[:, match] * shapes, axis=0) ** 2 / (np.sum(phi[:, match] ** 2, axis=0) * np.sum(shapes**2, axis=0))
    assert mac.min() >= 0.9999, mac


def test_the_measured_panel_runs_without_divergence(measured_runs):
    """Acceptance 7: the identified panel deploys as the computed one (bus rates, hinge angle),
    nothing grows over 20 s (the tip acceleration, unfiltered, at most twice the computed run's),
    and the momentum is kept as in the computed run (acceptance 2's bound)."""
    computed, measured = signals(measured_runs["computed"]), signals(measured_runs["measured"])
    assert np.all(np.isfinite(measured["tip acceleration"]))
    assert np.abs(measured["tip acceleration"]).max() <= 2 * np.abs(computed["tip acceleration"]).max()
    t = measured_runs["computed"].recorder.arrays()["time"]
    before = t < 3.4  # the first latch
    angles = (hinge_angle(measured_runs[k])[before] for k in ("measured", "computed"))
    assert np.abs(np.subtract(*angles)).max() <= 5e-5  # measured 7.2e-6 rad
    assert r2(computed["bus rates"][:, 1], measured["bus rates"][:, 1]) >= 1 - 1e-5  # measured 1 - 3.7e-7
    assert momentum_drift(measured_runs["measured"]) <= 1e-9  # measured 1.9e-15 (5.7e-6 without the group balance)


def test_the_measured_panel_s_tip_acceleration(measured_runs):
    """Acceptance 7: tip acceleration R^2 >= 0.95 against the computed-IRF run, both low-passed
    to the measurement's band (the record's 300 Hz anti-alias filter: the identified model has
    nothing above it; 8th-order Butterworth, zero phase)."""
    from scipy.signal import butter, sosfiltfilt

    t = measured_runs["computed"].recorder.arrays()["time"]
    band = butter(8, float(MEASURED[MEASURED.index("--measured-lowpass") + 1]), fs=1 / (t[1] - t[0]), output="sos")
    computed, measured = (sosfiltfilt(band, signals(measured_runs[k])["tip acceleration"], axis=0)
                          for k in ("computed", "measured"))
    for c in (0, 2):
        assert r2(computed[:, c], measured[:, c]) >= 0.95  # measured 0.9955 / 0.9951


@pytest.mark.parametrize("element, change, key, words", [
    (2, {"angle": 4.0}, "elements[1].angle", "the revolute's angles"),
    (1, {"stiffness": -10.0}, "elements[0].stiffness", "negative"),
])
def test_bad_input_is_one_clear_line(panel, element, change, key, words):
    """Acceptance 8, the scene's part."""
    raw = scene(panel)
    raw["elements"][element - 1].update(change)
    with pytest.raises(SceneError) as error:
        parse_scene(raw, panel / SCENE.name)
    message = str(error.value)
    assert "\n" not in message and f"key {key!r}" in message and words in message and "Fix:" in message
