"""One BLAS thread while stepping.

A step's dense algebra is on matrices of at most a few hundred rows (an elastic block's
inverse, the bordered system, small products). OpenBLAS splits even these over its threads,
and the hand-over costs more than the arithmetic: on the 2-core machine a 60 x 60 inverse
takes 6x longer with two threads than with one, far more when the cores are shared.
``serial_blas()`` sets OpenBLAS (the library numpy and scipy load, Makefile) to one thread
for its block and restores the count after; with another BLAS it does nothing.
"""
import contextlib
import ctypes


def _openblas():
    try:
        lib = ctypes.CDLL("libopenblas.so.0")  # the copy numpy loaded (same soname)
        return lib if hasattr(lib, "openblas_set_num_threads") else None
    except OSError:
        return None


@contextlib.contextmanager
def serial_blas():
    lib = _openblas()
    previous = lib.openblas_get_num_threads() if lib else 1
    if lib:
        lib.openblas_set_num_threads(1)
    try:
        yield
    finally:
        if lib:
            lib.openblas_set_num_threads(previous)
