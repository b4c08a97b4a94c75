"""Compiled kernels for the per-step physics (many small array operations, where the
interpreter's overhead would cost more than the arithmetic).

``kernel`` compiles a plain numpy function with numba (Debian's python3-numba) and caches the
machine code, so the compilation is paid once per machine. Without numba, or with
FIBS_NO_JIT=1, the same functions run as Python: one source either way.

numba invalidates a cached kernel when its own file changes, not when a kernel it calls from
another file does: a changed stepper/joints.py would leave the step loop's cached copy of the
old joints running (and mixing the two gave "NRT_adapt_ndarray_to_python: descr is NULL").
So the cache sits in numba-<digest of the stepper's sources> under __pycache__, or under
NUMBA_CACHE_DIR where that is set; other versions' directories there are removed once untouched
for an hour (a process of another version may still be writing to its own).

``borrowed`` gives the step loop (stepper.solve.step_kernel) views whose references are not
counted: numba's runtime counts them with atomic instructions, which cost the loop more than
its arithmetic did. ``shaped`` takes a block of a flat array as a matrix (or any C-ordered
shape) without numba's general reshape, which calls into its C helper library each time.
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


def _sources_digest() -> str:
    sources = sorted(Path(__file__).parents[1].rglob("*.py"))  # all of stepper/
    return hashlib.sha256(b"".join(p.read_bytes() for p in sources)).hexdigest()[:16]


SOURCES_DIGEST = _sources_digest()  # of every stepper source: the compiled kernels' version


def _versioned_cache_dir(root: Path) -> Path:
    cache = root / f"numba-{SOURCES_DIGEST}"
    for old in root.glob("numba-" + "?" * len(SOURCES_DIGEST)):
        try:
            stale = old != cache and time.time() - old.stat().st_mtime > STALE_AFTER_S
        except OSError:  # removed meanwhile by another process
            continue
        if stale:
            shutil.rmtree(old, ignore_errors=True)
    return cache


if ENABLED:
    numba.config.CACHE_DIR = str(_versioned_cache_dir(Path(os.environ.get("NUMBA_CACHE_DIR") or
                                                            Path(__file__).parents[1] / "__pycache__")))


def quiet_compile_hints() -> None:
    """Hide numba's hints on array layouts met while compiling (once per machine): they are for
    the kernels' authors, and a run's user can do nothing about them."""
    if ENABLED:
        warnings.filterwarnings("ignore", category=numba.NumbaPerformanceWarning)


quiet_compile_hints()


def kernel(function):
    return numba.njit(cache=True)(function) if ENABLED else function


def borrowed(array):
    """The same array without its reference to the memory's owner, in a compiled kernel (the
    array itself in Python). numba counts an array's references with atomic instructions at
    every view taken and dropped, and the step loop takes thousands a step: perf put 45 % of it
    in those counts. Views of a borrowed array are counted not at all. Only for an array that
    the caller keeps alive for the whole call (an argument passed from Python, never one
    allocated in the kernel), and never returned or stored beyond the call."""
    return array


def shaped(flat, offset, shape):
    """``flat[offset:offset + prod(shape)]`` of a one-dimensional C-contiguous array as a
    C-ordered array of ``shape`` (a tuple of ints), a view sharing its memory, like reshape. In a
    compiled kernel it is a few stores where numba's reshape calls its C helper library
    (numba_attempt_nocopy_reshape, perf: a tenth of a paper-beam step, taking the step loop's
    blocks out of its workspace); out of range raises IndexError."""
    size = 1
    for extent in shape:
        size *= extent
    if offset < 0 or offset + size > flat.size:
        raise IndexError(f"shaped: {shape} from offset {offset} exceeds the array's {flat.size} entries")
    return flat[offset:offset + size].reshape(shape)


if ENABLED:
    from numba.core import cgutils, types
    from numba.core.errors import TypingError
    from numba.extending import intrinsic, overload

    @intrinsic
    def _without_owner(typingctx, array):
        def codegen(context, builder, signature, args):
            view = cgutils.create_struct_proxy(array)(context, builder, value=args[0])
            view.meminfo = cgutils.get_null_value(view.meminfo.type)
            view.parent = cgutils.get_null_value(view.parent.type)
            return view._getvalue()

        return array(array), codegen

    @overload(borrowed)
    def _borrowed(array):
        return lambda array: _without_owner(array)


    @intrinsic
    def _view(typingctx, flat, offset, shape):
        result = types.Array(flat.dtype, len(shape), "C")

        def codegen(context, builder, signature, args):
            source = context.make_array(flat)(context, builder, value=args[0])
            view = context.make_array(result)(context, builder)
            extents = cgutils.unpack_tuple(builder, args[2])
            strides, stride = [], source.itemsize
            for extent in reversed(extents):
                strides.insert(0, stride)
                stride = builder.mul(stride, extent)
            nitems = extents[0] if extents else context.get_constant(types.intp, 1)
            for extent in extents[1:]:
                nitems = builder.mul(nitems, extent)
            view.data = builder.gep(source.data, [args[1]])
            view.shape = cgutils.pack_array(builder, extents)
            view.strides = cgutils.pack_array(builder, strides)
            view.itemsize, view.nitems = source.itemsize, nitems
            view.meminfo, view.parent = source.meminfo, source.parent
            context.nrt.incref(builder, result, view._getvalue())  # a new reference to the owner, as reshape's
            return view._getvalue()

        return result(flat, offset, shape), codegen

    @overload(shaped)
    def _shaped(flat, offset, shape):
        if not (isinstance(flat, types.Array) and flat.ndim == 1 and flat.layout == "C"):
            raise TypingError(f"shaped: a one-dimensional C-contiguous array, not {flat}")
        if not (isinstance(shape, types.UniTuple) and isinstance(shape.dtype, types.Integer)):
            raise TypingError(f"shaped: the shape is a tuple of integers, not {shape}")

        def impl(flat, offset, shape):
            size = 1
            for extent in shape:
                size *= extent
            if offset < 0 or size < 0 or offset + size > flat.size:
                raise IndexError("shaped: the block exceeds the array")
            return _view(flat, offset, shape)

        return impl
