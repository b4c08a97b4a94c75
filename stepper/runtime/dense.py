"""Dense products written into given arrays (views of a workspace), for the compiled kernels:
a fresh result array costs about 80 ns there (allocation and its bookkeeping), more than a
small product's arithmetic, and a BLAS call about 100 ns. Below BLAS_FROM entries the
products are plain loops; from there BLAS, which is faster on the full models' 123 x 123
blocks (its one result array costs little there; the arguments may be strided views).
"""
import numpy as np

from stepper.runtime.compiled import kernel

BLAS_FROM = 1024  # matrix entries from which BLAS beats the loops (measured: 32 x 32)


@kernel
def matvec(A, x, out):
    """out = A x."""
    if A.shape[0] * A.shape[1] >= BLAS_FROM:
        out[:] = np.ascontiguousarray(A) @ np.ascontiguousarray(x)
        return
    for i in range(A.shape[0]):
        total = 0.0
        for j in range(A.shape[1]):
            total += A[i, j] * x[j]
        out[i] = total


@kernel
def vecmat(x, A, out):
    """out = x A (A^T x)."""
    if A.shape[0] * A.shape[1] >= BLAS_FROM:
        out[:] = np.ascontiguousarray(x) @ np.ascontiguousarray(A)
        return
    out[:] = 0.0
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            out[j] += x[i] * A[i, j]


@kernel
def matmul(A, B, out):
    """out = A B."""
    if A.shape[0] * A.shape[1] * B.shape[1] >= 8 * BLAS_FROM:
        out[:] = np.ascontiguousarray(A) @ np.ascontiguousarray(B)
        return
    out[:] = 0.0
    for i in range(A.shape[0]):
        for k in range(A.shape[1]):
            a = A[i, k]
            for j in range(B.shape[1]):
                out[i, j] += a * B[k, j]


@kernel
def factor_in_place(A, pivots, b):
    """A's LU factors with partial pivoting, in place (LAPACK's getrf layout: the unit lower factor's
    multipliers below the diagonal, whole rows swapped), the row swapped with row k in pivots[k] (a
    float array of row indices; empty: not kept), and b (empty: none) eliminated alongside, so that
    upper_solve(A, b) then solves; solve_factored solves with the factors for another b. numpy's
    LinAlgError for a zero pivot or a non-finite entry, as np.linalg.solve."""
    n = A.shape[0]
    for i in range(n):
        if i < b.size and not np.isfinite(b[i]):
            raise np.linalg.LinAlgError("Array must not contain infs or NaNs.")
        for j in range(n):
            if not np.isfinite(A[i, j]):
                raise np.linalg.LinAlgError("Array must not contain infs or NaNs.")
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(A[i, k]) > abs(A[p, k]):
                p = i
        if A[p, k] == 0.0:
            raise np.linalg.LinAlgError("Matrix is singular to machine precision.")
        if pivots.size:
            pivots[k] = p
        if p != k:
            for j in range(n):
                A[k, j], A[p, j] = A[p, j], A[k, j]
            if b.size:
                b[k], b[p] = b[p], b[k]
        for i in range(k + 1, n):
            f = A[i, k] / A[k, k]
            A[i, k] = f
            for j in range(k + 1, n):
                A[i, j] -= f * A[k, j]
            if b.size:
                b[i] -= f * b[k]


@kernel
def upper_solve(A, b):
    """b = U^-1 b in place, U the upper triangle of A (factor_in_place's)."""
    for k in range(b.size - 1, -1, -1):
        total = b[k]
        for j in range(k + 1, b.size):
            total -= A[k, j] * b[j]
        b[k] = total / A[k, k]


@kernel
def solve_factored(A, pivots, b):
    """b = A^-1 b in place, for A's factors and pivots from factor_in_place (the same arithmetic, in
    the same order, as eliminating b alongside the factorization)."""
    n = b.size
    for i in range(n):
        if not np.isfinite(b[i]):
            raise np.linalg.LinAlgError("Array must not contain infs or NaNs.")
    for k in range(n):  # the rows' swaps, then the unit lower factor
        p = int(pivots[k])
        if p != k:
            b[k], b[p] = b[p], b[k]
    for k in range(n):
        for i in range(k + 1, n):
            b[i] -= A[i, k] * b[k]
    upper_solve(A, b)


@kernel
def solve_in_place(A, b):
    """b = A^-1 b by Gaussian elimination with partial pivoting, overwriting A (with its factors)
    and b (a small system formed afresh each time); numpy's LinAlgError for a zero pivot or a
    non-finite entry, as np.linalg.solve."""
    factor_in_place(A, b[:0], b)  # no pivots kept
    upper_solve(A, b)
