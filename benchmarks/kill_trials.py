#!/usr/bin/env python3
"""Killed and terminated commands leave no corrupt file and no orphaned temporary file.

    benchmarks/kill_trials.py --out DIR [--trials 20]

For `fibs irf` (a small coupler) and `fibs run` (a rigid slider-crank scene of a few seconds,
result flushed every FIBS_FLUSH_EVERY_S = 1 s): TRIALS SIGKILLs and TRIALS SIGTERMs at random
times. After each, the target file is absent or valid (a body file that reads; a result file
that opens, marked incomplete unless the run finished, with exactly its `steps` + 1 rows), and
after the next command on the same target no `.partial` file is left. Also the cost of the
flushes: `fibs run paper-beam --method ffr` with a flush every 0.5 s against none, scaled to the
default period of 10 s. Writes DIR/kill_trials.json.
"""
import argparse
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import ROOT, log, machine, write_json  # noqa: E402

sys.path.insert(0, str(ROOT / "tests"))
from signal_trials import fibs, target_state  # noqa: E402
from test_cli_checks import RIGID as SCENE  # noqa: E402


def trial(kind, signum, folder: Path, delay: float, env) -> dict:
    target = folder / ("body.h5" if kind == "irf" else "r.h5")
    scene = folder / "scene.toml"
    scene.write_text(SCENE.format(duration=3.0))
    command = {"irf": ["irf", "paper-coupler", "--elements", "20", "--duration", "0.8", "--out", str(target)],
               "run": ["run", str(scene), "--out", str(target)]}[kind]
    child = subprocess.Popen(fibs() + command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)
    time.sleep(delay)
    child.send_signal(signum)
    _, err = child.communicate(timeout=120)
    state = target_state(target, kind)
    # the next command on the same target (short) must leave no temporary file behind
    again = {"irf": command[:5] + ["0.01", "--out", str(target)], "run": command}[kind]
    scene.write_text(SCENE.format(duration=0.01))
    subprocess.run(fibs() + again, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, timeout=300)
    left = sorted(p.name for p in folder.glob(".*partial*"))
    return {"kind": kind, "signal": signal.Signals(signum).name, "delay_s": delay, "exit": child.returncode,
            "state": state, "partials_after_next": left, "last_line": (err.strip().splitlines() or [""])[-1][:200]}


def flush_cost(env) -> dict:
    def timed(period):
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            subprocess.run(fibs() + ["run", "paper-beam", "--method", "ffr", "--out", f"{d}/r.h5"], check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                           env=dict(env, FIBS_FLUSH_EVERY_S=str(period)))
            return time.perf_counter() - t0

    base, flushed = min(timed(1e9) for _ in range(2)), min(timed(0.5) for _ in range(2))
    flushes = base / 0.5
    per_flush = max(flushed - base, 0.0) / flushes
    return {"run_s": base, "run_with_flush_every_0.5s": flushed, "per_flush_s": per_flush,
            "overhead_at_10s": per_flush / 10.0}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True)
    p.add_argument("--trials", type=int, default=20)
    args = p.parse_args(argv)
    rng = random.Random(13)
    env = dict(os.environ, FIBS_FLUSH_EVERY_S="1", MPLBACKEND="Agg")
    results = []
    windows = {"irf": (0.3, 3.3), "run": (1.0, 5.8)}  # s after start, within each command (3.4 s, 5.9 s here)
    for kind in ("irf", "run"):
        for signum in (signal.SIGKILL, signal.SIGTERM):
            for i in range(args.trials):
                with tempfile.TemporaryDirectory() as d:
                    r = trial(kind, signum, Path(d), rng.uniform(*windows[kind]), env)
                results.append(r)
                log(f"kill_trials {kind} {r['signal']} {i + 1}/{args.trials}: after {r['delay_s']:.2f} s -> exit "
                    f"{r['exit']}, {r['state']}, partials after next {r['partials_after_next']}")
    corrupt = [r for r in results if r["state"].startswith("CORRUPT")]
    orphans = [r for r in results if r["partials_after_next"]]
    summary = {"machine": machine(), "trials": results, "corrupt": len(corrupt), "orphaned_partials": len(orphans),
               "states": {s: sum(r["state"] == s for r in results) for s in ("absent", "complete", "incomplete")},
               "flush": flush_cost(dict(os.environ))}
    write_json(Path(args.out) / "kill_trials.json", summary)
    log(f"kill_trials: {len(results)} trials, {len(corrupt)} corrupt, {len(orphans)} orphaned; flush overhead at "
        f"10 s: {100 * summary['flush']['overhead_at_10s']:.3f} %")
    return 1 if corrupt or orphans else 0


if __name__ == "__main__":
    sys.exit(main())
