"""FFCx 0.5 leaves a ResourceWarning for each module it JIT-compiles into a cold cache (it never
closes the C file it claims): irf_gen.dolfinx_compat silences those, and nothing else."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.dolfinx
ROOT = Path(__file__).parent.parent

SCRIPT = """
import dataclasses, gc, os, sys, warnings
from mpi4py import MPI
import dolfinx
import ufl
from fibs.presets import PAPER_COUPLER, build_fe_model
cache = os.path.join(os.environ["XDG_CACHE_HOME"], "fenics")
with warnings.catch_warnings(record=True) as seen:
    warnings.simplefilter("always")
    build_fe_model(dataclasses.replace(PAPER_COUPLER, elements=4))  # mesh, space, forms: compiled here
    print("compiled", sum(name.endswith(".c") for name in os.listdir(cache)))
    mine = open(sys.argv[1])  # the user's own file, left open
    del mine
    gc.collect()
    square = dolfinx.mesh.create_unit_square(MPI.COMM_SELF, 1, 1)
    dolfinx.fem.form(ufl.SpatialCoordinate(square)[0] * ufl.dx)  # a new form compiled past the compat layer
for w in seen:
    print("warning", w.category.__name__, w.message)
"""


def test_ffcx_resource_warnings_are_silenced_and_the_users_are_not(tmp_path):
    script = tmp_path / "script.py"
    script.write_text(SCRIPT)
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cache")}  # DOLFINx's JIT cache: cold
    done = subprocess.run([sys.executable, str(script), str(script)], capture_output=True, text=True, cwd=ROOT,
                          env=env, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    lines = done.stdout.splitlines()
    compiled = int(next(line for line in lines if line.startswith("compiled")).split()[1])
    assert compiled >= 3  # the coordinate element and the beam's forms, into the cold cache
    warned = [line for line in lines if line.startswith("warning")]
    ffcx = [line for line in warned if "libffcx_" in line]
    assert len(ffcx) == 1 and "ResourceWarning" in ffcx[0], warned  # the unguarded call's, only
    assert any("ResourceWarning" in line and str(script) in line for line in warned), warned
