#!/usr/bin/env python3
"""Wall time of `fibs demo` (what `make demo` runs), cold and warm.

Cold: a fresh, empty FIBS_CACHE, so the time includes generating the body files (the full
IRFs of the paper beam and the reductions). Warm: the same command again on the filled
cache. The target is a cold run under 3 minutes.

    benchmarks/demo_timing.py --out DIR [--keep-cache]

writes DIR/demo_timing.json and the runs' output (DIR/demo_{cold,warm}.log); the demo's own
results go to a temporary folder, removed afterwards like the cache (unless --keep-cache).
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import log, machine, write_json  # noqa: E402

TARGET_COLD_S = 180.0


def fibs_command() -> list[str]:
    """The installed `fibs` script next to this interpreter, else the module."""
    script = Path(sys.executable).with_name("fibs")
    return [str(script)] if script.exists() else [sys.executable, "-m", "fibs.cli"]


def folder_bytes(folder: Path) -> int:
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())


def timed_demo(label: str, out: Path, cache: Path, log_path: Path) -> dict:
    cmd = fibs_command() + ["demo", "--out", str(out)]
    env = dict(os.environ, FIBS_CACHE=str(cache), MPLBACKEND="Agg")
    log(f"demo_timing: {label}: {' '.join(cmd)} (FIBS_CACHE={cache}; output in {log_path}) ...")
    t0 = time.perf_counter()
    with open(log_path, "w") as f:
        proc = subprocess.run(cmd, env=env, stdout=f, stderr=subprocess.STDOUT)
    wall = time.perf_counter() - t0
    log(f"demo_timing: {label}: {wall:.1f} s, exit status {proc.returncode}")
    return {"wall_s": wall, "returncode": proc.returncode, "command": cmd, "log": log_path.name,
            "cache_bytes_after": folder_bytes(cache), "method_wall_s": method_times(out)}


def method_times(out: Path) -> dict:
    """Per-example, per-method wall times (s) from the demo's summary.json files, where given."""
    times = {}
    for path in sorted(out.glob("*/summary.json")):
        try:
            methods = json.loads(path.read_text()).get("methods", {})
        except (OSError, ValueError):
            continue
        times[path.parent.name] = {m: v["wall_s"] for m, v in methods.items() if isinstance(v, dict) and "wall_s" in v}
    return times


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True, help="folder for demo_timing.json and the logs")
    p.add_argument("--keep-cache", action="store_true", help="keep the cache (in DIR/demo-cache)")
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix="fibs-demo-timing-"))
    cache = out / "demo-cache" if args.keep_cache else tmp / "cache"
    if cache.exists():
        shutil.rmtree(cache)  # cold means empty
    cache.mkdir(parents=True)
    try:
        cold = timed_demo("cold", tmp / "cold", cache, out / "demo_cold.log")
        warm = timed_demo("warm", tmp / "warm", cache, out / "demo_warm.log")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    result = {"benchmark": "demo_timing", "units": "SI (times in s, sizes in bytes)", "machine": machine(),
              "cold": cold, "warm": warm, "target_cold_s": TARGET_COLD_S,
              "cold_meets_target": cold["returncode"] == 0 and cold["wall_s"] < TARGET_COLD_S,
              "body_file_generation_s_estimate": cold["wall_s"] - warm["wall_s"]}
    result["load_average_at_end"] = list(os.getloadavg())
    write_json(out / "demo_timing.json", result)
    if cold["returncode"] or warm["returncode"]:
        log(f"demo_timing: the demo failed; see {out / 'demo_cold.log'} and {out / 'demo_warm.log'}")
    return result


if __name__ == "__main__":
    main()
