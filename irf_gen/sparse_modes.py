"""Lowest natural frequencies of large sparse models: SLEPc shift-invert, MUMPS Cholesky.

K x = lambda M x with K, M symmetric, M positive definite. Shift-invert about a shift
sigma below the lowest eigenvalue iterates with (K - sigma M)^-1 M, whose largest
eigenvalues 1 / (lambda - sigma) are the wanted ones, so only one sparse Cholesky
factorisation of K - sigma M is made (positive definite for such a sigma).
"""
import numpy as np
import scipy.sparse as sp

EIGEN_TOLERANCE = 1e-13  # relative residual of each eigenpair; frequencies then good to ~1e-13


def petsc_matrix(A: sp.spmatrix, comm=None):
    """A serial PETSc AIJ copy of a SciPy sparse matrix."""
    from petsc4py import PETSc

    A = sp.csr_matrix(A)
    A.sort_indices()
    out = PETSc.Mat().createAIJ(size=A.shape, csr=(A.indptr.astype(PETSc.IntType), A.indices.astype(PETSc.IntType),
                                                   A.data), comm=comm or PETSc.COMM_SELF)
    out.assemble()
    return out


def lowest_eigenvalues(K, M, count: int, shift: float = 0.0) -> np.ndarray:
    """The ``count`` eigenvalues of K x = lambda M x nearest above ``shift`` (which must lie below
    the lowest eigenvalue), ascending. K, M: SciPy sparse or PETSc matrices."""
    from petsc4py import PETSc
    from slepc4py import SLEPc

    A = K if isinstance(K, PETSc.Mat) else petsc_matrix(K)
    B = M if isinstance(M, PETSc.Mat) else petsc_matrix(M)
    eps = SLEPc.EPS().create(A.getComm())
    try:
        eps.setOperators(A, B)
        eps.setProblemType(SLEPc.EPS.ProblemType.GHEP)
        eps.setDimensions(nev=count, ncv=max(2 * count + 1, count + 16))
        eps.setTarget(shift)
        eps.setWhichEigenpairs(SLEPc.EPS.Which.TARGET_REAL)
        eps.setTolerances(EIGEN_TOLERANCE, 500)
        st = eps.getST()
        st.setType(SLEPc.ST.Type.SINVERT)
        st.setShift(shift)
        ksp = st.getKSP()
        ksp.setType(PETSc.KSP.Type.PREONLY)
        pc = ksp.getPC()
        pc.setType(PETSc.PC.Type.CHOLESKY)
        pc.setFactorSolverType("mumps")
        eps.solve()
        found = eps.getConverged()
        if found < count:
            raise RuntimeError(f"SLEPc found {found} of the {count} lowest eigenvalues (reason {eps.getConvergedReason()})")
        values = np.sort([eps.getEigenvalue(i).real for i in range(found)])
    finally:
        eps.destroy()
    return values[:count]
