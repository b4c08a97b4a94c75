"""The full coordinate set of a large solid, by sparse algebra only (no n x n dense array):
inertia vectors by sparse products and the lowest frequencies by SLEPc shift-invert. Its
n x n matrices are not kept: the body is simulated through its reduction."""
import numpy as np

from irf_gen.fe_model import FEModel
from irf_gen.held import Held
from irf_gen.inertia import floating_frame_inertia
from irf_gen.reference_conditions import free_free_modes
from irf_gen.sparse_modes import lowest_modes
from irf_gen.stages import Stages
from stepper.runtime.resources import sparse_modes_bytes, too_big

SPARSE_MODES = 12  # frequencies a sparse full set stores by default: the lowest ones


def sparse_coordinate_set(held: Held, modes: int, stages=None, loads=None) -> dict:
    """A large full set by sparse products: its inertia vectors and its lowest ``modes``
    frequencies (SLEPc shift-invert) of the held structure ``held`` (irf_gen.held); its n x n
    matrices are left out of the body file (they are basis^T free/M basis etc.,
    docs/file-format.md), so it is used through a reduction. With nodal ``loads`` (n_dofs x
    cases) also the held structure's static displacements under them (``static``, n_dofs x
    cases), by the factorisation the modes made."""
    model, basis = held.model, held.basis
    problem = too_big(sparse_modes_bytes(model.n_dofs))
    if problem:  # before the factorisation fails in MUMPS, or the kernel kills the process
        raise ValueError(f"the modes of this {model.n_dofs}-dof {model.kind} (a sparse Cholesky factorisation) "
                         f"{problem}. Fix: a coarser mesh, or mpirun on machines with more memory")
    stages = stages or Stages(stream=False)
    with stages("inertia", f"{basis.shape[1]} coordinates, sparse products"):
        data = floating_frame_inertia(model, basis, square=False)
    static = None
    if free_free_modes(held.reference_conditions):  # eliminating dense mean-axis rows would fill in
        fields, static = free_free_elastic_modes(model, modes, stages, loads)
    else:
        with stages("held matrices", "basis^T K basis, basis^T M basis"):
            K_ff, M_ff = held.held_matrices()
        found = lowest_modes(K_ff, M_ff, modes, stages=stages, loads=None if loads is None else basis.T @ loads)
        fields = basis @ found[1]
        static = None if loads is None else basis @ found[2]
    with stages("Rayleigh quotients", f"{modes} modes, K by {'element-wise action' if model.stiffness_action else 'K'}"):
        lam = np.sort(rayleigh_quotients(model, fields))
    data["frequencies_hz"] = np.sqrt(np.clip(lam, 0.0, None)) / (2 * np.pi)
    data["basis"] = basis
    if static is not None:
        data["static"] = static
    return data


def rayleigh_quotients(model: FEModel, fields: np.ndarray) -> np.ndarray:
    """u^T K u / u^T M u (rad^2/s^2) of each mode shape u (columns, nodal): the eigenvalues
    again, with K u by the element-wise action (FEModel.stiffness_times). SLEPc's eigenvalues
    carry K's rounding amplified by the modes' near-rigid cells and the solver's partition-
    dependent round-off (the paper coupler's first frequency: 4e-11 apart between 1 and 2 ranks);
    a Rayleigh quotient is stationary, so the shapes' errors enter it squared."""
    return np.einsum("ij,ij->j", fields, model.stiffness_times(fields)) / np.einsum("ij,ij->j", fields,
                                                                                    model.M @ fields)


def free_free_elastic_modes(model: FEModel, count: int, stages=None, loads=None):
    """The lowest ``count`` elastic mode shapes (columns) of the free-free model, its rigid modes
    skipped. Shifted below zero, K - sigma M is positive definite; |sigma| = 1e-8 of the largest
    nodal K/M ratio keeps it well conditioned while round-off leaves rigid eigenvalues near
    eps of that ratio, far below |sigma| and below any elastic one of a body with L/h < 10^3.
    With nodal ``loads`` also the mean-axis structure's static displacements under them (else
    None): the free body's under the loads with their rigid-body resultant balanced by the rigid
    motion's inertia (inertia relief), M-orthogonal to the rigid modes."""
    R = model.rigid_modes()
    rigid = R.shape[1]
    shift = -1e-8 * float(np.max(model.K.diagonal() / model.M.diagonal()))
    relieved = None
    if loads is not None:  # f - M R (R^T M R)^-1 R^T f
        MR = model.M @ R
        relieved = loads - MR @ np.linalg.solve(R.T @ MR, R.T @ loads)
    found = lowest_modes(model.K, model.M, count + rigid, shift, stages=stages, loads=relieved)
    lam, shapes = found[:2]
    zero = int(np.sum(np.abs(lam) < 1e-6 * abs(shift)))
    if zero != rigid:
        raise ValueError(f"the free-free {model.kind} has {zero} zero-frequency modes, not its {rigid} rigid ones. "
                         "Fix: mesh the body as one connected part (no loose or duplicate nodes)")
    return shapes[:, rigid:], (found[2] if loads is not None else None)
