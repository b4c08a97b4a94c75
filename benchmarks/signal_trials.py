#!/usr/bin/env python3
"""SIGINT and SIGTERM at fixed times into `fibs run`, `fibs irf` and `fibs info` (issue 26).

    benchmarks/signal_trials.py --out DIR [--trials 30] [--delays 0.1,0.5,1,2,3]

TRIALS times each (command, signal, delay): the command is started in a folder of its own
(with its own cache and log folder) and signalled DELAY s after its start. Every exit must be
130 (SIGINT) or 143 (SIGTERM) with its one line last on stderr, or 0 if the command had
finished; no traceback, no internal error, no log file, no temporary file left, and the
target absent or whole (tests/signal_trials.py says exactly what is checked). The commands:
a rigid scene of 30,000 steps, `fibs irf paper-coupler --elements 20`, `fibs info` of the
bundled body file. Writes DIR/signal_trials.json with every trial and the counts.
"""
import argparse
import signal
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import ROOT, log, machine, write_json  # noqa: E402

sys.path.insert(0, str(ROOT / "tests"))
import signal_trials  # noqa: E402


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True)
    p.add_argument("--trials", type=int, default=30)
    p.add_argument("--delays", default="0.1,0.5,1,2,3", help="s after the start, comma separated")
    args = p.parse_args(argv)
    delays = [float(d) for d in args.delays.split(",")]
    cases = [(c, s, d) for c in signal_trials.COMMANDS for s in (signal.SIGINT, signal.SIGTERM) for d in delays]
    results, started = [], time.perf_counter()
    for i in range(args.trials):  # each round through every case: the machine's load spreads over all
        for command, signum, delay in cases:
            with tempfile.TemporaryDirectory(prefix="fibs-signal-") as folder:
                r = signal_trials.trial(command, signum, delay, Path(folder))
            results.append(r)
            if r["problems"]:
                log(f"signal_trials {command} {r['signal']} {delay} s: FAILED {r['problems']}")
        log(f"signal_trials: round {i + 1}/{args.trials} done, {time.perf_counter() - started:.0f} s, "
            f"{sum(bool(r['problems']) for r in results)} failed so far")
    counts = Counter((r["command"], r["signal"], r["delay_s"], r["exit"], r["target"]) for r in results)
    table = [{"command": c, "signal": s, "delay_s": d, "exit": e, "target": t, "trials": n}
             for (c, s, d, e, t), n in sorted(counts.items())]
    failed = [r for r in results if r["problems"]]
    write_json(Path(args.out) / "signal_trials.json", {
        "machine": machine(), "trials": len(results), "failed": len(failed), "wall_s": round(time.perf_counter() -
                                                                                              started, 1),
        "counts": table, "failures": failed, "results": results})
    for row in table:
        log(f"  {row['command']:4} {row['signal']:7} {row['delay_s']:>4} s: exit {row['exit']:3}, target "
            f"{row['target']:10} x {row['trials']}")
    log(f"signal_trials: {len(results)} trials, {len(failed)} failed, {time.perf_counter() - started:.0f} s")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
