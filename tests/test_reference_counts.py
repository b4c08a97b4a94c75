"""Plain (non-atomic) array reference counts (stepper.runtime.compiled, FIBS_PLAIN_REFCOUNTS=1, what the
fibs command runs with) free every array they should, and change no result: a run is bitwise
the same as with numba's atomic counts."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from stepper.runtime import compiled

pytestmark = pytest.mark.skipif(not compiled.ENABLED, reason="numba not available or FIBS_NO_JIT set")
ROOT = Path(__file__).resolve().parents[1]

ALLOCATIONS = """
import json
import numba
import numpy as np
from numba.core.runtime import rtsys
from stepper.runtime import compiled
from stepper.model.frames.planar import velocity_acceleration


@numba.njit
def temporaries(rows):  # a fresh 2-vector per row, each passed on and dropped
    total = 0.0
    for i in range(rows):
        total += velocity_acceleration(0.1 * i, 2.0, np.ones(2), np.ones(2))[0]
    return total


temporaries(1)  # compiled, loaded
before = rtsys.get_allocation_stats()
temporaries(5000)
after = rtsys.get_allocation_stats()
print(json.dumps({"plain": compiled.PLAIN_REFCOUNTS, "alloc": after.alloc - before.alloc,
                  "free": after.free - before.free}))
"""

RUN = """
import sys
import numpy as np
from fibs.body_sources import example_body
from fibs.examples import EXAMPLES
from stepper.runtime import compiled
from stepper.solve.newmark import Newmark
from stepper.simulate import simulate
spec = EXAMPLES["paper-slider-crank"]
body = example_body(spec.body, "ibs-reduced", 5, spec.dt, 0.05)
ex = spec.build(body, "ibs-reduced", spec.dt, 0.05)
out = simulate(ex.problem, Newmark(spec.dt), 0.05, ex.sensors, "ibs-reduced", show_progress=False)
assert compiled.PLAIN_REFCOUNTS == (sys.argv[2] == "1")
np.save(sys.argv[1], np.column_stack([out.recorder.arrays()["total"], out.recorder.arrays()["angular"]]))
"""


def _python(code, plain, *args):
    env = dict(os.environ, FIBS_PLAIN_REFCOUNTS=plain, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-c", code, *args], cwd=ROOT, env=env, capture_output=True, text=True,
                          check=True).stdout


@pytest.mark.parametrize("plain", ["0", "1"])
def test_every_temporary_is_freed(plain):
    stats = json.loads(_python(ALLOCATIONS, plain).splitlines()[-1])
    assert stats["plain"] == (plain == "1")
    assert stats["alloc"] > 10000  # the kernel did allocate per row
    assert stats["free"] == stats["alloc"]  # and freed all of it, the result included


def test_a_run_is_bitwise_the_same(tmp_path):
    for plain in ("0", "1"):
        _python(RUN, plain, str(tmp_path / f"{plain}.npy"), plain)
    atomic, plain = np.load(tmp_path / "0.npy"), np.load(tmp_path / "1.npy")
    assert atomic.shape[0] > 100
    assert np.array_equal(atomic, plain)
