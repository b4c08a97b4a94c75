"""Lowest natural frequencies of large sparse models: SLEPc shift-invert, MUMPS Cholesky.

K x = lambda M x with K, M symmetric, M positive definite. Shift-invert about a shift
sigma below the lowest eigenvalue iterates with (K - sigma M)^-1 M, whose largest
eigenvalues 1 / (lambda - sigma) are the wanted ones, so only one sparse Cholesky
factorisation of K - sigma M is made (positive definite for such a sigma).
"""
import numpy as np
import scipy.sparse as sp

EIGEN_TOLERANCE = 1e-13  # relative residual of each eigenpair; frequencies then good to ~1e-13


def petsc_matrix(A: sp.spmatrix, comm=None, rows=None):
    """A PETSc AIJ matrix from this rank's CSR rows ``A`` (all rows on one rank); ``rows`` the
    rows each rank holds, as (first, last) of this rank (the column split is the same)."""
    from petsc4py import PETSc

    A = sp.csr_matrix(A)
    A.sort_indices()
    csr = (A.indptr.astype(PETSc.IntType), A.indices.astype(PETSc.IntType), A.data)
    if rows is None:
        out = PETSc.Mat().createAIJ(size=A.shape, csr=csr, comm=comm or PETSc.COMM_SELF)
    else:
        local = rows[1] - rows[0]
        out = PETSc.Mat().createAIJ(size=((local, A.shape[1]), (local, A.shape[1])), csr=csr, comm=comm)
    out.assemble()
    return out


def lowest_eigenvalues(K, M, count: int, shift: float = 0.0, comm=None) -> np.ndarray:
    """The ``count`` eigenvalues of K x = lambda M x nearest above ``shift`` (which must lie below
    the lowest eigenvalue), ascending. K, M: SciPy sparse matrices on rank 0 of ``comm`` (MPI
    world by default), whose other ranks take part through ``irf_gen.distributed.serve``."""
    from irf_gen.distributed import post, world

    comm = comm or world()
    post(comm, (count, shift))  # the task the other ranks wait for
    return distributed_eigenvalues(comm, K, M, count, shift)


def _row_blocks(n: int, parts: int) -> list:
    edges = np.linspace(0, n, parts + 1).round().astype(int)
    return list(zip(edges[:-1], edges[1:]))


def distributed_eigenvalues(comm, K, M, count: int, shift: float) -> np.ndarray:
    """Collective: rank 0's K, M (SciPy) split by rows over ``comm``, solved by SLEPc with MUMPS."""
    from petsc4py import PETSc

    if comm.size == 1:
        return _solve(petsc_matrix(K), petsc_matrix(M), count, shift)
    blocks = _row_blocks(K.shape[0], comm.size) if comm.rank == 0 else None
    mine = comm.scatter(blocks, root=0)
    parts = []
    for A in (K, M):
        rows = [sp.csr_matrix(A)[a:b] for a, b in blocks] if comm.rank == 0 else None
        parts.append(petsc_matrix(comm.scatter(rows, root=0), PETSc.Comm(comm), mine))
    return _solve(*parts, count, shift)


def _solve(A, B, count: int, shift: float) -> np.ndarray:
    from petsc4py import PETSc
    from slepc4py import SLEPc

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
        A.destroy()
        B.destroy()
    return values[:count]
