"""ERA (irf_gen.era) against systems whose poles are known: exact realizations of Newmark IRFs
recover Newmark's discrete frequencies and reproduce the IRF; from modal IRFs with noise the
lowest frequencies come back within 1 %; bad requests are refused with the fix."""
import numpy as np
import pytest

from irf_gen.era import IdentificationError, era, stabilisation
from irf_gen.irf import measured_style_irf, modal_irf, newmark_irf, normal_modes

RNG = np.random.default_rng(7)
X = RNG.standard_normal((4, 4))
M = X @ X.T + 4 * np.eye(4)
K = 2e5 * (np.diag([1.0, 4.0, 9.0, 30.0]) + 0.2 * np.ones((4, 4)))
W, PHI = normal_modes(M, K)


def newmark_frequency(w, dt):
    """Average acceleration's discrete frequency: 2 atan(w dt / 2) / dt (period elongation)."""
    return 2 * np.arctan(w * dt / 2) / dt


def test_era_of_newmark_irfs_is_exact():
    dt, n = 1e-3, 300
    H = newmark_irf(M, K, dt, n)
    ident = era(H, dt, 8, block_rows=20)
    assert np.allclose(2 * np.pi * ident.frequencies_hz, newmark_frequency(W, dt), rtol=1e-9)
    assert np.all(np.abs(ident.damping_ratios) < 1e-9)
    assert ident.fit_error.max() < 1e-8
    assert ident.singular_values[8] < 1e-10 * ident.singular_values[0]  # order 8 = 2 x 4 modes: the gap


def test_era_of_noisy_modal_irfs_finds_the_lowest_frequencies():
    """40 dB of noise, 2 % damping: the lowest three frequencies within 1 %."""
    rate, length = 1000.0, 0.6
    H, _ = measured_style_irf(M, K, None, None, rate, length, snr_db=40.0, seed=1, damping_ratio=0.02)
    orders = stabilisation(H, 1 / rate, range(8, 31, 2))
    assert len(orders) >= 5
    for freqs, zeta in orders.values():
        physical = freqs[(zeta > 0) & (zeta < 0.1)]
        for w in W[:3]:
            assert np.min(np.abs(physical / (w / (2 * np.pi)) - 1)) < 0.01


def test_era_refuses_what_cannot_be_identified():
    dt = 1e-3
    H = modal_irf(M, K, dt, 41)
    with pytest.raises(IdentificationError, match="allows at most 20 block rows"):
        era(H, dt, 8, block_rows=30)
    with pytest.raises(IdentificationError, match="order 200 is outside 1..80"):
        era(H, dt, 200, block_rows=20)
    with pytest.raises(IdentificationError, match="exceeds the rank"):
        era(newmark_irf(M, K, dt, 41), dt, 20, block_rows=20)  # 8 states only
    growing = H * np.exp(40.0 * dt * np.arange(41))  # an unstable "structure"
    with pytest.raises(IdentificationError, match="unstable"):
        era(growing, dt, 8, block_rows=20)


def test_modal_fit_recovers_the_reciprocal_modes_and_rejects_noise():
    """From 40 dB IRFs: each of the four modes comes back within 1 % with its mass-normalised
    shape (MAC > 0.99, scale within 5 %); some noise poles are rejected."""
    from irf_gen.era import modal_fit

    rate, length = 1000.0, 0.6
    H, _ = measured_style_irf(M, K, None, None, rate, length, snr_db=40.0, seed=1, damping_ratio=0.02)
    fit = modal_fit(era(H, 1 / rate, 16))
    assert fit.rejected_hz.size > 0
    for i in range(4):
        j = np.argmin(np.abs(fit.omega - W[i]))
        assert abs(fit.omega[j] / W[i] - 1) < 0.01 and abs(fit.damping_ratios[j] - 0.02) < 0.005
        phi, true = fit.shapes[:, j], PHI[:, i]
        mac = (phi @ true) ** 2 / ((phi @ phi) * (true @ true))
        assert mac > 0.99 and abs(np.linalg.norm(phi) / np.linalg.norm(true) - 1) < 0.05, (i, mac)


def test_modal_fit_refuses_a_record_without_a_structural_mode():
    """Pure noise has poles but no symmetric rank-one residue: refused with the fix, not fitted."""
    from irf_gen.era import modal_fit

    noise = np.random.default_rng(3).standard_normal((4, 4, 301)) * 1e-6
    with pytest.raises(IdentificationError, match="no pole of the realization has the rank-one residue"):
        modal_fit(era(noise, 1e-3, 12, block_rows=20))


def test_modal_fit_keeps_undamped_modes_whose_damping_is_round_off():
    """Exact undamped modal IRFs: the poles sit on the unit circle; all four modes are kept
    undamped with their frequencies to 1e-9 (before, round-off negative damping rejected some)."""
    from irf_gen.era import modal_fit

    dt = 1e-3
    fit = modal_fit(era(modal_irf(M, K, dt, 301), dt, 8, block_rows=20))
    assert fit.rejected_hz.size == 0 and np.all(fit.damping_ratios == np.maximum(fit.damping_ratios, 0))
    assert np.allclose(fit.omega, W, rtol=1e-9) and np.all(fit.damping_ratios < 1e-9)


def test_one_eigendecomposition_per_identification(monkeypatch):
    """ERA decomposes its transition once, the modal fit reuses it, whichever path it takes: the
    one-step root of a lagged record, poles moved onto the unit circle (undamped Newmark IRFs)."""
    from irf_gen.era import modal_fit

    lagged, _ = measured_style_irf(M, K, None, None, 4000.0, 0.5, snr_db=40.0, seed=3, lowpass_hz=150.0,
                                   damping_ratio=0.01)
    calls = []
    for name in ("eig", "eigvals"):
        original = getattr(np.linalg, name)
        monkeypatch.setattr(np.linalg, name, lambda *a, _f=original, _n=name, **k: calls.append(_n) or _f(*a, **k))
    for H, dt, options in ((newmark_irf(M, K, 1e-3, 300), 1e-3, {"block_rows": 20}),
                           (lagged, 2.5e-4, {"max_frequency_hz": 150.0})):
        calls.clear()
        ident = era(H, dt, 8, **options)
        fit = modal_fit(ident)
        assert calls == ["eig"], calls
        # the kept decomposition is the realization's: A V = V diag(z)
        A, V, z = ident.realization.A, ident.eigenvectors, ident.poles
        assert np.abs(A @ V - V * z).max() <= 1e-12 * np.abs(A).max()
        assert fit.omega.size == 4
    assert "lag=2" in ident.realization.method


def test_a_pole_at_the_origin_has_infinite_frequency_and_damping_one():
    from irf_gen.era import poles

    f, zeta = poles(np.array([0.0, 0.5, np.exp(1j * 0.1)]), 1e-3)
    assert f[-1] == np.inf and zeta[-1] == 1.0
    assert np.isclose(f[0], 0.1 / 1e-3 / (2 * np.pi)) and abs(zeta[0]) < 1e-12


def test_the_modal_refinement_places_the_modes_to_their_noise():
    """Undamped, 40 dB, a 1 s record at 1 kHz whose lowest mode (4.3 Hz) has a quarter of a period
    in ERA's 30 block rows: ERA alone misses it by 1 %; refined against the whole record
    every frequency is within 5 standard deviations of the Cramer-Rao bound of a sinusoid in white
    noise (var(w dt) >= 12 / (eta N^3), eta = A^2 / (2 sigma^2) summed over the channels; over
    seeds 1 to 10 the errors were 1.4 to 1.8 of it RMS, 4.3 at most), the damping ratios are >= 0
    and below 1e-3, and the shapes' MAC above 0.9999."""
    from irf_gen.era import modal_fit

    K_low = K * (2 * np.pi * 4.3 / W[0]) ** 2  # the lowest mode at 4.3 Hz
    w, phi = normal_modes(M, K_low)
    rate, length, snr = 1000.0, 1.0, 40.0
    clean, _ = measured_style_irf(M, K_low, None, None, rate, length)
    H, _ = measured_style_irf(M, K_low, None, None, rate, length, snr_db=snr, seed=5)
    ident = era(H, 1 / rate, 8, block_rows=30)
    assert abs(ident.frequencies_hz[0] / (w[0] / (2 * np.pi)) - 1) > 5e-3
    fit = modal_fit(ident, record=(H, 1))
    assert fit.omega.size == 4
    sigma2 = np.mean(clean**2, axis=-1) * 10 ** (-snr / 10)  # the noise's variance per channel
    n = H.shape[2] - 1
    for k in range(4):
        eta = np.sum((np.outer(phi[:, k], phi[:, k]) / w[k]) ** 2 / (2 * sigma2))
        bound = np.sqrt(12 / (eta * n**3)) * rate  # rad/s
        assert abs(fit.omega[k] - w[k]) <= 5 * bound, (k, (fit.omega[k] - w[k]) / bound)
        mac = (fit.shapes[:, k] @ phi[:, k]) ** 2 / ((fit.shapes[:, k] @ fit.shapes[:, k]) * (phi[:, k] @ phi[:, k]))
        assert mac > 0.9999, (k, mac)
    assert np.all(fit.damping_ratios >= 0) and np.all(fit.damping_ratios < 1e-3)


def test_mass_orthonormal_shapes_and_aliases_rejected():
    """Identified shapes made orthonormal in M (Phi^T M Phi = I to round-off, nearest to the
    identified ones), and a mode of modal mass below ALIAS_MASS rejected as an alias."""
    from irf_gen.era import ALIAS_MASS, ModalFit, mass_orthonormal

    noisy = PHI * (1 + 1e-3 * RNG.standard_normal(PHI.shape))
    alias = 0.1 * ALIAS_MASS**0.5 * PHI[:, :1]
    fit = ModalFit(np.append(W, 50.0), np.zeros(5), np.hstack([noisy, alias]), np.array([]))
    out = mass_orthonormal(fit, M)
    assert np.allclose(out.omega, W) and np.allclose(out.rejected_hz, 50.0 / (2 * np.pi))
    assert np.abs(out.shapes.T @ M @ out.shapes - np.eye(4)).max() < 1e-12
    assert np.abs(out.shapes - PHI).max() < 3e-3 * np.abs(PHI).max()
