"""Rotations of the spatial floating frame (stepper.model.frames.spatial) against independent
definitions: scipy's Rotation, finite differences of exp, and mpmath's high precision."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from stepper.model.frames import spatial as sp
from tolerances import EPS

mpmath = pytest.importorskip("mpmath")  # installed with sympy (a DOLFINx dependency)


def _random_vectors(count, seed, scale=1.0):
    return np.random.default_rng(seed).standard_normal((count, 3)) * scale


def test_quaternions_match_scipy_and_compose():
    rng = np.random.default_rng(0)
    for psi in _random_vectors(20, 1, 2.0):
        A = sp.exp_rotation(psi)
        assert np.abs(A.T @ A - np.eye(3)).max() <= 8 * EPS
        assert np.linalg.det(A) == pytest.approx(1.0, abs=8 * EPS)
        assert np.abs(A - Rotation.from_rotvec(psi).as_matrix()).max() <= 8 * EPS
        p = sp.matrix_quaternion(A)  # scipy is scalar last; ours scalar first with p0 >= 0
        x, y, z, w = Rotation.from_matrix(A).as_quat()
        expected = np.array([w, x, y, z]) * np.sign(w)
        assert np.abs(p - expected).max() <= 8 * EPS
        assert np.abs(sp.quaternion_matrix(p) - A).max() <= 8 * EPS
    for _ in range(20):  # Hamilton's product is the product of the rotations
        p, r = rng.standard_normal(4), rng.standard_normal(4)
        sp.normalise_quaternion(p)
        sp.normalise_quaternion(r)
        pr = np.empty(4)
        sp.quaternion_product_into(p, r, pr)
        assert np.abs(sp.quaternion_matrix(pr) - sp.quaternion_matrix(p) @ sp.quaternion_matrix(r)).max() <= 16 * EPS
    # the step's update p exp(psi) is A_n exp(psi~)
    p = sp.matrix_quaternion(sp.exp_rotation(np.array([0.3, -1.0, 2.0])))
    psi, out = np.array([0.01, 0.2, -0.05]), np.empty(4)
    sp.turn_quaternion_into(p, psi, out)
    assert np.abs(sp.quaternion_matrix(out) - sp.quaternion_matrix(p) @ sp.exp_rotation(psi)).max() <= 16 * EPS
    assert abs(out @ out - 1) <= 4 * EPS


def test_shepperd_near_half_turns():
    """Rotations by pi about each axis (trace -1): the largest diagonal entry is used."""
    for axis in np.eye(3):
        for angle in (np.pi, np.pi - 1e-9):
            A = Rotation.from_rotvec(angle * axis).as_matrix()
            assert np.abs(sp.quaternion_matrix(sp.matrix_quaternion(A)) - A).max() <= 8 * EPS


def skew(v):
    out = np.empty((3, 3))
    sp.skew_into(v, out)
    return out


def tangent_inverse(psi):
    out = np.empty((3, 3))
    sp.tangent_inverse_into(psi, out)
    return out


def test_skew_is_the_cross_product():
    a, b = _random_vectors(2, 2)
    assert np.abs(skew(a) @ b - np.cross(a, b)).max() <= 4 * EPS


def test_tangent_is_the_derivative_of_exp():
    """exp(psi~)^T d/de exp((psi + e d)~) = (T(psi) d)~, by central differences (Richardson)."""
    for psi in list(_random_vectors(6, 3, 1.5)) + [np.array([1e-3, 0.0, 2e-3]), np.array([0.0, 3.0, 0.0])]:
        A = sp.exp_rotation(psi)
        T = sp.tangent(psi)
        for d in np.eye(3):
            def D(h):
                return A.T @ (sp.exp_rotation(psi + h * d) - sp.exp_rotation(psi - h * d)) / (2 * h)
            W = (4 * D(5e-4) - D(1e-3)) / 3
            assert np.abs(W + W.T).max() <= 1e-10
            assert np.abs(np.array([W[2, 1], W[0, 2], W[1, 0]]) - T @ d).max() <= 1e-10
        assert np.abs(tangent_inverse(psi) @ T - np.eye(3)).max() <= 16 * EPS


def _exact_coefficients(phi):
    """(1 - cos)/phi^2, (phi - sin)/phi^3, (1 - phi/2 cot(phi/2))/phi^2 at 30 digits more than the
    cancellation takes (3 |log10 phi| digits)."""
    with mpmath.workdps(30 + int(3 * max(0.0, -np.log10(phi)))):
        x = mpmath.mpf(phi)
        return (float((1 - mpmath.cos(x)) / x**2), float((x - mpmath.sin(x)) / x**3),
                float((1 - x / 2 * mpmath.cot(x / 2)) / x**2))


@pytest.mark.parametrize("phi", [1e-200, 1e-9, 1e-5, 3e-3, 0.0099, 0.0101, 0.3, 0.999, 1.0, 1.001, 2.0, 3.0, 6.0])
def test_coefficients_to_round_off(phi):
    """Both branches (series below SERIES_BELOW, closed forms above) within a few ulps of the
    exact values; so are the exp map's sin(phi/2)/phi and the small-angle limits."""
    c1, c2, c3 = _exact_coefficients(phi)
    got1, got2 = sp.tangent_coefficients(phi)
    assert abs(got1 - c1) <= 4 * EPS * c1
    assert abs(got2 - c2) <= 8 * EPS * c2
    assert abs(sp.tangent_inverse_coefficient(phi) - c3) <= 16 * EPS * c3
    p = np.empty(4)
    sp.exp_quaternion_into(np.array([phi, 0.0, 0.0]), p)
    with mpmath.workdps(40):
        assert abs(p[1] - float(mpmath.sin(mpmath.mpf(phi) / 2))) <= 2 * EPS * p[1]


def test_small_angle_limits():
    """At psi -> 0: exp = I + psi~ + psi~^2/2, T = I - psi~/2 + psi~^2/6, T^-1 = I + psi~/2 + psi~^2/12,
    to round-off (the next terms are O(|psi|^3), far below it here)."""
    psi = np.array([3e-7, -1e-7, 2e-7])
    K = skew(psi)
    assert np.abs(sp.exp_rotation(psi) - (np.eye(3) + K + K @ K / 2)).max() <= 2 * EPS
    assert np.abs(sp.tangent(psi) - (np.eye(3) - K / 2 + K @ K / 6)).max() <= 2 * EPS
    assert np.abs(tangent_inverse(psi) - (np.eye(3) + K / 2 + K @ K / 12)).max() <= 2 * EPS
    assert np.array_equal(sp.exp_rotation(np.zeros(3)), np.eye(3))
    assert np.array_equal(sp.tangent(np.zeros(3)), np.eye(3))
