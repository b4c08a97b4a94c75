"""Lowest natural frequencies of large sparse models: SLEPc shift-invert, MUMPS Cholesky.

K x = lambda M x with K, M symmetric, M positive definite. Shift-invert about a shift
sigma below the lowest eigenvalue iterates with (K - sigma M)^-1 M, whose largest
eigenvalues 1 / (lambda - sigma) are the wanted ones, so only one sparse Cholesky
factorisation of K - sigma M is made (positive definite for such a sigma).
"""
import numpy as np
import scipy.sparse as sp

from irf_gen.distributed import TASKS, post, row_blocks, scatter_rows, world

EIGEN_TOLERANCE = 1e-13  # relative residual of each eigenpair; frequencies then good to ~1e-13


def petsc_matrix(A: sp.spmatrix, comm=None, rows=None):
    """A PETSc AIJ matrix from this rank's CSR rows ``A`` (all rows on one rank); ``rows`` the
    rows each rank holds, as (first, last) of this rank (the column split is the same)."""
    from petsc4py import PETSc

    A = sp.csr_matrix(A)
    A.sort_indices()
    csr = (A.indptr.astype(PETSc.IntType, copy=False), A.indices.astype(PETSc.IntType, copy=False), A.data)
    if rows is None:
        out = PETSc.Mat().createAIJ(size=A.shape, csr=csr, comm=comm or PETSc.COMM_SELF)
    else:
        local = rows[1] - rows[0]
        out = PETSc.Mat().createAIJ(size=((local, A.shape[1]), (local, A.shape[1])), csr=csr, comm=comm)
    out.assemble()
    return out


def lowest_modes(K, M, count: int, shift: float = 0.0, comm=None, stages=None) -> tuple[np.ndarray, np.ndarray]:
    """The ``count`` eigenpairs of K x = lambda M x nearest above ``shift`` (which must lie below
    the lowest eigenvalue), ascending: (eigenvalues, vectors as columns). K, M: SciPy sparse
    matrices on rank 0 of ``comm`` (MPI world by default), whose other ranks take part through
    ``irf_gen.distributed.serve``. ``stages`` (irf_gen.stages) times the factorisation and the
    iterations."""
    comm = comm or world()
    post(comm, ("modes", count, shift))  # the task the other ranks wait for
    return distributed_modes(comm, K, M, count, shift, stages)


def distributed_modes(comm, K, M, count: int, shift: float, stages=None):
    """Collective: rank 0's K, M (SciPy) split by rows over ``comm``, solved by SLEPc with MUMPS."""
    from petsc4py import PETSc
    from slepc4py import SLEPc

    from irf_gen.stages import Stages

    stages = stages or Stages(stream=False)
    with stages("factorisation", f"MUMPS Cholesky of K - sigma M on {comm.size} rank(s)"):
        if comm.size == 1:
            A, B = petsc_matrix(K), petsc_matrix(M)
        else:
            blocks = row_blocks(K.shape[0], comm.size) if comm.rank == 0 else None
            mine = comm.scatter(blocks, root=0)
            A, B = (petsc_matrix(scatter_rows(comm, X, blocks), PETSc.Comm(comm), mine) for X in (K, M))
        eps = SLEPc.EPS().create(A.getComm())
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
        options = PETSc.Options()
        mumps = {}
        if comm.size > 1:  # MUMPS's analysis in parallel with ParMETIS (ICNTL 28, 29 = 2) where MUMPS
            # has it (Debian's has not: the analysis then stays sequential, 2.1 s on 1 and 2 ranks at
            # 339k dofs), and the root front without ScaLAPACK: a solid's root separator (a
            # cross-section) is small, and ScaLAPACK's 1 x 2 grid took 339k dofs' numeric
            # factorisation from 3.6 to 5.5 s on 2 ranks
            mumps = {"mat_mumps_icntl_28": 2, "mat_mumps_icntl_29": 2, "mat_mumps_icntl_13": 1}
        for key, value in mumps.items():
            options.setValue(key, value)
        eps.setUp()  # the factorisation of K - sigma M
        for key in mumps:
            options.delValue(key)
    try:
        with stages("modes", f"lowest {count}, SLEPc shift-invert"):
            eps.solve()
        found = eps.getConverged()
        if found < count:
            raise RuntimeError(f"SLEPc found {found} of the {count} lowest eigenvalues (reason {eps.getConvergedReason()})")
        vector = A.createVecRight()
        pairs = []
        for i in range(found):
            value = eps.getEigenpair(i, vector).real
            rows = comm.gather(vector.getArray().copy(), root=0) if comm.size > 1 else [vector.getArray().copy()]
            pairs.append((value, np.concatenate(rows) if comm.rank == 0 else None))
        vector.destroy()
    finally:
        for obj in (eps, A, B):
            obj.destroy()
    pairs = sorted(pairs, key=lambda pair: pair[0])[:count]
    values = np.array([v for v, _ in pairs])
    return values, (np.column_stack([x for _, x in pairs]) if comm.rank == 0 else None)


def _serve_modes(comm, count: int, shift: float) -> None:
    """The part of ``lowest_modes`` that the ranks other than 0 take, in ``serve``."""
    distributed_modes(comm, None, None, count, shift)


TASKS["modes"] = _serve_modes
