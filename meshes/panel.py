"""A flat panel hinged along one edge: a thin box of tetrahedra, the bundled example of a
user mesh with physical groups (docs/user-meshes.md).

The panel spans x in [0, length] (away from the hinge), y in [-thickness/2, thickness/2] (it
bends in x-y, the plane of motion) and z in [-width/2, width/2]. The hinge line is the edge
x = 0, y = 0 along z; its face x = 0 is the surface the frame is held on. Physical groups:
surfaces ``hinge`` (x = 0) and ``tip`` (x = length), volume ``panel``.
"""
from pathlib import Path

from meshes.gmsh_session import add_physical_group, gmsh_model, write_msh

PHYSICAL = {"hinge": 1, "tip": 2, "panel": 3}
SOLAR_WING = (2.0, 1.0, 0.02)  # m: the solar wing's panel, length (from the hinge), width (along it), thickness
SOLAR_WING_SIZE = 0.055  # m: its elements in data/scenes/solar-wing.toml (30,837 dofs; 0.017 m: about 300k)
SOLAR_WING_MODES = 12  # fixed-interface modes (docs/scenes.md, "The solar wing": the convergence)


def panel_mesh(length: float, width: float, thickness: float, element_size: float, path: Path,
               order: int = 2) -> Path:
    """Tetrahedra of about ``element_size`` (m) through the panel; ``order`` 2 for quadratic elements."""
    if min(length, width, thickness, element_size) <= 0:
        raise ValueError("panel_mesh: need length, width, thickness and element_size > 0 (m), "
                         f"got {length}, {width}, {thickness}, {element_size}")
    with gmsh_model("panel") as gmsh:
        occ = gmsh.model.occ
        body = occ.addBox(0.0, -thickness / 2, -width / 2, length, thickness, width)
        occ.synchronize()
        faces = {}
        for dim, face in gmsh.model.getBoundary([(3, body)], oriented=False):
            x = occ.getCenterOfMass(dim, face)[0]
            if abs(x) < 1e-9 * length:
                faces["hinge"] = face
            elif abs(x - length) < 1e-9 * length:
                faces["tip"] = face
        for name in ("hinge", "tip"):
            add_physical_group(gmsh, 2, [faces[name]], name, PHYSICAL[name])
        add_physical_group(gmsh, 3, [body], "panel", PHYSICAL["panel"])
        gmsh.option.setNumber("Mesh.CharacteristicLengthMin", element_size)
        gmsh.option.setNumber("Mesh.CharacteristicLengthMax", element_size)
        gmsh.model.mesh.generate(3)
        gmsh.model.mesh.setOrder(order)
        return write_msh(gmsh, path)


def panel_step(length: float, width: float, thickness: float, path: Path, thickness_axis: str = "y") -> Path:
    """The panel's solid (no mesh, no groups) as a STEP file written by Gmsh's OpenCASCADE kernel:
    what a CAD tool would export (``fibs irf PANEL.step --group hinge=x=0 ...``). Built in metres
    (OCCTargetUnit M); the STEP writer converts to the millimetres it declares. The thickness runs
    along ``thickness_axis``: y (bending in x-y, as planar scenes need) or z (the panel spans
    x-y, hinged about y: the solar wing, data/scenes/solar-wing.toml)."""
    if min(length, width, thickness) <= 0:
        raise ValueError(f"panel_step: need length, width and thickness > 0 (m), got {length}, {width}, {thickness}")
    if thickness_axis not in ("y", "z"):
        raise ValueError(f"panel_step: thickness_axis is {thickness_axis!r}; use 'y' or 'z'")
    across = (thickness, width) if thickness_axis == "y" else (width, thickness)
    with gmsh_model("panel") as gmsh:
        gmsh.option.setString("Geometry.OCCTargetUnit", "M")
        gmsh.model.occ.addBox(0.0, -across[0] / 2, -across[1] / 2, length, *across)
        gmsh.model.occ.synchronize()
        gmsh.write(str(path))
    return Path(path)


def solar_wing_irf(step, out, element_size: float = SOLAR_WING_SIZE) -> list[str]:
    """The `fibs irf` arguments that make the solar wing's panel body file from its STEP file
    (``panel_step(*SOLAR_WING, path, thickness_axis="z")``), as data/scenes/solar-wing.toml's panel
    made_by gives them: aluminium, the hinge face (x = 0, the 1 m edge) rigid and held as the
    frame, the tip face (x = 2 m) averaged, Craig-Bampton on both, spatial data, IRFs at the
    scene's dt."""
    return ["irf", str(step), "--element-size", f"{element_size:g}", "--material", "E=70e9,rho=2700,nu=0.33",
            "--group", "hinge=x=0", "--group", f"tip=x={SOLAR_WING[0]:g}", "--frame", "hinge",
            "--reference-conditions", "clamped", "--interfaces", "hinge=rigid,tip=averaged", "--basis",
            "craig-bampton", "--reduce", str(SOLAR_WING_MODES), "--spatial", "--no-full-irf", "--dt", "1e-3",
            "--duration", "1", "--out", str(out)]


if __name__ == "__main__":
    import argparse

    p = argparse.ArgumentParser(description="write the example panel mesh (SI units)")
    p.add_argument("out", help="the .msh file to write")
    p.add_argument("--length", type=float, default=0.5, help="m, away from the hinge (default 0.5)")
    p.add_argument("--width", type=float, default=0.2, help="m, along the hinge (default 0.2)")
    p.add_argument("--thickness", type=float, default=0.01, help="m (default 0.01)")
    p.add_argument("--element-size", type=float, default=0.01, help="m (default 0.01)")
    a = p.parse_args()
    print(panel_mesh(a.length, a.width, a.thickness, a.element_size, Path(a.out)))
