"""A body file from a STEP file (no physical groups, as CAD writes it): meshed by Gmsh at a
given element size, its faces named on the command line (`fibs irf PART.step --group ...`),
and the errors a bad selector gives (file, option and fix named, no file left).

The bar is written in millimetres, as CAD files are, and must come back in metres. Expected
values: the box is meshed exactly (flat faces), so the mass and face areas are rho L T W and
the faces' areas to round-off; pinned-roller holds the end faces' means, a simply supported
bar, whose first bending frequency (in x-y, across the thickness T) is Euler-Bernoulli's
f1 = pi / (2 L^2) sqrt(E T^2 / (12 rho)) within 1 % (Timoshenko shear takes 0.3 % off at
T/L = 1/30).
"""
import math

import numpy as np
import pytest

pytestmark = pytest.mark.dolfinx

L, T, W, H = 0.3, 0.01, 0.02, 0.005  # length (x), thickness (y), width (z), element size (m)
E, RHO, NU = 70e9, 2700.0, 0.33
MATERIAL = f"E={E:g},rho={RHO:g},nu={NU:g}"


def _write_cad(path, *boxes):
    """OpenCASCADE boxes (x, y, z, dx, dy, dz) written to ``path``, the format by its suffix."""
    import gmsh

    gmsh.initialize(readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        for box in boxes:
            gmsh.model.occ.addBox(*box)
        gmsh.model.occ.synchronize()
        gmsh.write(str(path))
    finally:
        gmsh.finalize()


@pytest.fixture(scope="module")
def step_file(tmp_path_factory):
    """The bar as a STEP file in mm, and the tag Gmsh gives its face y = +T/2 on reading it."""
    import gmsh

    path = tmp_path_factory.mktemp("cad") / "bar.step"
    mm = 1e3
    _write_cad(path, (0.0, -T / 2 * mm, -W / 2 * mm, L * mm, T * mm, W * mm))
    gmsh.initialize(readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(str(path))
        top = next(t for _, t in gmsh.model.getEntities(2)
                   if abs(gmsh.model.occ.getCenterOfMass(2, t)[1] - T / 2 * mm) < 1e-6 * mm)
    finally:
        gmsh.finalize()
    return path, top


@pytest.fixture(scope="module")
def bar_body(step_file, cli_body_file):
    path, top = step_file
    return cli_body_file("bar", [str(path), "--element-size", str(H), "--material", MATERIAL,
                                 "--group", "hinge=x=0", "--group", f"tip=box:{L},-1,-1,{L},1,1",
                                 "--group", f"top=faces:{top}", "--frame", "hinge", "--roller", "tip",
                                 "--interfaces", "top", "--reduce", "6", "--no-full-irf", "--duration", "0.01"])


def test_mass_and_faces_are_the_bar_s_in_metres(bar_body):
    b = bar_body
    assert b.attrs["mass"] == pytest.approx(RHO * L * T * W, rel=1e-10)
    assert b.attrs["length"] == pytest.approx(L, rel=1e-12)
    assert set(b.interfaces) == {"hinge", "tip", "top"}
    for name, area, centroid in (("hinge", T * W, [0.0, 0.0, 0.0]), ("tip", T * W, [L, 0.0, 0.0]),
                                 ("top", L * W, [L / 2, T / 2, 0.0])):
        face = b.interfaces[name]
        assert face.weights.sum() == pytest.approx(area, rel=1e-10), name
        np.testing.assert_allclose(face.centroid, centroid, atol=1e-12 * L, err_msg=name)


def test_first_bending_frequency_is_euler_bernoulli_s(bar_body):
    f_eb = math.pi / (2 * L**2) * math.sqrt(E * T**2 / (12 * RHO))
    assert bar_body.coordinates("full").frequencies_hz[0] == pytest.approx(f_eb, rel=0.01)


BAD = {
    "unknown selector": (["--group", "hinge=plane:0"], "bar.step: argument --group: 'hinge=plane:0' is not NAME=SELECTOR"),
    "plane without a face": (["--group", "hinge=x=0.1"], "bar.step: --group hinge=x=0.1: no face of the geometry lies in the plane x = 0.1 m"),
    "empty box": (["--group", "hinge=box:0.1,-1,-1,0.2,1,1"], "no face of the geometry lies inside that box"),
    "unknown face tag": (["--group", "hinge=faces:99"], "bar.step: --group hinge=faces:99: face 99 is not a face"),
    "group not given": ([], "bar.step: physical group 'hinge' (--frame): is not in the mesh (it has: body (volume)). Fix: "
                            "name one of its surface groups, or add it (--group hinge=x=VALUE"),
    "no element size": (["--group", "hinge=x=0"], "argument --element-size: is missing"),
}


def test_an_assembly_of_two_solids_is_refused(tmp_path, capsys):
    from fibs.cli import main

    path = tmp_path / "two.step"
    _write_cad(path, (0, 0, 0, 100, 10, 10), (200, 0, 0, 100, 10, 10))
    assert main(["irf", str(path), "--element-size", str(H), "--material", MATERIAL, "--reference-conditions",
                 "mean-axis", "--out", str(tmp_path / "body.h5")]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "two.step: geometry: holds 2 solids" in err and "Fix:" in err, err
    assert not (tmp_path / "body.h5").exists()


@pytest.mark.parametrize("case", list(BAD))
def test_bad_selector_is_named_with_its_fix(step_file, tmp_path, capsys, case):
    from fibs.cli import main

    options, expected = BAD[case]
    size = [] if case == "no element size" else ["--element-size", str(H)]
    out = tmp_path / "body.h5"
    assert main(["irf", str(step_file[0]), *size, *options, "--material", MATERIAL, "--frame", "hinge",
                 "--reference-conditions", "clamped", "--reduce", "6", "--no-full-irf", "--out", str(out)]) == 2
    errors = [line for line in capsys.readouterr().err.splitlines() if line.startswith("fibs: error: ")]
    assert len(errors) == 1 and expected in errors[0] and "Fix:" in errors[0], errors
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("body, option", [("paper-coupler", ["--group", "a=x=0"]),
                                          ("panel.msh", ["--group", "a=x=0"]),
                                          ("panel.msh", ["--element-size", "0.01"])])
def test_geometry_options_elsewhere_are_refused(tmp_path, capsys, body, option):
    from fibs.cli import main

    mesh = ["--material", MATERIAL, "--frame", "hinge", "--roller", "tip"] if body.endswith(".msh") else []
    assert main(["irf", str(tmp_path / body) if body.endswith(".msh") else body, *option, *mesh,
                 "--out", str(tmp_path / "body.h5")]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert f"argument {option[0]}: applies to" in err and "Fix: leave it out" in err, err
    assert not list(tmp_path.iterdir())


GEO_SCRIPT = f"""SetFactory("OpenCASCADE");
Box(1) = {{0, {-T / 2}, {-W / 2}, {L}, {T}, {W}}};
Physical Surface("hinge") = {{1}};
Physical Surface("tip") = {{2}};
Physical Volume("body") = {{1}};
"""  # OpenCASCADE numbers a box's faces x = 0, x = L, y-, y+, z-, z+


@pytest.fixture(scope="module", params=["brep", "geo"])
def other_format_body(request, tmp_path_factory, cli_body_file):
    """The bar as BREP and as a .geo script (both in m); the .geo names its own end faces. (IGES
    goes through the same OpenCASCADE reader as STEP, but Debian's Gmsh 4.8 cannot write one.)"""
    path = tmp_path_factory.mktemp("cad") / f"bar.{request.param}"
    if request.param == "geo":
        path.write_text(GEO_SCRIPT)
    else:
        _write_cad(path, (0.0, -T / 2, -W / 2, L, T, W))
    groups = [] if request.param == "geo" else ["--group", "hinge=x=0", "--group", f"tip=x={L}"]
    return cli_body_file(f"bar-{request.param}", [str(path), "--element-size", str(H), "--material", MATERIAL,
                                                  *groups, "--frame", "hinge", "--roller", "tip", "--reduce", "6",
                                                  "--no-full-irf", "--duration", "0.01"])


def test_brep_and_geo_give_the_bar(other_format_body):
    """Each format: the bar's mass and end faces in metres, and Euler-Bernoulli's f1 within 1 %."""
    b = other_format_body
    assert b.attrs["mass"] == pytest.approx(RHO * L * T * W, rel=1e-10)
    for name, centroid in (("hinge", [0.0, 0.0, 0.0]), ("tip", [L, 0.0, 0.0])):
        assert b.interfaces[name].weights.sum() == pytest.approx(T * W, rel=1e-10), name
        np.testing.assert_allclose(b.interfaces[name].centroid, centroid, atol=1e-12 * L, err_msg=name)
    f_eb = math.pi / (2 * L**2) * math.sqrt(E * T**2 / (12 * RHO))
    assert b.coordinates("full").frequencies_hz[0] == pytest.approx(f_eb, rel=0.01)
