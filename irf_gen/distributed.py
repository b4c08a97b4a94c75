"""MPI: what each rank assembled, gathered on rank 0 in an order that does not depend on the
number of ranks, rank 0's rows scattered back, and the collective tasks rank 0 hands out
afterwards (the modes of irf_gen.sparse_modes, the stiffness's element-wise action on a few
fields of irf_gen.solid_model), each registered in TASKS by the module that posts it.

DOLFINx numbers nodes by partition, so the same mesh on 1 or P ranks has its nodes in
different orders. Rank 0 puts them in a canonical order, sorted by their coordinates
(x, then y, then z, on a grid of 1e-9 of the body's extent, so that round-off in a node's
coordinates cannot swap two nodes), and every later step runs on that, so the body file is
the same for any P. A serial run takes the same path with one rank.
"""
import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp


def world():
    from mpi4py import MPI

    return MPI.COMM_WORLD


def canonical_order(coords: np.ndarray) -> np.ndarray:
    """Old node index of each new node: coordinates sorted lexicographically (x, y, z)."""
    extent = max(float(np.ptp(coords, axis=0).max()), 1e-300)
    grid = np.round((coords - coords.min(axis=0)) / (1e-9 * extent))
    return np.lexsort((grid[:, 2], grid[:, 1], grid[:, 0]))


@dataclass
class Numbering:
    """This rank's owned nodes in the canonical order (``canonical_order``), known on every rank."""

    new_of_old: np.ndarray  # canonical node of each global (DOLFINx) node
    rows: np.ndarray  # canonical dof of each of this rank's owned rows (3 per owned node)
    coords: np.ndarray | None  # (n_nodes, 3) all node coordinates in canonical order, on rank 0


def canonical_numbering(comm, coords, first_node) -> Numbering:
    """From each rank's owned node coordinates (``first_node`` its first global node)."""
    every = comm.gather(coords, root=0) if comm.size > 1 else [coords]
    order = canonical_order(np.vstack(every)) if comm.rank == 0 else None
    new_of_old = np.empty_like(order) if comm.rank == 0 else None
    if comm.rank == 0:
        new_of_old[order] = np.arange(order.size)
    if comm.size > 1:
        new_of_old = comm.bcast(new_of_old, root=0)
    mine = np.arange(first_node, first_node + coords.shape[0])
    rows = (3 * new_of_old[mine][:, None] + np.arange(3)).ravel()
    return Numbering(new_of_old, rows, np.vstack(every)[order] if comm.rank == 0 else None)


def gather_rows(comm, A: sp.csr_matrix, numbering: Numbering) -> sp.csr_matrix | None:
    """This rank's rows ``A`` of a blocked matrix (PETSc numbering, global columns) in canonical
    order on rank 0 (None elsewhere), stored zeros (partition-dependent) dropped, columns sorted;
    ``A`` is renumbered in place. Each rank renumbers its own rows, and MPI receives them straight
    into their canonical place (an indexed datatype per rank): rank 0 allocates the matrix once,
    no pickles, stacked or permuted copies. Fresh memory is what a gather costs most here (a VM
    pays a host page fault per page, one at a time for all ranks), more than the copying."""
    from mpi4py import MPI

    new_of_old = numbering.new_of_old
    A.indices = (3 * new_of_old[A.indices // 3] + A.indices % 3).astype(A.indices.dtype)
    A.eliminate_zeros()
    A.sort_indices()
    every = comm.gather((numbering.rows, np.diff(A.indptr)), root=0)
    sends = [comm.Isend(A.indices, dest=0, tag=ROW_TAG), comm.Isend(A.data, dest=0, tag=ROW_TAG + 1)]
    out = _receive_rows(comm, every, A.indices.dtype, A.data.dtype) if comm.rank == 0 else None
    MPI.Request.Waitall(sends)
    return out


ROW_TAG = 12  # point-to-point tags of gather_rows' column indices and values (and 13)


def _receive_rows(comm, every: list, index_dtype, value_dtype) -> sp.csr_matrix:
    """Rank 0 of ``gather_rows``: each rank's (canonical rows, row lengths) in ``every``."""
    from mpi4py import MPI
    from mpi4py.util.dtlib import from_numpy_dtype

    n = sum(rows.size for rows, _ in every)
    indptr = np.zeros(n + 1, dtype=np.int64)
    for rows, lengths in every:
        indptr[rows + 1] = lengths
    np.cumsum(indptr, out=indptr)
    if indptr[-1] >= 2**31:  # MPI's displacements are C ints
        raise ValueError(f"gather_rows: {indptr[-1]} stored entries, more than MPI can place (2^31)")
    indices, data = np.empty(indptr[-1], index_dtype), np.empty(indptr[-1], value_dtype)
    types, requests = [], []
    for rank, (rows, lengths) in enumerate(every):
        for tag, buffer in enumerate((indices, data)):
            placed = from_numpy_dtype(buffer.dtype).Create_indexed(lengths.astype(np.intc),
                                                                   indptr[rows].astype(np.intc)).Commit()
            types.append(placed)
            requests.append(comm.Irecv([buffer, 1, placed], source=rank, tag=ROW_TAG + tag))
    MPI.Request.Waitall(requests)
    for placed in types:
        placed.Free()
    return sp.csr_matrix((data, indices, indptr.astype(index_dtype)), shape=(n, n))


def row_blocks(n: int, parts: int) -> list:
    """(first, last) of the rows of each of ``parts`` ranks: n rows split as evenly as they go."""
    edges = np.linspace(0, n, parts + 1).round().astype(int)
    return list(zip(edges[:-1], edges[1:]))


def scatter_rows(comm, X, blocks) -> sp.csr_matrix:
    """Rows ``blocks[r]`` (first, last) of rank 0's CSR matrix ``X`` on rank r, by MPI into
    place: views of X on rank 0, no sliced or pickled copies (fresh memory is what a scatter
    costs most here, gather_rows)."""
    from mpi4py import MPI
    from mpi4py.util.dtlib import from_numpy_dtype

    if comm.rank == 0:
        X = sp.csr_matrix(X)
        X.sort_indices()
        starts = [int(X.indptr[a]) for a, _ in blocks]
        counts = [int(X.indptr[b]) - start for (_, b), start in zip(blocks, starts)]
        heads = [(X.indptr[a:b + 1] - X.indptr[a], X.shape[1], X.indices.dtype) for a, b in blocks]
    indptr, columns, index_dtype = comm.scatter(heads if comm.rank == 0 else None, root=0)
    arrays = []
    for name, dtype in (("indices", index_dtype), ("data", np.dtype(float))):
        if comm.rank == 0:
            full = getattr(X, name)
            comm.Scatterv([full, counts, starts, from_numpy_dtype(full.dtype)], MPI.IN_PLACE, root=0)
            arrays.append(full[starts[0]:starts[0] + counts[0]])
        else:
            arrays.append(np.empty(indptr[-1], dtype))
            comm.Scatterv(None, arrays[-1], root=0)
    return sp.csr_matrix((arrays[1], arrays[0], indptr), shape=(indptr.size - 1, columns))


def gather_faces(comm, numbering: Numbering, first_node: int, faces: dict) -> dict | None:
    """Each rank's owned face nodes (local indices; ``first_node`` their global offset) with
    weights, name -> (canonical nodes sorted, weights) on rank 0 (None elsewhere)."""
    local = {k: (numbering.new_of_old[first_node + n], w) for k, (n, w) in faces.items()}
    parts = comm.gather(local, root=0) if comm.size > 1 else [local]
    if comm.rank != 0:
        return None
    out = {}
    for name in local:
        nodes = np.concatenate([p[name][0] for p in parts])
        weights = np.concatenate([p[name][1] for p in parts])
        keep = np.argsort(nodes)
        out[name] = (nodes[keep], weights[keep])
    return out


# name -> the part of a collective task that the ranks other than 0 take in ``serve``, called
# with (comm, *arguments): each module that posts a task registers it here (a RowOperator, the
# modes of irf_gen.sparse_modes)
TASKS = {}


class RowOperator:
    """A linear operator that each rank applies to its own rows, e.g. a stiffness action
    assembled cell by cell, called on rank 0 with dense columns in canonical order: rank 0
    scatters each rank its rows, gathers the results back in canonical order. Collective:
    rank 0 posts the task, the other ranks join it in ``serve``."""

    def __init__(self, comm, name: str, rows: np.ndarray, apply):
        self.comm, self.name, self.apply = comm, name, apply  # apply: own rows (r x c) -> own rows
        self.every_rows = comm.gather(rows, root=0)
        if comm.rank != 0:
            TASKS[name] = lambda comm: self._run(None)

    def __call__(self, X: np.ndarray) -> np.ndarray:
        post(self.comm, (self.name,))
        return self._run(np.asarray(X, float))

    def _run(self, X):
        comm = self.comm
        mine = comm.scatter([X[r] for r in self.every_rows] if comm.rank == 0 else None, root=0)
        parts = comm.gather(self.apply(mine), root=0)
        if comm.rank != 0:
            return None
        out = np.empty_like(X)
        for rows, part in zip(self.every_rows, parts):
            out[rows] = part
        return out


class FieldMatrix(RowOperator):
    """A sparse matrix that each rank assembles from a field, e.g. the geometric stiffness of a
    displacement's stress, called on rank 0 with the field (canonical order): rank 0 scatters
    each rank its rows, each assembles its rows (``assemble``: own field values -> own rows, PETSc
    numbering), rank 0 gets the matrix in canonical order (``gather_rows``). Collective, as
    RowOperator."""

    def __init__(self, comm, name: str, numbering: Numbering, assemble):
        self.numbering = numbering
        super().__init__(comm, name, numbering.rows, assemble)

    def _run(self, u):
        comm = self.comm
        mine = comm.scatter([u[rows] for rows in self.every_rows] if comm.rank == 0 else None, root=0)
        return gather_rows(comm, self.apply(mine), self.numbering)


TASK_TAG = 11  # point-to-point tag of rank 0's task messages


def idle_barrier(comm) -> None:
    """A barrier that sleeps while it waits: Open MPI's own spins, taking a core from rank 0's
    serial work (gmsh, the reduction) on a machine with as many cores as ranks."""
    if comm.size > 1:
        request = comm.Ibarrier()
        while not request.Test():
            time.sleep(0.005)


def serve(comm) -> None:
    """Ranks other than 0: take part in the collective tasks rank 0 posts, (name, *arguments),
    until it posts None, sleeping in between (TASKS)."""
    while True:
        while not comm.Iprobe(source=0, tag=TASK_TAG):
            time.sleep(0.005)
        task = comm.recv(source=0, tag=TASK_TAG)
        if task is None:
            return
        TASKS[task[0]](comm, *task[1:])


def post(comm, task) -> None:
    """Rank 0: hand a task (or None: done) to the other ranks in ``serve``."""
    for rank in range(1, comm.size):
        comm.send(task, dest=rank, tag=TASK_TAG)
