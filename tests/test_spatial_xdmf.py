"""The deformed solid of a spatial scene in ParaView (issue 24 items 4 and 6): `fibs run` of the
solar wing (data/scenes/solar-wing.toml, on a coarse 0.3 m panel from the scene's own STEP and
`fibs irf` commands, its first 0.4 s of deployment) writes RESULT.panel.xdmf, x = R + A (X + u)
over the panel's mesh, and ParaView itself (pvbatch, headless) reads it.

What the XDMF holds at a mesh node is checked against a sensor placed at that node, which the
stepper records by another path (the sensor's interpolation of the reduction, its frame from the
recorded quaternion, not the basis over the mesh nodes that the XDMF writer uses): position to
round-off, elastic displacement in the body frame, and a configuration time per step. SI units.
"""
from pathlib import Path

import h5py
import numpy as np
import pytest
from paraview_reading import needs_pvbatch, paraview_steps

pytestmark = pytest.mark.dolfinx
SCENE = Path(__file__).parent.parent / "data" / "scenes" / "solar-wing.toml"
TIMES = (0.0, 0.2, 0.4)  # s: the configurations written (the panel turns by about 9e-3 rad by 0.4 s: its corner moves 19 mm)


@pytest.fixture(scope="module")
def wing(tmp_path_factory):
    """The panel's body file, a sensor at its far corner's node, the scene run by `fibs run`."""
    from fibs.cli import main
    from meshes.panel import SOLAR_WING, panel_step, solar_wing_irf
    from stepper.io.body_file import read_body

    folder = tmp_path_factory.mktemp("spatial-xdmf")
    step = panel_step(*SOLAR_WING, folder / "solar-wing-panel.step", thickness_axis="z")
    assert main(solar_wing_irf(step, folder / "solar-wing-panel.h5", 0.3)) == 0
    body = read_body(folder / "solar-wing-panel.h5")
    try:
        X = body.node_coords
    finally:
        body.close()
    node = int(np.argmax(X @ [1.0, 1.0, 1.0]))  # the corner at the tip, +y, +z
    text = SCENE.read_text().replace("duration = 20.0", f"duration = {TIMES[-1]}")
    text = text[:text.index("configurations = ")] + f"configurations = {list(TIMES)}\n"
    text += f'\n[[sensors]]\nname = "corner"\nbody = "panel"\npoint = {X[node].tolist()}\n'
    (folder / "solar-wing.toml").write_text(text)
    result = folder / "wing.h5"
    assert main(["run", str(folder / "solar-wing.toml"), "--out", str(result)]) == 0
    with h5py.File(result) as f:
        t = f["time"][()]
        rows = [int(np.argmin(np.abs(t - s))) for s in TIMES]
        sensor = {k: f[f"sensors/corner/{k}"][()][rows] for k in ("position", "displacement")}
    return {"xdmf": result.with_suffix(".panel.xdmf"), "node": node, "n_nodes": X.shape[0], "X": X[node],
            "sensor": sensor}


def test_the_xdmf_holds_the_sensor_s_motion_at_its_node(wing):
    """Without ParaView (meshio): one step per configuration, quadratic tetrahedra, and at the
    node the sensor's position and elastic displacement; the panel has turned and deformed."""
    import meshio

    with meshio.xdmf.TimeSeriesReader(str(wing["xdmf"])) as reader:
        points, cells = reader.read_points_cells()
        assert reader.num_steps == len(TIMES) and cells[0].type == "tetra10" and points.shape[0] == wing["n_nodes"]
        steps = [reader.read_data(i) for i in range(len(TIMES))]
    k, sensor = wing["node"], wing["sensor"]
    assert [t for t, _, _ in steps] == pytest.approx(list(TIMES), abs=1e-12)
    for i, (_, data, _) in enumerate(steps):
        assert np.allclose(data["displacement"][k], sensor["displacement"][i], rtol=1e-6, atol=1e-15)
    moved = np.linalg.norm(sensor["position"][-1] - sensor["position"][0])
    assert moved > 0.01 and np.abs(sensor["displacement"][-1]).max() > 1e-6  # turned by the hinge, and bent


@needs_pvbatch
def test_paraview_opens_the_spatial_series(wing):
    """ParaView itself: the node and cell counts, quadratic tetrahedra (VTK type 24), the time
    steps, and at the node the sensor's inertial position (3 components) and displacement."""
    seen = paraview_steps(wing["xdmf"], wing["node"])
    assert seen["times"] == pytest.approx(list(TIMES), abs=1e-12)
    for i, step in enumerate(seen["steps"]):
        assert step["points"] == wing["n_nodes"] and step["cell_type"] == 24
        assert np.allclose(step["position"], wing["sensor"]["position"][i], rtol=0, atol=1e-12)
        assert np.allclose(step["displacement"], wing["sensor"]["displacement"][i], rtol=1e-6, atol=1e-15)
