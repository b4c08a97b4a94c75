"""A body file from a user-style Gmsh mesh with physical groups (the bundled panel), and the
errors a bad mesh or material gives (file, group or key named, with the fix, no file left).

Expected values: the box's volume and faces are meshed exactly (flat faces), so the mass and
the interface areas are exact to round-off; the first bending frequency against the
Euler-Bernoulli beam.
"""
import math

import numpy as np
import pytest

from tolerances import roundoff

pytestmark = pytest.mark.dolfinx

L, W, T, H = 0.2, 0.1, 0.01, 0.01  # panel length, width (along the hinge), thickness, element size (m)
E, RHO, NU = 70e9, 2700.0, 0.33
MATERIAL = f"E={E:g},rho={RHO:g},nu={NU:g}"
SWING = 0.05  # s: the hinged panel falls from horizontal under gravity


@pytest.fixture(scope="module")
def meshes(tmp_path_factory):
    """The panel, and copies with a curve group added (an edge of the hinge face) and with
    the volume group removed."""
    import gmsh

    from meshes.panel import panel_mesh

    folder = tmp_path_factory.mktemp("meshes")
    panel = panel_mesh(L, W, T, H, folder / "panel.msh")
    variants = {"panel": panel}
    for name in ("with_curve", "no_volume"):
        gmsh.initialize(readConfigFiles=False)
        try:
            gmsh.option.setNumber("General.Terminal", 0)
            gmsh.open(str(panel))
            if name == "with_curve":
                edge = next(c for d, c in gmsh.model.getBoundary([(2, 1)], oriented=False))
                gmsh.model.setPhysicalName(1, gmsh.model.addPhysicalGroup(1, [edge], 10), "hinge_line")
            else:  # Gmsh 4.11 refuses to remove one group of a file it read: remove all, add the faces back
                faces = {tag: list(gmsh.model.getEntitiesForPhysicalGroup(2, tag)) for tag in (1, 2)}
                gmsh.model.removePhysicalGroups()
                for tag, face in ((1, "hinge"), (2, "tip")):
                    gmsh.model.setPhysicalName(2, gmsh.model.addPhysicalGroup(2, faces[tag], tag), face)
            gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
            gmsh.write(str(folder / f"{name}.msh"))
        finally:
            gmsh.finalize()
        variants[name] = folder / f"{name}.msh"
    return variants


@pytest.fixture(scope="module")
def panel_body(meshes, cli_body_file):
    return cli_body_file("panel", [str(meshes["panel"]), "--material", MATERIAL, "--frame", "hinge", "--roller",
                                   "tip", "--reduce", "6", "--no-full-irf", "--duration", str(SWING)])


def test_mass_and_interfaces_are_the_box_s(panel_body):
    b = panel_body
    assert b.attrs["mass"] == pytest.approx(RHO * L * W * T, rel=1e-10)
    assert set(b.interfaces) == {"hinge", "tip"}
    for name, x in (("hinge", 0.0), ("tip", L)):
        face = b.interfaces[name]
        assert face.weights.sum() == pytest.approx(W * T, rel=1e-10)
        np.testing.assert_allclose(face.centroid, [x, 0.0, 0.0], atol=1e-12 * L)
        assert np.all(np.abs(b.node_coords[face.nodes, 0] - x) < 1e-12)
    assert b.coordinates("full").sparse and b.coordinates("reduction").irf is not None


def test_first_bending_frequency_is_the_beam_s(panel_body):
    """Pinned-roller holds the face means: a simply supported strip. Euler-Bernoulli
    f1 = pi / (2 L^2) sqrt(E I / (rho A)); Timoshenko shear takes 0.4 % off at t/L = 1/20 and
    the free-edged strip's anticlastic stiffening (W/t = 10) adds a little: within 1 %."""
    f_eb = math.pi / (2 * L**2) * math.sqrt(E * T**2 / (12 * RHO))
    assert panel_body.coordinates("full").frequencies_hz[0] == pytest.approx(f_eb, rel=0.01)


def test_a_point_at_an_interface_moves_with_the_face_mean(panel_body):
    from stepper.model.material_points import material_point

    red = panel_body.coordinates("reduction")
    face = panel_body.interfaces["tip"]
    p0, N = material_point(panel_body, red, L, 0.0)
    y_rows = red.basis.toarray()[3 * face.nodes + 1]  # DOLFINx's blocked dofs: node j has 3j, 3j+1, 3j+2
    # the same weighted mean summed in another order: a rounding per face node
    np.testing.assert_allclose(N[1], face.weights @ y_rows / face.weights.sum(),
                               atol=roundoff(y_rows, 2 * face.nodes.size))
    np.testing.assert_allclose(p0, [L, 0.0], atol=1e-12 * L)


def test_hinged_panel_falls_like_the_rigid_pendulum(panel_body, tmp_path):
    """A scene: the panel hinged at its hinge face's centroid (a revolute joint acting on the
    face mean), gravity -y, from rest along x. Its frame is the chord hinge-tip, so the
    panel's sag (tip 9 um, 5e-5 rad) does not turn it: the frame angle is the rigid box's,
    theta'' = -g (L/2) cos(theta) / (L^2/3 + t^2/12)."""
    import h5py
    from scipy.integrate import solve_ivp

    from fibs.cli import main

    scene = tmp_path / "swing.toml"
    scene.write_text(f'''name = "panel-swing"
units = "SI"
effects = ["floating_frame", "elasticity", "centrifugal", "coriolis", "gravity"]
gravity = [0.0, -9.81]
[solver]
method = "ibs-reduced"
dt = 1e-4
duration = {SWING}
[[bodies]]
name = "panel"
kind = "flexible"
body_file = "{panel_body.path}"
[[joints]]
name = "hinge"
kind = "revolute"
a = {{ body = "panel", point = [0.0, 0.0] }}
''')
    assert main(["run", str(scene), "--out", str(tmp_path / "swing.h5")]) == 0
    with h5py.File(tmp_path / "swing.h5") as f:
        t, theta = f["time"][()], f["bodies/panel/angle"][()]
    rigid = solve_ivp(lambda _, y: [y[1], -9.81 * L / 2 * math.cos(y[0]) / (L**2 / 3 + T**2 / 12)], (0.0, SWING),
                      [0.0, 0.0], t_eval=t, rtol=1e-12, atol=1e-14).y[0]
    assert theta[-1] < -0.09  # it does swing
    assert np.abs(theta - rigid).max() < 1e-5


BAD = {
    "missing group": (["--frame", "hinges", "--roller", "tip"], "physical group 'hinges' (--frame): is not in the mesh"),
    "volume as frame": (["--frame", "panel", "--roller", "tip"], "physical group 'panel' (--frame): is a volume"),
    "curve as frame": (["--frame", "hinge_line", "--roller", "tip"], "'hinge_line' (--frame): is a curve"),
    "no volume": (["--frame", "hinge", "--roller", "tip"], "none is a volume"),
    "frame off x = 0": (["--frame", "tip", "--roller", "hinge"], "'tip' (--frame): its centroid is at x = 0.2"),
    "roller missing": (["--frame", "hinge"], "argument --roller: is missing"),
    "rigid modes left": (["--frame", "hinge", "--roller", "hinge"], "leave 2 rigid-body motions"),
    "nu 0.5": (["--frame", "hinge", "--roller", "tip", "--material", "E=70e9,rho=2700,nu=0.5"], "key 'nu' is 0.5"),
    "E 0": (["--frame", "hinge", "--roller", "tip", "--material", "E=0,rho=2700,nu=0.3"], "key 'E' is 0"),
    "key missing": (["--frame", "hinge", "--roller", "tip", "--material", "E=7e10,rho=2700"], "key 'nu' is missing"),
}
MESH_OF = {"curve as frame": "with_curve", "no volume": "no_volume"}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_input_is_named_with_its_fix(meshes, tmp_path, capsys, case):
    from fibs.cli import main

    options, expected = BAD[case]
    if "--material" not in options:
        options = options + ["--material", MATERIAL]
    out = tmp_path / "body.h5"
    assert main(["irf", str(meshes[MESH_OF.get(case, "panel")]), *options, "--reduce", "6", "--no-full-irf",
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith("fibs: error: ") and expected in err and "Fix:" in err, err
    assert not list(tmp_path.iterdir())
