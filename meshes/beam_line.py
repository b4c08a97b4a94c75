"""A straight beam as a line of two-node elements along x, from x = 0 to x = length (m).

Physical groups: points ``end_a`` (x = 0, where the floating frame sits) and ``end_b``
(x = length); curve ``beam``.
"""
from pathlib import Path

from meshes.gmsh_session import add_physical_group, gmsh_model, write_msh

PHYSICAL = {"end_a": 1, "end_b": 2, "beam": 3}


def beam_line_mesh(length: float, elements: int, path: Path) -> Path:
    if length <= 0 or elements < 1:
        raise ValueError(f"beam_line_mesh: need length > 0 and elements >= 1, got {length}, {elements}")
    with gmsh_model("beam_line") as gmsh:
        geo = gmsh.model.geo
        a = geo.addPoint(0.0, 0.0, 0.0)
        b = geo.addPoint(length, 0.0, 0.0)
        line = geo.addLine(a, b)
        geo.mesh.setTransfiniteCurve(line, elements + 1)
        geo.synchronize()
        add_physical_group(gmsh, 0, [a], "end_a", PHYSICAL["end_a"])
        add_physical_group(gmsh, 0, [b], "end_b", PHYSICAL["end_b"])
        add_physical_group(gmsh, 1, [line], "beam", PHYSICAL["beam"])
        gmsh.model.mesh.generate(1)
        return write_msh(gmsh, path)
