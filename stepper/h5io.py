"""Small HDF5 helpers shared by every file this project writes: atomic writes, sparse matrices."""
import os
from contextlib import contextmanager
from pathlib import Path

import h5py
import numpy as np
import scipy.sparse as sp


@contextmanager
def atomic_h5(path):
    """Open ``path`` for writing under a temporary name; rename into place only on success."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.partial-{os.getpid()}")
    try:
        with h5py.File(tmp, "w") as f:
            yield f
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_sparse(group: h5py.Group, name: str, matrix) -> None:
    A = sp.csr_matrix(matrix)
    g = group.create_group(name)
    g.attrs["format"] = "csr"
    g.attrs["shape"] = A.shape
    for key in ("data", "indices", "indptr"):
        g.create_dataset(key, data=getattr(A, key))


def read_sparse(group: h5py.Group) -> sp.csr_matrix:
    return sp.csr_matrix((group["data"][()], group["indices"][()], group["indptr"][()]),
                         shape=tuple(int(s) for s in group.attrs["shape"]))


def write_array(group: h5py.Group, name: str, data, chunk_time=None, **attrs) -> h5py.Dataset:
    """Plain dataset; 3D time series are chunked along time so windows read cheaply."""
    data = np.asarray(data)
    kw = {}
    if chunk_time and data.ndim == 3:
        kw["chunks"] = data.shape[:2] + (min(chunk_time, data.shape[2]),)
    ds = group.create_dataset(name, data=data, **kw)
    for k, v in attrs.items():
        ds.attrs[k] = v
    return ds
