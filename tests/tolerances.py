"""Round-off bounds for comparing floating-point results of different code paths.

FFCx kernels compiled with FMA/AVX-512 and different BLAS kernels differ in the last bits,
so a test compares to a bound that follows from the computation, never bitwise unless the
claim is bitwise (the same code path twice, a file round trip).
"""
import numpy as np
import scipy.linalg as sl

EPS = np.finfo(float).eps


def roundoff(A, terms=None) -> float:
    """Bound on the round-off of an entry of a computed matrix: ``terms`` ulps of its
    largest entry (default: its size, one rounding per summed contribution)."""
    A = np.asarray(A)
    return (A.shape[0] if terms is None else terms) * EPS * np.abs(A).max()


def assert_symmetric(A) -> None:
    A = np.asarray(A)
    asymmetry = np.abs(A - A.T).max()
    assert asymmetry <= roundoff(A), f"asymmetry {asymmetry:.3e} above round-off {roundoff(A):.3e}"


def generalized_eigenvalues(K, M):
    """Eigenvalues of K x = lambda M x with a first-order bound on their round-off.

    eigh is backward stable: each computed pair is exact for K + dK, M + dM with
    |dK| <= n eps ||K||, |dM| <= n eps ||M||, so |d lambda| <= n eps (||K|| + |lambda| ||M||) x^T x
    for the M-normalised eigenvector x (first-order perturbation of a simple eigenvalue).
    """
    w, X = sl.eigh(K, M)
    n = K.shape[0]
    bound = n * EPS * (np.linalg.norm(K, 2) + np.abs(w) * np.linalg.norm(M, 2)) * np.sum(X**2, axis=0)
    return w, bound
