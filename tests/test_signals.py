"""Signals at any moment of a `fibs` command (issues 13 and 26): SIGINT and SIGTERM give exit
130 / 143 and one line, no traceback and no file left behind, from the first line fibs runs
(inside the imports of numpy, numba or DOLFINx too); a run stops after its current steps with
its result written. A SIGKILL leaves a temporary file, which the next command writing to that
folder or to the cache removes, and never one that a live process is still writing.

The whole matrix (five times into `fibs run`, `fibs irf` and `fibs info`, 30 trials each) is
benchmarks/signal_trials.py; here a few trials of it (tests/signal_trials.py)."""
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import h5py
import pytest

import signal_trials
from test_cli_checks import RIGID

ROOT = Path(__file__).parent.parent
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


@pytest.mark.dolfinx  # fibs irf
@pytest.mark.parametrize("command,delay", [("info", 0.15), ("run", 0.3), ("irf", 0.3), ("irf", 2.0), ("run", 2.0)])
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_at_any_moment_gives_its_exit_and_one_line(tmp_path, command, delay, signum):
    """0.15 and 0.3 s: inside the imports (numpy, h5py, numba); 2 s: `fibs irf` inside DOLFINx's
    import or its assembly, `fibs run` in its checks, its compilation or its steps."""
    result = signal_trials.trial(command, signum, delay, tmp_path)
    assert not result["problems"], result


FAKE_EXTENSION = '''
import sys, time
print("initialising", flush=True)
try:
    time.sleep(60)
except BaseException as exc:  # as pybind11's module initialisation (DOLFINx's) does
    raise ImportError("initialization failed") from exc
'''


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_inside_an_extension_s_initialisation_is_not_an_internal_error(tmp_path, signum):
    """The issue's SIGTERM 3.1 s into `fibs irf`, inside `import dolfinx`: an exception raised into
    an extension's initialisation came back as "ImportError: initialization failed", an internal
    error with exit 1. A module that wraps it so stands in for DOLFINx here."""
    (tmp_path / "extension.py").write_text(FAKE_EXTENSION)
    script = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(tmp_path)!r})
        from fibs import boundary
        boundary.install()
        sys.exit(boundary.guarded(lambda args: __import__("extension"), None, []))
    """)
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, env=ENV, preexec_fn=signal_trials._default_signals)
    assert child.stdout.readline() == "initialising\n"
    child.send_signal(signum)
    _, err = child.communicate(timeout=30)
    assert child.returncode == 128 + signum and err == signal_trials.LINES[signum] + "\n", (child.returncode, err)


WRITER = textwrap.dedent("""
    import sys, time
    from fibs.boundary import guarded
    from stepper.io.h5io import atomic_h5

    def slow(args):
        with atomic_h5(sys.argv[1]) as f:
            f["x"] = [1.0] * 1000
            f.flush()
            print("writing", flush=True)
            time.sleep(60)

    sys.exit(guarded(slow, None, []))
""")


def _writer(target: Path):
    """A process that holds a temporary file of ``target`` open (being written) for a minute."""
    child = subprocess.Popen([sys.executable, "-c", WRITER, str(target)], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env=ENV, preexec_fn=signal_trials._default_signals)
    assert child.stdout.readline() == "writing\n"
    (partial,) = target.parent.glob(f".{target.name}.partial-{child.pid}")  # mid-write: it exists
    return child, partial


@pytest.mark.parametrize("signum,code,words", [(signal.SIGTERM, 143, "terminated (SIGTERM)"),
                                               (signal.SIGINT, 130, "interrupted (Ctrl-C)")])
def test_signals_during_a_write_remove_the_temporary_file(tmp_path, signum, code, words):
    child, _ = _writer(tmp_path / "out.h5")
    child.send_signal(signum)
    _, err = child.communicate(timeout=30)
    assert child.returncode == code
    assert err == f"fibs: {words}; temporary files removed\n"
    assert list(tmp_path.iterdir()) == []


def fibs_run(scene: Path, out: Path, cache: Path):
    """The next command: a short `fibs run` writing ``out`` (0.01 s of a rigid block)."""
    done = subprocess.run([sys.executable, "-m", "fibs.cli", "run", str(scene), "--out", str(out)], env={
        **ENV, "FIBS_CACHE": str(cache)}, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr


def test_sigkill_leaves_a_partial_that_the_next_command_writing_there_removes(tmp_path):
    """Killed writers leave their temporary files (up to 154 MB in the issue's trials): the next
    command writing to the folder removes them, whatever target they were for, and those in the
    cache; it leaves a live writer's alone, until that one is killed too."""
    scene, cache = tmp_path / "s.toml", tmp_path / "cache"
    scene.write_text(RIGID.format(duration=0.01))
    killed, (alive, alive_partial) = [_writer(tmp_path / "a.h5"), _writer(cache / "body-x.h5")], _writer(
        tmp_path / "b.h5")
    for child, _ in killed:
        child.kill()
        child.communicate(timeout=30)
    assert all(partial.exists() for _, partial in killed)
    fibs_run(scene, tmp_path / "r.h5", cache)  # another target, in both folders
    assert not any(partial.exists() for _, partial in killed)
    assert alive_partial.exists() and alive.poll() is None  # still being written: kept
    alive.kill()
    alive.communicate(timeout=30)
    fibs_run(scene, tmp_path / "r.h5", cache)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cache", "r.h5", "s.toml"]
    assert list(cache.iterdir()) == []


def test_a_reused_pid_does_not_keep_a_dead_writer_s_partial(tmp_path):
    """Where no lock tells (a file system without flock, or the moments around the lock), the
    writer's pid does: a process of that pid that started after the file was last written is
    not its writer. Without the lock, a live pid keeps a file it may be writing."""
    from stepper.io.h5io import process_start, remove_stale_partials

    parent = os.getppid()  # alive; started before this test
    started = process_start(parent)
    assert started is not None and started <= time.time()
    stale, recent = tmp_path / f".r.h5.partial-{parent}", tmp_path / f".s.h5.partial-{parent}"
    dead = tmp_path / ".t.h5.partial-999999999"  # beyond pid_max: no such process
    for p in (stale, recent, dead):
        p.write_bytes(b"x" * 100)
    os.utime(stale, (started - 60.0, started - 60.0))  # last written before its pid's process began
    assert remove_stale_partials(tmp_path) == [str(stale), str(dead)]
    assert recent.exists()


def test_two_writers_starting_at_once_keep_each_other_s_files(tmp_path):
    """Each writer removes the folder's stale temporary files as it starts: not each other's."""
    script = textwrap.dedent("""
        import sys, time
        from stepper.io.h5io import atomic_h5
        time.sleep(max(0.0, float(sys.argv[2]) - time.time()))  # start together
        with atomic_h5(sys.argv[1]) as f:
            f["x"] = [1.0] * 100000
            f.flush()
            time.sleep(1.0)  # while the other one starts, and cleans the folder
    """)
    at = time.time() + 1.5
    children = [subprocess.Popen([sys.executable, "-c", script, str(tmp_path / f"{name}.h5"), str(at)], env=ENV)
                for name in ("a", "b", "c")]
    assert [child.wait(timeout=60) for child in children] == [0, 0, 0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.h5", "b.h5", "c.h5"]
    for name in ("a", "b", "c"):
        with h5py.File(tmp_path / f"{name}.h5") as f:
            assert f["x"].shape == (100000,)


def test_ctrl_c_during_a_run_is_one_line(tmp_path):
    scene = tmp_path / "long.toml"
    scene.write_text(RIGID.format(duration=20.0))  # 200,000 steps: about a minute, 0.3 GB of records
    env = {**ENV, "FIBS_FLUSH_EVERY_S": "0.2"}
    child = subprocess.Popen([sys.executable, "-m", "fibs.cli", "run", str(scene), "--out", str(tmp_path / "r.h5")],
                             stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True, env=env,
                             preexec_fn=signal_trials._default_signals)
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


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_once_the_command_is_done_changes_nothing(signum):
    """The matrix's `fibs run` signalled as it exited died of the signal (exit -2, -15): the
    interpreter's shutdown sets Python handlers back to the default. Once the exit code is known,
    fibs ignores both (here an atexit function holds the shutdown open)."""
    script = textwrap.dedent(f"""
        import atexit, sys, time
        atexit.register(lambda: (print("exiting", flush=True), time.sleep(2)))
        sys.argv = ["fibs", "info", {str(signal_trials.STORED)!r}]
        from fibs.cli import main
        sys.exit(main())
    """)
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             env=ENV, preexec_fn=signal_trials._default_signals)
    deadline = time.time() + 60
    while child.stdout.readline() != "exiting\n" and time.time() < deadline:
        pass
    child.send_signal(signum)
    assert child.wait(timeout=60) == 0
    assert "Traceback" not in child.stderr.read()


GMSH_LIKE = '''import os, signal
signal.signal(signal.SIGINT, signal.SIG_DFL)  # what Gmsh 4.8 does when imported
os.kill(os.getpid(), signal.SIGINT)  # a Ctrl-C in the middle of the import
'''


def test_a_ctrl_c_during_gmshs_import_reaches_the_processs_handler(tmp_path):
    """Gmsh's import sets SIGINT to the default action: a Ctrl-C then would kill the process
    (exit -2, its temporary files left). meshes.gmsh_session.gmsh_api holds SIGINT back during
    the import and restores the handler first, so the signal reaches it once. A stand-in module
    named gmsh does what Gmsh does, and is hit by a SIGINT inside its import."""
    (tmp_path / "gmsh.py").write_text(GMSH_LIKE)
    script = ("import signal, sys\n"
              f"sys.path.insert(0, {str(tmp_path)!r}); sys.path.insert(1, {str(ROOT)!r})\n"
              "seen = []\n"
              "signal.signal(signal.SIGINT, lambda *a: seen.append(1))\n"
              "from meshes.gmsh_session import gmsh_api\n"
              "gmsh_api()\n"
              "print(len(seen), signal.getsignal(signal.SIGINT) is not signal.SIG_DFL)\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["1", "True"]


def test_a_signal_inside_the_writers_own_import_exits_with_its_line():
    """A signal can arrive while stepper.io.h5io itself is being imported: the handler then finds
    the module half made in sys.modules, without its remove_own_partials (measured: a SIGTERM
    0.3 s into `fibs irf` gave exit 1 and an AttributeError). No write through it has begun, so
    the handler removes nothing and exits with its line."""
    script = ("import signal, sys, types\n"
              f"sys.path.insert(0, {str(ROOT)!r})\n"
              "from fibs import boundary\n"
              "sys.modules['stepper.io.h5io'] = types.ModuleType('stepper.io.h5io')  # half imported\n"
              "boundary.exit_now(signal.SIGTERM)\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert done.returncode == 128 + signal.SIGTERM, done.stderr
    assert done.stderr.count("\n") == 1 and done.stderr.startswith("fibs: ") and "Error" not in done.stderr
