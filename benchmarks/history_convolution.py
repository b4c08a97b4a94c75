#!/usr/bin/env python3
"""Cost of the history sum of paper Eq. 18: DirectHistory (the literal sum, O(N^2) per run)
against PartitionedHistory (uniformly-doubling partitioned FFT, O(N log N) per run).

A run of N steps does what the integrator does (stepper/integrator.py, ConvolutionCoordinates):
build the history object with capacity N + 1, ask for the history once at the start, then
per step push one input mu and ask for the next history. The kernels and inputs are random:
the work does not depend on the values, and random data is a fair test of the round-off.

Direct runs whose estimated time (the last measured time scaled by (N / N_last)^2, the
asymptotic O(N^2) cost) exceeds the budget are skipped and reported as estimates; the
partitioned result is then checked against the literal sum at a few sampled steps instead.

    benchmarks/history_convolution.py --out DIR [--quick] [--direct-budget 60]

writes DIR/history_convolution.json and DIR/history_convolution.png.
"""
import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import log, machine, write_json  # noqa: E402

from stepper.solve.history import DirectHistory, PartitionedHistory  # noqa: E402

SIZES = (7, 33, 123)  # kernel n x n: 7 and 33 reduced-size, 123 the paper beam's full set
STEPS = (1000, 2000, 4000, 8000)  # 8000 = the paper's 0.8 s at dt = 1e-4 s
QUICK_STEPS = (200, 400, 800)
REPEAT_BELOW_S = 1.0  # runs shorter than this are repeated (3 times) and the fastest kept
SAMPLED_CHECKS = 6


def timed_run(cls, H, mus):
    """One run; returns every history (N + 1, n_out), setup time and stepping time in s."""
    N = mus.shape[0]
    c0, t0 = time.process_time(), time.perf_counter()
    hist = cls(H, N + 1)
    t1 = time.perf_counter()
    out = np.empty((N + 1, H.shape[0]))
    out[0] = hist.history()
    for step in range(N):
        hist.push(mus[step])
        out[step + 1] = hist.history()
    t2, c2 = time.perf_counter(), time.process_time()
    return out, t1 - t0, t2 - t1, c2 - c0


def measure(cls, H, mus) -> tuple[np.ndarray, dict]:
    out, setup, steps, cpu = timed_run(cls, H, mus)
    best = (setup, steps, cpu)
    repeats = 1
    while setup + steps < REPEAT_BELOW_S and repeats < 3:
        _, setup, steps, cpu = timed_run(cls, H, mus)
        best = min(best, (setup, steps, cpu), key=lambda b: b[0] + b[1])
        repeats += 1
    N = mus.shape[0]
    wall = best[0] + best[1]
    return out, {"wall_s": wall, "setup_s": best[0], "steps_s": best[1], "per_step_s": wall / N,
                 "cpu_s": best[2], "repeats": repeats, "estimated": False}


def literal_history(H, mus, k):
    """history after k inputs = sum_{i<k} H_{k+1-i} mu_i (lags 2 .. k+1), summed afresh."""
    if k == 0:
        return np.zeros(H.shape[0])
    return np.einsum("oil,li->o", H[:, :, 2:k + 2][:, :, ::-1], mus[:k])


def fit_exponent(steps, times):
    """Slope of log(time) against log(N), least squares; None with fewer than two points."""
    if len(steps) < 2:
        return None
    return float(np.polyfit(np.log(steps), np.log(times), 1)[0])


def benchmark(sizes, steps, budget_s, seed=0) -> dict:
    runs = []
    for n in sizes:
        measured_direct = []  # (N, wall_s) of direct runs actually done, for the estimates
        for N in steps:
            rng = np.random.default_rng([seed, n, N])
            # N + 2 samples: the last history() (after N pushes) needs lag N + 1. With the
            # integrator's N + 1 samples DirectHistory raises on that call (see the report).
            H = rng.standard_normal((n, n, N + 2))
            H[:, :, 0] = 0.0  # H_0 = 0 by the IRF definition (irf_gen/irf.py)
            mus = rng.standard_normal((N, n))
            log(f"history: n = {n:3d}, N = {N:5d}: partitioned ...")
            fast, part = measure(PartitionedHistory, H, mus)
            entry = {"n": n, "steps": N, "kernel_bytes": H.nbytes, "partitioned": part}
            estimate = (measured_direct[-1][1] * (N / measured_direct[-1][0]) ** 2) if measured_direct else 0.0
            if estimate <= budget_s:
                log(f"history: n = {n:3d}, N = {N:5d}: direct"
                    + (f" (about {estimate:.0f} s) ..." if estimate > 5 else " ..."))
                slow, direct = measure(DirectHistory, H, mus)
                measured_direct.append((N, direct["wall_s"]))
                diff = np.max(np.abs(fast - slow)) / np.max(np.abs(slow))
                entry["checked_against"] = f"DirectHistory at all {N + 1} history calls"
            else:
                direct = {"wall_s": estimate, "per_step_s": estimate / N, "estimated": True,
                          "estimated_from": f"N = {measured_direct[-1][0]} scaled by (N / N_measured)^2"}
                ks = np.unique(np.linspace(1, N, SAMPLED_CHECKS).astype(int))
                ref = np.array([literal_history(H, mus, k) for k in ks])
                diff = np.max(np.abs(fast[ks] - ref)) / np.max(np.abs(ref))
                entry["checked_against"] = f"the literal sum at steps {ks.tolist()}"
            entry["direct"] = direct
            entry["max_relative_difference"] = float(diff)
            entry["speedup"] = direct["wall_s"] / part["wall_s"]
            log(f"history: n = {n:3d}, N = {N:5d}: direct {direct['wall_s']:8.3f} s"
                f"{' (estimate)' if direct['estimated'] else ''}, partitioned {part['wall_s']:7.3f} s, "
                f"max rel. difference {diff:.1e}")
            runs.append(entry)
            del H, fast
    exponents = {}
    for n in sizes:
        mine = [r for r in runs if r["n"] == n]
        done = [r for r in mine if not r["direct"]["estimated"]]
        exponents[str(n)] = {
            "partitioned": fit_exponent([r["steps"] for r in mine], [r["partitioned"]["wall_s"] for r in mine]),
            "direct": fit_exponent([r["steps"] for r in done], [r["direct"]["wall_s"] for r in done]),
            "direct_fitted_on_steps": [r["steps"] for r in done]}
    return {"runs": runs, "scaling_exponent": exponents}


def figure(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    runs = result["runs"]
    for c, n in enumerate(result["settings"]["sizes"]):
        mine = [r for r in runs if r["n"] == n]
        N = np.array([r["steps"] for r in mine])
        ax.loglog(N, [r["partitioned"]["wall_s"] for r in mine], "o-", color=f"C{c}",
                  label=f"partitioned FFT, n = {n}")
        done = [r for r in mine if not r["direct"]["estimated"]]
        est = [r for r in mine if r["direct"]["estimated"]]
        ax.loglog([r["steps"] for r in done], [r["direct"]["wall_s"] for r in done], "s--", color=f"C{c}",
                  label=f"direct, n = {n}")
        if est:
            last = done[-1:] + est
            ax.loglog([r["steps"] for r in last], [r["direct"]["wall_s"] for r in last], ":", color=f"C{c}")
            ax.loglog([r["steps"] for r in est], [r["direct"]["wall_s"] for r in est], "s", mfc="none",
                      color=f"C{c}")
    N = np.array(result["settings"]["steps"], float)
    t_ref = min(r["partitioned"]["wall_s"] for r in runs)
    ax.loglog(N, t_ref * (N / N[0]), "k-", lw=0.6, alpha=0.5, label="slope 1")
    ax.loglog(N, t_ref * (N / N[0]) ** 2, "k-.", lw=0.6, alpha=0.5, label="slope 2")
    ax.set_xticks(N, [f"{x:.0f}" for x in N])
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xlabel("steps N")
    ax.set_ylabel("wall time per run (s)")
    ax.set_title("history sum (Eq. 18): direct vs partitioned FFT\n(hollow squares: direct, estimated)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    log(f"wrote {path}")


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True, help="folder for history_convolution.json and .png")
    p.add_argument("--quick", action="store_true", help=f"N in {QUICK_STEPS} (a check that it works)")
    p.add_argument("--direct-budget", type=float, help="skip direct runs estimated longer than this, s "
                   "(default 60, quick 5)")
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    steps = QUICK_STEPS if args.quick else STEPS
    budget = args.direct_budget if args.direct_budget is not None else (5.0 if args.quick else 60.0)
    started = time.perf_counter()
    result = {"benchmark": "history_convolution", "units": "SI (times in s, sizes in bytes)",
              "description": "one run = setup + N x (push, history) as in the integrator; random kernels",
              "settings": {"sizes": list(SIZES), "steps": list(steps), "direct_budget_s": budget,
                           "block": 16, "quick": args.quick, "repeat_runs_below_s": REPEAT_BELOW_S,
                           "max_relative_difference": "max |partitioned - direct| / max |direct| over all "
                                                      "outputs of the checked steps"},
              "machine": machine()}
    result.update(benchmark(SIZES, steps, budget))
    result["benchmark_wall_s"] = time.perf_counter() - started
    result["load_average_at_end"] = list(os.getloadavg())
    write_json(out / "history_convolution.json", result)
    figure(result, out / "history_convolution.png")
    return result


if __name__ == "__main__":
    main()
