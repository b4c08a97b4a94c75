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

from irf_gen.modal_refinement import refine
from stepper.solve.realization import Realization


class IdentificationError(ValueError):
    pass


@dataclass(frozen=True)
class Identified:
    realization: Realization
    singular_values: np.ndarray  # of H0, all of them (choose the order from their decay)
    frequencies_hz: np.ndarray  # identified poles, lowest first (one per complex pair)
    damping_ratios: np.ndarray
    fit_error: np.ndarray  # (n_out, n_in): |H - C A^(j-1) B| over the record, relative to the largest |H|
    block_rows: int
    poles: np.ndarray  # z, the eigenvalues of realization.A
    eigenvectors: np.ndarray  # V: realization.A = V diag(z) V^-1


HANKEL_ROWS = 1500  # default budget: block rows x outputs (the SVD is cubic in it)


def hankel(H, first: int, s: int, lag: int = 1) -> np.ndarray:
    """[H_{first+(i+j) lag}] for i, j = 0..s-1, (s n_out) x (s n_in)."""
    n_out, n_in = H.shape[:2]
    samples = H[:, :, first:first + (2 * s - 1) * lag:lag]
    blocks = np.lib.stride_tricks.sliding_window_view(samples, s, axis=2)  # (o, i, s, s)
    return blocks.transpose(2, 0, 3, 1).reshape(s * n_out, s * n_in)


MARGINAL = 1e-3  # poles this close outside the unit circle are an undamped mode plus noise
STRUCTURAL_DAMPING = 0.1  # damping ratio below which a pole can be a structural mode (refined, kept, drawn filled)


def _one_step(A_lag, lag, margin):
    """The one-step transition A from the identified A_lag = A^lag (its principal root, through
    A_lag's eigenvectors), with the poles just outside the unit circle (|z| <= 1 + margin:
    lightly damped modes identified from noisy records) moved onto it; farther out is an error.
    Returns A and its eigensystem (z, V), decomposed once: A = V diag(z) V^-1."""
    z, V = np.linalg.eig(A_lag)
    A = A_lag
    if lag > 1:
        root = z.astype(complex) ** (1.0 / lag)
        A = np.real(V @ np.diag(root) @ np.linalg.inv(V))
        # a real eigenvalue's vectors are real, so the real part above keeps Re(root) there
        z = np.where(z.imag == 0, root.real, root)
    radius = np.max(np.abs(z))
    if radius > 1 + margin:
        raise IdentificationError(f"the identified realization is unstable (spectral radius {radius:.6f} > 1): "
                                  "lower the order, or low-pass and lengthen the record")
    if radius > 1.0:
        outside = np.abs(z) > 1.0
        z = z.copy()
        z[outside] /= np.abs(z[outside])
        A = np.real(V @ np.diag(z) @ np.linalg.inv(V))
    return A, z, V


@dataclass(frozen=True)
class _Factored:
    """The Hankel matrices' SVD, shared by every order identified from one record."""
    H1: np.ndarray
    U: np.ndarray
    S: np.ndarray
    Vt: np.ndarray
    block_rows: int
    lag: int


def _factor(H, dt, block_rows=None, max_frequency_hz=None) -> _Factored:
    n_out, n_in, n_t = H.shape
    largest = (n_t - 1) // 2  # H1 reaches H_{2s}
    s = min(largest, max(1, HANKEL_ROWS // max(n_out, n_in))) if block_rows is None else int(block_rows)
    if s < 1 or 2 * s > n_t - 1:
        raise IdentificationError(f"a record of {n_t} samples allows at most {largest} block rows, not {s}: "
                                  "record longer IRFs or ask for fewer block rows")
    lag = 1
    if max_frequency_hz:
        lag = max(1, min((n_t - 2) // (2 * s), int(1 / (2 * dt * max_frequency_hz))))
    U, S, Vt = sl.svd(hankel(H, 1, s, lag), full_matrices=False)
    return _Factored(hankel(H, 1 + lag, s, lag), U, S, Vt, s, lag)


def era(H, dt: float, order: int, block_rows: int | None = None, max_frequency_hz: float | None = None,
        stability_margin: float = MARGINAL, factored: _Factored | None = None) -> Identified:
    """Identify a realization of ``order`` from H[n_out, n_in, n_t] (H_0 unused), sampled every
    ``dt`` s. ``block_rows`` s: default as many as the record allows (2 s <= n_t - 1) within
    HANKEL_ROWS. For IRFs without content above ``max_frequency_hz`` (low-passed) a longer
    record is spanned with lags of several samples, kept below that frequency's Nyquist limit:
    the identified transition is A^lag, whose principal root is the one-step A."""
    n_out, n_in, n_t = H.shape
    f = factored or _factor(H, dt, block_rows, max_frequency_hz)
    s, lag, S = f.block_rows, f.lag, f.S
    if not 1 <= order <= s * min(n_out, n_in):
        raise IdentificationError(f"order {order} is outside 1..{s * min(n_out, n_in)}, what {s} block rows of "
                                  f"a {n_out} x {n_in} IRF allow: ask for a lower order or a longer record")
    if S[order - 1] <= S[0] * np.finfo(float).eps * max(f.U.shape[0], f.Vt.shape[1]):
        raise IdentificationError(f"order {order} exceeds the rank of the Hankel matrix (singular value "
                                  f"{order} is {S[order - 1]:.3e} of {S[0]:.3e}): ask for a lower order")
    root = np.sqrt(S[:order])
    A, z, V = _one_step((f.U[:, :order].T @ f.H1 @ f.Vt[:order].T) / np.outer(root, root), lag, stability_margin)
    B = (root[:, None] * f.Vt[:order])[:, :n_in]
    C = (f.U[:, :order] * root)[:n_out]
    realization = Realization(A, B, C, dt, f"era(order={order}, block_rows={s}, lag={lag})")
    fit = realization.samples(n_t)
    # per IRF, relative to the largest IRF's norm: pairs that do not couple (axial and bending) are zero
    error = np.sqrt(np.sum((fit - H) ** 2, axis=2) / np.max(np.sum(H**2, axis=2)))
    frequencies, damping = poles(z, dt)
    return Identified(realization, S, frequencies, damping, error, s, z, V)


def poles(z, dt):
    """Frequencies (Hz) and damping ratios of discrete poles z, one per conjugate pair, lowest first.
    A pole at z = 0 (a state gone after one step) is s = -inf: infinite frequency, damping 1."""
    z = z[np.imag(z) >= 0].astype(complex)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.log(z) / dt
        w = np.abs(s)
        damping = np.where(z == 0, 1.0, -np.real(s) / np.maximum(w, np.finfo(float).tiny))
    order = np.argsort(w)
    return w[order] / (2 * np.pi), damping[order]


def stabilisation(H, dt, orders, block_rows=None, max_frequency_hz=None) -> dict:
    """The identified frequencies (Hz) and damping ratios for each order that identifies, from
    one factorisation: the data of a stabilisation diagram (physical poles repeat across
    orders, noise poles wander)."""
    factored = _factor(H, dt, block_rows, max_frequency_hz)
    out = {}
    for r in orders:
        try:
            ident = era(H, dt, r, factored=factored)
        except IdentificationError:
            continue
        out[r] = (ident.frequencies_hz, ident.damping_ratios)
    return out


def stabilisation_figure(diagram: dict, reference_hz, path, title="") -> None:
    """Identified frequencies against order, the FE frequencies as lines; lightly damped poles
    (0 <= damping < 10 %, structural modes) filled, the others (mostly noise) open."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.5))
    top = 1.05 * max(f[np.isfinite(f)].max(initial=0.0) for f, _ in diagram.values())  # the band the record holds
    for f in np.asarray(reference_hz)[np.asarray(reference_hz) <= top]:
        ax.axvline(f, color="0.7", lw=0.8, ls="--")
    for r, (f, z) in diagram.items():
        damped = (z >= 0) & (z < STRUCTURAL_DAMPING)
        ax.plot(f[damped], np.full(damped.sum(), r), "o", color="C0", ms=4)
        ax.plot(f[~damped], np.full((~damped).sum(), r), "o", mfc="none", color="C1", ms=4)
    ax.set_xlim(0, top)
    ax.set_xlabel("frequency (Hz); dashed: FE frequencies of the coordinate set")
    ax.set_ylabel("order")
    ax.set_title((title + ": " if title else "") + "stabilisation diagram (filled: damping below 10 %)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


@dataclass(frozen=True)
class ModalFit:
    """Structural modes fitted to an identified realization: mass-normalised in the measured
    coordinates (the displacement IRF h(t) = sum phi phi^T e^(-zeta w t) sin(w_d t) / w_d)."""
    omega: np.ndarray  # rad/s
    damping_ratios: np.ndarray
    shapes: np.ndarray  # (n, m), phi per column
    rejected_hz: np.ndarray  # poles whose residues are no symmetric rank-1 matrix (noise)


RANK_ONE = 0.01  # |second| / |first| eigenvalue of a residue: above it the pole is no structural mode


def modal_fit(ident: Identified, max_hz: float | None = None, rank_tolerance: float = RANK_ONE,
              record: tuple[np.ndarray, int] | None = None) -> ModalFit:
    """Reciprocal modes from ERA's poles and residues. For each pole s (z = e^(s dt)) the residue
    C v w^T B is e^(s dt/2) phi phi^T / (2 i w_d) for a structural mode; with the phase that a
    low-pass filter adds removed, its symmetric part must be rank one and positive: the mode
    shape is its leading eigenvector. Poles failing that (noise), damped beyond 10 % or above
    ``max_hz`` are rejected. Coupling through these modes is reciprocal, as the structure is.
    ``record`` = (H, first): the lightly damped poles and their residues are first refined in
    least squares against the IRFs H from sample ``first`` on (irf_gen.modal_refinement)."""
    r, z, V = ident.realization, ident.poles, ident.eigenvectors
    W = np.linalg.inv(V)
    upper = np.flatnonzero(np.imag(z) > 0)
    s = np.log(z[upper]) / r.dt
    # an undamped mode's pole sits on the unit circle (ERA or _one_step): the sign of
    # its damping is round-off, |z| - 1 of a few ulps per state
    undamped = np.abs(z[upper]) <= 1 + 100 * r.order * np.finfo(float).eps
    s = np.where(undamped & (s.real > 0), 1j * s.imag, s)
    residues = np.array([np.outer(r.C @ V[:, k], W[k] @ r.B) * 2j * s_k.imag * np.exp(-s_k * r.dt / 2)
                         for k, s_k in zip(upper, s)]).reshape(-1, r.C.shape[0], r.B.shape[1])
    light = (s.real <= 0) & (-s.real < STRUCTURAL_DAMPING * np.abs(s))
    if record is not None and light.any():
        s_light, R_light = refine(record[0], r.dt, s[light], record[1])
        s, residues = np.concatenate([s_light, s[~light]]), np.concatenate([R_light, residues[~light]])
    kept, rejected = [], []
    for s_k, residue in zip(s, residues):
        w, zeta = abs(s_k), -s_k.real / abs(s_k)
        P = np.real(residue * np.exp(-1j * np.angle(np.trace(residue))))
        values, vectors = np.linalg.eigh((P + P.T) / 2)
        ok = values[-1] > 0 and abs(values[0]) <= rank_tolerance * values[-1] and 0 <= zeta < STRUCTURAL_DAMPING
        if ok and (max_hz is None or w / (2 * np.pi) <= max_hz):
            kept.append((w, zeta, np.sqrt(values[-1]) * vectors[:, -1]))
        else:
            rejected.append(w / (2 * np.pi))
    if not kept:
        raise IdentificationError("no pole of the realization has the rank-one residue of a structural mode: "
                                  "raise the order, or record a longer, less noisy IRF")
    kept.sort(key=lambda m: m[0])
    return ModalFit(np.array([m[0] for m in kept]), np.array([m[1] for m in kept]),
                    np.column_stack([m[2] for m in kept]), np.sort(rejected))


ALIAS_MASS = 0.1  # least modal mass (in M) of an identified mode of the record's band


def mass_orthonormal(fit: ModalFit, M, least_mass: float = ALIAS_MASS) -> ModalFit:
    """The identified shapes made orthonormal in the coordinates' mass M, Phi (Phi^T M Phi)^-1/2:
    the nearest such set in M's norm (Baruch & Bar-Itzhack 1978). A run couples the identified
    modes with the body's own inertia; noise leaves a shape's modal mass up or down by its noise
    (0.1 %), the anti-alias filter's gain lowers those near its corner, and a modal mass above
    one implies more flexibility than M holds: the coupled panel is then unstable.
    A mode of modal mass below ``least_mass`` is rejected first: a mode of the band has one times
    the filter's gain at it (above 0.1 up to 1.8 times a 4th-order Butterworth's corner), the
    alias of a mode above the Nyquist frequency that gain times f_alias / f_true (the solar-wing
    panel's 987 Hz mode, sampled at 1 kHz behind a 300 Hz filter, at 13.3 Hz: 1e-4)."""
    mass = np.einsum("im,ij,jm->m", fit.shapes, M, fit.shapes)
    keep = mass >= least_mass
    if not keep.any():
        raise IdentificationError(f"no identified mode has a modal mass of {least_mass} in the body's mass matrix "
                                  f"(largest {mass.max():.3g}): measure the body the file describes")
    shapes = fit.shapes[:, keep]
    w, U = np.linalg.eigh(shapes.T @ M @ shapes)
    if w.min() <= 1e-6 * w.max():
        raise IdentificationError("the identified mode shapes are linearly dependent in the mass matrix: "
                                  "lower the order")
    return ModalFit(fit.omega[keep], fit.damping_ratios[keep], shapes @ (U / np.sqrt(w)) @ U.T,
                    np.sort(np.concatenate([fit.rejected_hz, fit.omega[~keep] / (2 * np.pi)])))
