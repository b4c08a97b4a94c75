"""Reference result: Kane's hub spin-up (data/scenes/spin-up.toml) as the hub-only geometric
stiffness gave it, before geometric stiffening came from load cases (issue 22).

The old effect was theta_dot^2 K_G q with K_G of the pre-stress N(x) = rho A (L^2 - x^2) / 2 of
a beam spun about its end x = 0: exact for this cantilever on a hub (frame at the root, clamped
reference conditions, the hub at rest) while the beam is rigid; the load cases that replaced it
also weigh what the deflected beam's own motion adds (tests/test_geometric_stiffening.py,
docs/accuracy.md: R^2 0.99964 of the tip deflection against this run). This file holds
the run made at commit 41a23a9 (the last with the old effect): `ffr`, dt = 5e-3 s, 20 s, the
tip's elastic deflection in the frame (m) and its inertial position (m) at every step.

    python data/reference/spin_up_tip.py   # rewrites spin_up_tip.csv with the code at hand: run it at
                                           # commit 41a23a9 (a worktree of it) for the stored series
"""
import os
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
CSV = Path(__file__).with_suffix(".csv")


def main():
    os.environ.setdefault("FIBS_CACHE", tempfile.mkdtemp(prefix="spin-up-reference-"))
    from fibs.body_sources import scene_generator
    from stepper.scene.parse import build, load_scene
    from stepper.simulate import simulate

    scene = load_scene(ROOT / "data" / "scenes" / "spin-up.toml", scene_generator)
    problem, sensors = build(scene)
    out = simulate(problem, scene.newmark, scene.solver["duration"], sensors, show_progress=False)
    t = out.recorder.arrays()["time"]
    tip = out.recorder.point("tip")
    table = np.column_stack([t, tip["displacement"][:, 1], tip["position"]])
    np.savetxt(CSV, table, delimiter=",", fmt="%.17g",
               header="time_s,tip_deflection_y_m,tip_position_x_m,tip_position_y_m", comments="")
    print(f"wrote {CSV} ({len(t)} rows)")


if __name__ == "__main__":
    main()
