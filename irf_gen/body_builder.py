"""From an FE model to a body file: reference conditions, inertia data, reduction, IRFs."""
import json
import subprocess
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from irf_gen.fe_model import FEModel
from irf_gen.inertia import floating_frame_inertia
from irf_gen.irf import IRF_BETA, IRF_GAMMA, measured_style_irf, modal_irf, newmark_irf, normal_modes
from irf_gen.reduction import reduction
from irf_gen.reference_conditions import constrained_basis, reference_constraints
from stepper.body_file import CHECKSUMS, FORMAT, INERTIA_KEYS, VERSION
from stepper.damping import damping_matrix, describe
from stepper.h5io import CHECKSUMMED_LIBVER, atomic_h5, write_array, write_sparse


@dataclass(frozen=True)
class IRFSettings:
    dt: float = 1e-4  # s
    duration: float = 0.8  # s
    method: str = "newmark"  # "newmark" | "modal"
    damping: dict | None = None  # {"kind": "rayleigh", "alpha", "beta"} or {"kind": "modal", "ratio"}

    def __post_init__(self):
        if self.method not in ("newmark", "modal"):
            raise ValueError(f"IRF method must be 'newmark' or 'modal', got {self.method!r}")
        if not (self.dt > 0 and self.duration >= self.dt):
            raise ValueError(f"IRF needs dt > 0 and duration >= dt, got dt = {self.dt}, duration = {self.duration}")

    def modal_ratios(self, w):
        """Modal damping ratios equal to the damping spec (Rayleigh is classical damping)."""
        d = self.damping or {}
        if d.get("kind") == "rayleigh":
            return d.get("alpha", 0.0) / (2 * np.maximum(w, 1e-300)) + d.get("beta", 0.0) * w / 2
        return np.full_like(w, d.get("ratio", 0.0) if d.get("kind") == "modal" else 0.0)

    @property
    def n_samples(self) -> int:
        return int(round(self.duration / self.dt)) + 1


@dataclass(frozen=True)
class MeasuredSettings:
    coordinates: str = "reduction"  # which coordinate set is "instrumented"
    rate: float | None = None  # Hz; default 1/dt of the computed IRFs
    record_length: float | None = None  # s; default the IRF duration
    snr_db: float | None = 40.0
    seed: int = 0
    lowpass_hz: float | None = None


def code_version() -> str:
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                             cwd=Path(__file__).parent, timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        rev = ""
    return f"0.1.0+{rev}" if rev else "0.1.0"


def coordinate_set(model: FEModel, basis, irf: IRFSettings | None, progress=None) -> dict:
    """Everything the stepper needs for one basis of elastic coordinates."""
    data = floating_frame_inertia(model, basis)
    w, _ = normal_modes(data["M_ff"], data["K_ff"])
    data["frequencies_hz"] = w / (2 * np.pi)
    data["basis"] = basis
    if model.K_geometric is not None:
        B = basis.toarray() if sp.issparse(basis) else np.asarray(basis)
        data["K_geometric"] = B.T @ (model.K_geometric @ B)
    if irf is not None:
        M, K = data["M_ff"], data["K_ff"]
        if irf.method == "newmark":
            data["H"] = newmark_irf(M, K, irf.dt, irf.n_samples, progress=progress, C=damping_matrix(M, K, irf.damping))
        else:
            data["H"] = modal_irf(M, K, irf.dt, irf.n_samples, damping_ratio=irf.modal_ratios(normal_modes(M, K)[0]))
        data["H_attrs"] = {"dt": irf.dt, "method": irf.method, "duration": irf.duration,
                           "newmark_beta": IRF_BETA, "newmark_gamma": IRF_GAMMA,
                           "damping": describe(irf.damping), "sample_time": "(j - 1/2) dt, H_0 = 0",
                           "units": "m/(N s)"}
    return data


def build_body(model: FEModel, reference_conditions: str, irf: IRFSettings | None = IRFSettings(),
               reduce_k: int | None = None, measured: MeasuredSettings | None = None,
               name: str = "body", progress=None, irf_sets=("full", "reduction"), basis: str = "lagrange",
               static_correction: bool = False) -> dict:
    """All data of a body file. ``irf_sets`` names the coordinate sets that get IRFs (the
    full set's are large: 123 x 123 x 8001 doubles for the paper's beam). ``reduce_k`` is the
    size of the reduction ``basis`` (irf_gen.reduction): k stations, or modes for ``modal``."""
    C = reference_constraints(model, reference_conditions)
    full = coordinate_set(model, constrained_basis(C), irf if "full" in irf_sets else None, progress=progress)
    body = {"model": model, "name": name, "reference_conditions": reference_conditions, "full": full}
    if reduce_k:
        red = reduction(model, reduce_k, reference_conditions, basis, static_correction)
        body["reduction"] = coordinate_set(model, red.T, irf if "reduction" in irf_sets else None, progress=progress)
        if red.stations is not None:
            body["reduction"]["stations"] = red.stations
        body["reduction_attrs"] = {"basis": red.basis, **red.attrs}
    if measured is not None:
        body["measured"] = measured_irf(body, measured, irf)
    return body


def measured_irf(body: dict, settings: MeasuredSettings, irf: IRFSettings) -> dict:
    if settings.coordinates not in body:
        raise ValueError(f"measured IRFs on {settings.coordinates!r} need that coordinate set (use --reduce K)")
    cs = body[settings.coordinates]
    rate = settings.rate or 1.0 / irf.dt
    record = settings.record_length or irf.duration
    H, made = measured_style_irf(cs["M_ff"], cs["K_ff"], None, None, rate, record, settings.snr_db,
                                 settings.seed, settings.lowpass_hz, irf.modal_ratios(normal_modes(cs["M_ff"], cs["K_ff"])[0]))
    return {"H": H, "attrs": {**made, "coordinates": settings.coordinates, "dt": 1.0 / rate,
                              "method": "measured-style", "sample_time": "(j - 1/2) dt, H_0 = 0",
                              "units": "m/(N s)"}}


def _write_set(f, prefix: str, data: dict):
    g = f.require_group(prefix) if prefix else f
    write_sparse(g, "basis", data["basis"])
    mats = g.create_group("matrices")
    for key in ("M_ff", "K_ff", "K_geometric"):
        if key in data:
            write_array(mats, key, data[key])
    inertia = g.create_group("inertia")
    for key in INERTIA_KEYS:
        write_array(inertia, key, data[key])
    write_array(g.create_group("modal"), "frequencies_hz", data["frequencies_hz"])
    if "stations" in data:
        write_array(g, "stations", data["stations"])
    if "H" in data:
        write_array(g.create_group("irf"), "H", data["H"], chunk_time=64, **data["H_attrs"])


def write_body_file(path, body: dict, command: str = "") -> Path:
    """Write atomically: an interrupted run leaves no file under ``path``."""
    model: FEModel = body["model"]
    with atomic_h5(path, libver=CHECKSUMMED_LIBVER, sealed=True) as f:
        f.attrs.update({
            "format": FORMAT, "version": VERSION, "units": "SI", "name": body["name"], "checksums": CHECKSUMS,
            "model": model.kind, "mass": body["full"]["mass"], "length": model.length,
            "reference_conditions": body["reference_conditions"], "material": json.dumps(model.material),
            "mesh_hash": model.mesh_hash, "code_version": code_version(), "command": command,
            "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        })
        write_array(f.create_group("nodes"), "coordinates", model.node_coords)
        dofs = f.create_group("dofs")
        write_array(dofs, "node", model.dof_node)
        write_array(dofs, "component", model.dof_component)
        dofs.attrs["components"] = "0 = x, 1 = y, 2 = z (solid) or cross-section rotation about z (beam)"
        free = f.create_group("free")
        write_sparse(free, "M", model.M)
        write_sparse(free, "K", model.K)
        _write_set(f, "", body["full"])
        if "reduction" in body:
            _write_set(f, "reduction", body["reduction"])
            f["reduction"].attrs.update(body["reduction_attrs"])
        if "measured" in body:
            write_array(f.create_group("measured").create_group("irf"), "H", body["measured"]["H"],
                        chunk_time=64, **body["measured"]["attrs"])
    return Path(path)
