"""The paper's bodies and examples, and the cache of body files they need (SI units)."""
import os
from dataclasses import dataclass
from pathlib import Path

from stepper.body_file import read_body


@dataclass(frozen=True)
class BeamSpec:
    """A straight circular rod: length (m), radius (m), E (Pa), rho (kg/m^3), nu."""

    length: float
    radius: float
    E: float
    rho: float
    nu: float
    shear: str
    reference_conditions: str = "pinned-roller"
    elements: int = 41


# Paper 4.1: aluminium beam, 41 elements, 123 flexible dofs.
PAPER_BEAM = BeamSpec(1.0, 5e-3, 70e9, 2780.0, 0.33, "timoshenko")
# Paper 4.2: steel coupler AB, Euler-Bernoulli-like.
PAPER_COUPLER = BeamSpec(0.3, 3e-3, 200e9, 7870.0, 0.3, "euler-bernoulli")
BODIES = {"paper-beam": PAPER_BEAM, "paper-coupler": PAPER_COUPLER}


def build_fe_model(spec: BeamSpec, model: str = "beam", elements: int | None = None, element_size: float | None = None):
    """The FE model of a spec (imports DOLFINx: offline side only)."""
    if model == "beam":
        from irf_gen.beam_model import planar_beam_model

        return planar_beam_model(spec.length, spec.radius, spec.E, spec.rho, spec.nu,
                                 elements or spec.elements, spec.shear)
    if model == "solid":
        from irf_gen.solid_model import solid_beam_model

        return solid_beam_model(spec.length, spec.radius, spec.E, spec.rho, spec.nu,
                                element_size or spec.radius, degree=2)
    raise ValueError(f"--model must be 'beam' or 'solid', got {model!r}")


def cache_dir() -> Path:
    """Where generated body files are kept: $FIBS_CACHE or ~/.cache/floating-ibs."""
    return Path(os.environ.get("FIBS_CACHE", Path.home() / ".cache" / "floating-ibs"))


def cached_body(name: str, dt: float, duration: float, reduce_k: int | None, full_irf: bool, log=print):
    """Open the body file for ``name``, generating it on first use (offline side, DOLFINx)."""
    tag = f"{name}_dt{dt:g}_T{duration:g}_k{reduce_k or 0}_{'full' if full_irf else 'reduced'}-irf.h5"
    path = cache_dir() / tag
    if not path.exists():
        from irf_gen.body_builder import IRFSettings, build_body, write_body_file

        log(f"generating body file {path} (once; cached)")
        spec = BODIES[name]
        body = build_body(build_fe_model(spec), spec.reference_conditions, IRFSettings(dt=dt, duration=duration),
                          reduce_k=reduce_k, name=name, irf_sets=("full", "reduction") if full_irf else ("reduction",))
        write_body_file(path, body, command=f"cached_body({name!r}, dt={dt}, duration={duration}, k={reduce_k})")
    return read_body(path)
