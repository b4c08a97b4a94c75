"""The spatial benchmarks' independent references in data/reference/: the rigid body's
torque-free tumbling (tumbling.py, SP4) against a tight numerical solution of Euler's
equations, and the rotating cantilever's frequencies (southwell.py, SP2) against the published
values and a shooting solution of the beam's boundary-value problem."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import southwell
import tumbling


def _euler_equations(moments, omega0, times):
    I = np.asarray(moments, float)

    def rates(_, w):
        return [(I[1] - I[2]) * w[1] * w[2] / I[0], (I[2] - I[0]) * w[2] * w[0] / I[1],
                (I[0] - I[1]) * w[0] * w[1] / I[2]]

    return solve_ivp(rates, (0.0, times[-1]), omega0, t_eval=times, method="DOP853", rtol=1e-13,
                     atol=1e-15 * np.abs(omega0).max()).y.T


def _upward_crossings(times, signal):
    i = np.nonzero((signal[:-1] < 0) & (signal[1:] >= 0))[0]
    return times[i] - signal[i] * (times[i + 1] - times[i]) / (signal[i + 1] - signal[i])


CASES = [(tumbling.SP4_MOMENTS, tumbling.SP4_OMEGA0),  # near the separatrix, M^2 < 2 E I_2
         ((3.0, 1.0, 2.0), (0.2, 0.1, 2.0)),  # moments in any order; M^2 > 2 E I_2
         ((2.0, 3.0, 1.0), (-1.0, 0.3, -0.4)),
         ((1.0, 2.0, 3.0), (0.05, -2.0, 0.03))]


@pytest.mark.parametrize("moments, omega0", CASES)
def test_tumbling_solves_euler_equations(moments, omega0):
    """omega(t) from Jacobi's functions equals Euler's equations integrated at rtol 1e-13 over two
    periods, and the period is the spacing of the intermediate axis's upward zero crossings."""
    T = tumbling.flip_period(moments, omega0)
    times = np.linspace(0.0, 2.2 * T, 4001)
    exact = tumbling.angular_velocity(moments, omega0, times)
    numeric = _euler_equations(moments, omega0, times)
    # near the separatrix scipy's ellipj holds m = k^2 to ~1e-9 of 1 - m, and the ODE's error grows
    # exponentially through each flip (1e-8 there; 1e-11 elsewhere)
    assert np.abs(exact - numeric).max() <= 1e-8 * np.abs(omega0).max()
    assert np.abs(exact[0] - omega0).max() <= 1e-13 * np.abs(omega0).max()
    dense = np.linspace(0.0, 2.2 * T, 200001)
    crossings = _upward_crossings(dense, _euler_equations(moments, omega0, dense)[:, int(np.argsort(moments)[1])])
    assert np.diff(crossings) == pytest.approx(T, rel=1e-7)


def test_tumbling_refuses_bad_bodies():
    for moments, omega0, words in (((1.0, 1.0, 2.0), (0.1, 1.0, 0.0), "distinct"),
                                   ((1.0, 2.0, 3.0), (0.0, 2.0, 0.0), "separatrix"),
                                   ((1.0, -2.0, 3.0), (0.0, 2.0, 0.1), "positive")):
        with pytest.raises(ValueError, match=words):
            tumbling.flip_period(moments, omega0)


def _shooting_mu(omega_bar, low, high):
    """The first mu (= lambda^2 flapwise, lambda^2 + Omega_bar^2 lead-lag) of
    w'''' = (Omega_bar^2 / 2) ((1 - xi^2) w'' - 2 xi w') + mu w, w(0) = w'(0) = 0,
    w''(1) = w'''(1) = 0, by shooting (rtol 1e-12) and the tip determinant's root in [low, high]."""
    def tip(mu):
        def f(xi, y):
            return [y[1], y[2], y[3], 0.5 * omega_bar**2 * ((1 - xi**2) * y[2] - 2 * xi * y[1]) + mu * y[0]]
        ends = [solve_ivp(f, (0.0, 1.0), y0, rtol=1e-12, atol=1e-14, method="DOP853").y[:, -1]
                for y0 in ([0, 0, 1, 0], [0, 0, 0, 1])]
        return ends[0][2] * ends[1][3] - ends[1][2] * ends[0][3]
    return brentq(tip, low, high, xtol=1e-13, rtol=1e-14)


def test_southwell_published_and_converged():
    """The first flapwise lambda at Omega_bar = 0, 1, 2, 4 is the published 3.5160, 3.6817, 4.1373,
    5.5850 to their last digit (at 1 it is 3.681647, which the shooting test confirms to 1e-9: the
    table's 3.6817 is 3.68165 rounded again), and 10 trial functions give it as 12 do (to 1e-10:
    exponential convergence); at rest the first three are beta^2 of cos(beta) cosh(beta) = -1."""
    for omega_bar, published in southwell.PUBLISHED_FLAP.items():
        value = southwell.lambdas(omega_bar)[0]
        assert abs(value - published) <= 1e-4
        assert southwell.lambdas(omega_bar, terms=10)[0] == pytest.approx(value, rel=1e-10)
    roots = [brentq(lambda b: np.cos(b) * np.cosh(b) + 1, a, a + 1.5, xtol=1e-15) ** 2 for a in (1.0, 4.0, 7.0)]
    assert southwell.lambdas(0.0) == pytest.approx(roots, rel=1e-10)


@pytest.mark.parametrize("omega_bar", [1.0, 4.0])
def test_southwell_matches_shooting_in_both_planes(omega_bar):
    """Galerkin and shooting, two independent solutions of the same boundary-value problem, agree
    on the first mode in both planes, which satisfy omega_lag^2 = omega_flap^2 - Omega^2."""
    flap, lag = southwell.lambdas(omega_bar, "flap", 1)[0], southwell.lambdas(omega_bar, "lag", 1)[0]
    mu = _shooting_mu(omega_bar, 10.0, 40.0)
    assert flap == pytest.approx(np.sqrt(mu), rel=1e-9)
    assert lag == pytest.approx(np.sqrt(mu - omega_bar**2), rel=1e-9)
    assert lag < flap
    # dimensional: Kane's beam (rho A = 1.2 kg/m, EI = 14000 N m^2, L = 10 m)
    rho, A, E, I, L = 1.2, 1.0, 14000.0, 1.0, 10.0
    scale = np.sqrt(E * I / (rho * A * L**4))
    assert southwell.frequencies(E, I, rho, A, L, omega_bar * scale)[0] == pytest.approx(scale * flap, rel=1e-12)
