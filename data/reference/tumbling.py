"""Reference result: torque-free rotation of a rigid body, solved exactly (SP4, the Dzhanibekov
effect).

A rigid body with principal moments I_1 < I_2 < I_3 (kg m^2) and body-frame angular velocity
omega(t) (rad/s) keeps its energy E = sum I_i omega_i^2 / 2 and the magnitude of its angular
momentum M^2 = sum I_i^2 omega_i^2. For M^2 > 2 E I_2 Euler's equations are solved by Jacobi's
elliptic functions (Landau & Lifshitz, Mechanics, 3rd ed., section 37, Eqs. 37.10-37.12):

    omega_1 = sqrt((2 E I_3 - M^2) / (I_1 (I_3 - I_1))) cn(tau, k)
    omega_2 = sqrt((2 E I_3 - M^2) / (I_2 (I_3 - I_2))) sn(tau, k)
    omega_3 = sqrt((M^2 - 2 E I_1) / (I_3 (I_3 - I_1))) dn(tau, k)
    tau = t sqrt((I_3 - I_2)(M^2 - 2 E I_1) / (I_1 I_2 I_3)),
    k^2 = (I_2 - I_1)(2 E I_3 - M^2) / ((I_3 - I_2)(M^2 - 2 E I_1)),

and for M^2 < 2 E I_2 by the same with the suffixes 1 and 3 interchanged. omega is periodic
with period T = 4 K(k) sqrt(I_1 I_2 I_3 / ((I_3 - I_2)(M^2 - 2 E I_1))) (Landau's Eq. 37.13,
K the complete elliptic integral of the first kind). A body spun about its intermediate axis
(M^2 near 2 E I_2, k near 1) turns over twice per period: omega_2 changes sign every T / 2
(the flips). Here an arbitrary initial omega0 (any order of the moments) is matched by the
phase tau_0 (the incomplete integral F(phi_0, k) of the amplitude that cn, sn take at t = 0)
and by the signs that Euler's equations fix. The differences 2 E I_j - M^2 are formed as
sum_i I_i (I_j - I_i) omega_i^2, without cancellation, and K from 1 - k^2 near the separatrix
(scipy.special.ellipkm1). Independent of the stepper; SI units.

    python data/reference/tumbling.py   # prints the period and flips of SP4's block
"""
import numpy as np
from scipy.special import ellipj, ellipkinc, ellipkm1


def _differences(moments, omega, j):
    """2 E I_j - M^2 = sum_i I_i (I_j - I_i) omega_i^2 (kg^2 m^4 / s^2)."""
    return float(np.sum(moments * (moments[j] - moments) * omega**2))


def _solution(moments, omega0):
    """The elliptic solution's data: the working axes (a permutation of the body axes with
    moments ascending, reversed when M^2 < 2 E I_2), amplitudes (3, rad/s), signs, rate lambda
    (1/s), parameter m = k^2 and 1 - m, phase tau_0."""
    moments, omega0 = np.asarray(moments, float), np.asarray(omega0, float)
    if moments.shape != (3,) or omega0.shape != (3,) or np.any(moments <= 0):
        raise ValueError("tumbling: give three positive principal moments (kg m^2) and omega0 (3, rad/s)")
    axes = np.argsort(moments)
    if np.any(np.diff(moments[axes]) <= 1e-12 * moments.max()):
        raise ValueError(f"tumbling: the principal moments {moments} must be distinct (an axisymmetric body "
                         "precesses steadily; this solution is for three distinct moments)")
    # sigma: the orientation of the working axes (Euler's equations change sign for an odd permutation)
    sigma = round(np.linalg.det(np.eye(3)[axes]))
    I, w = moments[axes], omega0[axes]
    if _differences(I, w, 1) > 0:  # M^2 < 2 E I_2: interchange the suffixes 1 and 3
        axes, sigma = axes[::-1], -sigma
        I, w = moments[axes], omega0[axes]
    # from here M^2 >= 2 E I_2 in the working axes, whose moments run from I_1 to I_3 (either way)
    # the differences and moments keep Landau's signs in either order (1 <-> 3 changes all of them)
    e31, e13, e12 = _differences(I, w, 2), -_differences(I, w, 0), -_differences(I, w, 1)
    d31, d32, d21 = I[2] - I[0], I[2] - I[1], I[1] - I[0]
    m, m1 = d21 * e31 / (d32 * e13), d31 * e12 / (d32 * e13)  # k^2 and 1 - k^2 (both exact forms)
    if not m1 > 1e-15:
        raise ValueError("tumbling: omega0 is on the separatrix (M^2 = 2 E I_2), where the period is infinite")
    amplitude = np.sqrt([e31 / (I[0] * d31), e31 / (I[1] * d32), e13 / (I[2] * d31)])
    rate = np.sqrt(d32 * e13 / np.prod(I))
    # I_1 omega_1' = sigma (I_2 - I_3) omega_2 omega_3 with cn' = -sn dn fixes the sign of omega_1
    # (s2 = +1: the other choice is the phase shifted by 2 K); dn > 0 takes omega_3's sign
    s3 = 1.0 if w[2] >= 0 else -1.0
    s1 = sigma * s3 * np.sign(d21)
    phase = ellipkinc(np.arctan2(w[1] / amplitude[1], w[0] / (s1 * amplitude[0])), m)
    return axes, amplitude, np.array([s1, 1.0, s3]), rate, m, m1, phase


def flip_period(moments, omega0) -> float:
    """The period T of omega(t) (s): 4 K(k) / lambda (Landau & Lifshitz Eq. 37.13). Spun near its
    intermediate axis the body flips twice per period, every T / 2."""
    _, _, _, rate, _, m1, _ = _solution(moments, omega0)
    return 4.0 * ellipkm1(m1) / rate


def angular_velocity(moments, omega0, times) -> np.ndarray:
    """omega(t) in the body's principal axes (len(times) x 3, rad/s), from omega(0) = omega0."""
    axes, amplitude, signs, rate, m, _, phase = _solution(moments, omega0)
    sn, cn, dn, _ = ellipj(rate * np.asarray(times, float) + phase, m)
    omega = np.empty((np.size(times), 3))
    omega[:, axes] = np.column_stack([cn, sn, dn]) * (signs * amplitude)
    return omega


# SP4's block (issue 23): three distinct principal moments, spun about the intermediate axis
# at 2 rad/s with a 1e-3 rad/s perturbation about the smallest one
SP4_MOMENTS = (1.0, 2.0, 3.0)  # kg m^2
SP4_OMEGA0 = (1e-3, 2.0, 0.0)  # rad/s

if __name__ == "__main__":
    T = flip_period(SP4_MOMENTS, SP4_OMEGA0)
    print(f"moments {SP4_MOMENTS} kg m^2, omega0 {SP4_OMEGA0} rad/s: period {T:.12g} s, a flip every {T / 2:.12g} s")
