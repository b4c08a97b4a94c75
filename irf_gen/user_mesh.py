"""A solid from the user's own Gmsh mesh: physical groups name where the frame is held and
where joints and sensors attach (conventions in docs/user-meshes.md).

Every check names the file and the group or key at fault, with the fix, before DOLFINx
converts the mesh.
"""
import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from irf_gen.fe_model import FEModel
from irf_gen.stages import Stages
from meshes.gmsh_session import DIMENSION_NAMES, physical_groups
from stepper.limits import material_problem

MATERIAL_KEYS = ("E", "rho", "nu")  # Pa, kg/m^3, -


@dataclass(frozen=True)
class MeshBody:
    """What to make of a mesh: the material, the reference conditions and the groups they use."""

    path: Path
    material: dict  # E (Pa), rho (kg/m^3), nu
    reference_conditions: str = "pinned-roller"
    frame: str | None = None  # surface held at end a (x = 0), where the floating frame sits
    roller: str | None = None  # surface held transversally (pinned-roller's end b)
    interfaces: tuple = field(default_factory=tuple)  # more surfaces for joints and sensors
    degree: int = 2


# which of frame / roller each kind of reference conditions holds
NEEDS = {"pinned-roller": ("frame", "roller"), "clamped": ("frame",), "mean-axis": ()}


def parse_material(text: str) -> dict:
    """``E=70e9,rho=2700,nu=0.33`` -> {"E": 7e10, ...}, checked; ValueError naming the key."""
    values = {}
    for item in filter(None, (t.strip() for t in text.split(","))):
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or key not in MATERIAL_KEYS:
            raise ValueError(f"argument --material: {item!r} is not KEY=VALUE with KEY one of "
                             f"{', '.join(MATERIAL_KEYS)}. Fix: give e.g. --material E=70e9,rho=2700,nu=0.33 (SI)")
        try:
            values[key] = float(value)
        except ValueError:
            raise ValueError(f"argument --material: key {key!r}: {value!r} is not a number. Fix: give a number "
                             "in SI units (Pa, kg/m^3)") from None
    missing = [k for k in MATERIAL_KEYS if k not in values]
    if missing:
        raise ValueError(f"argument --material: key {missing[0]!r} is missing. Fix: give all of "
                         f"{', '.join(MATERIAL_KEYS)}, e.g. --material E=70e9,rho=2700,nu=0.33")
    bad = material_problem(values["E"], values["rho"], values["nu"], "solid")
    if bad:
        raise ValueError(f"argument --material: key {bad[0]!r} {bad[1]}. Fix: {bad[2]}")
    return values


def check_groups(spec: MeshBody) -> dict:
    """The named groups, each a surface of the mesh, and a volume to mesh: {name: tag}."""
    if spec.reference_conditions not in NEEDS:
        raise ValueError(f"argument --reference-conditions: {spec.reference_conditions!r} is unknown. Fix: give "
                         f"one of {', '.join(NEEDS)}")
    groups = physical_groups(spec.path)
    have = ", ".join(f"{n} ({DIMENSION_NAMES[d]})" for n, (d, _) in groups.items()) or "none"
    if not any(d == 3 for d, _ in groups.values()):
        raise ValueError(f"{spec.path}: physical groups: none is a volume (it has: {have}). Fix: add a physical "
                         "volume holding every tetrahedron of the body (Gmsh: Physical Volume)")
    for role in NEEDS[spec.reference_conditions]:
        if getattr(spec, role) is None:
            raise ValueError(f"argument --{role}: is missing; {spec.reference_conditions} reference conditions hold "
                             f"the body on it. Fix: name a surface group of {spec.path} (it has: {have})")
    named = [(role, getattr(spec, role)) for role in ("frame", "roller") if getattr(spec, role)]
    faces = {}
    for role, name in named + [("interfaces", n) for n in spec.interfaces]:
        if name not in groups:
            raise ValueError(f"{spec.path}: physical group {name!r} (--{role}): is not in the mesh (it has: {have}). "
                             f"Fix: name one of its surface groups, or add it in Gmsh (Physical Surface)")
        dim, tag = groups[name]
        if dim != 2:
            raise ValueError(f"{spec.path}: physical group {name!r} (--{role}): is a {DIMENSION_NAMES[dim]} "
                             f"(dimension {dim}), not a surface. Fix: tag the face it lies on as a Physical Surface "
                             "(a hinge line: the face through it); its area-weighted mean is what is held or joined")
        faces[name] = tag
    return faces


def mesh_model(spec: MeshBody, stages=None) -> FEModel:
    """The FE model of a user mesh, its groups checked first."""
    from irf_gen.solid_model import solid_model

    faces = check_groups(spec)
    stages = stages or Stages(stream=False)
    with stages("assembly", f"DOLFINx, degree {spec.degree}, {spec.path.name}"):
        m = spec.material
        model = solid_model(spec.path, m["E"], m["rho"], m["nu"], spec.degree, faces, spec.frame, spec.roller)
    if model is None:  # an MPI rank other than 0: it took part in the assembly
        return None
    x = model.node_coords[:, 0]
    if abs(x.min()) > 1e-9 * model.length:
        raise ValueError(f"{spec.path}: nodes: the body spans x = {x.min():g} to {x.max():g} m; it must start at "
                         "x = 0 (its axis is x, the frame sits at x = 0). Fix: translate the mesh in Gmsh")
    if spec.frame is not None:
        centre = model.end_a_weights @ model.node_coords[model.end_a_nodes] / model.end_a_weights.sum()
        if abs(centre[0]) > 1e-6 * model.length:
            raise ValueError(f"{spec.path}: physical group {spec.frame!r} (--frame): its centroid is at x = "
                             f"{centre[0]:g} m, not at x = 0 where the frame sits. Fix: name the face at x = 0")
    return dataclasses.replace(model, material={**spec.material, "degree": spec.degree, "mesh": spec.path.name,
                                                "frame": spec.frame, "roller": spec.roller})
