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
import warnings
from pathlib import Path

try:
    import numba
except ImportError:  # the stepper still runs on numpy alone, slower
    numba = None

ENABLED = numba is not None and os.environ.get("FIBS_NO_JIT", "") in ("", "0")
STALE_AFTER_S = 3600.0  # s: another version's cache untouched this long is removed


def _plain_reference_counts() -> bool:
    """Have numba's runtime count array references with plain increments instead of
    lock-prefixed atomic ones. The kernels' small arrays make those counts the largest cost:
    perf put 45 % of the slider-crank's ibs-reduced step loop in them. Plain counts are exact
    where no two threads run numba code at once: every kernel here holds the GIL (numba's
    default) and the stepper starts no threads. Only a whole process can choose this (the
    counts serve every numba function in it), so it is opt-in: FIBS_PLAIN_REFCOUNTS=1, which
    the fibs command sets (fibs/__init__.py). It must be chosen before numba builds its runtime,
    at the first compiled function; returns whether it took effect."""
    from numba.core.runtime import nrt, nrtdynmod
    if nrt.rtsys._init or not hasattr(nrtdynmod, "_define_atomic_inc_dec"):
        return False
    from llvmlite import ir

    def plain_inc_dec(module, op, ordering):  # nrtdynmod's signature; returns the new count
        word = nrtdynmod._word_type
        function = ir.Function(module, ir.FunctionType(word, [word.as_pointer()]), name=f"nrt_atomic_{op}")
        builder = ir.IRBuilder(function.append_basic_block())
        count = getattr(builder, op)(builder.load(function.args[0]), ir.Constant(word, 1))
        builder.store(count, function.args[0])
        builder.ret(count)
        return function

    nrtdynmod._define_atomic_inc_dec = plain_inc_dec
    return True


PLAIN_REFCOUNTS = ENABLED and os.environ.get("FIBS_PLAIN_REFCOUNTS", "") == "1" and _plain_reference_counts()


def _sources_digest() -> str:
    sources = sorted(Path(__file__).parents[1].rglob("*.py"))  # all of stepper/
    return hashlib.sha256(b"".join(p.read_bytes() for p in sources)).hexdigest()[:16]


SOURCES_DIGEST = _sources_digest()  # of every stepper source: the compiled kernels' version


def _versioned_cache_dir() -> Path:
    cache = Path(__file__).parents[1] / "__pycache__" / f"numba-{SOURCES_DIGEST}"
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


def quiet_compile_hints() -> None:
    """Hide numba's hints on array layouts met while compiling (once per machine): they are for
    the kernels' authors, and a run's user can do nothing about them."""
    if ENABLED:
        warnings.filterwarnings("ignore", category=numba.NumbaPerformanceWarning)


quiet_compile_hints()


def kernel(function):
    return numba.njit(cache=True)(function) if ENABLED else function
