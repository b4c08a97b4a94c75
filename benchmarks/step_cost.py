#!/usr/bin/env python3
"""What a time step costs: every method and reduction size on both paper examples.

    benchmarks/step_cost.py --out DIR [--quick]

Each run is a fresh process (so its peak RSS is its own): the paper beam (0.8 s, 8000
steps) and the slider-crank (0.5 s, 5000 steps) at dt = 1e-4 s, methods linear / ffr / ibs
and ibs-reduced with k = 3, 5, 8, 12, 16, the IBS ones with their default history (auto: the
computed IRFs' exact realization) and (method/partitioned) with the partitioned FFT history
of the stored IRFs. "cold" is the first
process on an empty numba cache, "warm" the median of three runs of the same again; "python"
runs the same kernels uncompiled (FIBS_NO_JIT=1), over a tenth of the duration, for the ratio
per step. Body files
come from the cache (generated first, not timed). On a shared machine the wall times carry the
other processes' load: ``run_cpu_s`` (this process's CPU time over the run, all its threads)
is the steadier measure of the work. Each process first runs one step, timed apart as
``first_call_s``: the kernels' compilation (cold) or their loading from the cache (warm), paid
once per process; the timed run follows. Also: the paper beam's `ibs` over 1.6 s
against 0.8 s, three runs each (the realization's history sum is O(N), the FFT's O(N log N)).
Geometric stiffening by load cases (issue 22): the paper beam's `ibs-reduced` at k = 8 with the
effect (``+stiffening``) against the same without it, the ratio of their warm step times and CPU
times (target: at most 1.3).

SP1, the paper beam in space (data/scenes/spatial-paper-beam.toml, issue 23): its ibs-reduced at
k = 5 (14 elastic coordinates), 8000 steps, target at most 0.2 s warm.

Writes DIR/step_cost.json and DIR/step_cost.png (wall time against unknowns per body).
"""
import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import ROOT, child_json, log, machine, save_figure, write_json  # noqa: E402
from irf_gen.stages import peak_rss_bytes  # noqa: E402  (VmHWM: not carried over from the parent across exec)

KS = (3, 5, 8, 12, 16)
WARM_RUNS = 3  # warm processes per configuration; the median is reported
EXAMPLES = {"paper-beam": ("linear", "ffr", "ibs", "ibs/partitioned", "ibs-reduced", "ibs-reduced/partitioned",
                          "ibs-reduced+stiffening"),
            "paper-slider-crank": ("ffr", "ibs", "ibs/partitioned", "ibs-reduced", "ibs-reduced/partitioned")}
# scenes timed beside the examples: SP1, the paper beam in space (issue 23, acceptance 8: ibs-reduced
# with at most 20 elastic coordinates, 8000 steps, at most 0.2 s warm); k = 5 stations give 14
SCENES = {"spatial-paper-beam": ROOT / "data" / "scenes" / "spatial-paper-beam.toml"}
EXAMPLES["spatial-paper-beam"] = ("ibs-reduced",)
SCENE_KS = (5,)
TARGETS = {"paper-beam": {"linear": 0.25, "ffr": 1.0, "ibs-reduced k=5": 0.15},
           "paper-slider-crank": {"ffr": 1.0, "ibs-reduced k=5": 0.25},
           "spatial-paper-beam": {"ibs-reduced k=5": 0.2}}
STIFFENING_K, STIFFENING_RATIO = 8, 1.3  # the effect's cost target: at most 1.3x the run without it


def child(example, method, k, duration, fraction=1.0):
    """One timed run in this process, over ``fraction`` of the body file's ``duration``; prints
    its JSON. ``method``: a fibs method (its default history), or method/history."""
    if example in SCENES:
        return scene_child(example, method, k, duration, fraction)
    t0 = time.perf_counter()
    method, history, stiffening = split(method)
    options = {"stiffening": True} if stiffening else {}
    from fibs.body_sources import example_body
    from fibs.examples import EXAMPLES as SPECS
    from stepper.solve.newmark import Newmark
    from stepper.simulate import simulate

    spec = SPECS[example]
    body = example_body(spec.body, method, k, spec.dt, duration, history=history)
    t1 = time.perf_counter()  # one step first: the kernels' compilation (cold) or loading from the cache (warm)
    simulate(spec.build(body, method, spec.dt, spec.dt, history=history, **options).problem, Newmark(spec.dt), spec.dt,
             show_progress=False)
    first_call = time.perf_counter() - t1
    ex = spec.build(body, method, spec.dt, duration * fraction, history=history, **options)
    t1, c1 = time.perf_counter(), time.process_time()
    out = simulate(ex.problem, Newmark(spec.dt), duration * fraction, ex.sensors, method, show_progress=False)
    t2, c2 = time.perf_counter(), time.process_time()
    unknowns = {b.name: b.n for b in ex.problem.bodies}
    print(json.dumps({"setup_s": t1 - t0 - first_call, "first_call_s": first_call, "steps_s": out.stats["wall_s"], "run_s": t2 - t1, "total_s": t2 - t0,
                      "run_cpu_s": c2 - c1,
                      "steps": out.stats["steps"], "mean_iterations": out.stats["mean_iterations"],
                      "us_per_step": 1e6 * out.stats["wall_s"] / out.stats["steps"],
                      "peak_rss_bytes": peak_rss_bytes(),
                      "unknowns_per_body": unknowns}))


def scene_problem(example, method, k, duration):
    """A scene's Problem and sensors for ``method`` (with its /history), k stations, ``duration`` (s)."""
    from fibs.body_sources import scene_generator
    from stepper.scene.parse import build, load_scene

    method, history, _ = split(method)
    scene = load_scene(SCENES[example], scene_generator, {"method": method, "reduce": k, "duration": duration,
                                                          **({} if history == "auto" else {"history": history})})
    return scene, *build(scene)


def scene_child(example, method, k, duration, fraction):
    """child() for a scene: one step first (compiling or loading the kernels), then the timed run."""
    from stepper.simulate import simulate

    t0 = time.perf_counter()
    scene, problem, sensors = scene_problem(example, method, k, scene_dt(example))
    t1 = time.perf_counter()
    simulate(problem, scene.newmark, scene.solver["duration"], sensors, show_progress=False)
    first_call = time.perf_counter() - t1
    scene, problem, sensors = scene_problem(example, method, k, duration * fraction)
    t2, c2 = time.perf_counter(), time.process_time()
    out = simulate(problem, scene.newmark, scene.solver["duration"], sensors, method, show_progress=False)
    t3, c3 = time.perf_counter(), time.process_time()
    print(json.dumps({"setup_s": t2 - t0 - first_call, "first_call_s": first_call, "steps_s": out.stats["wall_s"],
                      "run_s": t3 - t2, "total_s": t3 - t0, "run_cpu_s": c3 - c2, "steps": out.stats["steps"],
                      "mean_iterations": out.stats["mean_iterations"],
                      "us_per_step": 1e6 * out.stats["wall_s"] / out.stats["steps"], "peak_rss_bytes": peak_rss_bytes(),
                      "unknowns_per_body": {b.name: b.n for b in problem.bodies}}))


def scene_dt(example):
    import tomllib

    return tomllib.loads(SCENES[example].read_text())["solver"]["dt"]


def scene_duration(example):
    import tomllib

    return tomllib.loads(SCENES[example].read_text())["solver"]["duration"]


def split(method):
    """(fibs method, history, geometric stiffening) of a configuration's name, e.g. ibs/partitioned,
    ibs-reduced+stiffening."""
    method, stiffening = (method[:-len("+stiffening")], True) if method.endswith("+stiffening") else (method, False)
    method, _, history = method.partition("/")
    return method, history or "auto", stiffening


def run_child(example, method, k, duration, env, fraction=1.0):
    return child_json([sys.executable, __file__, "--child", example, method, str(k or 0), str(duration), str(fraction)],
                      env)


def configurations(quick):
    for example, methods in EXAMPLES.items():
        for method in methods:
            stiffened = split(method)[2]
            ks = SCENE_KS if example in SCENES else KS
            for k in ((STIFFENING_K,) if stiffened else ks if split(method)[0] == "ibs-reduced" else (None,)):
                if quick and k not in (None, 5) and not (k == STIFFENING_K and method.startswith("ibs-reduced")
                                                        and split(method)[1] == "auto"):
                    continue
                yield example, method, k


def stiffening_ratio(results) -> dict:
    """The paper beam's ibs-reduced at k = STIFFENING_K with geometric stiffening over without:
    warm step time and CPU time (medians of their runs in this one benchmark run)."""
    warm = {r["method"]: r["warm"] for r in results if r["example"] == "paper-beam" and r["k"] == STIFFENING_K}
    if not {"ibs-reduced+stiffening", "ibs-reduced"} <= set(warm):
        return {}
    on, off = warm["ibs-reduced+stiffening"], warm["ibs-reduced"]
    out = {"k": STIFFENING_K, "target": STIFFENING_RATIO, "ratio": on["steps_s"] / off["steps_s"],
           "cpu_ratio": on["run_cpu_s"] / off["run_cpu_s"],
           "iterations": [on["mean_iterations"], off["mean_iterations"]]}
    log(f"step_cost: geometric stiffening, paper beam ibs-reduced k={STIFFENING_K}: {out['ratio']:.3f}x the steps' "
        f"wall time without it (cpu {out['cpu_ratio']:.3f}x, target <= {STIFFENING_RATIO}); Newton iterations "
        f"{on['mean_iterations']:.2f} against {off['mean_iterations']:.2f}")
    return out


def label(method, k):
    return method if k is None else f"{method} k={k}"


def figure(results, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(EXAMPLES), figsize=(5.5 * len(EXAMPLES), 4.2))
    for ax, example in zip(axes, EXAMPLES):
        rows = [r for r in results if r["example"] == example]
        for method in EXAMPLES[example]:
            pts = sorted((max(r["warm"]["unknowns_per_body"].values()), r["warm"]["steps_s"], r["k"])
                         for r in rows if r["method"] == method)
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-" if len(pts) > 1 else "o", label=method)
            for n, t, k in pts:
                if k:
                    ax.annotate(f"k={k}", (n, t), textcoords="offset points", xytext=(3, 3), fontsize=7)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("unknowns of the flexible body")
        ax.set_ylabel("wall time of the steps, warm (s)")
        ax.set_title(example)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    save_figure(fig, path)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", help="folder for step_cost.json and step_cost.png (required)")
    p.add_argument("--quick", action="store_true", help="k = 5 only (and k = 8 with and without geometric "
                   "stiffening), no 1.6 s run")
    p.add_argument("--child", nargs=5, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.child:
        example, method, k, duration, fraction = args.child
        return child(example, method, int(k) or None, float(duration), float(fraction))
    if not args.out:
        p.error("--out is required")
    out = Path(args.out)
    from fibs.body_sources import example_body
    from fibs.examples import EXAMPLES as SPECS

    configs = list(configurations(args.quick))
    log("step_cost: body files (generated once, cached) ...")
    for example, method, k in configs:
        if example in SCENES:
            scene_problem(example, method, k, scene_duration(example))
            continue
        spec = SPECS[example]
        example_body(spec.body, split(method)[0], k, spec.dt, spec.duration, history=split(method)[1]).close()
    results = []
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, MPLBACKEND="Agg")
        for i, (example, method, k) in enumerate(configs, 1):
            duration = scene_duration(example) if example in SCENES else SPECS[example].duration
            r = {"example": example, "method": method, "k": k}
            for mode, mode_env in (("cold", env), ("warm", env), ("python", dict(env, FIBS_NO_JIT="1"))):
                if mode == "python" and k not in (None, 5):
                    continue
                # uncompiled, a tenth of the run gives its cost per step (the kernels' loops are slow in Python)
                r[mode] = run_child(example, method, k, duration, mode_env, 0.1 if mode == "python" else 1.0)
            repeats = [r["warm"]] + [run_child(example, method, k, duration, env) for _ in range(WARM_RUNS - 1)]
            r["warm"] = sorted(repeats, key=lambda w: w["steps_s"])[WARM_RUNS // 2]  # the median run
            r["warm_steps_s"] = [w["steps_s"] for w in repeats]
            w = r["warm"]
            log(f"step_cost [{i}/{len(configs)}] {example} {label(method, k)}: warm {w['steps_s']:.3f} s "
                f"({w['us_per_step']:.0f} us/step, cpu {w['run_cpu_s']:.3f} s, {w['mean_iterations']:.2f} it/step), "
                f"first call {w['first_call_s']:.2f} s (cold, compiling: {r['cold']['first_call_s']:.1f} s), peak {w['peak_rss_bytes'] / 1e6:.0f} MB"
                + (f", python {r['python']['us_per_step']:.0f} us/step" if "python" in r else ""))
            results.append(r)
        doubling = {}
        if not args.quick:
            example_body("paper-beam", "ibs", None, 1e-4, 1.6, history="partitioned").close()
            for method in ("ibs", "ibs/partitioned"):  # the realization (O(N)) and the FFT history (O(N log N))
                log(f"step_cost: paper beam {method} over 1.6 s (twice the duration), {WARM_RUNS} runs ...")
                runs = [run_child("paper-beam", method, None, 1.6, env) for _ in range(WARM_RUNS)]
                long = sorted(runs, key=lambda w: w["steps_s"])[WARM_RUNS // 2]
                short = next(r["warm"] for r in results if r["example"] == "paper-beam" and r["method"] == method)
                doubling[method] = {"0.8 s": short, "1.6 s": long, "1.6 s steps_s": [w["steps_s"] for w in runs],
                                    "ratio": long["steps_s"] / short["steps_s"],
                                    "cpu_ratio": long["run_cpu_s"] / short["run_cpu_s"]}
                log(f"step_cost: {method} 1.6 s / 0.8 s = {doubling[method]['ratio']:.2f} (medians of {WARM_RUNS}; "
                    f"cpu {doubling[method]['cpu_ratio']:.2f})")
    stiffening = stiffening_ratio(results)
    summary = {"machine": machine(), "dt_s": 1e-4, "results": results, "doubling": doubling,
               "targets_s": TARGETS, "stiffening": stiffening}
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "step_cost.json", summary)
    figure(results, out / "step_cost.png")
    return summary


if __name__ == "__main__":
    main()
