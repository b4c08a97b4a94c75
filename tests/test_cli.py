"""The command line end to end on small models: irf, info, run (preset and CSV), errors."""
import h5py
import numpy as np
import pytest

from fibs.cli import main

pytestmark = pytest.mark.dolfinx


@pytest.fixture(scope="module")
def coupler_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("cli") / "ab.h5"
    assert main(["irf", "paper-coupler", "--out", str(path), "--elements", "6", "--duration", "0.02",
                 "--reduce", "4", "--measured", "--measured-snr", "30", "--measured-lowpass", "2000"]) == 0
    return path


def test_irf_and_info(coupler_file, capsys):
    assert main(["info", str(coupler_file)]) == 0
    text = capsys.readouterr().out
    for expected in ("18 flexible dofs", "mass 0.0667557 kg", "H (18, 18, 201)", "k = 4 stations",
                     "measured-style IRF on reduction", "SNR 30 dB"):
        assert expected in text
    with h5py.File(coupler_file) as f:
        assert f.attrs["units"] == "SI" and f["measured/irf/H"].attrs["lowpass_hz"] == 2000.0


def test_run_preset_with_a_body_file_and_csv(coupler_file, tmp_path):
    out, csv = tmp_path / "r.h5", tmp_path / "r.csv"
    assert main(["run", "paper-slider-crank", "--method", "ibs", "--body-file", str(coupler_file),
                 "--duration", "0.02", "--out", str(out), "--csv", str(csv)]) == 0
    with h5py.File(out) as f:
        assert f.attrs["complete"] and f.attrs["method"] == "ibs" and f["time"].shape == (201,)
        assert f["sensors/slider/position"].shape == (201, 2) and f["joints/O/reaction"].shape == (201, 2)
        rate = f["bodies/crank/angular_velocity"][()]
    table = np.genfromtxt(csv, delimiter=",", names=True)
    assert np.allclose(table["crankangular_velocity_rad_per_s"], rate)


def test_a_preset_ibs_run_makes_no_full_irfs_for_its_default_history(tmp_path, monkeypatch):
    """`fibs run paper-beam --method ibs` couples through the IRFs' exact realization: the body
    file it generates holds no full IRF (0.97 GB at 0.8 s), which `--history partitioned` makes
    and convolves; the two runs agree to round-off."""
    monkeypatch.setenv("FIBS_CACHE", str(tmp_path / "cache"))
    tips = []
    for history in ([], ["--history", "partitioned"]):
        out = tmp_path / f"r{len(tips)}.h5"
        assert main(["run", "paper-beam", "--method", "ibs", "--duration", "0.005", "--out", str(out), *history]) == 0
        with h5py.File(out) as f:
            tips.append(f["sensors/tip/velocity"][:, 1])
    held = []
    for body in (tmp_path / "cache").glob("body-*.h5"):
        with h5py.File(body) as f:
            held.append("irf/H" in f)
    assert sorted(held) == [False, True]
    assert np.abs(tips[0] - tips[1]).max() <= 1e-9 * np.abs(tips[1]).max()


def test_errors_are_one_line_with_a_fix(tmp_path, capsys):
    not_a_body = tmp_path / "x.h5"
    with h5py.File(not_a_body, "w") as f:
        f.attrs["format"] = "something else"
    assert main(["info", str(not_a_body)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("fibs: error:") and str(not_a_body) in err and "Fix:" in err and "Traceback" not in err
    assert main(["run", "paper-beam", "--dt", "-1", "--out", str(tmp_path / "r.h5")]) == 2
    assert "dt" in capsys.readouterr().err
    assert main(["run", "no-such-example", "--out", str(tmp_path / "r.h5")]) == 2


def test_compare_a_scene_writes_table_json_and_figures(tmp_path, monkeypatch):
    """`fibs compare SCENE.toml`: ibs equals the ffr reference, figures and JSON are written."""
    import json
    from pathlib import Path

    monkeypatch.setenv("FIBS_CACHE", str(tmp_path / "cache"))
    scene = Path(__file__).parent.parent / "data" / "scenes" / "double-pendulum.toml"
    assert main(["compare", str(scene), "--json", str(tmp_path / "s.json"), "--plots", str(tmp_path / "plots"),
                 "--duration", "0.02", "--sweep", "4", "--nodes", "4"]) == 0
    summary = json.loads((tmp_path / "s.json").read_text())
    assert summary["methods"]["ibs"]["r2_v"] >= 0.999999 and summary["methods"]["ibs-reduced"]["k"] == 4
    for figure in ("configurations", "histories", "spectra", "accuracy_vs_wall_time"):
        assert (tmp_path / "plots" / f"{figure}.png").stat().st_size > 10_000


def test_identify_stores_a_realization_that_finds_the_fe_frequencies(coupler_file, tmp_path, capsys):
    """ERA and the modal fit on the 30 dB measured-style IRFs (20 ms, 2 kHz low-pass) of the reduced coupler find
    its two lowest held frequencies within 2 %; refusals leave the file as it was."""
    import shutil

    from stepper.io.body_file import read_body
    from stepper.solve.realization import identified_realization

    path = tmp_path / "ab.h5"
    shutil.copyfile(coupler_file, path)
    before = path.read_bytes()
    assert main(["identify", str(path), "--order", "1000"]) == 2
    assert "order 1000 is outside" in capsys.readouterr().err and path.read_bytes() == before
    assert main(["identify", str(path), "--order", "10", "--plot", str(tmp_path / "plots")]) == 0
    assert "from ERA of order 10" in capsys.readouterr().out
    assert (tmp_path / "plots" / "stabilisation.png").stat().st_size > 0
    body = read_body(path)
    try:
        realization = identified_realization(body, "reduction")
        fe = body.coordinates("reduction").frequencies_hz
        found = np.sort(np.abs(np.log(np.linalg.eigvals(realization.A).astype(complex)))) / (2 * np.pi * realization.dt)
        for f in fe[:2]:
            assert np.min(np.abs(found / f - 1)) < 0.02, (found, fe)
        assert realization.order % 2 == 0 and realization.order <= 10 and realization.shape == (5, 5)
    finally:
        body.close()


def test_modal_irfs_drive_the_free_beam_through_their_identified_realization(tmp_path, capsys):
    """Issue 10's commands: exact modal IRFs of the reduction (a 0.4 s record), identified at full
    order, couple the free paper beam over 0.8 s as the Newmark IRFs do."""
    from fibs.metrics import r_squared

    body = tmp_path / "modal.h5"
    assert main(["irf", "paper-beam", "--method", "modal", "--reduce", "8", "--no-full-irf", "--duration", "0.4",
                 "--out", str(body)]) == 0
    run = ["run", "paper-beam", "--method", "ibs-reduced", "--nodes", "8", "--duration", "0.8", "--body-file", str(body),
           "--history", "recursive", "--out", str(tmp_path / "m.h5"), "--csv", str(tmp_path / "modal.csv")]
    assert main(run) == 2  # not yet identified: refused, naming the group and the command
    assert "/reduction/irf/realization: is missing" in capsys.readouterr().err
    direct = run[:run.index("--duration") + 1] + ["0.001", "--body-file", str(body), "--out", str(tmp_path / "d.h5")]
    assert main(direct) == 0 and "are modal, not Newmark's" in capsys.readouterr().err  # warned: it would diverge
    assert main(["identify", str(body), "--irf", "computed", "--order", "26"]) == 0
    assert main(run) == 0
    assert main(["run", "paper-beam", "--method", "ibs-reduced", "--nodes", "8", "--history", "recursive",
                 "--out", str(tmp_path / "n.h5"), "--csv", str(tmp_path / "newmark.csv")]) == 0
    modal, newmark = (np.genfromtxt(tmp_path / f, delimiter=",", names=True) for f in ("modal.csv", "newmark.csv"))
    assert r_squared(modal["tipvelocity_y_m_per_s"], newmark["tipvelocity_y_m_per_s"]) >= 0.999


def test_the_basis_is_chosen_on_the_command_line(tmp_path, monkeypatch, capsys):
    """`fibs irf --basis`, `fibs run --basis` (a preset, and every generated body of a scene)."""
    from pathlib import Path

    from stepper.io.body_file import read_body

    monkeypatch.setenv("FIBS_CACHE", str(tmp_path / "cache"))
    body = tmp_path / "ab.h5"
    assert main(["irf", "paper-coupler", "--out", str(body), "--elements", "6", "--duration", "0.01", "--reduce", "3",
                 "--basis", "modal", "--static-correction", "--no-full-irf"]) == 0
    assert "reduction (modal): 3 modes + 3 static correction modes, 6 coordinates" in capsys.readouterr().out
    assert main(["run", "paper-beam", "--method", "ffr-reduced", "--basis", "hermite", "--nodes", "3",
                 "--duration", "0.005", "--out", str(tmp_path / "r.h5")]) == 0
    scene = Path(__file__).parent.parent / "data" / "scenes" / "double-pendulum.toml"
    assert main(["run", str(scene), "--method", "ffr-reduced", "--basis", "modal", "--nodes", "2",
                 "--duration", "0.005", "--out", str(tmp_path / "s.h5")]) == 0
    cached = [read_body(p) for p in (tmp_path / "cache").glob("body-*.h5")]
    assert sorted((b.coordinates("reduction").basis_name, b.coordinates("reduction").n) for b in cached) == [
        ("hermite", 6), ("modal", 2)]  # the preset beam's 3k - 3 and the scene's link's modes
    for b in cached:
        b.close()
    assert main(["run", "paper-beam", "--static-correction", "--out", str(tmp_path / "x.h5")]) == 2
    assert "--static-correction" in capsys.readouterr().err
