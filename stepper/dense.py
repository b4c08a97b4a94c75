"""Dense products written into given arrays (views of a workspace), for the compiled kernels:
a fresh result array costs about 80 ns there (allocation and its bookkeeping), more than a
small product's arithmetic, and a BLAS call about 100 ns. Below BLAS_FROM entries the
products are plain loops; from there BLAS (np.dot with ``out``), which is faster on the
full models' 123 x 123 blocks.
"""
import numpy as np

from stepper.compiled import kernel

BLAS_FROM = 1024  # matrix entries from which BLAS beats the loops (measured: 32 x 32)


@kernel
def matvec(A, x, out):
    """out = A x."""
    if A.shape[0] * A.shape[1] >= BLAS_FROM:
        np.dot(A, x, out)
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
        np.dot(x, A, out)
        return
    out[:] = 0.0
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            out[j] += x[i] * A[i, j]


@kernel
def matmul(A, B, out):
    """out = A B."""
    if A.shape[0] * A.shape[1] * B.shape[1] >= 8 * BLAS_FROM:
        np.dot(A, B, out)
        return
    out[:] = 0.0
    for i in range(A.shape[0]):
        for k in range(A.shape[1]):
            a = A[i, k]
            for j in range(B.shape[1]):
                out[i, j] += a * B[k, j]
