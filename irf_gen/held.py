"""The auxiliary structure held by its reference conditions (paper Eq. 10-11: u = B q_f with
C B = 0), built once per body: the full coordinate set and every reduction basis take their
constraints, basis, held matrices and modes from it, so none is formed twice.

Whether its n x n algebra is dense or sparse is decided here, once (``choose_algebra``): a
dense held structure has its matrices as arrays and all its modes from one dense eigensolve,
which the full set needs anyway (its frequencies, the stepper's M_ff, K_ff); a sparse one keeps
sparse matrices (arrays where mean-axis rows fill them in), one factorisation of K, and only
the lowest modes (shift-invert).
"""
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sl
import scipy.sparse as sp
import scipy.sparse.linalg as spl

from irf_gen.fe_model import FEModel
from irf_gen.reference_conditions import constrained_basis, free_free_modes, reference_constraints, unheld_rigid_modes

# Coordinates up to which a solid's held structure is dense: the one question the full set's
# algebra and the modal reduction's eigensolver used to answer apart (2000 and 3000). Dense buys
# the full set for full-model methods and all its frequencies, at n^3 time and n^2 memory;
# sparse builds a body in about 1 s at any of these sizes. benchmarks/dense_limit.py (build_body
# of a solid cylinder, forced dense and sparse, 2 cores shared, load 4-5): dense 1.6-3.9 s and
# 0.4-0.5 GB peak up to 1680 dofs, 5.7-14 s and 0.5-0.7 GB at 2334, 10-40 s and 0.9-1.3 GB at
# 3873. 2000 keeps a dense build near 5 s and half a gigabyte.
DENSE_LIMIT = 2000


def choose_algebra(model: FEModel, algebra: str | None = None) -> str:
    """``"dense"`` for beams and small solids, ``"sparse"`` above DENSE_LIMIT coordinates."""
    if algebra is None:
        return "sparse" if model.kind == "solid" and model.n_dofs > DENSE_LIMIT else "dense"
    if algebra not in ("dense", "sparse"):
        raise ValueError(f"algebra must be 'dense' or 'sparse', got {algebra!r}")
    return algebra


@dataclass
class Held:
    model: FEModel
    reference_conditions: str
    constraints: np.ndarray  # C (m x n): the reference conditions' rows
    basis: sp.csr_matrix  # B (n x (n - m)), C B = 0
    dense: bool
    matrices: tuple | None = None  # (K, M) = (B^T K B, B^T M B): arrays or sparse (held_matrices)
    modes: tuple | None = None  # (w², Phi) ascending, M-normalised: all of them (dense) or the lowest
    _solve: object = field(default=None, repr=False)  # F -> K^-1 F by one factorisation of K

    @property
    def n(self) -> int:
        return self.basis.shape[1]

    def held_matrices(self) -> tuple:
        """(K, M) of the held structure, formed on first use: arrays if dense, or where the
        reference conditions' rows are dense (mean axes: eliminated, they fill the matrices in)."""
        if self.matrices is None:
            B = self.basis
            K, M = B.T @ self.model.stiffness_times(B), B.T @ (self.model.M @ B)
            filled = free_free_modes(self.reference_conditions)
            self.matrices = ((K.toarray(), M.toarray()) if self.dense or filled
                             else (sp.csr_matrix(K), sp.csr_matrix(M)))
        return self.matrices

    def solve(self, F: np.ndarray) -> np.ndarray:
        """K^-1 F (columns): through all the modes if dense (K^-1 = Phi diag(1/w²) Phi^T), else
        through one factorisation of K, the one the modes' shift-invert uses too."""
        if self.dense:
            w2, Phi = self.lowest_modes(self.n)
            return Phi @ ((Phi.T @ F) / w2[:, None])
        return self._solver()(np.asarray(F, float))

    def lowest_modes(self, m: int) -> tuple:
        """The lowest m eigenpairs of K x = w² M x, ascending, M-normalised (held, definite)."""
        if self.modes is None or self.modes[0].size < m:
            K, M = self.held_matrices()
            if self.dense:  # all of them: the full set's frequencies, and K^-1
                self.modes = sl.eigh(K, M)
            elif not sp.issparse(K):
                self.modes = sl.eigh(K, M, subset_by_index=[0, m - 1])
            else:
                inverse = spl.LinearOperator(K.shape, matvec=self._solver(), dtype=float)
                w2, Phi = spl.eigsh(K, m, M, sigma=0.0, which="LM", OPinv=inverse)
                order = np.argsort(w2)
                self.modes = (w2[order], Phi[:, order])
        w2, Phi = self.modes
        return w2[:m], Phi[:, :m]

    def _solver(self):
        if self._solve is None:
            K = self.held_matrices()[0]
            if sp.issparse(K):
                self._solve = spl.splu(sp.csc_matrix(K)).solve
            else:
                factor = sl.cho_factor(K)
                self._solve = lambda F: sl.cho_solve(factor, F)
        return self._solve


def hold(model: FEModel, reference_conditions: str, algebra: str | None = None) -> Held:
    """The held structure, after checking that the reference conditions hold every rigid motion."""
    C = reference_constraints(model, reference_conditions)
    free = unheld_rigid_modes(model, C)
    if free:
        groups = ", ".join(f"--{k} {model.material[k]}" for k in ("frame", "roller") if model.material.get(k))
        where = f"{model.material['mesh']}: " if "mesh" in model.material else ""
        raise ValueError(f"{where}reference conditions {reference_conditions!r}{f' ({groups})' if groups else ''}: "
                         f"they leave {free} rigid-body motion{'s' if free > 1 else ''} of the {model.kind} free, so "
                         "the held structure is singular. Fix: hold the frame on a face and the roller on another "
                         "face away from it, or choose reference conditions that remove all rigid modes (mean-axis)")
    return Held(model, reference_conditions, C, constrained_basis(C), choose_algebra(model, algebra) == "dense")
