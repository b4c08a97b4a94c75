"""The deformed solid in ParaView (issue 24 item 4): a solid body file keeps its mesh and its
reduction's stress modes, `fibs run` writes an XDMF time series of the deformed mesh, ParaView
itself (pvbatch, headless) opens it, and `fibs render` makes PNG frames of it.

The XDMF's values are checked against what the stepper recorded by another path: a sensor at
a node of the coupler (its position, velocity and elastic displacement in the result file,
from the sensor's displacement map), and the stress modes against fields of known stress.
"""
import xml.etree.ElementTree as ET

import h5py
import numpy as np
import pytest
from paraview_reading import needs_pvbatch, paraview_steps

from fibs.render import render
from fibs.presets import PAPER_COUPLER
from stepper.io.body_file import BodyFileError, read_body, read_mesh, stress_modes
from stepper.io.h5io import seal

pytestmark = pytest.mark.dolfinx

C = PAPER_COUPLER
TIMES = (0.0, 0.01, 0.02)  # s, the configurations written

SCENE = """
name = "solid-slider-crank"
effects = ["floating_frame", "elasticity", "centrifugal", "coriolis"]
[solver]
method = "ibs-reduced"
dt = 1e-4
duration = {duration}
[[bodies]]
name = "crank"
kind = "rigid"
mass = 0.033377851148064755
inertia = 6.258347090262141e-05
centre = [0.075, 0.0]
outline = [[0.0, 0.0], [0.15, 0.0]]
angular_velocity = 25.0
[[bodies]]
name = "coupler"
kind = "flexible"
position = [0.15, 0.0]
body_file = "{body_file}"
[[bodies]]
name = "slider"
kind = "point_mass"
mass = 0.033377851148064755
position = [0.45, 0.0]
[[joints]]
name = "O"
kind = "revolute"
a = {{ body = "crank", point = [0.0, 0.0] }}
ground = [0.0, 0.0]
[[joints]]
name = "A"
kind = "revolute"
a = {{ body = "crank", point = [0.15, 0.0] }}
b = {{ body = "coupler", point = [0.0, 0.0] }}
[[joints]]
name = "B"
kind = "revolute"
a = {{ body = "coupler", point = [0.3, 0.0] }}
b = {{ body = "slider" }}
[[joints]]
name = "guide"
kind = "slider"
a = {{ body = "slider" }}
[initial]
independent_velocities = ["crank.angular_velocity"]
[[sensors]]
name = "node"
body = "coupler"
point = [{x!r}, {y!r}]
[output]
xdmf = true
configurations = {times}
"""


def _coupler(folder, order):
    from irf_gen.body_builder import IRFSettings, build_body, write_body_file
    from irf_gen.solid_model import solid_beam_model

    model = solid_beam_model(C.length, C.radius, C.E, C.rho, C.nu, 0.004, degree=2, order=order)
    body = build_body(model, C.reference_conditions, IRFSettings(dt=1e-4, duration=0.05), reduce_k=5,
                      irf_sets=("reduction",), name="coupler")
    return model, write_body_file(folder / f"coupler-order{order}.h5", body)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """The paper's slider-crank with a solid coupler (9.8k dofs, k = 5), 0.02 s, through `fibs run`."""
    from fibs.cli import main

    folder = tmp_path_factory.mktemp("xdmf")
    model, path = _coupler(folder, order=2)
    X = model.node_coords
    on_plane = np.flatnonzero((np.abs(X[:, 2]) < 1e-12) & (np.abs(X[:, 1]) > 0.5 * C.radius))
    node = int(on_plane[np.argmin(np.abs(X[on_plane, 0] - 0.2))])  # a node off the axis near x = 0.2 m
    scene = folder / "scene.toml"
    scene.write_text(SCENE.format(duration=TIMES[-1], body_file=path, x=X[node, 0], y=X[node, 1], times=list(TIMES)))
    result = folder / "run.h5"
    assert main(["run", str(scene), "--out", str(result)]) == 0
    return {"model": model, "body_file": path, "node": node, "result": result,
            "xdmf": result.with_suffix(".coupler.xdmf")}


def _sensor_at(result, times):
    """The node sensor's recorded position, velocity, displacement at ``times`` (rows)."""
    with h5py.File(result) as f:
        t = f["time"][()]
        rows = [int(np.argmin(np.abs(t - s))) for s in times]
        return {k: f[f"sensors/node/{k}"][()][rows] for k in ("position", "velocity", "displacement")}


def _bending_field(X, kappa, nu):
    """Pure bending about z at curvature kappa (1/m): sigma_xx = -E kappa y, all else 0."""
    x, y, z = X.T
    return np.column_stack([-kappa * x * y, kappa / 2 * (x**2 + nu * (y**2 - z**2)), kappa * nu * y * z])[:, :, None]


def test_stress_of_fields_of_known_stress(tmp_path):
    """Nodal stress on straight 10-node cells: a uniform strain and pure bending (a quadratic
    displacement, in the P2 space) give their exact stress at every node."""
    from irf_gen.mesh_fields import nodal_stress
    from irf_gen.solid_model import solid_beam_model

    model = solid_beam_model(C.length, C.radius, C.E, C.rho, C.nu, 0.004, degree=2, order=1)
    X, cells = model.node_coords, model.cells
    assert cells.shape[1] == 10 and np.unique(cells).size == X.shape[0]
    eps = np.array([[1e-3, 2e-4, 0.0], [2e-4, -3e-4, 1e-4], [0.0, 1e-4, 5e-4]])
    lam, mu = C.E * C.nu / ((1 + C.nu) * (1 - 2 * C.nu)), C.E / (2 * (1 + C.nu))
    sigma = 2 * mu * eps + lam * np.trace(eps) * np.eye(3)
    voigt = np.array([sigma[i, j] for i, j in ((0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1))])
    uniform = nodal_stress(X, cells, (X @ eps.T)[:, :, None], C.E, C.nu)[:, :, 0]
    assert np.abs(uniform - voigt).max() <= 1e-9 * np.abs(voigt).max()
    kappa = 0.05
    bending = nodal_stress(X, cells, _bending_field(X, kappa, C.nu), C.E, C.nu)[:, :, 0]
    expected = np.zeros_like(bending)
    expected[:, 0] = -C.E * kappa * X[:, 1]
    assert np.abs(bending - expected).max() <= 1e-8 * C.E * kappa * C.radius


def test_body_file_keeps_mesh_and_stress_modes(run):
    """The file's cells are the model's; its stress modes are the stress of the reduction's basis
    vectors (float32), and a beam's file (no mesh) still loads, with neither."""
    from irf_gen.mesh_fields import nodal_fields, nodal_stress

    body = read_body(run["body_file"])
    try:
        mesh, S = read_mesh(body), stress_modes(body, "reduction")
        assert mesh.cell_type == "tetra10" and np.array_equal(mesh.cells, run["model"].cells)
        cs = body.coordinates("reduction")
        fields = nodal_fields(cs.basis, body.dof_node, body.dof_component, body.node_coords.shape[0])
        exact = nodal_stress(body.node_coords, mesh.cells, fields, C.E, C.nu)
        assert S.dtype == np.float32 and S.shape == (body.node_coords.shape[0], 6, cs.n)
        assert np.abs(S - exact).max() <= 1e-6 * np.abs(exact).max()
        assert stress_modes(body, "full") is None  # n_nodes x 6 x n_dofs: quadratic in the mesh, not stored
    finally:
        body.close()


def test_older_and_beam_files_load_without_mesh():
    from pathlib import Path

    beam = read_body(Path(__file__).resolve().parent.parent / "data" / "bodies" / "coupler-8el-k5.h5")
    try:
        assert read_mesh(beam) is None and stress_modes(beam, "reduction") is None
    finally:
        beam.close()


def test_a_bad_cell_type_is_refused_in_one_line(run, tmp_path):
    bad = tmp_path / "bad.h5"
    bad.write_bytes(run["body_file"].read_bytes())
    with h5py.File(bad, "r+") as f:
        f["mesh/cells"].attrs["cell_type"] = "hexahedron"
    seal(bad)
    body = read_body(bad)
    try:
        with pytest.raises(BodyFileError, match=r"mesh/cells: has attribute cell_type 'hexahedron'.*Fix:"):
            read_mesh(body)
    finally:
        body.close()


def test_xdmf_reads_back_as_the_recorded_motion(run):
    """Without ParaView: the XDMF's XML and arrays (h5py) hold one grid per configuration time,
    the file's cells, and at the sensor's node the recorded position, velocity and displacement."""
    root = ET.parse(run["xdmf"]).getroot()
    grids = root.findall("./Domain/Grid/Grid")
    assert [float(g.find("Time").get("Value")) for g in grids] == list(TIMES)
    assert {g.find("Topology").get("TopologyType") for g in grids} == {"Tetrahedron_10"}
    recorded, k = _sensor_at(run["result"], TIMES), run["node"]
    with h5py.File(run["xdmf"].with_suffix(".h5")) as f:
        assert np.array_equal(f["cells"][()], run["model"].cells)
        for i in range(len(TIMES)):
            step = f[f"steps/{i}"]
            assert step["points"].shape == (run["model"].node_coords.shape[0], 3)
            assert np.allclose(step["points"][k, :2], recorded["position"][i], rtol=0, atol=1e-12)
            assert np.allclose(step["velocity"][k, :2], recorded["velocity"][i], rtol=1e-6, atol=1e-9)
            assert np.allclose(step["displacement"][k, :2], recorded["displacement"][i], rtol=1e-6, atol=1e-15)
            s = np.column_stack([step[f"stress_{c}"][()] for c in ("xx", "yy", "zz", "yz", "xz", "xy")])
            vm = np.sqrt(0.5 * ((s[:, 0] - s[:, 1])**2 + (s[:, 1] - s[:, 2])**2 + (s[:, 2] - s[:, 0])**2)
                         + 3 * (s[:, 3:]**2).sum(axis=1))
            assert np.allclose(step["von_mises"][()], vm, rtol=1e-5, atol=1e-6 * vm.max())
        assert np.abs(f[f"steps/{len(TIMES) - 1}/displacement"][()]).max() > 1e-5  # the coupler does bend
    import meshio  # another XDMF reader: the cells, and the last step's displacement

    with meshio.xdmf.TimeSeriesReader(str(run["xdmf"])) as reader:
        _, cells = reader.read_points_cells()
        assert reader.num_steps == len(TIMES) and cells[0].type == "tetra10"
        t, point_data, _ = reader.read_data(len(TIMES) - 1)
        assert t == TIMES[-1]
        assert np.allclose(point_data["displacement"][k, :2], recorded["displacement"][-1], rtol=1e-6, atol=1e-15)



@needs_pvbatch
def test_paraview_opens_the_series(run):
    """ParaView itself (pvbatch, headless): the node and cell counts, quadratic tetrahedra (VTK
    cell type 24), the time steps, and the displacement and position of the sensor's node
    against the result file."""
    seen = paraview_steps(run["xdmf"], run["node"])
    assert seen["times"] == pytest.approx(list(TIMES), abs=1e-15)
    recorded, n_nodes = _sensor_at(run["result"], TIMES), run["model"].node_coords.shape[0]
    for i, step in enumerate(seen["steps"]):
        assert (step["points"], step["cells"], step["cell_type"]) == (n_nodes, run["model"].cells.shape[0], 24)
        assert np.allclose(step["position"][:2], recorded["position"][i], rtol=0, atol=1e-12)
        assert np.allclose(step["displacement"][:2], recorded["displacement"][i], rtol=1e-6, atol=1e-15)
    assert abs(seen["steps"][-1]["displacement"][1]) > 1e-5


@needs_pvbatch
def test_render_writes_frames(run, tmp_path):
    import matplotlib.image as mpimg

    frames = render(run["xdmf"], tmp_path / "frames")
    assert [p.name for p in frames] == [f"frame_{i:04d}.png" for i in range(len(TIMES))]
    image = mpimg.imread(frames[-1])
    assert image.shape[:2] == (720, 1280) and np.ptp(image[..., :3]) > 0.5  # the body drawn, not a blank frame


def test_render_without_pvbatch_says_so_in_one_line(run, tmp_path, monkeypatch, capsys):
    from fibs.cli import main

    monkeypatch.setenv("PATH", str(tmp_path))  # no pvbatch on it
    assert main(["render", str(run["xdmf"]), "--out", str(tmp_path / "frames")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fibs: error: pvbatch: pvbatch is not installed (Debian: apt-get")


def test_pvbatch_without_paraview_s_python_modules_says_so_in_one_line(run, tmp_path, monkeypatch, capsys):
    """Debian's paraview without python3-paraview (installed without its recommends): pvbatch is
    there but cannot import paraview.simple; said before it runs, not as its traceback."""
    import importlib.util

    from fibs.cli import main

    (tmp_path / "pvbatch").write_text("#!/bin/sh\nexit 1\n")
    (tmp_path / "pvbatch").chmod(0o755)
    monkeypatch.setenv("PATH", str(tmp_path))
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "paraview" else real(name, *a))
    assert main(["render", str(run["xdmf"]), "--out", str(tmp_path / "frames")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "python3-paraview" in err[0] and "ParaView's Python modules are not" in err[0]
