"""Identified structural poles and residues refined by least squares against the whole record
(variable projection, Golub & Pereyra 1973, with Kaufman's Jacobian; scipy's bounded
trust-region solver). ERA's Hankel matrices span only 2 s samples of the record (s block rows),
which places a mode with few periods in them off by its noise (the solar-wing panel's 4.33 Hz at
4.23 Hz from 0.17 s of a 1 s record); the whole record places it to its noise level.

The model: H_j = sum_k Im(R_k e^(s_k t_j)) / w_d,k at t_j = (j - 1/2) dt, for the samples from
``first`` on (those before it hold the anti-alias filter's transient, which no mode describes).
Given the poles s_k = -zeta w + i w_d the residues R_k (n_out x n_in, complex) are linear least
squares; the poles (w, zeta) are the nonlinear unknowns, started from ERA's. The damping ratios
are bounded to [0, 0.5]: an undamped mode's estimate stays on the unit circle or inside it,
never unstable (the bound is the constraint, not a clip afterwards).
"""
import numpy as np
from scipy.optimize import least_squares

COMPRESSION = 2  # principal responses kept per time function of the model
MAX_DAMPING = 0.5  # structural modes are lightly damped; the bound keeps the basis oscillatory


def _basis(t, w, zeta):
    """Columns e^(-zeta w t) cos(w_d t) for each mode, then e^(-zeta w t) sin(w_d t), with the
    parts of their derivatives: decay rate a = zeta w and damped frequency b = w_d."""
    a, b = zeta * w, w * np.sqrt(1 - zeta**2)
    decay = np.exp(-np.outer(t, a))
    cos, sin = decay * np.cos(np.outer(t, b)), decay * np.sin(np.outer(t, b))
    return cos, sin, b


def refine(H, dt: float, s0, first: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Poles s (upper half plane) and residues R[m, n_out, n_in] that fit H[n_out, n_in, n_t] from
    sample ``first`` on in least squares, started from the poles ``s0``."""
    n_out, n_in, n_t = H.shape
    s0 = np.asarray(s0, complex)
    t = (np.arange(first, n_t) - 0.5) * dt
    m = s0.size
    Y = H[:, :, first:].reshape(n_out * n_in, -1).T
    # the record's principal responses: the model's 2 m time functions span at most 2 m of Y's
    # columns; of the others, beyond COMPRESSION times that, only noise is left
    U, S, _ = np.linalg.svd(Y, full_matrices=False)
    Y = U[:, :COMPRESSION * 2 * m] * S[:COMPRESSION * 2 * m]

    def split(x):
        return x[:m], x[m:]

    def solve(x):
        cos, sin, b = _basis(t, *split(x))
        Phi = np.hstack([cos, sin])
        Q, Rq = np.linalg.qr(Phi)
        coefficients = np.linalg.solve(Rq, Q.T @ Y)
        return cos, sin, b, Q, coefficients

    def residual(x):
        *_, Q, _ = solve(x)
        return (Y - Q @ (Q.T @ Y)).ravel()

    def jacobian(x):
        w, zeta = split(x)
        cos, sin, b, Q, coefficients = solve(x)
        Cc, Cs = coefficients[:m], coefficients[m:]
        root = np.sqrt(1 - zeta**2)
        # d/dp of each mode's two columns, with da, db (decay rate zeta w, damped frequency w_d) per
        # unknown: w gives (zeta, root), zeta gives (w, -w zeta / root)
        da = np.concatenate([zeta, w])
        db = np.concatenate([root, -w * zeta / root])
        k = np.tile(np.arange(m), 2)
        dcos = -t[:, None] * (da * cos[:, k] + db * sin[:, k])
        dsin = -t[:, None] * (da * sin[:, k] - db * cos[:, k])
        dcos, dsin = (d - Q @ (Q.T @ d) for d in (dcos, dsin))  # Kaufman: the projected derivative
        # each column of J is -vec((I - P) dPhi C), the two columns' parts of rank one
        return -(np.einsum("tp,pc->tcp", dcos, Cc[k]) + np.einsum("tp,pc->tcp", dsin, Cs[k])).reshape(Y.size, 2 * m)

    w0 = np.abs(s0)
    zeta0 = np.clip(-s0.real / w0, 0.0, MAX_DAMPING)
    nyquist = np.pi / dt
    x0 = np.concatenate([np.clip(w0, 1e-9 * nyquist, nyquist * (1 - 1e-9)), zeta0])
    lower = np.zeros(2 * m)
    upper = np.concatenate([np.full(m, nyquist), np.full(m, MAX_DAMPING)])
    x = least_squares(residual, x0, jac=jacobian, bounds=(lower, upper), x_scale="jac", method="trf").x
    w, zeta = split(x)
    cos, sin, b, *_ = solve(x)
    s = -zeta * w + 1j * b
    coefficients = np.linalg.lstsq(np.hstack([cos, sin]), H[:, :, first:].reshape(n_out * n_in, -1).T, rcond=None)[0]
    R = (b[:, None] * (coefficients[m:] + 1j * coefficients[:m])).reshape(m, n_out, n_in)
    return s, R
