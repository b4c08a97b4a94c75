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


def panel_step(length: float, width: float, thickness: float, path: Path) -> Path:
    """The panel's solid (no mesh, no groups) as a STEP file written by Gmsh's OpenCASCADE kernel:
    what a CAD tool would export (``fibs irf PANEL.step --group hinge=x=0 ...``). Built in metres
    (OCCTargetUnit M); the STEP writer converts to the millimetres it declares."""
    if min(length, width, thickness) <= 0:
        raise ValueError(f"panel_step: need length, width and thickness > 0 (m), got {length}, {width}, {thickness}")
    with gmsh_model("panel") as gmsh:
        gmsh.option.setString("Geometry.OCCTargetUnit", "M")
        gmsh.model.occ.addBox(0.0, -thickness / 2, -width / 2, length, thickness, width)
        gmsh.model.occ.synchronize()
        gmsh.write(str(path))
    return Path(path)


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
