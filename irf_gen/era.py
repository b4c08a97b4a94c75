"""The eigensystem realization algorithm (Juang & Pappa 1985): a state-space realization
H_j = C A^(j-1) B identified from sampled IRFs (design notes, section 8), for measured IRFs
whose exact realization is unknown.

With s block rows and columns, H0 = [H_{1+i+j}] and H1 = [H_{2+i+j}] (i, j = 0..s-1) are
block Hankel matrices; H0 = U S V^T truncated to the order r gives A = S^-1/2 U^T H1 V S^-1/2,
B the first n_in columns of S^1/2 V^T and C the first n_out rows of U S^1/2. The poles are
the eigenvalues z of A; s = ln(z) / dt gives the circular frequency |s| and damping
-Re(s) / |s|. No maintained package on PyPI or Debian offers ERA for MIMO IRFs with these
checks (python-control realises transfer functions, sdypy-EMA fits modal models), and the
algorithm is these few lines of linear algebra.
"""
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sl

from stepper.realization import Realization


class IdentificationError(ValueError):
    pass


@dataclass(frozen=True)
class Identified:
    realization: Realization
    singular_values: np.ndarray  # of H0, all of them (choose the order from their decay)
    frequencies_hz: np.ndarray  # identified poles, lowest first (one per complex pair)
    damping_ratios: np.ndarray
    fit_error: np.ndarray  # (n_out, n_in): |H - C A^(j-1) B| / |H| over the record used
    block_rows: int


def hankel(H, first: int, s: int) -> np.ndarray:
    """[H_{first+i+j}] for i, j = 0..s-1, (s n_out) x (s n_in)."""
    n_out, n_in = H.shape[:2]
    blocks = np.lib.stride_tricks.sliding_window_view(H[:, :, first:first + 2 * s - 1], s, axis=2)  # (o, i, s, s)
    return blocks.transpose(2, 0, 3, 1).reshape(s * n_out, s * n_in)


def era(H, dt: float, order: int, block_rows: int | None = None, stability_margin: float = 1e-9) -> Identified:
    """Identify a realization of ``order`` from H[n_out, n_in, n_t] (H_0 unused), sampled every
    ``dt`` s. ``block_rows`` s: default as many as the record allows (2 s <= n_t - 1)."""
    n_out, n_in, n_t = H.shape
    largest = (n_t - 1) // 2  # H1 reaches H_{2s}
    s = largest if block_rows is None else int(block_rows)
    if s < 1 or 2 * s > n_t - 1:
        raise IdentificationError(f"a record of {n_t} samples allows at most {largest} block rows, not {s}: "
                                  "record longer IRFs or ask for fewer block rows")
    if not 1 <= order <= s * min(n_out, n_in):
        raise IdentificationError(f"order {order} is outside 1..{s * min(n_out, n_in)}, what {s} block rows of "
                                  f"a {n_out} x {n_in} IRF allow: ask for a lower order or a longer record")
    H0, H1 = hankel(H, 1, s), hankel(H, 2, s)
    U, S, Vt = sl.svd(H0, full_matrices=False)
    if S[order - 1] <= S[0] * np.finfo(float).eps * max(H0.shape):
        raise IdentificationError(f"order {order} exceeds the rank of the Hankel matrix (singular value "
                                  f"{order} is {S[order - 1]:.3e} of {S[0]:.3e}): ask for a lower order")
    root = np.sqrt(S[:order])
    A = (U[:, :order].T @ H1 @ Vt[:order].T) / np.outer(root, root)
    B = (root[:, None] * Vt[:order])[:, :n_in]
    C = (U[:, :order] * root)[:n_out]
    z = np.linalg.eigvals(A)
    radius = np.max(np.abs(z))
    if radius > 1 + stability_margin:
        raise IdentificationError(f"the identified realization is unstable (spectral radius {radius:.6f} > 1): "
                                  "lower the order, or low-pass and lengthen the record")
    realization = Realization(A, B, C, dt, f"era(order={order}, block_rows={s})")
    fit = realization.samples(n_t)
    error = np.sqrt(np.sum((fit - H) ** 2, axis=2) / np.maximum(np.sum(H**2, axis=2), np.finfo(float).tiny))
    frequencies, damping = poles(z, dt)
    return Identified(realization, S, frequencies, damping, error, s)


def poles(z, dt):
    """Frequencies (Hz) and damping ratios of discrete poles z, one per conjugate pair, lowest first."""
    s = np.log(z[np.imag(z) >= 0].astype(complex)) / dt
    w = np.abs(s)
    order = np.argsort(w)
    return w[order] / (2 * np.pi), (-np.real(s) / np.maximum(w, np.finfo(float).tiny))[order]


def stabilisation(H, dt, orders, block_rows=None):
    """The identified frequencies (Hz) and damping ratios for each order: the data of a
    stabilisation diagram (physical poles repeat across orders, noise poles wander)."""
    out = {}
    for r in orders:
        try:
            ident = era(H, dt, r, block_rows)
            out[r] = (ident.frequencies_hz, ident.damping_ratios)
        except IdentificationError:
            continue
    return out
