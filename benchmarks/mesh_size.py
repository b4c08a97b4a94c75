#!/usr/bin/env python3
"""Cost that does not grow with the mesh (issue 24 item 6, acceptance 5), `ibs-reduced`, one of
two cases, each with a solid of about 30k and of about 300k dofs and the same reduction:
- `slider-crank`: the paper's slider-crank with its coupler as a solid (k = 5 Lagrange
  stations, 7 coordinates, dt 1e-4 s, 0.5 s);
- `solar-wing`: data/scenes/solar-wing.toml, its panel made from the STEP file by the `fibs irf`
  command of the panel's made_by (meshes.panel.solar_wing_irf: Craig-Bampton, 18 coordinates),
  20 s at dt 1e-3 s; also the 300k body's IRF generation (target 5 min serial) and its body file
  (target 200 MB).

    benchmarks/mesh_size.py --out DIR [--case slider-crank|solar-wing] [--sizes H1,H2] [--duration T]
                            [--repeats 3] [--bodies DIR] [--method M --dt DT: solar-wing's solver]

Each body file is built once, in a fresh process, serial (`--bodies`, default DIR/bodies; an
existing file of the same element size is reused), with its mesh and stress modes for output. Then,
in one process (ratios on this shared machine mean more than times):
- the file-open cost: `read_body` (wall, and the memory it holds: the free-free matrices and
  the basis over the mesh are read at opening);
- the step loop: `simulate` of the scene, the integrator's wall time (`stats["wall_s"]`: setup
  and steps), the sizes alternated `--repeats` times after a warm-up run (compilation), the
  median taken; target: the large mesh's within 1.2x of the small one's;
- the output cost, which grows with the mesh by nature: the XDMF series (stepper/io/xdmf.py)
  of 11 configurations, the mesh, basis and stress modes read after the run.

Writes DIR/mesh_size.json and DIR/mesh_size.md (DIR/solar-wing-mesh_size.* for the wing).
"""
import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import ROOT, log, machine, write_json  # noqa: E402

SIZES = (0.002, 0.00088)  # m: about 32k and 300k dofs (quadratic tetrahedra, curved geometry)
WING_SIZES = (0.055, 0.017)  # m: the solar wing's panel, 30,837 and about 306k dofs
DT, K = 1e-4, 5
RATIO_TARGET = 1.2
GENERATION_TARGET_S, FILE_TARGET_BYTES = 300.0, 200e6  # the 300k body's IRF generation and file
FRAMES = 11
WING = ROOT / "data" / "scenes" / "solar-wing.toml"


def build(h: float, duration: float, path: Path) -> None:
    """The coupler of element size ``h`` as a body file (this process: run as `--build`)."""
    from irf_gen.body_builder import IRFSettings, build_body, write_body_file
    from irf_gen.solid_model import solid_beam_model
    from irf_gen.stages import Stages
    from fibs.presets import PAPER_COUPLER as c

    stages = Stages(stream=False)
    model = solid_beam_model(c.length, c.radius, c.E, c.rho, c.nu, h, degree=2, order=2, stages=stages)
    body = build_body(model, c.reference_conditions, IRFSettings(dt=DT, duration=duration), reduce_k=K,
                      irf_sets=("reduction",), name="coupler", stages=stages)
    write_body_file(path, body, command=f"benchmarks/mesh_size.py --build {h!r}")


def body_file(folder: Path, h: float, duration: float, case: str) -> dict:
    if case == "solar-wing":
        path = folder / f"wing-h{h:g}" / "solar-wing-panel.h5"
        command = [sys.executable, "-m", "fibs.cli"]
    else:
        path = folder / f"coupler-h{h:g}-T{duration:g}.h5"
        command = [sys.executable, __file__, "--build", repr(h), "--duration", repr(duration), "--bodies", str(folder)]
    made = path.with_suffix(".generation.json")  # the `fibs irf` process's wall time, kept with a reused file
    if not path.exists():
        log(f"building the h = {h:g} m {case} body (a fresh process, serial) -> {path}")
        start, cpu = time.perf_counter(), children_cpu()
        if case == "solar-wing":
            from meshes.panel import SOLAR_WING, panel_step, solar_wing_irf

            path.parent.mkdir(parents=True, exist_ok=True)
            step = panel_step(*SOLAR_WING, path.with_suffix(".step"), thickness_axis="z")
            start = time.perf_counter()  # the STEP file is the user's: `fibs irf` from it on
            command += solar_wing_irf(step, path, h)
        subprocess.run(command, check=True, cwd=ROOT, stdout=subprocess.DEVNULL,
                       env=dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1"))
        generation = time.perf_counter() - start
        made.write_text(json.dumps({"wall_s": generation, "cpu_s": children_cpu() - cpu,
                                    "load_average": list(os.getloadavg())}))
        log(f"  built in {generation:.1f} s")
    import h5py

    with h5py.File(path, "r") as f:
        stages = json.loads(f.attrs["stages"])
        return {"path": str(path), "element_size_m": h, "dofs": int(f["dofs/node"].shape[0]),
                "nodes": int(f["nodes/coordinates"].shape[0]), "cells": int(f["mesh/cells"].shape[0]),
                "file_bytes": path.stat().st_size,
                "dataset_bytes": {k: _stored(f, k) for k in ("free", "basis", "reduction/basis", "mesh/cells",
                                                             "reduction/stress_modes") if k in f},
                "generation": json.loads(made.read_text()) if made.exists() else None,  # wall s, load after
                "build_wall_s": sum(s["wall_s"] for s in stages),
                "build_cpu_s": sum(s.get("cpu_s", 0.0) for s in stages),
                "build_peak_rss_bytes": max(s["peak_rss_bytes"] for s in stages)}


def children_cpu() -> float:
    used = resource.getrusage(resource.RUSAGE_CHILDREN)
    return used.ru_utime + used.ru_stime


def _stored(f, name) -> int:
    """Bytes a dataset or group occupies in the file (compressed where it is)."""
    import h5py

    obj = f[name]
    if isinstance(obj, h5py.Dataset):
        return int(obj.id.get_storage_size())
    sizes = []
    obj.visititems(lambda _, o: sizes.append(int(o.id.get_storage_size())) if isinstance(o, h5py.Dataset) else None)
    return sum(sizes)


def rss() -> int:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def slider_crank_runs(path: Path, solver: dict):
    """run(T, times) -> (problem, out) of the slider-crank with the coupler of ``path``."""
    from fibs.examples import paper_slider_crank
    from stepper.io.body_file import read_body
    from stepper.simulate import simulate
    from stepper.solve.newmark import Newmark

    body = read_body(path)

    def run(T, times=()):
        ex = paper_slider_crank(body, "ibs-reduced", DT, T)
        out = simulate(ex.problem, Newmark(DT), T, ex.sensors, "ibs-reduced", configuration_times=times,
                       show_progress=False)
        return ex.problem, out, float(abs(out.recorder.point("coupler_mid")["deflection"]).max())

    return run


def solar_wing_runs(path: Path, solver: dict):
    """run(T, times) -> (problem, out) of data/scenes/solar-wing.toml with the panel of ``path``
    and the scene's solver keys updated by ``solver`` (--method, --dt)."""
    import tomllib

    from stepper.scene.parse import build, parse_scene
    from stepper.simulate import simulate

    raw = tomllib.loads(WING.read_text())
    raw["solver"].update(solver)
    scene = parse_scene(raw, path.parent / WING.name)  # opens the body file next to it

    def run(T, times=()):
        problem, sensors = build(scene)
        out = simulate(problem, scene.newmark, T, sensors, scene.solver["method"], configuration_times=times,
                       newton=scene.newton, show_progress=False)
        return problem, out, float(np.abs(out.recorder.point("tip")["acceleration"]).max())

    return run


RUNS = {"slider-crank": slider_crank_runs, "solar-wing": solar_wing_runs}


def measure(bodies: list, duration: float, repeats: int, folder: Path, case: str, solver: dict) -> list:
    from stepper.io.body_file import read_body
    from stepper.io.xdmf import write_xdmf

    runs = []
    for b in bodies:
        before, start = rss(), time.perf_counter()
        read_body(b["path"]).close()
        b["open_s"], b["open_rss_bytes"] = time.perf_counter() - start, rss() - before
        log(f"  {b['dofs']} dofs: read_body {b['open_s']:.2f} s, +{b['open_rss_bytes'] / 2**20:.0f} MiB")
        runs.append(RUNS[case](Path(b["path"]), solver))
    runs[0](duration / 100)  # compiles the kernels
    for b in bodies:
        b["step_loop_s"] = []
    for _ in range(repeats):
        for b, run in zip(bodies, runs):
            _, out, b["response_max"] = run(duration)  # coupler mid deflection (m), wing tip acceleration (m/s^2)
            b["step_loop_s"].append(out.stats["wall_s"])
            b["steps"] = out.stats["steps"]
            log(f"  {b['dofs']} dofs: step loop {out.stats['wall_s']:.3f} s")
    times = [duration * i / (FRAMES - 1) for i in range(FRAMES)]
    for b, run in zip(bodies, runs):
        problem, out, _ = run(duration, times)
        start = time.perf_counter()
        paths = write_xdmf(folder / f"{case}-output-{b['dofs']}.h5", problem, out.recorder)
        b["xdmf_s"] = time.perf_counter() - start
        b["xdmf_bytes"] = sum(p.stat().st_size + p.with_suffix(".h5").stat().st_size for p in paths)
        b["step_loop_median_s"] = statistics.median(b["step_loop_s"])
        log(f"  {b['dofs']} dofs: XDMF of {FRAMES} frames {b['xdmf_s']:.2f} s")
    return bodies


def table(bodies, ratio) -> str:
    rows = ["| dofs | nodes | file | build (wall, peak RSS) | read_body | step loop (median) | XDMF, 11 frames |",
            "|---|---|---|---|---|---|---|"]
    for b in bodies:
        rows.append(f"| {b['dofs']:,} | {b['nodes']:,} | {b['file_bytes'] / 1e6:.0f} MB | {b['build_wall_s']:.0f} s, "
                    f"{b['build_peak_rss_bytes'] / 2**30:.2f} GiB | {b['open_s']:.2f} s | "
                    f"{b['step_loop_median_s']:.3f} s ({b['steps']} steps) | {b['xdmf_s']:.2f} s |")
    large = bodies[-1]
    made = "not recorded" if large["generation"] is None else f"{large['generation']['wall_s']:.0f} s wall"
    made += f", its stages {large['build_cpu_s']:.0f} s CPU"
    return ("\n".join(rows) + f"\n\nstep loop ratio (large / small): {ratio:.3f} (target <= {RATIO_TARGET})\n"
            f"largest body: built in {made} (target <= {GENERATION_TARGET_S:.0f} s serial), file "
            f"{large['file_bytes'] / 1e6:.1f} MB (target <= {FILE_TARGET_BYTES / 1e6:.0f} MB)\n")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path)
    p.add_argument("--case", choices=tuple(RUNS), default="slider-crank")
    p.add_argument("--sizes", help="element sizes, m (small mesh first; default the case's)")
    p.add_argument("--duration", type=float, help="s: the run (default 0.5 s, the coupler's IRFs too; 20 s)")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--method", help="solar-wing: the scene's solver.method instead (e.g. ffr-reduced)")
    p.add_argument("--dt", type=float, help="solar-wing: the scene's solver.dt instead, s")
    p.add_argument("--bodies", type=Path, help="folder of the body files (default OUT/bodies)")
    p.add_argument("--build", type=float, help=argparse.SUPPRESS)  # internal: build one body file
    args = p.parse_args()
    duration = args.duration or (20.0 if args.case == "solar-wing" else 0.5)
    if args.build is not None:
        return build(args.build, duration, args.bodies / f"coupler-h{args.build:g}-T{duration:g}.h5")
    if args.out is None:
        p.error("--out is required")
    folder = args.bodies or args.out / "bodies"
    folder.mkdir(parents=True, exist_ok=True)
    env = machine()
    sizes = args.sizes.split(",") if args.sizes else WING_SIZES if args.case == "solar-wing" else SIZES
    bodies = [body_file(folder, float(h), duration, args.case) for h in sizes]
    solver = {k: v for k, v in (("method", args.method), ("dt", args.dt)) if v is not None}
    if solver and args.case != "solar-wing":
        p.error("--method and --dt change the solar wing's scene only (--case solar-wing)")
    bodies = measure(bodies, duration, args.repeats, args.out, args.case, solver)
    ratio = bodies[-1]["step_loop_median_s"] / bodies[0]["step_loop_median_s"]
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    stem = "mesh_size" if args.case == "slider-crank" else f"{args.case}-mesh_size"
    write_json(args.out / f"{stem}.json", {"machine": env, "case": args.case, "duration_s": duration,
                                           **({"dt_s": DT, "k": K} if args.case == "slider-crank" else {}),
                                           "solver": solver,
                                           "bodies": bodies, "step_loop_ratio": ratio, "target": RATIO_TARGET,
                                           "measure_peak_rss_bytes": peak})
    text = table(bodies, ratio)
    (args.out / f"{stem}.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
