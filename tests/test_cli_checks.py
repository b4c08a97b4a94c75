"""Issue 13's command-line reproducers: bad arguments are refused before anything runs
(never replaced by defaults), errors are one line, internal errors leave a log file (the
signals: tests/test_signals.py)."""
import time
from pathlib import Path

import pytest

import fibs.cli as cli
from fibs.cli import main

RIGID = """
[solver]
dt = 1e-4
duration = {duration}
[[bodies]]
name = "block"
kind = "rigid"
mass = 1.0
inertia = 0.1
angular_velocity = 1.0
[[sensors]]
name = "s"
body = "block"
point = [1.0, 0.0]
"""


@pytest.mark.parametrize("argv,argument", [
    (["run", "paper-beam", "--dt", "0"], "--dt"), (["run", "paper-beam", "--duration", "0"], "--duration"),
    (["run", "paper-beam", "--nodes", "0"], "--nodes"), (["run", "paper-beam", "--force-scale", "nan"], "--force-scale"),
    (["run", "paper-beam", "--dt", "inf"], "--dt"), (["run", "paper-beam", "--nodes", "2.5"], "--nodes"),
    (["irf", "paper-beam", "--elements", "0"], "--elements"), (["irf", "paper-beam", "--damping", "-0.1"], "--damping"),
    (["compare", "paper-beam", "--json", "j", "--plots", "p", "--sweep", "3,0"], "--sweep"),
])
def test_bad_arguments_are_refused_not_defaulted(argv, argument, tmp_path, capsys):
    assert main(argv + ["--out", str(tmp_path / "r.h5")] if argv[0] != "compare" else argv) == 2
    err = capsys.readouterr().err
    assert f"argument {argument}" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("argv,words", [
    (["run", "paper-beam", "--dt", "1e-12", "--duration", "1e9"], ("--duration", "of memory", "is available")),
    (["run", "paper-beam", "--method", "ibs-reduced", "--nodes", "1000000"], ("--nodes", "42 nodes")),
    (["run", "paper-slider-crank", "--method", "linear"], ("--method",)),
    (["run", "paper-slider-crank", "--force-scale", "2"], ("--force-scale", "paper-beam only")),
    (["irf", "paper-beam", "--dt", "1e-12"], ("--duration", "of memory")),
    (["irf", "paper-beam", "--elements", "2", "--reduce", "5"], ("--reduce", "3 nodes")),
])
def test_runs_that_cannot_work_are_refused_up_front(argv, words, tmp_path, capsys):
    started = time.perf_counter()
    assert main(argv + ["--out", str(tmp_path / "r.h5")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("fibs: error: argument") and "Fix:" in err and err.count("\n") == 1, err
    for w in words:
        assert w in err, (w, err)
    assert time.perf_counter() - started < 5  # refused before any body file is generated
    assert list(tmp_path.iterdir()) == []


def test_the_preset_memory_check_counts_what_the_history_keeps(monkeypatch):
    """Full ibs over 8 s of the paper beam convolves 123 x 123 x 80,001 IRFs by FFT (19 GB by
    stepper.runtime.resources' estimate of the history), and keeps 246 states through the default
    history's exact realization: only the first is refused on an 8 GiB machine."""
    import stepper.runtime.resources as resources
    from fibs.examples import EXAMPLES
    from fibs.preset_checks import check_preset

    monkeypatch.setattr(resources, "available_bytes", lambda meminfo=None: 8 * 2**30)
    spec = EXAMPLES["paper-beam"]
    check_preset("paper-beam", spec, "ibs", 1e-4, 8.0, 5)
    with pytest.raises(ValueError, match="--duration.*GB"):
        check_preset("paper-beam", spec, "ibs", 1e-4, 8.0, 5, history="partitioned")


def test_scene_options_that_do_not_apply_and_scene_paths(tmp_path, capsys):
    scene = tmp_path / "s.toml"
    scene.write_text(RIGID.format(duration=0.01))
    assert main(["run", str(scene), "--beta", "0.3", "--out", str(tmp_path / "r.h5")]) == 2
    assert "argument --beta: does not apply to a scene file" in capsys.readouterr().err
    folder = tmp_path / "DIR.toml"
    folder.mkdir()
    assert main(["run", str(folder), "--out", str(tmp_path / "r.h5")]) == 2
    err = capsys.readouterr().err
    assert f"{folder}: is a directory" in err and err.count("\n") == 1
    assert main(["run", str(scene), "--out", str(tmp_path / "r.h5")]) == 0, capsys.readouterr().err  # control
    assert (tmp_path / "r.h5").exists()


def test_an_internal_error_is_one_line_and_a_log_file(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("FIBS_LOG_DIR", str(tmp_path / "logs"))

    def boom(path):
        raise KeyError("deep inside")

    monkeypatch.setattr(cli, "info_text", boom)
    assert main(["info", "x.h5"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("fibs: internal error: KeyError") and err.count("\n") == 1 and "Traceback" not in err
    (log,) = (tmp_path / "logs").iterdir()
    assert str(log) in err
    text = log.read_text()
    assert text.startswith("fibs info x.h5") and "Traceback" in text and "in boom" in text


def test_outputs_that_are_directories_and_warnings_in_one_line(tmp_path, capsys):
    assert main(["run", "paper-beam", "--out", str(tmp_path)]) == 2
    assert "argument --out" in capsys.readouterr().err
    old = Path(__file__).parent / "data" / "coupler-8el-k5-before-checksums.h5"  # warns: no checksums
    assert main(["info", str(old)]) == 0
    err = capsys.readouterr().err
    assert err.startswith("fibs: warning: ") and "no checksums" in err and err.count("\n") == 1, err


def test_an_unwritable_output_is_one_line(tmp_path, capsys):
    """A parent that is a file (unwritable even for root): one line naming it, exit 2."""
    scene = tmp_path / "s.toml"
    scene.write_text(RIGID.format(duration=0.01))
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["run", str(scene), "--out", str(blocker / "r.h5")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"fibs: error: {blocker}") and "Fix:" in err and err.count("\n") == 1, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "s.toml"]
