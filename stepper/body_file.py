"""Reading and validating body files (format in docs/file-format.md). SI units throughout.

A body file holds one flexible body: its free-free matrices, DOF map, and for each set of
elastic coordinates (``full`` at the root, ``reduction`` when reduced) the constrained
auxiliary structure's matrices, floating-frame inertia data, frequencies and IRFs.
"""
from dataclasses import dataclass, field, fields
from pathlib import Path

import h5py
import numpy as np
import scipy.sparse as sp

from stepper.h5io import read_sparse

FORMAT = "floating-ibs body"
VERSION = 1
INERTIA_KEYS = ("I0", "S1", "I02", "I03", "I04", "S2", "S3")


class BodyFileError(ValueError):
    """A body file that cannot be used, with the dataset at fault and what to do."""

    def __init__(self, path, where, problem, fix):
        self.path, self.where = str(path), where
        super().__init__(f"{path}: {where}: {problem}. Fix: {fix}")


@dataclass(frozen=True)
class Inertia:
    """Paper Eq. 12 constants for n elastic coordinates (kg, kg m, kg m^2)."""

    mass: float
    I0: np.ndarray  # (2,)
    S1: np.ndarray  # (2, n)
    I02: float
    I03: np.ndarray  # (n,)
    I04: np.ndarray  # (n,)
    S2: np.ndarray  # (n, n)
    S3: np.ndarray  # (n, n), skew

    @property
    def arrays(self) -> tuple:
        """(mass, I0, S1, I02, I03, I04, S2, S3) as contiguous float64, for the compiled kernels."""
        if "_arrays" not in self.__dict__:
            values = [getattr(self, f.name) for f in fields(self)]
            object.__setattr__(self, "_arrays", tuple(
                float(v) if np.ndim(v) == 0 else np.ascontiguousarray(v, dtype=float) for v in values))
        return self.__dict__["_arrays"]


@dataclass(frozen=True)
class IRF:
    H: h5py.Dataset | np.ndarray  # (n, n, n_t), m/(N s); read lazily
    dt: float
    method: str
    attrs: dict


@dataclass(frozen=True)
class CoordinateSet:
    name: str
    basis: sp.csr_matrix  # nodal dofs = basis @ q
    M_ff: np.ndarray
    K_ff: np.ndarray
    inertia: Inertia
    frequencies_hz: np.ndarray
    irf: IRF | None
    stations: np.ndarray | None = None
    K_geometric: np.ndarray | None = None  # centrifugal stiffening per unit spin rate^2

    @property
    def n(self) -> int:
        return self.M_ff.shape[0]


@dataclass
class Body:
    path: Path
    attrs: dict
    node_coords: np.ndarray
    dof_node: np.ndarray
    dof_component: np.ndarray
    free_M: sp.csr_matrix
    free_K: sp.csr_matrix
    sets: dict = field(default_factory=dict)
    _file: h5py.File | None = None

    @property
    def length(self) -> float:
        return float(self.attrs["length"])

    @property
    def kind(self) -> str:
        return str(self.attrs["model"])

    def coordinates(self, name: str) -> CoordinateSet:
        if name not in self.sets:
            fix = ("regenerate it with `fibs irf ... --reduce K`" if name == "reduction"
                   else "regenerate the body file")
            raise BodyFileError(self.path, f"group /{name}" if name != "full" else "/", "has no such coordinate set", fix)
        return self.sets[name]

    def close(self):
        if self._file is not None:
            self._file.close()


def _need(f, path, name, shape=None, finite=True):
    if name not in f:
        raise BodyFileError(path, f"dataset {name}", "is missing",
                            "regenerate the file with `fibs irf`; a body file must hold every dataset in docs/file-format.md")
    obj = f[name]
    if isinstance(obj, h5py.Group):
        return _need_sparse(f, path, name, shape)
    if shape is not None:
        expect = tuple(shape)
        if obj.shape != expect:
            raise BodyFileError(path, f"dataset {name}", f"has shape {obj.shape}, expected {expect}",
                                "regenerate the file with `fibs irf`")
    data = obj[()]
    if finite and np.issubdtype(np.asarray(data).dtype, np.floating) and not np.all(np.isfinite(data)):
        raise BodyFileError(path, f"dataset {name}", "contains NaN or Inf", "regenerate the file with `fibs irf`")
    return data


def _need_sparse(f, path, name, shape=None):
    """A CSR matrix stored as a group (data, indices, indptr, attribute shape), validated."""
    for key in ("data", "indices", "indptr"):
        if f"{name}/{key}" not in f:
            raise BodyFileError(path, f"dataset {name}/{key}", "is missing (a sparse matrix needs data, indices, indptr)",
                                "regenerate the file with `fibs irf`")
    try:
        A = read_sparse(f[name])
    except (KeyError, ValueError, TypeError) as exc:
        raise BodyFileError(path, f"sparse matrix {name}", f"is not a valid CSR matrix ({exc})",
                            "regenerate the file with `fibs irf`") from None
    if shape is not None and A.shape != tuple(shape):
        raise BodyFileError(path, f"sparse matrix {name}", f"has shape {A.shape}, expected {tuple(shape)}",
                            "regenerate the file with `fibs irf`")
    if not np.all(np.isfinite(A.data)):
        raise BodyFileError(path, f"dataset {name}/data", "contains NaN or Inf", "regenerate the file with `fibs irf`")
    return A


def _read_set(f, path, prefix, name) -> CoordinateSet:
    g = lambda key: f"{prefix}{key}"  # noqa: E731
    M_ff = _need(f, path, g("matrices/M_ff"))
    if M_ff.ndim != 2 or M_ff.shape[0] != M_ff.shape[1]:
        raise BodyFileError(path, f"dataset {g('matrices/M_ff')}", f"has shape {M_ff.shape}, expected square",
                            "regenerate the file with `fibs irf`")
    n = M_ff.shape[0]
    K_ff = _need(f, path, g("matrices/K_ff"), (n, n))
    shapes = {"I0": (2,), "S1": (2, n), "I02": (), "I03": (n,), "I04": (n,), "S2": (n, n), "S3": (n, n)}
    inertia = {k: _need(f, path, g(f"inertia/{k}"), shapes[k]) for k in INERTIA_KEYS}
    basis = _need(f, path, g("basis"))
    if basis.shape[1] != n:
        raise BodyFileError(path, f"dataset {g('basis')}", f"has {basis.shape[1]} columns for {n} coordinates",
                            "regenerate the file with `fibs irf`")
    if basis.shape[0] != f["dofs/node"].shape[0]:
        raise BodyFileError(path, f"dataset {g('basis')}", f"has {basis.shape[0]} rows for "
                            f"{f['dofs/node'].shape[0]} dofs", "regenerate the file with `fibs irf`")
    irf = None
    if g("irf/H") in f:
        H = f[g("irf/H")]
        if H.ndim != 3 or H.shape[:2] != (n, n):
            raise BodyFileError(path, f"dataset {g('irf/H')}", f"has shape {H.shape}, expected ({n}, {n}, n_t)",
                                "regenerate the IRFs with `fibs irf`")
        if "dt" not in H.attrs or not float(H.attrs["dt"]) > 0:
            raise BodyFileError(path, f"dataset {g('irf/H')}", "has no positive attribute dt (s)",
                                "regenerate the IRFs with `fibs irf --dt DT`")
        irf = IRF(H=H, dt=float(H.attrs["dt"]), method=str(H.attrs.get("method", "")), attrs=dict(H.attrs))
    stations = _need(f, path, g("stations")) if g("stations") in f else None
    K_geo = _need(f, path, g("matrices/K_geometric"), (n, n)) if g("matrices/K_geometric") in f else None
    return CoordinateSet(name=name, basis=basis, M_ff=M_ff, K_ff=K_ff, K_geometric=K_geo,
                         inertia=Inertia(mass=float(f.attrs["mass"]), **inertia),
                         frequencies_hz=_need(f, path, g("modal/frequencies_hz")), irf=irf, stations=stations)


def read_body(path) -> Body:
    """Open and validate a body file; IRF matrices stay on disk until ``load_irf``."""
    path = Path(path)
    if not path.exists():
        raise BodyFileError(path, "file", "does not exist", "create it with `fibs irf paper-beam --out FILE` or check the path")
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise BodyFileError(path, "file", f"is not an HDF5 file ({exc})", "pass a body file written by `fibs irf`") from None
    try:
        fmt = f.attrs.get("format")
        if fmt != FORMAT:
            raise BodyFileError(path, "root attribute 'format'", f"is {fmt!r}, not {FORMAT!r}",
                                "pass a body file written by `fibs irf`")
        version = int(f.attrs.get("version", -1))
        if version > VERSION:
            raise BodyFileError(path, "root attribute 'version'", f"is {version}, newer than this reader ({VERSION})",
                                "upgrade floating-ibs or regenerate the file with this version's `fibs irf`")
        if version < 1:
            raise BodyFileError(path, "root attribute 'version'", f"is {version}", "regenerate the file with `fibs irf`")
        for key in ("mass", "length", "model", "units", "reference_conditions"):
            if key not in f.attrs:
                raise BodyFileError(path, f"root attribute '{key}'", "is missing", "regenerate the file with `fibs irf`")
        if f.attrs["units"] != "SI":
            raise BodyFileError(path, "root attribute 'units'", f"is {f.attrs['units']!r}", "body files are SI; regenerate it")
        node_coords = _need(f, path, "nodes/coordinates")
        n_dofs = _need(f, path, "dofs/node").shape[0]
        body = Body(path=path, attrs=dict(f.attrs), node_coords=node_coords,
                    dof_node=_need(f, path, "dofs/node"), dof_component=_need(f, path, "dofs/component", (n_dofs,)),
                    free_M=_need(f, path, "free/M", (n_dofs, n_dofs)), free_K=_need(f, path, "free/K", (n_dofs, n_dofs)),
                    _file=f)
        body.sets["full"] = _read_set(f, path, "", "full")
        if "reduction" in f:
            body.sets["reduction"] = _read_set(f, path, "reduction/", "reduction")
        return body
    except BodyFileError:
        f.close()
        raise


def measured_irf(body: Body, coordinates: str) -> IRF:
    """The measured-style IRF stored for ``coordinates`` (group /measured)."""
    where = "dataset /measured/irf/H"
    f = body._file
    if f is None or "measured/irf/H" not in f:
        raise BodyFileError(body.path, where, "is missing", "generate it with `fibs irf ... --measured`")
    H = f["measured/irf/H"]
    on = str(H.attrs.get("coordinates", ""))
    n = body.coordinates(coordinates).n
    if on != coordinates or H.ndim != 3 or H.shape[:2] != (n, n):
        raise BodyFileError(body.path, where, f"covers the {on!r} coordinates with shape {H.shape}, not all {n} "
                            f"{coordinates!r} coordinates", f"generate it with `fibs irf ... --measured --measured-on "
                            f"{coordinates}`")
    return IRF(H=H, dt=float(H.attrs["dt"]), method=str(H.attrs.get("method", "")), attrs=dict(H.attrs))


class StoredIRF:
    """An IRF left on disk: slices ``H[:, :, a:b]`` are read when asked for and checked finite,
    so a history can transform it segment by segment without a copy of the whole (0.97 GB for
    the paper beam) in memory."""

    def __init__(self, dataset, n_samples, path, where):
        self._dataset, self.path, self.where = dataset, path, where
        self.shape = dataset.shape[:2] + (n_samples,)

    def __getitem__(self, index):
        rows, cols, lags = index
        if isinstance(lags, slice):
            lags = slice(*lags.indices(self.shape[2])[:2])
        elif not 0 <= lags < self.shape[2]:
            raise IndexError(f"lag {lags} outside the {self.shape[2]} samples used")
        H = self._dataset[rows, cols, lags]
        if not np.all(np.isfinite(H)):
            raise BodyFileError(self.path, self.where, "contains NaN or Inf", "regenerate the IRFs with `fibs irf`")
        return H


def load_irf(body: Body, coordinates: str, n_samples: int | None = None, source: str = "computed",
             in_memory: bool = True):
    """The IRF of one coordinate set (first ``n_samples`` samples), checked finite: the
    computed one, or (``source="measured"``) the measured-style one. Returns (H, dt); H is an
    array, or with ``in_memory=False`` a StoredIRF read slice by slice."""
    if source == "measured":
        irf, where = measured_irf(body, coordinates), "dataset /measured/irf/H"
    elif source == "computed":
        irf = body.coordinates(coordinates).irf
        where = "dataset /irf/H" if coordinates == "full" else f"dataset /{coordinates}/irf/H"
    else:
        raise ValueError(f"IRF source must be 'computed' or 'measured', got {source!r}")
    if irf is None:
        raise BodyFileError(body.path, where, "is missing", "generate IRFs with `fibs irf` (without --no-full-irf for the full set)")
    have = irf.H.shape[2]
    if n_samples is not None and n_samples > have:
        raise BodyFileError(body.path, where, f"holds {have} samples ({(have - 1) * irf.dt:g} s) but the run "
                            f"needs {n_samples} ({(n_samples - 1) * irf.dt:g} s)",
                            "regenerate with a longer `fibs irf --duration`, shorten the run, or couple through "
                            "the IRFs' exact realization (solver.history = \"recursive\", Newmark IRFs)")
    stored = StoredIRF(irf.H, n_samples or have, body.path, where)
    return (stored[:, :, :] if in_memory else stored), irf.dt
