"""A geometry file Gmsh opens (STEP, IGES, BREP, .geo) meshed into tetrahedra of a given size,
with physical groups named from the command line where the file has none (docs/user-meshes.md).

A CAD file rarely carries names, so a face group is chosen the way one points at a face on a
drawing: ``NAME=x=VALUE`` (every face lying in the plane x = VALUE, m; y and z alike),
``NAME=box:XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX`` (every face inside that box, m) or
``NAME=faces:T1,T2`` (the geometry's face tags, as Gmsh's GUI shows them). STEP and IGES are
read in metres whatever length unit the file declares; BREP and .geo coordinates are taken as
metres. A CAD file must hold one solid; without a physical volume in the file, all its
volumes become the volume ``body``.
"""
from pathlib import Path

from meshes.gmsh_session import add_physical_group, gmsh_model, write_msh

GEOMETRY_SUFFIXES = (".step", ".stp", ".iges", ".igs", ".brep", ".geo")
PLANES = {"x": 0, "y": 1, "z": 2}
VOLUME = "body"  # the physical volume made when the file has none
GROUP_FIX = ("Fix: give --group NAME=x=VALUE (faces in that plane, m; also y=, z=), "
             "NAME=box:XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX or NAME=faces:T1,T2 (the geometry's face tags)")


def parse_group(text: str) -> tuple[str, str, list]:
    """``NAME=SELECTOR`` -> (name, kind, values): kind "x"/"y"/"z" (one value), "box" (six),
    "faces" (integer tags). ValueError naming the option and the fix."""
    name, sep, selector = text.partition("=")
    kind, sep2, values = selector.partition("=" if selector[:1] in PLANES and selector[1:2] == "=" else ":")
    counts = {"box": 6, **{p: 1 for p in PLANES}}
    try:
        if not (sep and sep2 and name.strip() and (kind in counts or kind == "faces")):
            raise ValueError
        numbers = [float(v) if kind != "faces" else int(v) for v in values.split(",")]
        if kind in counts and len(numbers) != counts[kind]:
            raise ValueError
    except ValueError:
        raise ValueError(f"argument --group: {text!r} is not NAME=SELECTOR. {GROUP_FIX}") from None
    return name.strip(), kind, numbers


def select_faces(gmsh, kind: str, values: list) -> list:
    """Face tags of the current model that the selector picks (bounding boxes within 1e-6 of
    the model's extent, at least 1e-6 m: OpenCASCADE pads boxes by its 1e-7 m precision)."""
    faces = [tag for _, tag in gmsh.model.getEntities(2)]
    if kind == "faces":
        return [t for t in values if t in faces]
    model = gmsh.model.getBoundingBox(-1, -1)
    tol = max(1e-6 * max(model[3 + i] - model[i] for i in range(3)), 1e-6)
    if kind == "box":
        lo, hi = values[:3], values[3:]
    else:
        axis = PLANES[kind]
        lo, hi = list(model[:3]), list(model[3:])
        lo[axis] = hi[axis] = values[0]
    picked = []
    for tag in faces:
        box = gmsh.model.getBoundingBox(2, tag)
        if all(lo[i] - tol <= box[i] and box[3 + i] <= hi[i] + tol for i in range(3)):
            picked.append(tag)
    return picked


def _extent(gmsh) -> str:
    box = gmsh.model.getBoundingBox(-1, -1)
    return ", ".join(f"{a} {box[i]:.6g} to {box[3 + i]:.6g}" for a, i in PLANES.items())


def mesh_geometry(path: Path, element_size: float, groups: list, out: Path, order: int = 2) -> Path:
    """Mesh the geometry file ``path`` with tetrahedra of ``element_size`` (m), geometry order
    ``order``, its face groups ``groups`` (texts NAME=SELECTOR) added, into the .msh ``out``."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: file: does not exist. Fix: check the path of the geometry file")
    with gmsh_model(path.stem) as gmsh:
        gmsh.option.setString("Geometry.OCCTargetUnit", "M")
        try:
            gmsh.open(str(path))
        except Exception as exc:  # gmsh raises a bare Exception with its log line
            raise ValueError(f"{path}: file: Gmsh cannot read it ({exc}). Fix: export the part as STEP "
                             "(AP203/AP214), IGES or BREP") from None
        volumes = [tag for _, tag in gmsh.model.getEntities(3)]
        if not volumes:
            raise ValueError(f"{path}: geometry: holds no solid (only surfaces or curves). Fix: export the "
                             "part as a solid body")
        if len(volumes) > 1 and path.suffix.lower() != ".geo":  # a CAD assembly: its parts mesh apart
            raise ValueError(f"{path}: geometry: holds {len(volumes)} solids; fibs meshes one body, and separate "
                             "solids would be loose parts. Fix: fuse them into one solid in the CAD tool (or "
                             "export one part)")
        named = {gmsh.model.getPhysicalName(d, t) for d, t in gmsh.model.getPhysicalGroups()}
        for text in groups:
            try:
                name, kind, values = parse_group(text)
            except ValueError as exc:
                raise ValueError(f"{path}: {exc}") from None
            if name in named:
                raise ValueError(f"{path}: --group {text}: the name {name!r} is taken. Fix: give each group "
                                 "its own name")
            faces = select_faces(gmsh, kind, values)
            if kind == "faces" and len(faces) < len(values):
                have = sorted(t for _, t in gmsh.model.getEntities(2))
                raise ValueError(f"{path}: --group {text}: face {sorted(set(values) - set(faces))[0]} is not a "
                                 f"face of the geometry (its faces are {have[0]} to {have[-1]}). Fix: give face "
                                 "tags as Gmsh shows them (Tools > Visibility), or select by x=VALUE or box:")
            if not faces:
                raise ValueError(f"{path}: --group {text}: no face of the geometry lies "
                                 f"{'inside that box' if kind == 'box' else f'in the plane {kind} = {values[0]:g} m'}"
                                 f" (it spans {_extent(gmsh)} m). Fix: give a plane or box (m) that holds a face")
            add_physical_group(gmsh, 2, faces, name, _free_tag(gmsh, 2))
            named.add(name)
        if not any(d == 3 for d, _ in gmsh.model.getPhysicalGroups()):
            add_physical_group(gmsh, 3, volumes, VOLUME, _free_tag(gmsh, 3))
        gmsh.option.setNumber("Mesh.CharacteristicLengthMin", element_size)
        gmsh.option.setNumber("Mesh.CharacteristicLengthMax", element_size)
        gmsh.model.mesh.generate(3)
        gmsh.model.mesh.setOrder(order)
        return write_msh(gmsh, out)


def _free_tag(gmsh, dim: int) -> int:
    return 1 + max((t for d, t in gmsh.model.getPhysicalGroups() if d == dim), default=0)
