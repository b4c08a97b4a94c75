"""Compiled kernels for the per-step physics (many small array operations, where the
interpreter's overhead would cost more than the arithmetic).

``kernel`` compiles a plain numpy function with numba (Debian's python3-numba) and caches the
machine code, so the compilation is paid once per machine. Without numba, or with
FIBS_NO_JIT=1, the same functions run as Python: one source either way.

numba invalidates a cached kernel when its own file changes, not when a kernel it calls from
another file does: a changed stepper/joints.py would leave the step loop's cached copy of the
old joints running (and mixing the two gave "NRT_adapt_ndarray_to_python: descr is NULL").
So the cache sits in __pycache__/numba-<digest of the stepper's sources>, unless
NUMBA_CACHE_DIR says where; other versions' directories are removed once untouched for an hour
(a process of another version may still be writing to its own).
"""
import hashlib
import os
import shutil
import time
from pathlib import Path

try:
    import numba
except ImportError:  # the stepper still runs on numpy alone, slower
    numba = None

ENABLED = numba is not None and os.environ.get("FIBS_NO_JIT", "") in ("", "0")
STALE_AFTER_S = 3600.0  # s: another version's cache untouched this long is removed


def _versioned_cache_dir() -> Path:
    sources = sorted(Path(__file__).parent.glob("*.py"))
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in sources)).hexdigest()[:16]
    cache = Path(__file__).parent / "__pycache__" / f"numba-{digest}"
    for old in cache.parent.glob("numba-*"):
        try:
            stale = old != cache and time.time() - old.stat().st_mtime > STALE_AFTER_S
        except OSError:  # removed meanwhile by another process
            continue
        if stale:
            shutil.rmtree(old, ignore_errors=True)
    return cache


if ENABLED and not os.environ.get("NUMBA_CACHE_DIR"):
    numba.config.CACHE_DIR = str(_versioned_cache_dir())


def kernel(function):
    return numba.njit(cache=True)(function) if ENABLED else function
