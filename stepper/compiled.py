"""Compiled kernels for the per-step physics (many small array operations, where the
interpreter's overhead would cost more than the arithmetic).

``kernel`` compiles a plain numpy function with numba (Debian's python3-numba) and caches the
machine code beside the sources (``__pycache__``), so the compilation is paid once per
machine. Without numba, or with FIBS_NO_JIT=1, the same functions run as Python: one source
either way.
"""
import os

try:
    import numba
except ImportError:  # the stepper still runs on numpy alone, slower
    numba = None

ENABLED = numba is not None and os.environ.get("FIBS_NO_JIT", "") in ("", "0")


def kernel(function):
    return numba.njit(cache=True)(function) if ENABLED else function
