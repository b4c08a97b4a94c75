"""SP1 (issue 23, the paper beam in space) against a peer of another kind: Exudyn's geometrically
exact 3D beam (Simo-Reissner, two rigid-body nodes per element, nonlinear in the large), run and
converged by benchmarks/spatial_peers.py and stored in data/reference/sp1_exudyn.{csv,json}.

The comparison: ffr on ELEMENTS elements at DT over the first WINDOW s (all three loads act in
it), each component of the tip velocity, R² >= the bound that follows from the errors of the
two models against the exact SP1 (e = ||y - y_exact|| / ||y_exact - mean||, e² = 1 - R², every
e of the worst component). The three errors have independent sources (two discretisations of
different kinds, and a term one model lacks), so they add in squares:
1 - R² <= e_peer² + e_ffr² + e_model²:
- e_peer: the stored peer's estimated error over the window (sp1_exudyn.json, mesh + step);
- e_ffr, mesh: the spatial beam moving in a plane is the planar beam exactly
  (irf_gen/spatial_beam_model.py), whose ffr on 82 elements has R²(V) 0.999962 against the
  converged planar reference at dt 1e-4 s (docs/accuracy.md, "R² against elastic dofs"):
  sqrt(1 - 0.999962) = 0.0062 (mesh and step of that run);
- e_ffr, step: the same trapezoidal rule on the same bending modes: the peer's step study's
  change from DT to its finest step plus that step's estimated error, over the window;
- e_model: SP1's scene leaves out geometric stiffening (the paper's Eq. 12), which the peer has
  by construction; in the planar example it changes the tip velocity by 1 - R² = 3.6e-5
  (docs/accuracy.md): 0.006.
With the stored numbers that is R² >= 0.9994, above the issue's 0.999 (test_derived_bound fails
when a refit of the peer no longer supports 0.999). Were the errors to add at worst
((e_peer + e_ffr + e_model)²) the bound would be 0.9985: the peer's mesh error (e = 0.020 over
the window) is most of it (docs/accuracy.md, "SP1 peer").

The planar limit checks the peer's set-up: with load (a) alone its in-plane tip velocity against
data/reference/paper_beam_converged.csv (the planar converged ffr reference, no stiffening), to
the same kind of bound (e_peer, e_reference, e_model in squares).
"""
import json
from pathlib import Path

import numpy as np
import pytest

from fibs.metrics import r_squared
from fibs.reference import csv_path, read_histories
from fibs.signals import on_common_times

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "data" / "scenes" / "spatial-paper-beam.toml"
PEER = ROOT / "data" / "reference" / "sp1_exudyn.csv"
ELEMENTS = 82  # the ffr mesh: converged enough for the bound (e_ffr above); the scene's 41 give e = 0.03
DT = 5e-5  # s: at SP1's 1e-4 s the step alone changes the tip velocity by e = 0.014 over the window
WINDOW = 0.4  # s
E_FFR_MESH = float(np.sqrt(1 - 0.999962))  # planar ffr, 82 elements, dt 1e-4 s (docs/accuracy.md)
E_MODEL = float(np.sqrt(3.6e-5))  # geometric stiffening left out (docs/accuracy.md, example 4.1)
E_PLANAR_REFERENCE = 3.6e-4 + 8.3e-4  # paper_beam_converged.json: mesh + time estimated errors of V
R2_BOUND = 0.999  # issue 23's
VELOCITY = [f"tip_velocity_{c}_m_per_s" for c in "xyz"]


def peer_record() -> dict:
    return json.loads(PEER.with_suffix(".json").read_text())


def test_stored_peer_is_small_and_says_how_it_was_made():
    assert PEER.stat().st_size <= 2e6
    record = peer_record()
    for key in ("command", "elements", "dt_s", "peer", "machine", "convergence", "estimated_error"):
        assert key in record, f"sp1_exudyn.json lacks {key!r}"
    histories = read_histories(PEER)
    assert histories["time_s"][-1] == pytest.approx(0.8) and np.diff(histories["time_s"]).max() <= 1e-4 + 1e-12
    v = np.column_stack([histories[c] for c in VELOCITY])
    assert np.all(np.isfinite(v))


def e_ffr() -> float:
    """The ffr run's estimated error: the mesh's (planar) and the step's (the peer's step study)."""
    study = peer_record()["convergence"][f"first {WINDOW:g} s"]["time"]
    steps = [float(level.split("-dt")[1]) for level in study["levels"]]
    at = steps.index(DT)
    step = sum(study["velocity"]["changes"][at:]) + (study["velocity"]["estimated_error_of_finest"] or 0.0)
    return E_FFR_MESH + step


def e_peer() -> float:
    """The stored level's estimated error over the window."""
    error = peer_record()["estimated_error"]
    return error["candidates"][f"first {WINDOW:g} s"][error["stored"]]["velocity"]


def derived_bound() -> float:
    return 1 - (e_peer() ** 2 + e_ffr() ** 2 + E_MODEL**2)


def test_derived_bound():
    """The stored errors support the issue's R² >= 0.999."""
    bound = derived_bound()
    assert bound >= R2_BOUND, (f"the peer's estimated error {e_peer():.3g} with e_ffr {e_ffr():.3g} and e_model "
                               f"{E_MODEL:.3g} gives R² >= {bound:.5f}, below issue 23's {R2_BOUND}: refine the peer "
                               "(benchmarks/spatial_peers.py) or the ffr run (ELEMENTS, DT)")


def test_planar_limit_of_the_peer_matches_the_planar_reference():
    """Load (a) alone: the peer's in-plane tip velocity against the planar converged reference."""
    peer, reference = read_histories(PEER), read_histories(csv_path("paper-beam"))
    run = {"time_s": peer["time_s"], "tip_velocity_y_m_per_s": peer["planar_tip_velocity_y_m_per_s"]}
    ref, got = on_common_times(reference, run)
    r2 = r_squared(ref["tip_velocity_y_m_per_s"], got["tip_velocity_y_m_per_s"])
    e_peer = peer_record()["planar_limit"]["estimated_error_velocity"]
    bound = 1 - (e_peer**2 + E_PLANAR_REFERENCE**2 + E_MODEL**2)
    assert r2 >= bound, f"planar limit: R²(V) {r2:.7f} below {bound:.7f}"


def spatial_stepper_missing() -> str:
    if not SCENE.exists():
        return ("no spatial scene support yet: data/scenes/spatial-paper-beam.toml is absent (issue 23's spatial "
                "stepper, branch i23s)")
    return ""


@pytest.mark.dolfinx
@pytest.mark.skipif(bool(spatial_stepper_missing()), reason=spatial_stepper_missing())
def test_sp1_ffr_tip_velocity_matches_the_exudyn_peer(tmp_path, monkeypatch):
    from fibs.presets import generated_body
    from stepper.scene.parse import build, load_scene
    from stepper.simulate import simulate

    monkeypatch.setenv("FIBS_CACHE", str(tmp_path))

    def generator(spec, dt, duration, reduce_k, full_irf, damping, measured=None):
        return generated_body(spec, dt, duration, reduce_k, full_irf, damping, measured, log=lambda m: None)

    scene = load_scene(SCENE, generator, {"method": "ffr", "dt": DT, "duration": WINDOW},
                       generate_overrides={"elements": ELEMENTS})
    problem, sensors = build(scene)
    out = simulate(problem, scene.newmark, scene.solver["duration"], sensors, "ffr", newton=scene.newton,
                   show_progress=False)
    v = out.recorder.point("tip")["velocity"]
    assert v.shape[1] == 3, f"/sensors/tip/velocity is N x {v.shape[1]}, not N x 3"
    run = {"time_s": out.recorder.arrays()["time"], **{c: v[:, i] for i, c in enumerate(VELOCITY)}}
    ref, got = on_common_times(read_histories(PEER), run)
    keep = ref["time_s"] <= WINDOW + 1e-9
    r2 = {c: r_squared(ref[c][keep], got[c][keep]) for c in VELOCITY}
    bound = derived_bound()
    assert min(r2.values()) >= bound, (f"SP1 ffr ({ELEMENTS} elements, dt {DT:g} s, first {WINDOW:g} s) against the "
                                       f"Exudyn peer: R²(V) {r2}, below the bound {bound:.5f}")
