"""Reference result: the paper's slider-crank with a rigid coupler, solved exactly.

With a rigid coupler the mechanism has one degree of freedom and no external work, so
J(theta) theta_dot^2 / 2 is constant (design notes section 4); theta(t) follows from
d theta/dt = w0 sqrt(J(0) / J(theta)), integrated here to 1e-12 with scipy. Independent of
the stepper. SI units: crank OA 0.15 m, coupler AB 0.3 m, both steel rods of radius 3 mm,
slider B with the crank's mass, crank along X at 25 rad/s.

    python data/reference/slider_crank_rigid.py   # rewrites slider_crank_rigid.csv
"""
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

R_OA, L_AB, RADIUS, RHO, OMEGA0 = 0.15, 0.3, 3e-3, 7870.0, 25.0
M_CRANK = RHO * np.pi * RADIUS**2 * R_OA
M_COUPLER = RHO * np.pi * RADIUS**2 * L_AB
M_SLIDER = M_CRANK
CSV = Path(__file__).with_suffix(".csv")


def crank_kinematics(theta):
    """Per unit crank rate: dphi/dtheta (phi the coupler angle), v_G/theta_dot,
    dx_B/dtheta (G = coupler centre of mass), from sin(phi) = -r sin(theta) / l."""
    r, l = R_OA, L_AB
    s, c = np.sin(theta), np.cos(theta)
    sphi = -r * s / l
    cphi = np.sqrt(1 - sphi**2)
    dphi = -r * c / (l * cphi)
    vG = np.array([-r * s, r * c]) + l / 2 * dphi * np.array([-sphi, cphi])
    dxB = -r * s - l * sphi * dphi
    return dphi, vG, dxB


def inertia_J(theta):
    """J(theta) of T = J theta_dot^2 / 2 (kg m^2): crank about O (m r^2 / 3), coupler
    (m |v_G|^2 + m l^2/12 phi_dot^2), slider (m x_B_dot^2), all per unit theta_dot^2."""
    dphi, vG, dxB = crank_kinematics(theta)
    return (M_CRANK * R_OA**2 / 3 + M_COUPLER * (vG @ vG) + M_COUPLER * L_AB**2 / 12 * dphi**2
            + M_SLIDER * dxB**2)


def slider_x(theta):
    return R_OA * np.cos(theta) + np.sqrt(L_AB**2 - R_OA**2 * np.sin(theta) ** 2)


def exact_crank(times):
    """theta(t) (rad) and theta_dot(t) (rad/s) of the rigid mechanism."""
    J0 = inertia_J(0.0)
    rate = lambda th: OMEGA0 * np.sqrt(J0 / inertia_J(th))  # noqa: E731 - never 0: J > 0
    sol = solve_ivp(lambda t, y: [rate(y[0])], (0.0, times[-1]), [0.0], t_eval=times, method="DOP853",
                    rtol=1e-12, atol=1e-12)
    theta = sol.y[0]
    return theta, np.array([rate(th) for th in theta])


def write_csv(path=CSV, duration=1.0, step=1e-3):
    times = np.round(np.arange(0.0, duration + step / 2, step), 12)
    theta, rate = exact_crank(times)
    np.savetxt(path, np.column_stack([times, theta, rate, slider_x(theta)]), delimiter=",",
               header="time_s,crank_angle_rad,crank_rate_rad_per_s,slider_x_m", comments="", fmt="%.15e")
    return path


if __name__ == "__main__":
    print(write_csv())
