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
from irf_gen.reference_conditions import constrained_basis, reference_constraints, unheld_rigid_modes
from irf_gen.sparse_set import SPARSE_MODES, sparse_coordinate_set
from irf_gen.stages import Stages
from stepper.body_file import CHECKSUMS, FORMAT, INERTIA_KEYS, VERSION, BodyFileError, check_body_file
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


DENSE_LIMIT = 2000  # coordinates: above it the full set is sparse (a dense n x n is 32 MB at 2000, eigh O(n^3))
SQUARE_KEYS = ("M_ff", "K_ff", "S2", "S3")  # the n x n entries of a coordinate set


def _irf_data(M, K, irf: IRFSettings, progress=None) -> dict:
    if irf.method == "newmark":
        H = newmark_irf(M, K, irf.dt, irf.n_samples, progress=progress, C=damping_matrix(M, K, irf.damping))
    else:
        H = modal_irf(M, K, irf.dt, irf.n_samples, damping_ratio=irf.modal_ratios(normal_modes(M, K)[0]))
    return {"H": H, "H_attrs": {"dt": irf.dt, "method": irf.method, "duration": irf.duration,
                                "newmark_beta": IRF_BETA, "newmark_gamma": IRF_GAMMA,
                                "damping": describe(irf.damping), "sample_time": "(j - 1/2) dt, H_0 = 0",
                                "units": "m/(N s)"}}


def _dense(A) -> np.ndarray:
    return A.toarray() if sp.issparse(A) else np.asarray(A)


def coordinate_set(model: FEModel, basis, irf: IRFSettings | None, progress=None) -> dict:
    """Everything the stepper needs for one basis of elastic coordinates, dense (small sets)."""
    data = floating_frame_inertia(model, basis)
    for key in SQUARE_KEYS:
        data[key] = _dense(data[key])
    w, _ = normal_modes(data["M_ff"], data["K_ff"])
    data["frequencies_hz"] = w / (2 * np.pi)
    data["basis"] = basis
    if model.K_geometric is not None:
        data["K_geometric"] = _dense(basis.T @ (model.K_geometric @ basis))
    if irf is not None:
        data.update(_irf_data(data["M_ff"], data["K_ff"], irf, progress))
    return data


def choose_algebra(model: FEModel, algebra: str | None) -> str:
    """``"dense"`` for beams and small solids, ``"sparse"`` above DENSE_LIMIT coordinates."""
    if algebra is None:
        return "sparse" if model.kind == "solid" and model.n_dofs > DENSE_LIMIT else "dense"
    if algebra not in ("dense", "sparse"):
        raise ValueError(f"algebra must be 'dense' or 'sparse', got {algebra!r}")
    return algebra


def held_basis(model: FEModel, reference_conditions: str) -> sp.csr_matrix:
    """The reference conditions' basis, after checking that they hold every rigid motion."""
    C = reference_constraints(model, reference_conditions)
    free = unheld_rigid_modes(model, C)
    if free:
        groups = ", ".join(f"--{k} {model.material[k]}" for k in ("frame", "roller") if model.material.get(k))
        where = f"{model.material['mesh']}: " if "mesh" in model.material else ""
        raise ValueError(f"{where}reference conditions {reference_conditions!r}{f' ({groups})' if groups else ''}: "
                         f"they leave {free} rigid-body motion{'s' if free > 1 else ''} of the {model.kind} free, so "
                         "the held structure is singular. Fix: hold the frame on a face and the roller on another "
                         "face away from it, or choose reference conditions that remove all rigid modes (mean-axis)")
    return constrained_basis(C)


def build_body(model: FEModel, reference_conditions: str, irf: IRFSettings | None = IRFSettings(),
               reduce_k: int | None = None, measured: MeasuredSettings | None = None,
               name: str = "body", progress=None, irf_sets=("full", "reduction"), algebra: str | None = None,
               modes: int = SPARSE_MODES, stages=None, basis: str = "lagrange", static_correction: bool = False) -> dict:
    """All data of a body file. ``irf_sets`` names the coordinate sets that get IRFs (the
    full set's are large: 123 x 123 x 8001 doubles for the paper's beam). ``reduce_k`` is the
    size of the reduction ``basis`` (irf_gen.reduction): k stations, or modes for ``modal``. ``algebra``:
    ``"dense"`` or ``"sparse"`` for the full set (default by size, ``choose_algebra``); a
    sparse full set keeps its lowest ``modes`` frequencies and no IRFs."""
    stages = stages or Stages(stream=False)
    algebra = choose_algebra(model, algebra)
    if algebra == "sparse" and irf is not None and "full" in irf_sets:
        raise ValueError(f"the full set of this {model.n_dofs}-dof {model.kind} is sparse: its IRFs would be "
                         f"n^2 n_t doubles. Fix: use its reduction's IRFs (`fibs irf ... --reduce K --no-full-irf`; "
                         "in a scene, method ibs-reduced)")
    if algebra == "sparse" and measured is not None and measured.coordinates == "full":
        raise ValueError(f"measured IRFs on 'full': the full set of this {model.n_dofs}-dof {model.kind} is sparse "
                         "(no M_ff, K_ff). Fix: measure the reduction (--measured-on reduction)")
    with stages("reference conditions", reference_conditions):
        held = held_basis(model, reference_conditions)
    if algebra == "sparse":
        full = sparse_coordinate_set(model, held, reference_conditions, modes, stages)
    else:
        with stages("full set", f"{held.shape[1]} coordinates, dense"):
            full = coordinate_set(model, held, irf if "full" in irf_sets else None, progress=progress)
    body = {"model": model, "name": name, "reference_conditions": reference_conditions, "full": full,
            "stages": stages.records}
    if reduce_k:
        with stages("reduction", f"{basis} {reduce_k}, Ritz model"):
            red = reduction(model, reduce_k, reference_conditions, basis, static_correction)
            body["reduction"] = coordinate_set(model, red.T, None)
        if irf is not None and "reduction" in irf_sets:
            cs = body["reduction"]
            with stages("IRF steps", f"{irf.n_samples - 1} steps, {cs['M_ff'].shape[0]} inputs"):
                cs.update(_irf_data(cs["M_ff"], cs["K_ff"], irf, progress))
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
        if key in data:  # a sparse full set has no S2, S3
            write_array(inertia, key, data[key])
    write_array(g.create_group("modal"), "frequencies_hz", data["frequencies_hz"])
    if "stations" in data:
        write_array(g, "stations", data["stations"])
    if "H" in data:
        write_array(g.create_group("irf"), "H", data["H"], chunk_time=64, **data["H_attrs"])


def _generated(tmp, path):
    """The checks of a body just written under the temporary name ``tmp``: a failure is the inputs'."""
    try:
        check_body_file(tmp)
    except BodyFileError as exc:
        raise BodyFileError(path, exc.where, f"{exc.problem}, in the body as generated (so not written)",
                            "give inputs of physical size: the material (E, rho, nu; SI units), the geometry "
                            "and the time step") from None


def write_body_file(path, body: dict, command: str = "") -> Path:
    """Write atomically: an interrupted run leaves no file under ``path``, and neither does a body
    that fails the reader's checks (``check_body_file``: NaN from extreme inputs, say)."""
    model: FEModel = body["model"]
    # the lowest version that describes the file: older readers keep reading dense bodies
    version = VERSION if "M_ff" not in body["full"] else 1
    with atomic_h5(path, libver=CHECKSUMMED_LIBVER, sealed=True, validate=lambda tmp: _generated(tmp, path)) as f:
        f.attrs.update({
            "format": FORMAT, "version": version, "units": "SI", "name": body["name"], "checksums": CHECKSUMS,
            "model": model.kind, "mass": body["full"]["mass"], "length": model.length,
            "reference_conditions": body["reference_conditions"], "material": json.dumps(model.material),
            "mesh_hash": model.mesh_hash, "code_version": code_version(), "command": command,
            "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "stages": json.dumps(body.get("stages", [])),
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
        if model.interfaces:
            faces = f.create_group("interfaces")
            for name, (nodes, weights) in model.interfaces.items():
                g = faces.create_group(name)
                write_array(g, "nodes", np.asarray(nodes, dtype=np.int64))
                write_array(g, "weights", np.asarray(weights, dtype=float))
        if "reduction" in body:
            _write_set(f, "reduction", body["reduction"])
            f["reduction"].attrs.update(body["reduction_attrs"])
        if "measured" in body:
            write_array(f.create_group("measured").create_group("irf"), "H", body["measured"]["H"],
                        chunk_time=64, **body["measured"]["attrs"])
    return Path(path)
