#!/usr/bin/env python3
"""Which rotation coordinates for spatial floating frames (issue 23, item 1): a measurement.

    benchmarks/rotation_parameterisation.py --out DIR [--quick]

SP4's rigid block (principal moments 1, 2, 3 kg m^2) tumbles torque-free from a spin of 2 rad/s
about its intermediate axis perturbed by 1e-3 rad/s about the smallest: it flips every half
period, T = 31.13 s (data/reference/tumbling.py, elliptic integrals). Two integrations, both
Newmark's average acceleration (beta = 1/4, gamma = 1/2, the paper's Eq. 19) with Newton
iterations to increments below 1e-12 and an exact Newton matrix:

(a) euler: Euler parameters p (4) with the normalisation p.p = 1 by a Lagrange multiplier
    (the classical vector form): T = 2 p'^T Gb^T J Gb p' with omega = 2 Gb(p) p'; Lagrange's
    equations give M p'' + h + 2 p lambda = 0, M = 4 Gb^T J Gb (singular: M p = 0),
    h = 8 Gb(p')^T J Gb(p) p'; Newton on [p, lambda] (5 x 5). Index-3 Newmark enforces p.p = 1
    but not its rate p.p' = 0; euler-projected adds, after each step, the projection of p' and
    p'' onto the constraint's first and second derivatives (as the stepper's joints do, Bayo &
    Ledesma 1996): p' -= (p.p') p, p'' -= (p.p'' + p'.p') p, which leaves omega unchanged (Gb p = 0).
(b) incremental: the incremental rotation vector psi of each step (A = A_n exp(psi~),
    psi_n = 0, so Newmark's vector rule on psi is the convected Lie-group Newmark), the
    body-frame Euler equations J omega' + omega x J omega = 0; Newton on psi (3 x 3).

Per dt over two periods: the period of omega(t) from the upward zero crossings of omega_2
(linear interpolation) against the analytic T, the largest relative drift of the energy and of
the inertial angular momentum vector, Newton iterations per step, wall time per step (pure
numpy, one process; load average recorded); a run whose energy is off by 50 % or whose Newton
fails is reported as diverged, with the time. Writes DIR/rotation_parameterisation.json.
"""
import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "data" / "reference"))
from _common import log, machine, write_json  # noqa: E402
from tumbling import SP4_MOMENTS, SP4_OMEGA0, flip_period  # noqa: E402

BETA, GAMMA, TOLERANCE, MAX_ITERATIONS = 0.25, 0.5, 1e-12, 30
LOST = 0.5  # a run whose energy is off by this fraction has diverged: it stops there
STEPS = (1e-3, 2e-3, 5e-3, 1e-2, 2e-2)  # s
PERIODS = 2  # periods of omega(t) integrated


def skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def exp_so3(psi):
    """Rodrigues' formula (psi of one step: never near 0/0 trouble at these sizes, series below 1e-8)."""
    phi = np.linalg.norm(psi)
    K = skew(psi)
    if phi < 1e-8:
        return np.eye(3) + K + 0.5 * K @ K
    return np.eye(3) + np.sin(phi) / phi * K + (1 - np.cos(phi)) / phi**2 * K @ K


def quaternion_matrix(p):
    """A(p) for Euler parameters p = [p0, p1, p2, p3] (scalar first)."""
    e0, e = p[0], p[1:]
    return (2 * e0**2 - 1) * np.eye(3) + 2 * np.outer(e, e) + 2 * e0 * skew(e)


# Gb(x) = sum_i x_i E_i: body-frame omega = 2 Gb(p) p' (Nikravesh's L matrix)
# Gb(p) = [[-p1, p0, p3, -p2], [-p2, -p3, p0, p1], [-p3, p2, -p1, p0]]: (index of p, sign) per entry
_G_PATTERN = [[(1, -1), (0, 1), (3, 1), (2, -1)], [(2, -1), (3, -1), (0, 1), (1, 1)],
              [(3, -1), (2, 1), (1, -1), (0, 1)]]
E_BASIS = np.zeros((4, 3, 4))
for _r, _row in enumerate(_G_PATTERN):
    for _c, (_i, _sign) in enumerate(_row):
        E_BASIS[_i, _r, _c] = _sign


def G_bar(x):
    return np.tensordot(x, E_BASIS, axes=1)


def newmark_history(q, v, a, dt):
    """Eq. 19's parts of the new acceleration and velocity known from step n."""
    b, g = BETA, GAMMA
    a_int = -q / (b * dt**2) - v / (b * dt) - (1 / (2 * b) - 1) * a
    v_int = -q * g / (b * dt) + (1 - g / b) * v + (1 - g / (2 * b)) * a * dt
    return a_int, v_int


class Diverged(RuntimeError):
    pass


def check_energy(J, omega, energy0, t):
    if abs(0.5 * omega @ J @ omega / energy0 - 1) > LOST:
        raise Diverged(f"energy off by more than {LOST:.0%} at t = {t:.4g} s")


def run_euler_parameters(J, omega0, dt, steps, project=False):
    """(a): omega (steps+1 x 3, body), A (steps+1 x 3 x 3), Newton iterations; ``project``: the
    rates projected onto the constraint's derivatives after each step."""
    c_a, c_v = 1 / (BETA * dt**2), GAMMA / (BETA * dt)
    p = np.array([1.0, 0.0, 0.0, 0.0])
    dp = 0.5 * G_bar(p).T @ omega0  # Gb Gb^T = I, p.p' = 0

    def parts(p, dp, ddp):
        G, Gd = G_bar(p), G_bar(dp)
        M = 4 * G.T @ J @ G
        h = 8 * Gd.T @ J @ G @ dp
        return M, h

    # consistent initial acceleration: [M 2p; 2p^T 0] [p''; lambda] = [-h; -2 p'.p']
    M, h = parts(p, dp, None)
    K = np.zeros((5, 5))
    K[:4, :4], K[:4, 4], K[4, :4] = M, 2 * p, 2 * p
    sol = np.linalg.solve(K, np.concatenate([-h, [-2 * dp @ dp]]))
    ddp, lam = sol[:4], sol[4]
    omegas, rotations, iterations = [2 * G_bar(p) @ dp], [quaternion_matrix(p)], 0
    energy0 = 0.5 * omegas[0] @ J @ omegas[0]
    for _ in range(steps):
        a_int, v_int = newmark_history(p, dp, ddp, dt)
        x = p + dt * dp + 0.5 * dt**2 * ddp  # predictor
        for it in range(MAX_ITERATIONS):
            a, v = a_int + c_a * x, v_int + c_v * x
            G, Gv = G_bar(x), G_bar(v)
            Ga, JGv = G @ a, J @ (G @ v)
            r = np.concatenate([4 * G.T @ J @ Ga + 8 * Gv.T @ JGv + 2 * x * lam, [x @ x - 1]])
            K[:] = 0.0
            for i in range(4):  # the exact derivatives of r over x (through a, v) and lambda
                Ei = E_BASIS[i]
                d_x = 4 * Ei.T @ J @ Ga + 4 * G.T @ J @ (Ei @ a) + 8 * Gv.T @ J @ (Ei @ v)
                d_v = 8 * Ei.T @ JGv + 8 * Gv.T @ J @ G[:, i]
                K[:4, i] = d_x + c_v * d_v + c_a * 4 * G.T @ J @ G[:, i]
                K[i, i] += 2 * lam
            K[:4, 4], K[4, :4] = 2 * x, 2 * x
            d = np.linalg.solve(K, -r)
            x, lam = x + d[:4], lam + d[4]
            iterations += 1
            if np.abs(d[:4]).max() <= TOLERANCE:
                break
        else:
            raise Diverged(f"Newton did not converge at t = {len(omegas) * dt:.4g} s")
        p = x
        ddp, dp = a_int + c_a * p, v_int + c_v * p
        if project:
            dp = dp - (p @ dp) * p
            ddp = ddp - (p @ ddp + dp @ dp) * p
        omegas.append(2 * G_bar(p) @ dp)
        rotations.append(quaternion_matrix(p))
        check_energy(J, omegas[-1], energy0, len(omegas) * dt)
    return np.array(omegas), np.array(rotations), iterations


def run_incremental(J, omega0, dt, steps):
    """(b): omega (steps+1 x 3, body), A (steps+1 x 3 x 3), Newton iterations."""
    c_a, c_v = 1 / (BETA * dt**2), GAMMA / (BETA * dt)
    A, omega = np.eye(3), omega0.copy()
    domega = np.linalg.solve(J, -np.cross(omega, J @ omega))
    omegas, rotations, iterations = [omega.copy()], [A.copy()], 0
    energy0, zero = 0.5 * omega @ J @ omega, np.zeros(3)
    for _ in range(steps):
        a_int, v_int = newmark_history(zero, omega, domega, dt)  # psi_n = 0
        psi = dt * omega + 0.5 * dt**2 * domega  # predictor
        for it in range(MAX_ITERATIONS):
            a, w = a_int + c_a * psi, v_int + c_v * psi
            Jw = J @ w
            r = J @ a + np.cross(w, Jw)
            K = c_a * J + c_v * (skew(w) @ J - skew(Jw))
            d = np.linalg.solve(K, -r)
            psi = psi + d
            iterations += 1
            if np.abs(d).max() <= TOLERANCE:
                break
        else:
            raise Diverged(f"Newton did not converge at t = {len(omegas) * dt:.4g} s")
        domega, omega = a_int + c_a * psi, v_int + c_v * psi
        A = A @ exp_so3(psi)
        omegas.append(omega.copy())
        rotations.append(A.copy())
        check_energy(J, omega, energy0, len(omegas) * dt)
    return np.array(omegas), np.array(rotations), iterations


METHODS = {"euler": run_euler_parameters,
           "euler-projected": lambda J, omega0, dt, steps: run_euler_parameters(J, omega0, dt, steps, project=True),
           "incremental": run_incremental}


def measured_period(times, signal):
    """Mean spacing of the upward zero crossings (linear interpolation), or nan if fewer than two."""
    up = np.nonzero((signal[:-1] < 0) & (signal[1:] >= 0))[0]
    crossings = times[up] - signal[up] * (times[up + 1] - times[up]) / (signal[up + 1] - signal[up])
    return float(np.mean(np.diff(crossings))) if crossings.size >= 2 else float("nan")


def measure(method, dt, moments, omega0, period):
    J = np.diag(moments)
    steps = int(round(PERIODS * period / dt))
    t0 = time.perf_counter()
    try:
        omegas, rotations, iterations = METHODS[method](J, np.asarray(omega0, float), dt, steps)
    except Diverged as exc:
        return {"dt_s": dt, "steps": steps, "diverged": str(exc)}
    wall = time.perf_counter() - t0
    times = dt * np.arange(steps + 1)
    energy = 0.5 * np.einsum("ki,ij,kj->k", omegas, J, omegas)
    momentum = np.einsum("kij,jl,kl->ki", rotations, J, omegas)  # A J omega, inertial
    axis = int(np.argsort(moments)[1])
    got = measured_period(times, omegas[:, axis])
    return {"dt_s": dt, "steps": steps, "period_s": got, "period_error": got / period - 1,
            "energy_drift": float(np.abs(energy / energy[0] - 1).max()),
            "momentum_drift": float(np.linalg.norm(momentum - momentum[0], axis=1).max() / np.linalg.norm(momentum[0])),
            "newton_per_step": iterations / steps, "wall_per_step_us": 1e6 * wall / steps}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True)
    p.add_argument("--quick", action="store_true", help="only the two largest steps")
    args = p.parse_args(argv)
    at_start = machine()  # with the load average before the runs
    period = flip_period(SP4_MOMENTS, SP4_OMEGA0)
    rows = []
    for dt in STEPS[-2:] if args.quick else STEPS:
        for method in METHODS:
            row = {"method": method, **measure(method, dt, SP4_MOMENTS, SP4_OMEGA0, period)}
            rows.append(row)
            if "diverged" in row:
                log(f"{method:15s} dt {dt:7.0e} s: diverged ({row['diverged']})")
                continue
            log(f"{method:15s} dt {dt:7.0e} s: period error {row['period_error']:+.2e}, energy drift "
                f"{row['energy_drift']:.1e}, momentum drift {row['momentum_drift']:.1e}, "
                f"{row['newton_per_step']:.2f} Newton/step, {row['wall_per_step_us']:.0f} us/step")
    return write_json(Path(args.out) / "rotation_parameterisation.json",
                      {"machine": at_start, "moments_kg_m2": SP4_MOMENTS, "omega0_rad_s": SP4_OMEGA0,
                       "analytic_period_s": period, "periods": PERIODS, "newton_tolerance": TOLERANCE,
                       "rows": rows, "load_average_at_end": list(os.getloadavg())})


if __name__ == "__main__":
    main()
