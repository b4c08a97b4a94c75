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


def lowest_modes(K, M, count: int, shift: float = 0.0, comm=None, stages=None, loads=None):
    """The ``count`` eigenpairs of K x = lambda M x nearest above ``shift`` (which must lie below
    the lowest eigenvalue), ascending: (eigenvalues, vectors as columns). K, M: SciPy sparse
    matrices on rank 0 of ``comm`` (MPI world by default), whose other ranks take part through
    ``irf_gen.distributed.serve``. ``stages`` (irf_gen.stages) times the factorisation and the
    iterations. With ``loads`` (columns) also the static responses K^-1 loads by the same
    factorisation (``static_responses``), as a third result."""
    comm = comm or world()
    columns = 0 if loads is None else loads.shape[1]
    post(comm, ("modes", count, shift, columns))  # the task the other ranks wait for
    return distributed_modes(comm, K, M, count, shift, stages, loads if loads is not None else columns)


def distributed_modes(comm, K, M, count: int, shift: float, stages=None, loads=0):
    """Collective: rank 0's K, M (SciPy) split by rows over ``comm``, solved by SLEPc with MUMPS;
    ``loads``: rank 0's load columns (their count on the other ranks) for static_responses."""
    from petsc4py import PETSc
    from slepc4py import SLEPc

    from irf_gen.stages import Stages

    stages = stages or Stages(stream=False)
    with stages("factorisation", f"MUMPS Cholesky of K - sigma M on {comm.size} rank(s)"):
        if comm.size == 1:
            A, B = petsc_matrix(K), petsc_matrix(M)
            blocks = [(0, K.shape[0])]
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
        pairs = sorted(pairs, key=lambda pair: pair[0])[:count]
        values = np.array([v for v, _ in pairs])
        vectors = np.column_stack([x for _, x in pairs]) if comm.rank == 0 else None
        if isinstance(loads, np.ndarray) or loads:
            columns = loads if comm.rank else loads.shape[1]
            solve = lambda F: _solve_columns(comm, st.getKSP(), A, F, blocks, columns)  # noqa: E731
            with stages("static responses", f"{columns} loads, the same factorisation"):
                return values, vectors, static_responses(solve, K, M, loads, shift, values, vectors, comm.rank == 0)
    finally:
        for obj in (eps, A, B):
            obj.destroy()
    return values, vectors


def _solve_columns(comm, ksp, A, F, blocks, columns):
    """(A - sigma B)^-1 F by the factorisation in ``ksp``, for rank 0's columns F (rows split by
    ``blocks`` over the ranks); collective, the result on rank 0."""
    b, x = A.createVecLeft(), A.createVecRight()
    out = np.empty(F.shape) if comm.rank == 0 else None
    for j in range(columns):
        pieces = [F[a:e, j] for a, e in blocks] if comm.rank == 0 else None
        b.setArray(comm.scatter(pieces, root=0) if comm.size > 1 else pieces[0])
        ksp.solve(b, x)
        parts = comm.gather(x.getArray().copy(), root=0) if comm.size > 1 else [x.getArray().copy()]
        if comm.rank == 0:
            out[:, j] = np.concatenate(parts)
    b.destroy()
    x.destroy()
    return out


def static_responses(solve, K, M, F, shift, values, vectors, root):
    """K^-1 F through ``solve`` = (K - shift M)^-1 (the factorisation of the modes): exact for
    shift 0 (a held K). Below 0 K is a free-free one, singular, and F must carry no rigid-body
    resultant: the response M-orthogonal to the rigid modes is wanted (inertia relief, the
    mean-axis structure's). (K - shift M)^-1 scales each mode's part by lambda / (lambda - shift)
    instead of 1: the computed modes are corrected exactly, the others (lambda above the modes
    found, where |shift| / lambda is small) by one refinement step. Collective; rank 0 gets the
    result (``root``: this is rank 0, which holds K, M, F and the modes)."""
    X = solve(F)
    if shift == 0.0:
        return X
    if root:
        Phi = vectors / np.sqrt(np.einsum("ij,ij->j", vectors, M @ vectors))
        rigid = np.abs(values) < 1e-6 * abs(shift)
        elastic, null, lam = Phi[:, ~rigid], Phi[:, rigid], values[~rigid]

        def corrected(X, F):  # the computed modes' parts exact, no rigid part
            X = X + elastic @ ((1 / lam - 1 / (lam - shift))[:, None] * (elastic.T @ F))
            return X - null @ (null.T @ (M @ X))

        X = corrected(X, F)
        residual = F - K @ X
    step = solve(residual if root else None)
    return X + corrected(step, residual) if root else None


def _serve_modes(comm, count: int, shift: float, loads: int = 0) -> None:
    """The part of ``lowest_modes`` that the ranks other than 0 take, in ``serve``."""
    distributed_modes(comm, None, None, count, shift, loads=loads)


TASKS["modes"] = _serve_modes
