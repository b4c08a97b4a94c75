"""A solid cylinder of tetrahedra: axis along x from x = 0 to x = length, centred on y = z = 0 (m).

Physical groups: surfaces ``end_a`` (x = 0, where the floating frame sits), ``end_b``
(x = length) and ``mid`` (the section x = length/2, inside: a sensor there reads the section's
mean displacement); volume ``body``.
"""
import math
from pathlib import Path

from meshes.gmsh_session import add_physical_group, gmsh_model, write_msh

PHYSICAL = {"end_a": 1, "end_b": 2, "body": 3, "mid": 4}


def solid_beam_mesh(length: float, radius: float, element_size: float, path: Path, order: int = 1) -> Path:
    """Mesh with tetrahedra of about ``element_size`` (m); ``order`` 2 curves the edges onto the cylinder."""
    if length <= 0 or radius <= 0 or element_size <= 0:
        raise ValueError("solid_beam_mesh: need length, radius and element_size > 0 (m), "
                         f"got {length}, {radius}, {element_size}")
    if order not in (1, 2):
        raise ValueError(f"solid_beam_mesh: order must be 1 or 2, got {order}")
    with gmsh_model("solid_beam") as gmsh:
        occ = gmsh.model.occ
        cylinder = occ.addCylinder(0.0, 0.0, 0.0, length, 0.0, 0.0, radius)
        section = occ.addDisk(0.0, 0.0, 0.0, radius, radius)  # in x-y: turned into the plane x = L/2
        occ.rotate([(2, section)], 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, math.pi / 2)
        occ.translate([(2, section)], length / 2, 0.0, 0.0)
        halves = [tag for dim, tag in occ.fragment([(3, cylinder)], [(2, section)])[0] if dim == 3]
        occ.synchronize()
        # Flat faces are told apart by their centre's x: 0, L/2 (the section both halves share), L.
        faces = {}
        for dim, face in gmsh.model.getEntities(2):
            x = occ.getCenterOfMass(dim, face)[0]
            for name, at in (("end_a", 0.0), ("mid", length / 2), ("end_b", length)):
                if abs(x - at) < 1e-9 * length and gmsh.model.getType(dim, face) == "Plane":
                    faces[name] = face
        for name in ("end_a", "end_b", "mid"):
            add_physical_group(gmsh, 2, [faces[name]], name, PHYSICAL[name])
        add_physical_group(gmsh, 3, halves, "body", PHYSICAL["body"])
        gmsh.option.setNumber("Mesh.CharacteristicLengthMin", element_size)
        gmsh.option.setNumber("Mesh.CharacteristicLengthMax", element_size)
        gmsh.model.mesh.generate(3)
        gmsh.model.mesh.setOrder(order)
        return write_msh(gmsh, path)
