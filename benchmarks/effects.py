"""Time saved by leaving effects out: the paper beam scene run with fewer physical effects.

    python benchmarks/effects.py --out DIR [--duration 0.8]

Writes effects.json (wall time per effect set, s) into DIR.
"""
import argparse
import copy
import json
import sys
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import fibs  # noqa: E402,F401  (single-threaded BLAS, as the command line)
from fibs.cli import scene_generator  # noqa: E402
from stepper.scene import build, parse_scene  # noqa: E402
from stepper.simulate import simulate  # noqa: E402

SETS = {
    "complete (Eq. 12)": ["floating_frame", "elasticity", "centrifugal", "coriolis"],
    "no Coriolis": ["floating_frame", "elasticity", "centrifugal"],
    "no centrifugal, no Coriolis": ["floating_frame", "elasticity"],
    "no floating frame (Eq. 28)": ["elasticity"],
    "rigid (no elasticity)": ["floating_frame"],
}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True)
    p.add_argument("--duration", type=float, default=0.8)
    p.add_argument("--method", default="ffr")
    args = p.parse_args()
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
        print(f"{label:<32} {wall:7.2f} s", file=sys.stderr)
    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "effects.json").write_text(json.dumps({"scene": "paper-beam", "method": args.method,
                                                      "duration_s": args.duration, "runs": results}, indent=2))


if __name__ == "__main__":
    main()
