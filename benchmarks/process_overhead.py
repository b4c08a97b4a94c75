#!/usr/bin/env python3
"""What a command costs as a whole process (issue 25 items 7 and 8), on this checkout.

    benchmarks/process_overhead.py --out DIR [--runs 3] [--cold] [--compile]

- ``python -c pass``: the interpreter's own start, for reference;
- ``fibs --help``;
- ``fibs run paper-beam --method ibs-reduced --out r.h5`` warm (body file cached, kernels
  compiled): the process's wall time, and from its start the first call of the step loop and
  the end of ``main`` (the result file closed); medians of ``--runs``;
- ``--cold``: the same run with an empty body-file cache (FIBS_CACHE), the kernels as
  ``make setup`` leaves them: the body file is generated;
- ``--compile``: ``python -m fibs.warm_up`` (what ``make setup`` runs) on an empty numba cache:
  wall and CPU time, and the specialisations it caches (one file each).

Writes DIR/process_overhead.json. The machine's load goes into the wall times: the load
average is recorded beside them.
"""
import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import ROOT, log, machine, write_json  # noqa: E402

MARKED = """
import json, sys, time
import stepper.solve.integrator as integrator
advance, marks = integrator.advance, {}
def first_call(*args):
    marks.setdefault("first_step", time.time())
    return advance(*args)
integrator.advance = first_call
from fibs.cli import main
sys.argv = ["fibs"] + sys.argv[1:]
try:
    main()
finally:
    marks["closed"] = time.time()
    print("marks " + json.dumps(marks), file=sys.stderr)
"""  # the step loop's first call and main's end, in the child's clock (the same as ours)


def timed(cmd, env) -> dict:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.time()
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=ROOT)
    wall = time.time() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{proc.stderr[-2000:]}")
    out = {"wall_s": wall, "cpu_s": after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime}
    for line in proc.stderr.splitlines():
        if line.startswith("marks "):
            out.update({f"{k}_s": v - t0 for k, v in json.loads(line[6:]).items()})
    return out


def medians(runs) -> dict:
    return {key: statistics.median(r[key] for r in runs) for key in runs[0]} | {"runs": runs}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True, help="folder for process_overhead.json")
    p.add_argument("--runs", type=int, default=3, help="runs of each warm command (medians)")
    p.add_argument("--cold", action="store_true", help="also the run with the body file generated")
    p.add_argument("--compile", action="store_true", help="also fibs.warm_up on an empty numba cache")
    args = p.parse_args(argv)
    env = dict(os.environ)
    result_file = Path(tempfile.mkdtemp()) / "r.h5"
    run = [sys.executable, "-c", MARKED, "run", "paper-beam", "--method", "ibs-reduced", "--out", str(result_file)]
    timed(run, env)  # the body file cached, the kernels compiled (as after `make setup`)
    results = {}
    for name, cmd in (("python -c pass", [sys.executable, "-c", "pass"]),
                      ("fibs --help", [sys.executable, "-m", "fibs.cli", "--help"]),
                      ("fibs run paper-beam --method ibs-reduced, warm", run)):
        results[name] = medians([timed(cmd, env) for _ in range(args.runs)])
        log(f"process_overhead: {name}: " + ", ".join(f"{k} {v:.2f} s" for k, v in results[name].items()
                                                        if k != "runs"))
    if args.cold:
        with tempfile.TemporaryDirectory() as cache:
            results["fibs run paper-beam --method ibs-reduced, body file generated"] = timed(
                run, dict(env, FIBS_CACHE=cache))
    if args.compile:
        with tempfile.TemporaryDirectory() as cache:
            r = timed([sys.executable, "-m", "fibs.warm_up"], dict(env, NUMBA_CACHE_DIR=cache))
            r["specialisations"] = sum(1 for _ in Path(cache).rglob("*.nbc"))
            results["fibs.warm_up, empty numba cache"] = r
    for name in list(results)[3:]:
        log(f"process_overhead: {name}: " + ", ".join(f"{k} {v:.2f}" for k, v in results[name].items()))
    return write_json(Path(args.out) / "process_overhead.json", {"machine": machine(), "results": results})


if __name__ == "__main__":
    main()
