"""Time saved by leaving effects out: the paper beam scene run with fewer physical effects.

    python benchmarks/effects.py --out DIR [--duration 0.8]

Writes effects.json (wall time per effect set, s) into DIR.
"""
import argparse
import copy
import os
import sys
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _common import log, machine, write_json  # noqa: E402
from fibs.body_sources import scene_generator  # noqa: E402  (fibs sets single-threaded BLAS, as the command line)
from stepper.scene.parse import build, parse_scene  # noqa: E402
from stepper.simulate import simulate  # noqa: E402

SETS = {
    "complete (Eq. 12)": ["floating_frame", "elasticity", "centrifugal", "coriolis"],
    "no Coriolis": ["floating_frame", "elasticity", "centrifugal"],
    "no centrifugal, no Coriolis": ["floating_frame", "elasticity"],
    "no floating frame (Eq. 28)": ["elasticity"],
    "rigid (no elasticity)": ["floating_frame"],
}


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True)
    p.add_argument("--duration", type=float, help="s (default 0.8; 0.1 with --quick)")
    p.add_argument("--method", default="ffr")
    p.add_argument("--quick", action="store_true")
    args = p.parse_args(argv)
    args.duration = args.duration or (0.1 if args.quick else 0.8)
    started = machine()
    raw = tomllib.loads((ROOT / "data" / "scenes" / "paper-beam.toml").read_text())
    raw["solver"].update(method=args.method, duration=args.duration)
    results = {}
    for label, effects in SETS.items():
        scene_raw = copy.deepcopy(raw)
        scene_raw["effects"] = effects
        scene = parse_scene(scene_raw, ROOT / "data" / "scenes" / "paper-beam.toml", scene_generator)
        problem, sensors = build(scene)
        t0 = time.perf_counter()
        out = simulate(problem, scene.newmark, args.duration, sensors, show_progress=False)
        wall = time.perf_counter() - t0
        results[label] = {"effects": effects, "wall_s": wall, "steps": out.stats["steps"],
                          "newton_iterations_per_step": out.stats["mean_iterations"]}
        log(f"{label:<32} {wall:7.2f} s")
    result = {"benchmark": "effects", "scene": "paper-beam", "method": args.method, "duration_s": args.duration,
              "runs": results, "machine": started, "load_average_at_end": list(os.getloadavg())}
    write_json(Path(args.out) / "effects.json", result)
    return result


if __name__ == "__main__":
    main()
