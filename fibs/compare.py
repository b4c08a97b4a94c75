"""Accuracy against wall time: every method of an example against the ``ffr`` reference.

Prints the paper's Table 1 (R^2 and RAAE of the tip's Y velocity and acceleration) with a
wall-time column and a sweep over the reduction's k, writes the JSON summary and figures.
"""
import json
import sys
import time
from pathlib import Path

import numpy as np

from fibs.cli import example_body
from fibs.examples import paper_beam
from stepper.metrics import r_squared, raae
from stepper.newmark import Newmark
from stepper.simulate import simulate

CONFIG_TIMES = tuple(np.round(np.arange(0.0, 0.81, 0.1), 10))


def _run(method, k, dt, duration, log):
    t0 = time.perf_counter()
    body = example_body("paper-beam", method, k, dt, duration)
    ex = paper_beam(body, method, dt, duration)
    out = simulate(ex.problem, Newmark(dt), ex.duration, ex.sensors, method,
                   configuration_times=CONFIG_TIMES, label=f"{method}{'' if k is None else f' k={k}'}")
    wall = time.perf_counter() - t0
    log(f"  {method:<12}{'' if k is None else f' k={k}':<6} {wall:7.2f} s")
    body.close()
    return out, wall


def _accuracy(ref, out):
    r, p = ref.recorder.point("tip"), out.recorder.point("tip")
    v, vh = r["velocity"][:, 1], p["velocity"][:, 1]
    a, ah = r["acceleration"][:, 1], p["acceleration"][:, 1]
    return {"r2_v": r_squared(v, vh), "raae_v": raae(v, vh), "r2_a": r_squared(a, ah), "raae_a": raae(a, ah)}


def physics_checks(out, dt) -> dict:
    """Momenta, energy and length of the beam after the pulse (ends at 0.02 s)."""
    a = out.recorder.arrays()
    after = a["time"] > 0.02 + 1e-12
    E, L = a["total"][after], a["angular"][after]
    ends = [c[[0, -1]] for c in out.recorder.configurations["beam"][1]]
    return {"linear_momentum_Ns": a["linear"][-1].tolist(),
            "angular_momentum_relative_change": float(np.ptp(L) / abs(L[0])),
            "energy_relative_drift": float(np.ptp(E) / E[0]),
            "end_to_end_m": [float(np.hypot(*(e[1] - e[0]))) for e in ends]}


def compare_paper_beam(json_path, plots, dt, duration, k, sweep, log=lambda m: print(m, file=sys.stderr)):
    log(f"paper-beam: dt = {dt:g} s over {duration:g} s")
    runs = {"ffr": _run("ffr", None, dt, duration, log), "ibs": _run("ibs", None, dt, duration, log),
            "linear": _run("linear", None, dt, duration, log)}
    for kk in sorted(set(sweep) | {k}):
        runs[f"ibs-reduced/k={kk}"] = _run("ibs-reduced", kk, dt, duration, log)
    ref = runs["ffr"][0]
    methods = {}
    for name, (out, wall) in runs.items():
        entry = {"wall_s": wall, "integration_s": out.stats["wall_s"],
                 "newton_iterations_per_step": out.stats["mean_iterations"]}
        if name != "ffr":
            entry.update(_accuracy(ref, out))
        if name.startswith("ibs-reduced"):
            entry["k"] = int(name.split("=")[1])
        methods[name] = entry
    methods["ibs-reduced"] = dict(methods[f"ibs-reduced/k={k}"])
    summary = {"example": "paper-beam", "dt": dt, "duration": duration, "reference": "ffr", "units": "SI",
               "methods": methods,
               "physics": {m: physics_checks(runs[m][0], dt) for m in ("ffr", "ibs", "linear")}}
    json_path = Path(json_path)
    json_path.parent.mkdir(parents=True, exist_ok=True)
    json_path.write_text(json.dumps(summary, indent=2))
    table = table_text(methods, k)
    print(table)
    plots = Path(plots)
    plots.mkdir(parents=True, exist_ok=True)
    (plots / "table1.txt").write_text(table + "\n")
    figures(runs, methods, k, plots)
    log(f"wrote {json_path} and figures in {plots}")
    return summary


def table_text(methods, k) -> str:
    rows = ["Table 1 (tip Y velocity V and acceleration A against ffr, same dt)",
            f"{'method':<20}{'R2 V':>12}{'RAAE V':>11}{'R2 A':>12}{'RAAE A':>11}{'wall s':>9}"]
    order = ["ffr", "ibs", f"ibs-reduced/k={k}"] + sorted(
        (n for n in methods if n.startswith("ibs-reduced/") and n != f"ibs-reduced/k={k}"),
        key=lambda n: methods[n]["k"]) + ["linear"]
    for name in order:
        m = methods[name]
        if name == "ffr":
            rows.append(f"{name + ' (reference)':<20}{'':>12}{'':>11}{'':>12}{'':>11}{m['wall_s']:9.2f}")
            continue
        rows.append(f"{name:<20}{m['r2_v']:12.7f}{m['raae_v']:11.3e}{m['r2_a']:12.7f}{m['raae_a']:11.3e}"
                    f"{m['wall_s']:9.2f}")
    return "\n".join(rows)


def figures(runs, methods, k, plots: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    # Fig. 3 and 4: configurations over 0-0.8 s, linear vs floating frame
    fig, axes = plt.subplots(1, 2, figsize=(11, 5), sharex=True, sharey=True)
    for ax, name, title in zip(axes, ("linear", "ffr"), ("linear FE model (Eq. 28, paper Fig. 3)",
                                                         "floating frame (Eq. 15, paper Fig. 4)")):
        times, shapes = runs[name][0].recorder.configurations["beam"]
        for t, xy in zip(times, shapes):
            ax.plot(xy[:, 0], xy[:, 1], "-", lw=1.5, color=plt.cm.viridis(t / max(times[-1], 1e-9)))
            ax.annotate(f"{t:.1f} s", xy[-1], fontsize=7)
        ax.set_title(title)
        ax.set_xlabel("X (m)")
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("Y (m)")
    fig.tight_layout()
    fig.savefig(plots / "fig3_fig4_configurations.png", dpi=120)
    plt.close(fig)

    shown = [("ffr", "FEM (ffr)", "k-"), ("ibs", "floating IBS", "C1--"), (f"ibs-reduced/k={k}", f"reduced floating IBS, k = {k}", "C2:")]
    t = runs["ffr"][0].recorder.arrays()["time"]
    fig, axes = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    for name, label, style in shown:
        tip = runs[name][0].recorder.point("tip")
        axes[0].plot(t, tip["velocity"][:, 1], style, lw=1, label=label)
        axes[1].plot(t, tip["acceleration"][:, 1], style, lw=1, label=label)
    axes[0].set_ylabel("tip velocity Y (m/s)")
    axes[1].set_ylabel("tip acceleration Y (m/s²)")
    axes[1].set_xlabel("time (s)")
    axes[0].legend()
    axes[0].set_title("paper Fig. 6")
    fig.tight_layout()
    fig.savefig(plots / "fig6_tip_histories.png", dpi=120)
    plt.close(fig)

    fig, axes = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    dt = t[1] - t[0]
    for name, label, style in shown:
        tip = runs[name][0].recorder.point("tip")
        for ax, key in zip(axes, ("velocity", "acceleration")):
            y = tip[key][:, 1]
            f = np.fft.rfftfreq(y.size, dt)
            ax.semilogy(f, np.abs(np.fft.rfft(y - y.mean())) * dt, style, lw=1, label=label)
    axes[0].set_ylabel("|V(f)| (m)")
    axes[1].set_ylabel("|A(f)| (m/s)")
    axes[1].set_xlabel("frequency (Hz)")
    axes[1].set_xlim(0, 500)
    axes[0].legend()
    axes[0].set_title("paper Fig. 7: tip spectra")
    fig.tight_layout()
    fig.savefig(plots / "fig7_tip_spectra.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 5))
    for key, marker, label in (("r2_v", "o", "velocity"), ("r2_a", "s", "acceleration")):
        for name, m in methods.items():
            if key not in m or name == "ibs-reduced":
                continue
            err = max(1 - m[key], 1e-16)
            ax.loglog(m["wall_s"], err, marker, color="C0" if key == "r2_v" else "C3")
            ax.annotate(name.replace("ibs-reduced/", ""), (m["wall_s"], err), fontsize=7)
        ax.plot([], [], marker, color="C0" if key == "r2_v" else "C3", label=f"1 - R² ({label})")
    ax.set_xlabel("wall time (s)")
    ax.set_ylabel("1 - R² against ffr")
    ax.set_title("accuracy against wall time (paper beam)")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    fig.tight_layout()
    fig.savefig(plots / "accuracy_vs_wall_time.png", dpi=120)
    plt.close(fig)
