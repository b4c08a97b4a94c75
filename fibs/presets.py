"""The paper's bodies and examples, and the cache of body files they need (SI units)."""
import hashlib
import json
import os
from dataclasses import asdict, dataclass
from pathlib import Path

from stepper.io.body_file import VERSION, read_body


@dataclass(frozen=True)
class BeamSpec:
    """A straight circular rod: length (m), radius (m), E (Pa), rho (kg/m^3), nu; as a spatial
    beam (model beam3d) also of a rectangular ``section``, ``width`` along y by ``height`` along z (m)."""

    length: float
    radius: float
    E: float
    rho: float
    nu: float
    shear: str
    reference_conditions: str = "pinned-roller"
    elements: int = 41
    basis: str = "lagrange"  # of the reduction (irf_gen.reduction.BASES)
    static_correction: bool = False  # modal basis: add the ends' static correction modes
    section: str = "circular"  # of the spatial beam (irf_gen.sections.SHAPES): circular (radius) or rectangular
    width: float | None = None  # rectangular: along y, m
    height: float | None = None  # rectangular: along z, m
    load_points: tuple = ()  # (x, y) points beside the ends where loads act: load cases (irf_gen.load_cases)


# Paper 4.1: aluminium beam, 41 elements, 123 flexible dofs.
PAPER_BEAM = BeamSpec(1.0, 5e-3, 70e9, 2780.0, 0.33, "timoshenko")
# Paper 4.2: steel coupler AB, Euler-Bernoulli-like.
PAPER_COUPLER = BeamSpec(0.3, 3e-3, 200e9, 7870.0, 0.3, "euler-bernoulli")
BODIES = {"paper-beam": PAPER_BEAM, "paper-coupler": PAPER_COUPLER}


MODELS = ("beam", "solid", "beam3d")  # `fibs irf --model`: the planar beam, the solid, the spatial beam
SECTION_DEFAULTS = (("section", "circular"), ("width", None), ("height", None))


def build_fe_model(spec: BeamSpec, model: str = "beam", elements: int | None = None, element_size: float | None = None,
                   stages=None):
    """The FE model of a spec (imports DOLFINx: offline side only)."""
    if model != "beam3d" and spec.section != "circular":
        raise ValueError(f"section {spec.section!r}: applies to the spatial beam only. Fix: add --model beam3d, or "
                         "leave --section out")
    if model == "beam3d":
        from irf_gen.sections import section
        from irf_gen.spatial_beam_model import spatial_beam_model

        shape = section(spec.section, spec.nu, spec.radius, spec.width, spec.height)
        return spatial_beam_model(spec.length, shape, spec.E, spec.rho, spec.nu, elements or spec.elements, spec.shear)
    if model == "beam":
        from irf_gen.beam_model import planar_beam_model

        return planar_beam_model(spec.length, spec.radius, spec.E, spec.rho, spec.nu,
                                 elements or spec.elements, spec.shear)
    if model == "solid":
        from irf_gen.solid_model import solid_beam_model

        return solid_beam_model(spec.length, spec.radius, spec.E, spec.rho, spec.nu,
                                element_size or spec.radius, degree=2, order=2, stages=stages)
    raise ValueError(f"--model must be one of {', '.join(MODELS)}, got {model!r}")


def cache_dir() -> Path:
    """Where generated body files are kept: $FIBS_CACHE or ~/.cache/floating-ibs."""
    return Path(os.environ.get("FIBS_CACHE", Path.home() / ".cache" / "floating-ibs"))


def generated_body(spec: dict, dt: float, duration: float, reduce_k: int | None, full_irf: bool,
                   damping: dict | None = None, measured: dict | None = None, log=print, reduced_irf: bool = True):
    """The body file of a beam spec (BeamSpec fields), generated on first use and cached
    under a hash of everything that shapes it (offline side: imports DOLFINx then).
    ``measured`` (MeasuredSettings fields) adds measured-style IRFs of the IRF'd coordinates;
    with ``identify_order`` also the modal realization `fibs identify` fits to them. Without
    ``reduced_irf`` the reduction gets no IRFs (ffr-reduced needs none)."""
    # the basis, the section and the load points joined the spec later: bodies of their defaults keep
    # the cache key they had before
    shape = {k: v for k, v in spec.items()
             if (k, v) not in (("basis", "lagrange"), ("static_correction", False)) + SECTION_DEFAULTS
             and not (k == "load_points" and not v)}
    # "load_cases": files made before them (issue 22) hold no geometric stiffness of load cases
    key = {"spec": shape, "dt": dt, "duration": duration, "k": reduce_k, "full_irf": full_irf, "damping": damping,
           "load_cases": 1, "version": VERSION}  # files of the coded layout before body-file version 4 carry 1 to 3
    if not reduced_irf:
        key["reduced_irf"] = False
    if measured:
        key["measured"] = measured = {k: v for k, v in measured.items() if v is not None}
    digest = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]
    path = cache_dir() / f"body-{digest}.h5"
    if not path.exists():
        from irf_gen.body_builder import IRFSettings, MeasuredSettings, build_body, write_body_file

        log(f"generating body file {path} (once; cached)")
        beam = BeamSpec(**{k: tuple(map(tuple, v)) if k == "load_points" else v for k, v in spec.items()
                           if k != "model"})
        body = build_body(build_fe_model(beam, spec.get("model", "beam")), beam.reference_conditions,
                          IRFSettings(dt=dt, duration=duration, damping=damping), reduce_k=reduce_k,
                          basis=beam.basis, static_correction=beam.static_correction, load_points=beam.load_points,
                          irf_sets=("full",) * full_irf + ("reduction",) * reduced_irf,
                          measured=MeasuredSettings(coordinates="reduction" if reduce_k else "full",
                                                    **{k: v for k, v in measured.items() if k != "identify_order"})
                          if measured else None)
        write_body_file(path, body, command=f"generated_body({json.dumps(key, sort_keys=True)})")
        if measured and measured.get("identify_order"):
            from irf_gen.identify import identify_body_file

            identify_body_file(path, measured["identify_order"])
    return read_body(path)


def cached_body(name: str, dt: float, duration: float, reduce_k: int | None, full_irf: bool, log=print,
                reduced_irf: bool = True, **overrides):
    """The body file of a preset body (paper-beam, paper-coupler); ``overrides`` replace BeamSpec
    fields (elements, reference_conditions, basis, static_correction)."""
    return generated_body({"model": "beam", **asdict(BODIES[name]), **overrides}, dt, duration, reduce_k, full_irf,
                          log=log, reduced_irf=reduced_irf)
