"""The files in data/: a stored body file still loads and runs without DOLFINx, and the
stored reference result is what its script computes."""
import subprocess
import sys
from pathlib import Path

import numpy as np

import slider_crank_rigid

DATA = Path(__file__).parent.parent / "data"


def test_stored_body_file_runs_without_dolfinx():
    """A version-1 body file from data/bodies drives ibs-reduced = ffr-reduced in a process
    where importing DOLFINx, Gmsh or PETSc fails: the stepper needs only the file."""
    script = f"""
import sys
for name in ("dolfinx", "gmsh", "petsc4py", "ufl"):
    sys.modules[name] = None  # any import of them now raises ImportError
sys.path.insert(0, {str(DATA.parent)!r})
from fibs.examples import paper_slider_crank
from stepper.io.body_file import read_body
from fibs.metrics import r_squared
from stepper.solve.newmark import Newmark
from stepper.simulate import simulate
body = read_body({str(DATA / "bodies" / "coupler-8el-k5.h5")!r})
w = []
for method in ("ffr-reduced", "ibs-reduced"):
    ex = paper_slider_crank(body, method, 1e-4, 0.05)
    out = simulate(ex.problem, Newmark(1e-4), 0.05, ex.sensors, show_progress=False)
    w.append(out.recorder.angle("crank")["angular_velocity"])
print(r_squared(w[0], w[1]))
"""
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert float(done.stdout.strip().splitlines()[-1]) >= 0.999999


def test_stored_spatial_body_file_runs_without_dolfinx():
    """The spatial body file of make setup's warm-up drives the spatial loop without DOLFINx, Gmsh
    or PETSc: ibs-reduced = ffr-reduced on the free beam (a tip force and torque, 0.01 s)."""
    script = f"""
import sys
for name in ("dolfinx", "gmsh", "petsc4py", "ufl"):
    sys.modules[name] = None
sys.path.insert(0, {str(DATA.parent)!r})
from fibs.metrics import r_squared
from fibs.warm_up import SPATIAL_BODY, free_beam
from stepper.scene.parse import build, parse_scene
from stepper.simulate import simulate
v = []
for method in ("ffr-reduced", "ibs-reduced"):
    raw = free_beam(method, "auto")
    raw["solver"]["duration"] = 0.01
    scene = parse_scene(raw, SPATIAL_BODY.parent / "check.toml")
    problem, sensors = build(scene)
    out = simulate(problem, scene.newmark, 0.01, sensors, show_progress=False)
    v.append(out.recorder.point("tip")["velocity"])
print(min(r_squared(v[0][:, a], v[1][:, a]) for a in range(3)))
"""
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert float(done.stdout.strip().splitlines()[-1]) >= 0.999999


def test_stored_reference_is_reproducible(tmp_path):
    fresh = np.loadtxt(slider_crank_rigid.write_csv(tmp_path / "ref.csv"), delimiter=",", skiprows=1)
    stored = np.loadtxt(DATA / "reference" / "slider_crank_rigid.csv", delimiter=",", skiprows=1)
    # solve_ivp's rtol 1e-12 per step, over the 17 rad of a second: the step sequence (and so the
    # result's last digits) differs between CPUs, by 1.6e-10 rad/s of 25 measured (AMD EPYC)
    assert stored.shape == fresh.shape and np.allclose(stored, fresh, rtol=1e-9, atol=1e-12)
    # and it is the physics it claims: energy J(theta) theta_dot^2 / 2 constant, slider on its track
    J = np.array([slider_crank_rigid.inertia_J(th) for th in stored[:, 1]])
    assert np.ptp(J * stored[:, 2] ** 2) / (J[0] * 25.0**2) < 1e-10
