"""A solid cylinder of tetrahedra: axis along x from x = 0 to x = length, centred on y = z = 0 (m).

Physical groups: surfaces ``end_a`` (x = 0, where the floating frame sits) and ``end_b``
(x = length); volume ``body``.
"""
from pathlib import Path

from meshes.gmsh_session import add_physical_group, gmsh_model, write_msh

PHYSICAL = {"end_a": 1, "end_b": 2, "body": 3}


def solid_beam_mesh(length: float, radius: float, element_size: float, path: Path, order: int = 1) -> Path:
    """Mesh with tetrahedra of about ``element_size`` (m); ``order`` 2 curves the edges onto the cylinder."""
    if length <= 0 or radius <= 0 or element_size <= 0:
        raise ValueError("solid_beam_mesh: need length, radius and element_size > 0 (m), "
                         f"got {length}, {radius}, {element_size}")
    if order not in (1, 2):
        raise ValueError(f"solid_beam_mesh: order must be 1 or 2, got {order}")
    with gmsh_model("solid_beam") as gmsh:
        occ = gmsh.model.occ
        body = occ.addCylinder(0.0, 0.0, 0.0, length, 0.0, 0.0, radius)
        occ.synchronize()
        # The cylinder has three faces; the two flat ones are told apart by their centre's x.
        ends = {}
        for dim, face in gmsh.model.getBoundary([(3, body)], oriented=False):
            x = occ.getCenterOfMass(dim, face)[0]
            if abs(x) < 1e-9 * length:
                ends["end_a"] = face
            elif abs(x - length) < 1e-9 * length:
                ends["end_b"] = face
        add_physical_group(gmsh, 2, [ends["end_a"]], "end_a", PHYSICAL["end_a"])
        add_physical_group(gmsh, 2, [ends["end_b"]], "end_b", PHYSICAL["end_b"])
        add_physical_group(gmsh, 3, [body], "body", PHYSICAL["body"])
        gmsh.option.setNumber("Mesh.CharacteristicLengthMin", element_size)
        gmsh.option.setNumber("Mesh.CharacteristicLengthMax", element_size)
        gmsh.model.mesh.generate(3)
        gmsh.model.mesh.setOrder(order)
        return write_msh(gmsh, path)
