"""Issue 13's command-line reproducers: bad arguments are refused before anything runs
(never replaced by defaults), errors are one line, internal errors leave a log file, and
SIGTERM / SIGINT remove temporary files and exit 143 / 130 with one line."""
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import h5py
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
    stepper.resources' estimate of the history), and keeps 246 states through the default
    history's exact realization: only the first is refused on an 8 GiB machine."""
    import stepper.resources as resources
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


WRITER = textwrap.dedent("""
    import sys, time
    from fibs.boundary import guarded
    from stepper.h5io import atomic_h5

    def slow(args):
        with atomic_h5(sys.argv[1]) as f:
            f["x"] = [1.0] * 1000
            f.flush()
            print("writing", flush=True)
            time.sleep(60)

    sys.exit(guarded(slow, None, []))
""")


def _ctrl_c_default():
    """A child of a suite started from a background shell inherits SIGINT ignored, and Python
    then installs no KeyboardInterrupt; give it the terminal's default, as a user's fibs has."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _writer(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parent.parent)}
    child = subprocess.Popen([sys.executable, "-c", WRITER, str(tmp_path / "out.h5")], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env=env, preexec_fn=_ctrl_c_default)
    assert child.stdout.readline() == "writing\n"
    assert len(list(tmp_path.glob(".out.h5.partial-*"))) == 1  # mid-write: the temporary file exists
    return child


@pytest.mark.parametrize("signum,code,words", [(signal.SIGTERM, 143, "terminated (SIGTERM)"),
                                               (signal.SIGINT, 130, "interrupted (Ctrl-C)")])
def test_signals_during_a_write_remove_the_temporary_file(tmp_path, signum, code, words):
    child = _writer(tmp_path)
    child.send_signal(signum)
    _, err = child.communicate(timeout=30)
    assert child.returncode == code
    assert err == f"fibs: {words}; temporary files removed\n"
    assert list(tmp_path.iterdir()) == []


def test_sigkill_leaves_a_partial_that_the_next_write_removes(tmp_path):
    child = _writer(tmp_path)
    child.kill()
    child.communicate(timeout=30)
    (partial,) = tmp_path.glob(".out.h5.partial-*")
    from stepper.h5io import atomic_h5

    with atomic_h5(tmp_path / "out.h5") as f:
        f["x"] = 2.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.h5"]


def test_ctrl_c_during_a_run_is_one_line(tmp_path):
    scene = tmp_path / "long.toml"
    scene.write_text(RIGID.format(duration=20.0))  # 200,000 steps: about a minute, 0.3 GB of records
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parent.parent), "FIBS_FLUSH_EVERY_S": "0.2"}
    child = subprocess.Popen([sys.executable, "-m", "fibs.cli", "run", str(scene), "--out", str(tmp_path / "r.h5")],
                             stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True, env=env,
                             preexec_fn=_ctrl_c_default)
    deadline = time.time() + 120  # imports, checks, compilation: wait for the run's first flush
    while not (tmp_path / "r.h5").exists() and time.time() < deadline and child.poll() is None:
        time.sleep(0.1)
    child.send_signal(signal.SIGINT)
    _, err = child.communicate(timeout=30)
    assert child.returncode == 130 and "Traceback" not in err, err
    last = err.strip().splitlines()[-1]  # the run ends after the steps in progress, its steps written
    assert last.startswith("fibs: stopped by SIGINT after step ") and last.endswith("marked incomplete")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["long.toml", "r.h5"]
    with h5py.File(tmp_path / "r.h5") as f:
        assert not f.attrs["complete"] and f["time"].shape == (int(f.attrs["steps"]) + 1,)


def test_outputs_that_are_directories_and_warnings_in_one_line(tmp_path, capsys):
    assert main(["run", "paper-beam", "--out", str(tmp_path)]) == 2
    assert "argument --out" in capsys.readouterr().err
    stored = Path(__file__).parent.parent / "data" / "bodies" / "coupler-8el-k5.h5"
    assert main(["info", str(stored)]) == 0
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
