"""``craig-bampton``: a jointed solid's reduction. Its interfaces (the faces named with a kind,
irf_gen.interfaces: ``rigid`` or ``averaged``) are fixed, and the lowest m modes of that
fixed-interface structure are kept together with the static constraint modes: the response to a
unit translation or rotation of each interface point with every other interface fixed, 6 per
interface. Their span is then held by the body's reference conditions (T = T_cb N, C T_cb N = 0),
which remove the 6 rigid motions the constraint modes carry: m + 6 i - 6 coordinates for i
interfaces. The constraint modes represent every static state of the interfaces exactly, and
the interface points' coordinates are the ones the joints act on; the fixed-interface modes
converge from below on what the interfaces' loads leave free.

Why Craig-Bampton, not free-interface modes with residual-flexibility attachment modes: the
latter is the ``modal`` member with ``static_correction`` (the held structure's modes plus its
residual static responses to unit interface loads), so it exists; and Craig-Bampton's interface
coordinates are the physical 6 dofs of each point, which a rigid (RBE2) face needs, since it
constrains the model itself. benchmarks/jointed_solid.py measures both (docs/accuracy.md).

The fixed-interface structure is solved once: dense below irf_gen.held.DENSE_LIMIT coordinates,
else by SLEPc shift-invert with MUMPS (irf_gen.sparse_modes, also over MPI ranks), whose one
factorisation gives the constraint modes' static solves too."""
import numpy as np
import scipy.linalg as sl
import scipy.sparse as sp
import scipy.sparse.linalg as spl

from irf_gen.fe_model import FEModel
from irf_gen.held import DENSE_LIMIT, Held
from irf_gen.interfaces import conditions
from irf_gen.reduction._common import Reduction
from irf_gen.reference_conditions import constrained_basis, unheld_rigid_modes
from irf_gen.sparse_modes import lowest_modes


def jointed_interfaces(model: FEModel) -> list:
    """The faces of the model that carry an interface kind, in their order; refused without any."""
    names = [name for name in model.interfaces if name in model.interface_kinds]
    if model.kind != "solid" or not names:
        faces = ", ".join(model.interfaces) or "none"
        raise ValueError(f"reduction: basis 'craig-bampton' needs a solid with interfaces of a kind (this {model.kind} "
                         f"has faces: {faces}). Fix: give --interfaces NAME=rigid or NAME=averaged on its face groups")
    return names


def fixed_interface(model: FEModel, names: list) -> tuple:
    """(B, P): the basis B (n_dofs x n_i, sparse) of the structure with the interfaces ``names``
    fixed (rigid faces: all their dofs; averaged ones: their 6 means, eliminated), and the
    particular fields P (n_dofs x 6 i): unit coordinates of each interface point, the others fixed."""
    pairs = [conditions(model, name) for name in names]
    rows = sp.vstack([r for r, _ in pairs]).tocsr()
    touched = np.concatenate([np.unique(r.indices) for r, _ in pairs])  # each interface's dofs
    shared = np.flatnonzero(np.bincount(touched, minlength=model.n_dofs) > 1)
    if shared.size:
        raise ValueError(f"reduction: interfaces {', '.join(names)}: the faces share dof {shared[0]} (faces that "
                         "meet at an edge). Fix: name faces apart from each other as interfaces")
    single = np.diff(rows.indptr) == 1  # a rigid face's rows: single dofs, dropped from the basis
    fixed = rows.indices[rows.indptr[:-1][single]]
    free = np.setdiff1d(np.arange(model.n_dofs), fixed)
    S = sp.csr_matrix((np.ones(free.size), (free, np.arange(free.size))), shape=(model.n_dofs, free.size))
    means = rows[~single]  # averaged faces' rows: eliminated on the free dofs
    B = S @ constrained_basis((means @ S).toarray()) if means.shape[0] else S
    # particular fields: each interface's rows' minimum-norm solution for its targets, zero on the
    # other faces (faces apart; R R^T is the identity on a rigid face, 6 x 6 on an averaged one)
    P = np.hstack([np.asarray(r.T @ spl.splu(sp.csc_matrix(r @ r.T)).solve(np.asarray(t, float)))
                   for r, t in pairs])
    if unheld_rigid_modes(model, rows):
        raise ValueError(f"reduction: interfaces {', '.join(names)}: fixed, they leave a rigid motion of the solid "
                         "free (averaged faces on one line?). Fix: name faces that together hold the body")
    return B, np.asarray(P)


def fixed_interface_modes(model: FEModel, B, m: int, loads=None) -> tuple:
    """(w², Phi[, (B^T K B)^-1 loads]) of the fixed-interface structure B: the lowest m, ascending."""
    K = (B.T @ model.stiffness_times(B)).tocsc()
    M = (B.T @ (model.M @ B)).tocsc()
    n = K.shape[0]
    if not 1 <= m < n:
        raise ValueError(f"reduction: modes is {m}; the fixed-interface structure has {n} coordinates. Fix: give "
                         f"1 <= modes < {n}")
    if n <= DENSE_LIMIT:
        w2, Phi = sl.eigh(K.toarray(), M.toarray(), subset_by_index=[0, m - 1])
        return (w2, Phi) if loads is None else (w2, Phi, sl.solve(K.toarray(), loads, assume_a="pos"))
    return lowest_modes(K, M, m, loads=loads)


def reduce(held: Held, m: int) -> Reduction:
    model = held.model
    names = jointed_interfaces(model)
    B, P = fixed_interface(model, names)
    _, Phi, X = fixed_interface_modes(model, B, m, loads=-(B.T @ model.stiffness_times(P)))
    T_cb = np.hstack([B @ Phi, P + B @ X])  # fixed-interface modes, constraint modes
    N = constrained_basis(held.constraints @ T_cb).toarray()  # the reference conditions on the span
    return Reduction(T=T_cb @ N, stations=None, basis="craig-bampton",
                     attrs={"modes": m, "static_modes": N.shape[1] - m, "interfaces": ",".join(names)})
