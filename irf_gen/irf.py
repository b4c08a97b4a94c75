"""Impulse response function matrices of the constrained auxiliary structure.

Discrete definition (consistent with the stepper's convolution, paper Eq. 17-18):
  q_{n+1} = sum_{i=0}^{n} H_{n+1-i} mu_i,   mu_i = (lambda_i + lambda_{i+1}) dt / 2,
i.e. Eq. 18 with the lag counted from the end of each interval. For Newmark's average
acceleration rule (beta = 1/4, gamma = 1/2) the state [q, qdot] advances as
  x_{n+1} = Psi x_n + B mu_n,  B = [dt/2 S^-1 ; S^-1],  S = M + beta dt^2 K,
so H_j = C Psi^(j-1) B exactly and the convolution reproduces Newmark to round-off.
H_j samples the continuous displacement IRF h(t) at the middle of its interval,
t = (j - 1/2) dt; H_0 = 0. Units: m / (N s) (a response per unit impulse).
"""
import numpy as np
import scipy.linalg as sl
import scipy.signal as ss

from stepper.runtime.limits import IRF_BETA, IRF_GAMMA  # noqa: F401 (the rule for which the trapezoidal convolution is exact)
from stepper.solve.newmark import Newmark


def _load_patterns(n, inputs):
    """Inputs as load patterns (n x n_in): dof indices mean unit loads at those dofs."""
    if inputs is None:
        return np.eye(n)
    inputs = np.asarray(inputs)
    if inputs.ndim == 2:
        return inputs.astype(float)
    return np.eye(n)[:, inputs.astype(int)]


def _observations(n, outputs):
    """Outputs as observation rows (n_out x n): dof indices mean those dofs."""
    if outputs is not None and np.ndim(outputs) == 2:
        return np.asarray(outputs, float)
    return _load_patterns(n, outputs).T


def newmark_irf(M, K, dt, n_samples, outputs=None, inputs=None, progress=None, C=None) -> np.ndarray:
    """H[n_out, n_in, n_samples] by Newmark integration of unit impulses (one per input),
    for M q'' + C q' + K q = lambda (C optional).

    ``inputs``/``outputs``: dof indices, or load patterns (n x n_in) / observation rows
    (n_out x n); None means every dof.
    """
    M, K = np.asarray(M, float), np.asarray(K, float)
    C = np.zeros_like(M) if C is None else np.asarray(C, float)
    nm = Newmark(dt, IRF_BETA, IRF_GAMMA)
    P_in, P_out = _load_patterns(M.shape[0], inputs), _observations(M.shape[0], outputs)
    # a free step: (c_a M + c_v C + K) q_{n+1} = -(M a_int + C v_int)  (Eq. 19)
    step = sl.cho_factor(nm.c_a * M + nm.c_v * C + K)
    # the unit impulse, spread over the first interval, sets the state at step 1:
    # v_1 = S^-1, q_1 = dt/2 S^-1 with S = M + gamma dt C + beta dt^2 K (trapezoidal rule)
    S = sl.cho_factor(M + nm.gamma * dt * C + nm.beta * dt**2 * K)
    v = sl.cho_solve(S, P_in)
    q = dt / 2 * v
    a = -sl.cho_solve(sl.cho_factor(M), K @ q + C @ v)
    H = np.zeros((P_out.shape[0], P_in.shape[1], n_samples))
    for j in range(1, n_samples):
        H[:, :, j] = P_out @ q
        a_int, v_int = nm.history_terms(q, v, a)
        q = sl.cho_solve(step, -(M @ a_int + C @ v_int))
        a, v = nm.new_rates(q, a_int, v_int)
        if progress:
            progress(j)
    return H


def normal_modes(M, K, count=None):
    """Circular frequencies (rad/s) and mass-normalised mode shapes, lowest first."""
    w2, phi = sl.eigh(np.asarray(K, float), np.asarray(M, float))
    if count is not None:
        w2, phi = w2[:count], phi[:, :count]
    return np.sqrt(np.clip(w2, 0.0, None)), phi


def modal_irf(M, K, dt, n_samples, outputs=None, inputs=None, damping_ratio=0.0, modes=None,
              times=None) -> np.ndarray:
    """H by modal superposition, h(t) = sum phi phi^T exp(-zeta w t) sin(w_d t) / w_d.

    Sampled at t = (j - 1/2) dt (j >= 1, H_0 = 0) like the Newmark IRF, or at ``times``.
    """
    w, phi = normal_modes(M, K, modes)
    zeta = np.broadcast_to(np.asarray(damping_ratio, float), w.shape)
    if np.any(zeta >= 1) or np.any(zeta < 0):
        raise ValueError("modal damping ratios must lie in [0, 1)")
    wd = w * np.sqrt(1 - zeta**2)
    if times is None:
        times = np.concatenate([[0.0], (np.arange(1, n_samples) - 0.5) * dt])
    g = np.exp(-np.outer(times, zeta * w)) * np.sin(np.outer(times, wd)) / wd  # (n_t, modes)
    left = _observations(M.shape[0], outputs) @ phi
    right = phi.T @ _load_patterns(M.shape[0], inputs)
    return np.einsum("om,tm,mi->oit", left, g, right, optimize=True)


def measured_style_irf(M, K, outputs, inputs, rate, record_length, snr_db=None, seed=0,
                       lowpass_hz=None, damping_ratio=0.0, oversample=8) -> tuple[np.ndarray, dict]:
    """An IRF as a hammer test would give it: interface/sensor dofs only, sampled at ``rate``
    (Hz) over ``record_length`` (s), optionally low-passed before sampling (causal 4th order
    Butterworth, an analog anti-alias filter) and with white noise at ``snr_db``.

    Returns H[n_out, n_in, n_t] on the rule above (sample j at (j - 1/2)/rate) and the record
    of how it was made.
    """
    if rate <= 0 or record_length <= 0:
        raise ValueError("measured IRF: rate (Hz) and record_length (s) must be > 0")
    dt = 1.0 / rate
    n_t = int(round(record_length * rate)) + 1
    fine = np.arange(1, (n_t - 1) * oversample + 1) * dt / oversample - dt / 2
    fine = np.concatenate([[0.0], np.clip(fine, 0.0, None)])
    H_fine = modal_irf(M, K, dt, 0, outputs, inputs, damping_ratio, times=fine)
    if lowpass_hz is not None:
        sos = ss.butter(4, lowpass_hz, fs=rate * oversample, output="sos")
        H_fine = ss.sosfilt(sos, H_fine, axis=-1)
    H = np.zeros(H_fine.shape[:2] + (n_t,))
    H[:, :, 1:] = H_fine[:, :, oversample::oversample][:, :, : n_t - 1]
    record = {"rate_hz": rate, "record_length_s": record_length, "lowpass_hz": lowpass_hz or 0.0,
              "snr_db": np.inf if snr_db is None else snr_db, "seed": seed,
              "damping_ratio": float(np.max(damping_ratio)), "oversample": oversample}
    if snr_db is not None:
        rng = np.random.default_rng(seed)
        rms = np.sqrt(np.mean(H**2, axis=-1, keepdims=True))
        H = H + rng.standard_normal(H.shape) * rms * 10 ** (-snr_db / 20)
    return H, record
