#!/usr/bin/env python3
"""benchmarks/step_cost.py's cases, warm, for this checkout and another one in one run: the
ratio of their step times, measured side by side on the same (possibly loaded) machine.

    benchmarks/step_cost_against.py OTHER --out DIR [--quick] [--runs 3] [--only TEXT] [--skip TEXT]
        [--other-env NAME=VALUE ...] [--loop REPEATS]

OTHER: another checkout (e.g. `git worktree add /tmp/before <commit>`); each checkout's
processes run its own code and numba cache, the other's with ``--other-env`` set (the plain
reference counts of before issue 25: FIBS_PLAIN_REFCOUNTS=1). Per case one untimed run each
(compiling or loading), then ``--runs`` runs each, alternating which goes first, and two more
where a run takes under 2 s; the medians of the steps' wall time (``steps_s``) and CPU time
(``run_cpu_s``) and the ratios this / other, with the ratio of the smallest CPU times (the least
disturbed runs). Writes DIR/step_cost_against.json and prints a Markdown table.

``--loop REPEATS``: the step loop's own CPU time instead (the thread's CPU time inside
stepper.solve.integrator.advance, which a busy machine disturbs least): ``--runs`` processes of
each version, alternating, each running the case REPEATS times after one untimed run, by this
file's own child for both versions; the smallest time of each version and the ratios this / other
of the smallest and of the processes' medians. Examples only (a scene is left out).
"""
import argparse
import json
import os
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import step_cost  # noqa: E402
from _common import ROOT, child_json, log, machine, write_json  # noqa: E402

DURATIONS = {"paper-beam": 0.8, "paper-slider-crank": 0.5}  # s: step_cost's (its examples' defaults)


def duration(example) -> float:
    """s: step_cost's duration of an example, or of a scene its file's."""
    return DURATIONS[example] if example in DURATIONS else step_cost.scene_duration(example)


def run(tree: Path, env: dict, example, method, k) -> dict:
    return child_json([sys.executable, str(tree / "benchmarks" / "step_cost.py"), "--child", example, method,
                       str(k or 0), str(duration(example)), "1.0"], env, tree)


def loop_child(example, name, k, duration, repeats):
    """In this process (the checkout on PYTHONPATH): the case's step loop CPU time, ``repeats``
    runs after one untimed one; prints them as JSON."""
    import time
    import warnings

    import stepper.solve.integrator as integrator
    from fibs.body_sources import example_body
    from fibs.examples import EXAMPLES
    from stepper.simulate import simulate
    from stepper.solve.newmark import Newmark

    warnings.simplefilter("ignore")  # the effects' advice: not the point here
    method, history, stiffening = step_cost.split(name)
    spec, advance, spent = EXAMPLES[example], integrator.advance, [0.0]

    def timed(*args):
        c = time.thread_time()
        advance(*args)
        spent[0] += time.thread_time() - c

    integrator.advance = timed
    body = example_body(spec.body, method, k, spec.dt, duration, history=history)
    times = []
    for _ in range(repeats + 1):
        spent[0] = 0.0
        options = {"stiffening": True} if stiffening else {}
        ex = spec.build(body, method, spec.dt, duration, history=history, **options)
        simulate(ex.problem, Newmark(spec.dt), duration, ex.sensors, method, show_progress=False)
        times.append(spent[0])
    print(json.dumps({"loop_cpu_s": times[1:]}))


def run_loop(tree: Path, env: dict, example, method, k, repeats) -> list:
    return child_json([sys.executable, __file__, "--loop-child", example, method, str(k or 0), str(duration(example)),
                       str(repeats)], env, tree)["loop_cpu_s"]


def compare_loops(trees, example, method, k, runs, repeats) -> dict:
    """--loop: per version the smallest loop CPU time of each of ``runs`` processes, alternating."""
    smallest = {"this": [], "other": []}
    for i in range(runs):
        for version in ("other", "this") if i % 2 == 0 else ("this", "other"):
            smallest[version].append(min(run_loop(*trees[version], example, method, k, repeats)))
    least = {v: min(t) for v, t in smallest.items()}
    median = {v: statistics.median(t) for v, t in smallest.items()}
    return {"example": example, "method": method, "k": k, "loop_cpu_s": least, "ratio": least["this"] / least["other"],
            "median_ratio": median["this"] / median["other"], "load_average": os.getloadavg()[0],
            "smallest_per_process": smallest}


def main(argv=None):
    if argv is None and sys.argv[1:2] == ["--loop-child"]:
        example, method, k, seconds, repeats = sys.argv[2:7]
        return loop_child(example, method, int(k) or None, float(seconds), int(repeats))
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("other", type=Path, help="the other checkout")
    p.add_argument("--out", required=True, help="folder for step_cost_against.json")
    p.add_argument("--quick", action="store_true", help="step_cost's --quick cases")
    p.add_argument("--runs", type=int, default=3)
    p.add_argument("--only", default="", help="cases whose 'example method k' contains this")
    p.add_argument("--skip", default="", help="cases whose 'example method k' contains this are left out")
    p.add_argument("--other-env", action="append", default=[], help="NAME=VALUE for the other's processes")
    p.add_argument("--loop", type=int, default=0, metavar="REPEATS",
                   help="the step loop's CPU time, REPEATS runs in each of --runs processes")
    args = p.parse_args(argv)
    base = {key: value for key, value in os.environ.items() if key not in ("NUMBA_CACHE_DIR", "PYTHONPATH")}
    trees = {"this": (ROOT, dict(base, PYTHONPATH=str(ROOT))),
             "other": (args.other.resolve(), dict(base, PYTHONPATH=str(args.other.resolve()),
                                                  **dict(e.split("=", 1) for e in args.other_env)))}
    rows = []
    if args.loop:
        print("| example | case | other (s) | this (s) | this/other smallest | medians | load |\n"
              "|---|---|---:|---:|---:|---:|---:|")
    else:
        print("| example | case | other (s) | this (s) | this/other wall | CPU | smallest CPU |\n"
              "|---|---|---:|---:|---:|---:|---:|")
    for example, method, k in step_cost.configurations(args.quick):
        name = f"{example} {method} {k}"
        if args.only not in name or (args.skip and args.skip in name):
            continue
        if example in step_cost.SCENES and not (args.other / step_cost.SCENES[example].relative_to(ROOT)).is_file():
            log(f"step_cost_against: {name} left out, {args.other} has no {step_cost.SCENES[example].name}")
            continue
        if args.loop:
            if example in step_cost.SCENES:
                log(f"step_cost_against: {name} left out (--loop: examples only)")
                continue
            row = compare_loops(trees, example, method, k, args.runs, args.loop)
            rows.append(row)
            print(f"| {example} | {step_cost.label(method, k)} | {row['loop_cpu_s']['other']:.4f} | "
                  f"{row['loop_cpu_s']['this']:.4f} | {row['ratio']:.3f} | {row['median_ratio']:.3f} | "
                  f"{row['load_average']:.1f} |", flush=True)
            continue
        runs = {"this": [], "other": []}
        for version, (tree, env) in trees.items():
            run(tree, env, example, method, k)
        for i in range(args.runs + 2):
            if i >= args.runs and runs["other"][0]["steps_s"] > 2.0:
                break
            for version in ("other", "this") if i % 2 == 0 else ("this", "other"):
                runs[version].append(run(*trees[version], example, method, k))
        wall = {v: statistics.median(r["steps_s"] for r in rs) for v, rs in runs.items()}
        cpu = {v: statistics.median(r["run_cpu_s"] for r in rs) for v, rs in runs.items()}
        least = {v: min(r["run_cpu_s"] for r in rs) for v, rs in runs.items()}
        row = {"example": example, "method": method, "k": k, "steps_s": wall, "run_cpu_s": cpu,
               "ratio": wall["this"] / wall["other"], "cpu_ratio": cpu["this"] / cpu["other"],
               "smallest_cpu_ratio": least["this"] / least["other"], "load_average": os.getloadavg()[0],
               "runs": {v: [{key: r[key] for key in ("steps_s", "run_cpu_s")} for r in rs] for v, rs in runs.items()}}
        rows.append(row)
        print(f"| {example} | {step_cost.label(method, k)} | {wall['other']:.3f} | {wall['this']:.3f} | "
              f"{row['ratio']:.3f} | {row['cpu_ratio']:.3f} | {row['smallest_cpu_ratio']:.3f} |", flush=True)
    log(f"step_cost_against: {len(rows)} cases")
    return write_json(Path(args.out) / "step_cost_against.json", {"machine": machine(), "other": str(args.other),
                                                                   "rows": rows})


if __name__ == "__main__":
    main()
