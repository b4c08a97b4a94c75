"""Interrupted runs keep their work: SIGTERM/SIGINT finish the current step and write the
result file marked incomplete; a SIGKILL leaves the last periodic flush, never a corrupt file."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from fibs.examples import paper_slider_crank
from stepper.io.body_file import read_body
from stepper.solve.newmark import Newmark
from stepper.io.results import Recorder
from stepper.simulate import Interrupted, simulate

ROOT = Path(__file__).parent.parent
BODY = ROOT / "data" / "bodies" / "coupler-8el-k5.h5"


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_signal_ends_the_run_after_the_current_steps_with_the_file_written(tmp_path, monkeypatch, signum):
    """The compiled step loop returns to Python every few tens of ms (CHUNK_SECONDS); the signal
    is acted on there, with every finished step recorded."""
    n_steps = 2000  # several compiled calls after the signal's (each ~0.05 s, ~500 steps here)
    ex = paper_slider_crank(read_body(BODY), "ffr-reduced", 1e-4, n_steps * 1e-4)
    stop_at, record = 37, Recorder.__call__

    def record_then_signal(self, times, states):  # the signal arrives once step 37 is done
        record(self, times, states)
        if times[0] <= stop_at * 1e-4 <= times[-1] + 1e-12:
            os.kill(os.getpid(), signum)

    monkeypatch.setattr(Recorder, "__call__", record_then_signal)
    out = tmp_path / "r.h5"
    with pytest.raises(Interrupted) as info:
        simulate(ex.problem, Newmark(1e-4), n_steps * 1e-4, ex.sensors, out=out, show_progress=False)
    steps = info.value.steps
    assert info.value.exit_code == 128 + signum and stop_at <= steps < n_steps
    with h5py.File(out) as f:
        assert not f.attrs["complete"] and signal.Signals(signum).name in f.attrs["error"]
        assert f["time"].shape == (steps + 1,)  # the initial state and every finished step
        assert np.allclose(f["time"], np.arange(steps + 1) * 1e-4, rtol=0, atol=1e-12)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.h5"]  # no temporary file left


def test_sigkill_leaves_the_last_flush(tmp_path):
    """A killed run keeps the steps of its last flush (here every 0.2 s of wall time), in a
    file that opens, marked incomplete; nothing else is left behind once the next write runs."""
    out = tmp_path / "r.h5"
    script = f"""
import sys
sys.path.insert(0, {str(ROOT)!r})
from fibs.examples import paper_slider_crank
from stepper.io.body_file import read_body
from stepper.solve.newmark import Newmark
from stepper.io.results import Recorder
from stepper.simulate import simulate
ex = paper_slider_crank(read_body({str(BODY)!r}), "ffr-reduced", 1e-4, 60.0)
simulate(ex.problem, Newmark(1e-4), 60.0, ex.sensors, out={str(out)!r}, show_progress=False, flush_every=0.2)
"""
    proc = subprocess.Popen([sys.executable, "-c", script])
    deadline = time.time() + 120
    while not out.exists() and time.time() < deadline:
        time.sleep(0.1)
    time.sleep(1.0)
    proc.kill()
    proc.wait()
    with h5py.File(out) as f:
        steps = int(f.attrs["steps"])
        assert not f.attrs["complete"] and steps > 0
        assert f["time"].shape == (steps + 1,)
        assert np.all(np.diff(f["time"][()]) > 0)
