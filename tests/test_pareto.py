"""The Pareto sweep (fibs.pareto): its front, and an interrupted sweep that resumes with its
finished points kept. The points' runs are stood in for here (each real one is a full run of an
example); what is checked is the bookkeeping around them."""
import json

import numpy as np
import pytest

import fibs.pareto as pareto_module
from fibs.pareto import Point, default_grid, pareto_front


def entry(key, wall, r2):
    return {"key": key, "wall_s": wall, "r2_v": r2}


def test_the_front_keeps_exactly_the_points_nothing_beats():
    entries = [entry("slow-exact", 10.0, 0.999999), entry("fast-rough", 1.0, 0.9), entry("dominated", 5.0, 0.8),
               entry("middle", 3.0, 0.999), entry("tie-slower", 3.5, 0.999)]
    assert [e["key"] for e in pareto_front(entries, "v")] == ["fast-rough", "middle", "slow-exact"]


def test_the_grid_has_no_repeated_point_and_covers_every_basis_and_kind():
    for example in ("paper-beam", "paper-slider-crank"):
        keys = [p.key for p in default_grid(example)]
        assert len(keys) == len(set(keys))
        grid = default_grid(example)
        assert {p.basis for p in grid} == {None, "lagrange", "hermite", "modal"}
        assert {"pinned-roller", "mean-axis"} <= {p.reference_conditions for p in grid}
        assert {5e-4, 2e-4, 1e-4, 5e-5} <= {p.dt for p in grid}


def test_an_interrupted_sweep_resumes_with_its_finished_points(tmp_path, monkeypatch):
    points = [Point("ibs-reduced", 1e-4, basis="modal", size=m) for m in (2, 4, 8)]
    calls = []

    def fake_measure(example, point):
        if len(calls) == 2 and point.size == 8 and not calls[-1] == "resumed":
            raise KeyboardInterrupt  # Ctrl-C during the third point
        calls.append(point.key)
        return {"key": point.key, "wall_s": 1.0, "elastic_dofs": point.size}, {"time_s": np.arange(3) * point.dt}

    monkeypatch.setattr(pareto_module, "measure", fake_measure)
    monkeypatch.setattr(pareto_module, "run_example", lambda *a, **k: None)  # the warm-up run
    with pytest.raises(KeyboardInterrupt):
        pareto_module.sweep("paper-beam", tmp_path, points, log=lambda m: None)
    done = sorted(p.name for p in (tmp_path / "points").iterdir())
    assert len(done) == 4 and {name.split(".")[-1] for name in done} == {"json", "npz"}  # no partial file left
    calls.append("resumed")
    log = []
    entries = pareto_module.sweep("paper-beam", tmp_path, points, log=log.append)
    assert "3 points, 2 done before, 1 to run" in log[0]
    assert calls[-1] == points[2].key and calls.count(points[0].key) == 1  # the finished ones are not rerun
    assert [e["key"] for e in entries] == [p.key for p in points]
    assert json.loads((tmp_path / "points" / done[0]).read_text())["elastic_dofs"] == 2


def test_accuracy_of_the_whole_signal_and_of_its_band():
    """Ringing above BAND_HZ costs R² of the whole signal, not of the band; on shared samples only."""
    from fibs.reference import REFERENCE_SIGNALS
    from fibs.signals import BAND_HZ, accuracy

    t = np.arange(0, 0.8, 5e-5)
    low = np.sin(2 * np.pi * 40 * t) + 0.3 * np.sin(2 * np.pi * 300 * t)
    reference = {"time_s": t, "tip_velocity_y_m_per_s": low, "tip_acceleration_y_m_per_s2": low}
    ringing = 0.05 * np.sin(2 * np.pi * 3 * BAND_HZ * t)
    run = {"time_s": t[::2], "tip_velocity_y_m_per_s": low[::2],  # a run at twice the step
           "tip_acceleration_y_m_per_s2": (low + ringing)[::2]}
    got = accuracy(REFERENCE_SIGNALS["paper-beam"], reference, run, band=True)
    assert got["r2_v"] == 1.0 and got["raae_v"] == 0.0
    share = np.sum(ringing**2) / np.sum((low - low.mean())**2)  # 1 - R² the ringing alone makes
    assert abs((1 - got["r2_a"]) - share) <= 1e-3 * share
    assert 1 - got["r2_a_band"] <= 1e-6 * share
