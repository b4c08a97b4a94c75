"""State-space realizations of IRFs (design notes, section 8): H_j = C A^(j-1) B for j >= 1,
H_0 = 0, on the discrete rule of the body files (docs/file-format.md). The recursive history
(stepper.solve.history.RecursiveHistory) advances the state once per step instead of summing the
IRF over all past steps.
"""
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sl

from stepper.io.body_file import Body, BodyFileError, realization_group
from stepper.io.h5io import read_array
from stepper.solve.newmark import Newmark


@dataclass(frozen=True)
class ModalForm:
    """A realization of decoupled modes, A's and B's structure: the state is [eta, eta'] of m
    modes, A has the four diagonals ``transition`` (4, m) (eta from eta, eta from eta', eta'
    from eta, eta' from eta'), B = [diag g_q; diag g_v] Phi_in^T with ``gains`` (2, m), and
    C = [Phi_out, 0]. The step loop advances it in O(m) plus one product with each of
    Phi_in^T and Phi_out, where the dense A, B and C A cost 2m(2m + n_in + n_out)."""
    transition: np.ndarray  # (4, m)
    gains: np.ndarray  # (2, m): the [eta, eta'] a unit modal impulse leaves, dt/2 S^-1 and S^-1
    output_shapes: np.ndarray  # (n_out, m), Phi_out
    input_shapes: np.ndarray  # (n_in, m), Phi_in


@dataclass(frozen=True)
class Realization:
    A: np.ndarray  # (r, r), discrete state transition over one step
    B: np.ndarray  # (r, n_in), m/(N s) per state
    C: np.ndarray  # (n_out, r)
    dt: float  # s
    method: str  # how it was obtained
    modal: ModalForm | None = None  # the same A, B, C in decoupled modes, where they are

    @property
    def order(self) -> int:
        return self.A.shape[0]

    @property
    def shape(self) -> tuple:
        return self.C.shape[0], self.B.shape[1]

    def samples(self, n: int, start: int = 0) -> np.ndarray:
        """H[:, :, start:start + n] (for checks against stored IRFs)."""
        H = np.zeros(self.shape + (n,))
        X = np.linalg.matrix_power(self.A, start - 1) @ self.B if start else self.B
        for j in range(max(start, 1), start + n):
            H[:, :, j - start] = self.C @ X
            X = self.A @ X
        return H


def newmark_realization(M, K, dt, C=None, modes=None) -> Realization:
    """The exact realization of Newmark IRFs of M q'' + C q' + K q = lambda (irf_gen.irf's
    newmark_irf): state [q, q'], A = one free average-acceleration step, B = the state a unit
    impulse spread over the first interval leaves, [dt/2 S^-1; S^-1] with S = M + dt/2 C +
    dt^2/4 K, and C = [I, 0]. Order 2n; with ``modes`` the same in the lowest ``modes``
    mass-normalised modes (q = Phi eta), order 2 modes: a truncation whose IRFs converge to the
    full ones as modes -> n, and with all n modes the same realization in other coordinates,
    decoupled (Realization.modal) where C is (Rayleigh and modal damping)."""
    M, K = np.asarray(M, float), np.asarray(K, float)
    C = np.zeros_like(M) if C is None else np.asarray(C, float)
    if modes is not None:
        phi = sl.eigh(K, M, subset_by_index=[0, int(modes) - 1])[1]
        return modal_newmark_realization(np.sqrt(np.clip(np.diag(phi.T @ K @ phi), 0, None)), None, phi, dt,
                                         phi.T @ C @ phi, f"newmark (exact, {phi.shape[1]} modes)")
    n = M.shape[0]
    nm = Newmark(dt)
    # free step from every unit state [q, v] (a from the equation of motion)
    q, v = np.hstack([np.eye(n), np.zeros((n, n))]), np.hstack([np.zeros((n, n)), np.eye(n)])
    a = -sl.solve(M, K @ q + C @ v, assume_a="pos")
    a_int, v_int = nm.history_terms(q, v, a)
    q_next = sl.solve(nm.c_a * M + nm.c_v * C + K, -(M @ a_int + C @ v_int), assume_a="pos")
    v_next = nm.new_rates(q_next, a_int, v_int)[1]
    S_inv = sl.inv(M + nm.gamma * dt * C + nm.beta * dt**2 * K)
    B = np.vstack([dt / 2 * S_inv, S_inv])
    return Realization(np.vstack([q_next, v_next]), B, np.hstack([np.eye(n), np.zeros((n, n))]), dt,
                       "newmark (exact)")


def modal_newmark_realization(omega, damping_ratios, shapes, dt, C_modal=None, method="modal") -> Realization:
    """The Newmark realization of the modal model q = Phi eta, eta'' + C eta' + diag(omega^2) eta
    = Phi^T lambda (mass-normalised shapes ``shapes`` = Phi, n x m; modal damping ratios, or a
    modal damping matrix ``C_modal``): what IBS couples like FFR, for identified modes too."""
    omega = np.asarray(omega, float)
    if C_modal is None:
        C_modal = np.diag(2 * np.asarray(damping_ratios, float) * omega) if damping_ratios is not None else None
    decoupled = C_modal is None or _diagonal_to_roundoff(C_modal)  # then A's blocks are diagonal
    if decoupled and C_modal is not None:  # Rayleigh and modal damping: Phi^T C Phi is diagonal
        C_modal = np.diag(np.diag(C_modal))
    r = newmark_realization(np.eye(omega.size), np.diag(omega**2), dt, C_modal)
    modal = None
    if decoupled:
        m = omega.size
        modal = ModalForm(np.array([np.diag(r.A[i:i + m, j:j + m]) for i in (0, m) for j in (0, m)]),
                          np.array([np.diag(r.B[:m]), np.diag(r.B[m:])]), shapes, shapes)
    return Realization(r.A, r.B @ shapes.T, shapes @ r.C, dt, method, modal)


def _diagonal_to_roundoff(C_modal) -> bool:
    """Off-diagonal entries no larger than the round-off of forming Phi^T C Phi."""
    roundoff = 100 * C_modal.shape[0] * np.finfo(float).eps * np.abs(C_modal).max(initial=0.0)
    return np.abs(C_modal - np.diag(np.diag(C_modal))).max(initial=0.0) <= roundoff


def identified_realization(body: Body, coordinates: str, source: str = "measured"):
    """The realization `fibs identify` stored for ``coordinates`` from the ``source`` IRFs."""
    group = realization_group(source, coordinates)
    where = f"group /{group}"
    f = body._file
    if f is None or group not in f:
        raise BodyFileError(body.path, where, "is missing", f"identify one from the {source} IRFs with "
                            f"`fibs identify BODY.h5 --order R{' --irf computed' if source == 'computed' else ''}`")
    g = f[group]
    parts = {}
    for key in ("A", "B", "C"):
        try:
            parts[key] = np.asarray(read_array(g[key]))
        except (KeyError, ValueError) as exc:  # missing, or its checksum failed
            raise BodyFileError(body.path, f"dataset /{group}/{key}", f"cannot be read ({exc})", "identify it again") from None
        if parts[key].ndim != 2 or parts[key].dtype.kind != "f" or not np.all(np.isfinite(parts[key])):
            raise BodyFileError(body.path, f"dataset /{group}/{key}", "is not a finite real matrix",
                                "identify it again")
    A, B, C = parts["A"], parts["B"], parts["C"]
    n, r = body.coordinates(coordinates).n, A.shape[0]
    if g.attrs.get("coordinates") != coordinates or A.shape != (r, r) or B.shape != (r, n) or C.shape != (n, r):
        raise BodyFileError(body.path, where, f"covers {g.attrs.get('coordinates')!r} with A {A.shape}, B {B.shape}, "
                            f"C {C.shape}, not the {n} {coordinates!r} coordinates", "identify it again")
    if not np.all(np.abs(np.linalg.eigvals(A)) <= 1 + 1e-9):
        raise BodyFileError(body.path, where, "is unstable (spectral radius > 1)", "identify it at a lower order")
    return Realization(A, B, C, float(g.attrs["dt"]), str(g.attrs["method"]))
