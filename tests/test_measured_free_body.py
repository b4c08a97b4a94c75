"""Issue 10: measured-style IRFs at the k = 8 reduction stations of the free paper beam drive
it through `fibs identify`'s modal fit, stably, as the computed IRFs do.

The reference is ibs-reduced through the exact realization of the computed Newmark IRFs (FFR on
the same coordinates, tested elsewhere). A raw ERA realization diverges within a few steps on
this free body (its residues are not reciprocal), and so do exact modal IRFs convolved directly
(Newmark's rate recursion on a non-Newmark q, see test_history); through the modal fit's
Newmark realization both run.
"""
import numpy as np
import pytest

from fibs.presets import PAPER_BEAM, build_fe_model
from stepper.io.body_file import read_body
from stepper.solve.integrator import Problem
from stepper.model.loads import PointForce, paper_pulse
from stepper.solve.methods import flexible_body
from fibs.metrics import r_squared
from stepper.solve.newmark import Newmark
from stepper.io.results import PointSensor
from stepper.simulate import simulate

pytestmark = pytest.mark.dolfinx
DT, T = 1e-4, 0.8


@pytest.fixture(scope="module", params=[40.0, 30.0], ids=["40dB", "30dB"])
def measured_beam(request, tmp_path_factory):
    from irf_gen.body_builder import IRFSettings, MeasuredSettings, build_body, write_body_file
    from irf_gen.identify import identify_body_file

    path = tmp_path_factory.mktemp("measured") / "beam.h5"
    measured = MeasuredSettings("reduction", record_length=0.4, snr_db=request.param, seed=0, lowpass_hz=500.0)
    body = build_body(build_fe_model(PAPER_BEAM), PAPER_BEAM.reference_conditions, IRFSettings(dt=DT, duration=T),
                      reduce_k=8, measured=measured, irf_sets=("reduction",))
    write_body_file(path, body)
    _, fit = identify_body_file(path, 26)
    return request.param, path, fit


def _free_beam(body, irf_source, duration=T):
    beam, coords = flexible_body("ibs-reduced", "beam", body, int(round(duration / DT)), history="recursive",
                                 irf_source=irf_source, dt=DT)
    beam.add_force(PointForce("beam", (1.0, 0.0), (0.0, 1.0), paper_pulse()))
    return simulate(Problem([beam], [coords]), Newmark(DT), duration, [PointSensor("tip", "beam", (1.0, 0.0))],
                    show_progress=False)


def _assert_momentum_and_bounded_energy(out):
    a = out.recorder.arrays()
    assert out.complete
    assert np.abs(a["linear"][-1] - [0.0, 0.1]).max() <= 1e-9 * 0.1  # the pulse's impulse, 0.1 N s
    E = a["total"][a["time"] > 0.02 + 1e-9]  # after the pulse
    assert E.max() <= 1.01 * E[0]  # no growth: the identified damping (noise) only removes energy
    assert E[-1] >= (0.95 if a["time"][-1] <= T else 0.8) * E[0]  # ... and little of it


def test_measured_irfs_drive_the_free_beam(measured_beam):
    snr, path, fit = measured_beam
    body = read_body(path)
    try:
        fe = body.coordinates("reduction").frequencies_hz
        found = fit.omega / (2 * np.pi)
        assert all(np.min(np.abs(found / f - 1)) < 0.01 for f in fe[:3]), (found, fe[:3])  # the lowest three
        computed, measured = _free_beam(body, "computed"), _free_beam(body, "measured")
        long = _free_beam(body, "measured", 10 * T) if snr < 40 else None  # 8 s: 20 records long
    finally:
        body.close()
    v = [out.recorder.point("tip")["velocity"][:, 1] for out in (computed, measured)]
    assert r_squared(*v) >= (0.99 if snr >= 40 else 0.98)
    for out in (measured, long) if long else (measured,):
        _assert_momentum_and_bounded_energy(out)


def test_exact_modal_irfs_drive_the_free_beam(tmp_path):
    """Noise-free measured-style IRFs are the exact modal IRFs (sampled continuous responses,
    not Newmark's): identified at full order, every mode is kept and the run matches the
    Newmark-IRF one, which isolates the coupling from noise."""
    from irf_gen.body_builder import IRFSettings, MeasuredSettings, build_body, write_body_file
    from irf_gen.era import ALIAS_MASS
    from irf_gen.identify import identify_body_file
    from irf_gen.irf import modal_irf

    body = build_body(build_fe_model(PAPER_BEAM), PAPER_BEAM.reference_conditions, IRFSettings(dt=DT, duration=T),
                      reduce_k=8, measured=MeasuredSettings("reduction", record_length=0.4, snr_db=None),
                      irf_sets=("reduction",))
    cs = body["reduction"]
    exact = modal_irf(cs["M_ff"], cs["K_ff"], DT, body["measured"]["H"].shape[2])
    assert np.abs(body["measured"]["H"] - exact).max() <= 1e-12 * np.abs(exact).max()
    write_body_file(tmp_path / "beam.h5", body)
    _, fit = identify_body_file(tmp_path / "beam.h5", 2 * cs["M_ff"].shape[0])
    # modes above the Nyquist frequency (5 kHz) are sampled, so found, at their aliases, with the
    # modal mass f_alias / f (sin(w t) / w sampled as sin(w_alias t) / w): below 0.1 rejected
    rate = 1 / DT
    aliases = np.abs(cs["frequencies_hz"] - np.round(cs["frequencies_hz"] / rate) * rate)
    kept = aliases / cs["frequencies_hz"] >= ALIAS_MASS
    assert np.allclose(fit.omega / (2 * np.pi), np.sort(aliases[kept]), rtol=1e-6, atol=0)
    assert np.allclose(fit.rejected_hz, np.sort(aliases[~kept]), rtol=1e-6, atol=0)
    b = read_body(tmp_path / "beam.h5")
    try:
        computed, measured = _free_beam(b, "computed"), _free_beam(b, "measured")
    finally:
        b.close()
    v = [out.recorder.point("tip")["velocity"][:, 1] for out in (computed, measured)]
    assert r_squared(*v) >= 0.999


def test_the_bundled_measured_scene(tmp_path, monkeypatch):
    """data/scenes/paper-beam-measured.toml, as `make demo` runs it: generated, identified and
    coupled through the scene keys alone."""
    import json

    from fibs.cli import MEASURED_SCENE, demo_measured

    monkeypatch.setenv("FIBS_CACHE", str(tmp_path / "cache"))
    demo_measured(MEASURED_SCENE, tmp_path / "out")
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["r2_tip_velocity"] >= 0.99
    assert abs(summary["linear_momentum_end_Ns"][1] - 0.1) <= 1e-9 * 0.1
    assert summary["energy_ptp_over_mean_second_half"] < 0.05


def test_the_slider_crank_through_measured_coupler_irfs(tmp_path, monkeypatch):
    """The coupler's k = 8 stations measured at 30 dB (2 kHz low-pass, 0.25 s record) and
    identified: the crank angle at 0.5 s within 1e-3 rad of the run through computed IRFs."""
    import json
    import tomllib
    from pathlib import Path

    from fibs.body_sources import scene_generator
    from stepper.scene.parse import build, parse_scene

    monkeypatch.setenv("FIBS_CACHE", str(tmp_path / "cache"))
    path = Path(__file__).parent.parent / "data" / "scenes" / "paper-slider-crank.toml"
    raw = tomllib.loads(path.read_text())
    raw["solver"].update({"method": "ibs-reduced", "reduce": 8, "history": "recursive"})
    coupler = next(b for b in raw["bodies"] if b["name"] == "coupler")
    coupler["measured"] = {"snr_db": 30.0, "lowpass_hz": 2000.0, "record_length": 0.25, "identify_order": 26}
    angles = {}
    for source in ("computed", "measured"):
        raw["solver"]["irf"] = source
        scene = parse_scene(json.loads(json.dumps(raw)), path, scene_generator)
        problem, sensors = build(scene)
        out = simulate(problem, scene.newmark, 0.5, sensors, show_progress=False)
        angles[source] = out.recorder.angle("crank")["angle"]
    assert abs(angles["measured"][-1] - angles["computed"][-1]) < 1e-3
    assert np.ptp(angles["computed"]) > 2 * np.pi  # the crank turns more than a revolution: not vacuous

