"""`mpirun -n 2 fibs irf` writes the body file a serial run writes.

Assembled over two partitions, the matrices' entries are summed in another order, so they
agree to round-off (1e-16), not bitwise; every dataset must agree to 1e-10 relative to its
largest entry, the reduced IRFs over the paper's 0.8 s (8000 steps) too. That needs the
reduction's Ritz products to be insensitive to that round-off: its fields are nearly rigid on
each cell, so T^T K T with the assembled K, and T from DOLFINx's tabulated node coordinates
(2.5e-16 m apart between partitions), moved the lowest reduced frequency by 1.1e-11 and the
IRFs by 3.8e-9 at 0.8 s (a phase drift 2 pi df t). Node coordinates now come from the mesh
and K T from the element-wise action (FEModel.stiffness_times): 5e-15 and 2.4e-12, measured.
The full set's lowest frequencies (SLEPc, MUMPS on 1 or 2 ranks) were 3.9e-11 apart in f_1;
as Rayleigh quotients of SLEPc's shapes with that action they are 3e-15 apart.

Both the preset's pinned-roller conditions and mean-axis ones (a free body's frame) are run;
under mean-axis, S1 and I04 are zero by construction and are compared to a physical scale.
"""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

pytestmark = [pytest.mark.dolfinx,
              pytest.mark.skipif(shutil.which("mpirun") is None, reason="needs mpirun (Open MPI)")]

SAME = 1e-10
# The paper coupler as a solid at 4371 dofs: above the dense limit, so the modes are SLEPc's
# (MUMPS distributed over both ranks).
ARGS = ["irf", "paper-coupler", "--model", "solid", "--element-size", "0.006", "--reduce", "5", "--no-full-irf",
        "--duration", "0.8"]
PROVENANCE = ("created", "command", "stages", "code_version")


def fibs(tmp_path, name, ranks, extra=()):
    exe = str(Path(sys.executable).with_name("fibs"))
    out = tmp_path / f"{name}.h5"
    cmd = [exe, *ARGS, *extra, "--out", str(out)]
    if ranks > 1:
        cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-n", str(ranks), *cmd]
    # this process's MPI (DOLFINx's, a singleton) put Open MPI's variables in its environment:
    # an mpirun that inherits them fails without a word
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMIX_", "ORTE_", "OPAL_"))}
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return out


def datasets(f):
    """name -> array (CSR groups as dense-comparable scipy matrices)."""
    from stepper.io.h5io import read_sparse

    out = {}

    def visit(name, obj):
        if isinstance(obj, h5py.Group) and obj.attrs.get("format") == "csr":
            out[name] = read_sparse(obj)
        elif isinstance(obj, h5py.Dataset) and not any(name.startswith(s + "/") for s in out):
            out[name] = obj[()]

    f.visititems(visit)
    return out


# Under mean-axis conditions (Tisserand frame) S1 q = 0 and I04 q = 0 hold by construction: those
# datasets are round-off, compared to the scale they have for a held body, mass (kg) and mass
# times length (kg m), not to their own largest entry.
ZERO_BY_CONSTRUCTION = {"mean-axis": {"inertia/S1": lambda f: f.attrs["mass"],
                                      "inertia/I04": lambda f: f.attrs["mass"] * f.attrs["length"]}}


def _scale(f, name, x, conditions):
    floors = [scale(f) for suffix, scale in ZERO_BY_CONSTRUCTION.get(conditions, {}).items() if name.endswith(suffix)]
    return max([abs(x).max(), 1e-300, *floors])


@pytest.mark.parametrize("conditions", [None, "mean-axis"])  # the preset's pinned-roller; the free body's
def test_two_ranks_write_the_serial_body_file(tmp_path, conditions):
    extra = [] if conditions is None else ["--reference-conditions", conditions]
    with h5py.File(fibs(tmp_path, "serial", 1, extra)) as a, h5py.File(fibs(tmp_path, "mpi", 2, extra)) as b:
        assert set(a.attrs) == set(b.attrs)
        for key in set(a.attrs) - set(PROVENANCE):
            x, y = a.attrs[key], b.attrs[key]
            assert (abs(x - y) <= SAME * abs(x)) if isinstance(x, float) else str(x) == str(y), key
        da, db = datasets(a), datasets(b)
        assert da.keys() == db.keys()
        for name, x in da.items():
            y = db[name]
            assert x.shape == y.shape, name
            if np.asarray(x).dtype.kind in "iu":
                np.testing.assert_array_equal(x, y, err_msg=name)
            else:
                diff = abs(x - y).max() / _scale(a, name, x, conditions)
                assert diff <= SAME, f"{name}: {diff:.2e}"
