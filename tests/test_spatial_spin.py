"""Geometric stiffening online in the spatial step loop (issue 23, stepper.model.spatial_load_cases):
a free rod spinning about an axis perpendicular to it through its centre, its flap (out of the
spin plane) and lag (in it) frequencies measured from the stepper's response to a small pulse,
against the rotating-beam eigenproblem solved here (an independent Euler-Bernoulli model:
EI w'''' - (T w')' + rho A w'' = 0 with T(x) = rho A Omega^2 (L^2/4 - x^2) / 2 and, in the spin
plane, the centrifugal softening -rho A Omega^2 w); without the effect the frequencies are
those of the rod at rest, 15 % low. A free tumble with the effect on conserves energy and angular
momentum; a force where the body file has no load case is refused in one line. SI units."""
import copy

import numpy as np
import pytest
import scipy.linalg as sl
from scipy.optimize import least_squares

from stepper.scene.parse import build, parse_scene
from stepper.scene.schema import SceneError
from stepper.simulate import simulate
from test_scenes import cache, generator  # noqa: F401 (the private body-file cache, autouse; the generator)

pytestmark = pytest.mark.dolfinx
L, RHO, E, R = 1.0, 2780.0, 70e9, 5e-3  # the paper beam's rod, Euler-Bernoulli: its first free mode 280.7 rad/s
AREA, INERTIA = np.pi * R**2, np.pi * R**4 / 4
OMEGA = 100.0  # rad/s: Omega / sqrt(EI / (rho A L^4)) = 8, the first flap mode 18 % stiffer
PULSE_END = 2e-3  # s
BASE = ["floating_frame", "elasticity", "centrifugal", "coriolis"]


def spinning_rod(effects, omega=(0.0, 0.0, OMEGA), peak=0.1, duration=0.2, dt=1e-4):
    """The rod along x, its centre at the origin, spinning at ``omega`` (inertial, rad/s) as a rigid
    body; equal triangle pulses at both ends along the body's y and z (the symmetric modes only)."""
    pulse = {"kind": "triangle", "peak": peak, "rise": PULSE_END / 2}
    loads = [{"name": f"{axis}{end}", "body": "beam", "point": [x, 0.0, 0.0], "direction": direction, "frame": "body",
              "magnitude": pulse} for axis, direction in (("y", [0.0, 1.0, 0.0]), ("z", [0.0, 0.0, 1.0]))
             for end, x in (("a", 0.0), ("b", L))]
    centre_velocity = -np.cross(omega, [-L / 2, 0.0, 0.0])  # the frame origin's, rigid about the centre
    return {"effects": effects, "solver": {"method": "ffr", "dt": dt, "duration": duration},
            "bodies": [{"name": "beam", "kind": "flexible", "position": [-L / 2, 0.0, 0.0],
                        "velocity": list(-centre_velocity), "angular_velocity": list(omega),
                        "generate": {"model": "beam3d", "length": L, "radius": R, "E": E, "rho": RHO, "nu": 0.33,
                                     "elements": 20, "shear": "euler-bernoulli", "reference_conditions": "mean-axis"}}],
            "loads": loads, "sensors": [{"name": "end", "body": "beam", "point": [L, 0.0, 0.0]}]}


def run(raw):
    scene = parse_scene(copy.deepcopy(raw), "spin.toml", generator)
    problem, sensors = build(scene)
    return simulate(problem, scene.newmark, scene.solver["duration"], sensors, scene.solver["method"],
                    newton=scene.newton, show_progress=False)


def rotating_beam_frequency(omega, plane, length=L, bending=E * INERTIA, line_mass=RHO * AREA, clamped=False,
                            elements=200):
    """The first elastic frequency (rad/s) of a uniform beam spinning at omega about a transverse axis,
    in the flap or lag plane (EI w'''' - (T w')' + rho A w'' = 0, in the lag plane - rho A omega^2 w
    beside): free, about its centre (T = rho A omega^2 (L^2/4 - x^2)/2; the rigid modes, flap 0 and
    the tilt at omega, lag -omega^2 and 0, skipped), or clamped at its root on the axis
    (T = rho A omega^2 (L^2 - x^2)/2, Southwell's problem). Hermite cubic elements, six Gauss points each."""
    h, n = length / elements, 2 * (elements + 1)
    start, centre = (0.0, 0.0) if clamped else (-length / 2, length / 2)
    K, M = np.zeros((n, n)), np.zeros((n, n))
    points, weights = np.polynomial.legendre.leggauss(6)
    for e in range(elements):
        dofs = slice(2 * e, 2 * e + 4)
        for xi, w in zip(points, weights):
            s = (xi + 1) / 2
            x = start + (e + s) * h
            N = np.array([1 - 3 * s**2 + 2 * s**3, h * (s - 2 * s**2 + s**3), 3 * s**2 - 2 * s**3, h * (s**3 - s**2)])
            dN = np.array([6 * s**2 - 6 * s, h * (1 - 4 * s + 3 * s**2), 6 * s - 6 * s**2, h * (3 * s**2 - 2 * s)]) / h
            d2N = np.array([12 * s - 6, h * (6 * s - 4), 6 - 12 * s, h * (6 * s - 2)]) / h**2
            tension = line_mass * omega**2 * ((length - centre)**2 - x**2) / 2
            K[dofs, dofs] += (bending * np.outer(d2N, d2N) + tension * np.outer(dN, dN)) * w * h / 2
            M[dofs, dofs] += line_mass * np.outer(N, N) * w * h / 2
    if plane == "lag":
        K -= omega**2 * M
    if clamped:  # w(0) = w'(0) = 0
        K, M = K[2:, 2:], M[2:, 2:]
    first = 0 if clamped else 2
    return float(np.sqrt(sl.eigh(K, M, eigvals_only=True, subset_by_index=[first, first])[0]))


def measured_frequency(t, y, after=1.5 * PULSE_END):
    """The dominant frequency (rad/s) of a free vibration y(t) after the pulse: the spectrum's peak,
    refined by least squares with the next mode (the pulses excite the symmetric modes 1 and 3)."""
    keep = t >= after
    t, y = t[keep] - t[keep][0], y[keep] - y[keep].mean()
    size = 1 << 16
    spectrum = np.abs(np.fft.rfft(y * np.hanning(len(y)), size))
    w = np.fft.rfftfreq(size, t[1] - t[0]) * 2 * np.pi
    first = w[np.argmax(spectrum)]
    higher = w > 3 * first
    guess = [first, w[higher][np.argmax(spectrum[higher])]]

    def misfit(frequencies):
        B = np.column_stack([np.ones_like(t)] + [f(k * t) for k in frequencies for f in (np.cos, np.sin)])
        return B @ np.linalg.lstsq(B, y, rcond=None)[0] - y

    fit = least_squares(misfit, guess, x_scale=guess)
    assert np.sqrt(np.mean(fit.fun**2)) < 0.1 * np.std(y)  # two modes describe the response
    return fit.x[0]


@pytest.fixture(scope="module")
def spinning():
    return {on: run(spinning_rod(BASE + ["geometric_stiffening"] * on)) for on in (True, False)}


@pytest.mark.parametrize("plane,component", [("flap", 2), ("lag", 1)])
def test_spin_stiffens_both_planes_as_the_rotating_rod(spinning, plane, component):
    expected = rotating_beam_frequency(OMEGA, plane)
    at_rest = rotating_beam_frequency(0.0, plane)
    assert expected / at_rest - 1 > 0.1  # the test can tell: the spin stiffens the rod by > 10 %
    for on, outcome in spinning.items():
        assert outcome.complete
        t = outcome.recorder.arrays()["time"]
        measured = measured_frequency(t, outcome.recorder.point("end")["displacement"][:, component])
        error = measured / expected - 1
        assert abs(error) < 0.01 if on else error < -0.1, (plane, on, measured, expected)


def test_the_stiffened_newton_converges_as_the_unstiffened(spinning):
    """The residual's K_G(c) q with its border (dc/dpsi through the mean angular velocity) and K_G(c) in
    the frozen elastic block: no more iterations than without the effect."""
    on, off = (spinning[k].stats["mean_iterations"] for k in (True, False))
    assert on <= off + 0.05, (on, off)


def geometric_energy(body, Q, V):
    """1/2 q^T K_G(c) q at recorded states (rows [R, phi, q] and [R', omega, q']), the loads zero: the
    potential of the pre-stress, which the recorded potential (1/2 q^T K_ff q) leaves out; c from
    the state's mean angular velocity (stepper.model.spatial_load_cases, its Python wrappers)."""
    from stepper.io.spatial_data import SPATIAL
    from stepper.model.frames import spatial as sf
    from stepper.model.spatial_bodies import quaternions
    from stepper.model.spatial_load_cases import mean_angular_velocity, spatial_coefficients

    K_G, n = body.body.geometric_stiffness(body.coords.name, SPATIAL), body.n
    points = body.body.load_cases.points
    mass, I1, S_bar = body.arrays[0], body.arrays[1], body.arrays[3]
    energy = np.empty(len(Q))
    for i, (X, v) in enumerate(zip(Q, V)):
        A, q = sf.quaternion_matrix(quaternions(X[3:6])[0]), np.ascontiguousarray(X[6:])
        rows = np.empty((6, n))
        sf.mass_rows_into(rows, np.empty(sf.mass_work_size(n - 6)), *body.arrays, A, q)
        omega = mean_angular_velocity(rows, A, mass, v)[0]
        c = spatial_coefficients(A, omega, mass, I1 + S_bar @ q, rows[3:6, 3:6], points, np.zeros_like(points),
                                 np.zeros(3))[0]
        energy[i] = 0.5 * q @ np.tensordot(c, K_G, 1) @ q
    return energy


def energy_change(omega, effects, dt=1e-4):
    """The energy's relative change after the pulses (kinetic + strain, + the pre-stress's with the effect)
    of a tumble; the angular momentum's checked to 1e-10 on the way."""
    from stepper.solve.spatial_integrator import run as integrate

    scene = parse_scene(spinning_rod(effects, omega, peak=2.0, duration=0.1, dt=dt), "spin.toml", generator)
    problem, _ = build(scene)
    calls = []
    integrate(problem, scene.newmark, 0.1, scene.newton, observe=lambda times, rows: calls.append((times, rows.copy())))
    times, rows = np.concatenate([c[0] for c in calls]), np.concatenate([c[1] for c in calls])
    body, n = problem.bodies[0], problem.bodies[0].n
    after = times > PULSE_END
    Q, V = np.ascontiguousarray(rows[after, :n]), np.ascontiguousarray(rows[after, n:2 * n])
    observed = body.observables(Q, V)
    H = observed[:, 5:8]
    assert np.ptp(H, axis=0).max() <= 1e-10 * np.linalg.norm(H[-1])
    energy = observed[:, 0] + observed[:, 1] + (geometric_energy(body, Q, V) if "geometric_stiffening" in effects else 0)
    return np.ptp(energy) / energy.mean()


def test_a_free_tumble_with_the_effect_conserves_energy():
    """Spin about the rod's three axes at once (its direction wanders, and with it c), 2 N pulses:
    after them the energy with the pre-stress's potential stays to 1e-8, as without the effect (the
    Lie-group Newmark's O((omega dt)^2) error; measured 3.3e-9 both). Left out, that potential (1.4e-6
    of the energy here) would carry the difference."""
    tumble = (2.0, 4.0, 20.0)
    on, off = energy_change(tumble, BASE + ["geometric_stiffening"]), energy_change(tumble, BASE)
    assert on <= 1e-8 and off <= 1e-8, (on, off)


def _on_the_stored_file(raw):
    """``raw`` with its beam read from the body file the generator makes for the unedited rod (load
    cases at its ends only): a stored file gets no load case where ``raw`` has moved a point to."""
    path = parse_scene(copy.deepcopy(spinning_rod(BASE)), "spin.toml", generator).body_files["beam"].path
    for body in raw["bodies"]:
        body.pop("generate")
        body["body_file"] = str(path)
    return raw


def test_a_force_without_a_load_case_is_one_clear_line(tmp_path):
    """A stored body file without a load case at a force's point: refused, naming the point and the fix;
    the default effects leave the stiffening out there instead."""
    raw = spinning_rod(BASE + ["geometric_stiffening"])
    raw["loads"][0]["point"] = [0.5, 0.0, 0.0]  # the generator would add it: a stored file does not
    raw = _on_the_stored_file(raw)
    with pytest.raises(SceneError) as info:
        parse_scene(copy.deepcopy(raw), tmp_path / "spin.toml", generator)
    message = str(info.value)
    assert "\n" not in message and "loads[0].point" in message and "no load case" in message
    raw.pop("effects")
    assert "geometric_stiffening" not in parse_scene(raw, tmp_path / "spin.toml", generator).effects


def test_a_joint_without_a_load_case_is_one_clear_line(tmp_path):
    """The same for a joint's point on the stiffened body (its reaction is weighed there)."""
    raw = _on_the_stored_file(spinning_rod(BASE + ["geometric_stiffening"]))
    raw["joints"] = [{"name": "pin", "kind": "spherical", "i": {"body": "beam", "point": [0.5, 0.0, 0.0]},
                      "j": {"point": [0.5, 0.0, 0.0]}}]
    with pytest.raises(SceneError) as info:
        parse_scene(raw, tmp_path / "spin.toml", generator)
    message = str(info.value)
    assert "\n" not in message and "joints[0].i.point" in message and "no load case" in message
    assert "the joint's reaction" in message


def test_sp3_flaps_at_the_stiffened_frequency_of_sp2():
    """Acceptance 5, second point: SP3 (data/scenes/spatial-spin-up.toml; its hub's revolute and
    driver carry the beam's reaction into the load cases) after the out-of-plane pulse at 16 s flaps
    at the first flap frequency of the cantilever spinning at 6 rad/s (SP2's problem, solved here),
    to 1 %; the spin doubles it, so the test can tell."""
    import tomllib
    from pathlib import Path

    path = Path(__file__).parent.parent / "data" / "scenes" / "spatial-spin-up.toml"
    raw = tomllib.loads(path.read_text())
    g = raw["bodies"][0]["generate"]
    area, inertia = np.pi * g["radius"]**2, np.pi * g["radius"]**4 / 4
    scene = parse_scene(raw, path, generator)
    problem, sensors = build(scene)
    outcome = simulate(problem, scene.newmark, scene.solver["duration"], sensors, "ffr", newton=scene.newton,
                       show_progress=False)
    assert outcome.complete
    t = outcome.recorder.arrays()["time"]
    measured = measured_frequency(t, outcome.recorder.point("tip")["displacement"][:, 2], after=16.2)
    beam = dict(length=g["length"], bending=g["E"] * inertia, line_mass=g["rho"] * area, clamped=True)
    expected, at_rest = rotating_beam_frequency(6.0, "flap", **beam), rotating_beam_frequency(0.0, "flap", **beam)
    assert expected / at_rest > 1.9  # 7.51 against 3.80 rad/s at rest
    assert abs(measured / expected - 1) < 0.01, (measured, expected)


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "python"])
def test_stiffening_terms_of_a_residual_only_iteration_leave_the_border_alone(compiled):
    """K_G(c) q into the elastic residual; its frame border dc/dpsi only where the rates are given
    (a residual-only iteration passes none: the border is not formed). Also as plain Python
    (FIBS_NO_JIT), where the empty rates were once indexed."""
    from stepper.model.spatial_load_cases import stiffening_terms_into

    kernel = stiffening_terms_into if compiled else getattr(stiffening_terms_into, "py_func", stiffening_terms_into)
    rng = np.random.default_rng(3)
    n, a = 4, 2
    K = rng.standard_normal((a, n, n))
    weights, rates, q = rng.standard_normal(a), rng.standard_normal((a, 3)), rng.standard_normal(n)
    expected = sum(weights[i] * K[i] @ q for i in range(a))
    for given, border in ((rates, np.einsum("im,ij->jm", rates, K @ q)), (np.zeros((0, 3)), np.zeros((n, 3)))):
        r, J_eb = np.zeros(n), np.zeros((n, 6))
        kernel(r, J_eb, K.reshape(a * n, n), weights, given, q, np.zeros(a * n))
        assert np.allclose(r, expected, rtol=1e-13, atol=0) and not J_eb[:, :3].any()
        assert np.allclose(J_eb[:, 3:], border, rtol=1e-13, atol=1e-15)
