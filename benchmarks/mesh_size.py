#!/usr/bin/env python3
"""Cost that does not grow with the mesh (issue 24 item 6): the paper's slider-crank with its
coupler as a solid of about 30k and of about 300k dofs, the same reduction (k = 5 Lagrange
stations, 7 coordinates), `ibs-reduced`.

    benchmarks/mesh_size.py --out DIR [--sizes 0.002,0.00088] [--duration 0.5] [--repeats 3] [--bodies DIR]

Each body file is built once, in a fresh process (`--bodies`, default DIR/bodies; an existing
file of the same element size is reused), with its mesh and stress modes for output. Then,
in one process (ratios on this shared machine mean more than times):
- the file-open cost: `read_body` (wall, and the memory it holds: the free-free matrices and
  the basis over the mesh are read at opening);
- the step loop: `simulate` of the scene, the integrator's wall time (`stats["wall_s"]`: setup
  and steps), the sizes alternated `--repeats` times after a warm-up run (compilation), the
  median taken; target: the large mesh's within 1.2x of the small one's;
- the output cost, which grows with the mesh by nature: the XDMF series (stepper/io/xdmf.py)
  of 11 configurations, the mesh, basis and stress modes read after the run.

Writes DIR/mesh_size.json and DIR/mesh_size.md.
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

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import ROOT, log, machine, write_json  # noqa: E402

SIZES = (0.002, 0.00088)  # m: about 32k and 300k dofs (quadratic tetrahedra, curved geometry)
DT, K = 1e-4, 5
RATIO_TARGET = 1.2
FRAMES = 11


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


def body_file(folder: Path, h: float, duration: float) -> dict:
    path = folder / f"coupler-h{h:g}-T{duration:g}.h5"
    if not path.exists():
        log(f"building the h = {h:g} m coupler (a fresh process) -> {path}")
        start = time.perf_counter()
        subprocess.run([sys.executable, __file__, "--build", repr(h), "--duration", repr(duration), "--bodies",
                        str(folder)], check=True, cwd=ROOT,
                       env=dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1"))
        log(f"  built in {time.perf_counter() - start:.1f} s")
    import h5py

    with h5py.File(path, "r") as f:
        stages = json.loads(f.attrs["stages"])
        return {"path": str(path), "element_size_m": h, "dofs": int(f["dofs/node"].shape[0]),
                "nodes": int(f["nodes/coordinates"].shape[0]), "cells": int(f["mesh/cells"].shape[0]),
                "file_bytes": path.stat().st_size,
                "dataset_bytes": {k: _stored(f, k) for k in ("free", "basis", "reduction/basis", "mesh/cells",
                                                             "reduction/stress_modes")},
                "build_wall_s": sum(s["wall_s"] for s in stages),
                "build_peak_rss_bytes": max(s["peak_rss_bytes"] for s in stages)}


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


def measure(bodies: list, duration: float, repeats: int, folder: Path) -> list:
    from fibs.examples import paper_slider_crank
    from stepper.io.body_file import read_body
    from stepper.io.xdmf import write_xdmf
    from stepper.simulate import simulate
    from stepper.solve.newmark import Newmark

    opened = []
    for b in bodies:
        before, start = rss(), time.perf_counter()
        opened.append(read_body(b["path"]))
        b["open_s"], b["open_rss_bytes"] = time.perf_counter() - start, rss() - before
        log(f"  {b['dofs']} dofs: read_body {b['open_s']:.2f} s, +{b['open_rss_bytes'] / 2**20:.0f} MiB")

    def run(body, T, times=()):
        ex = paper_slider_crank(body, "ibs-reduced", DT, T)
        return ex, simulate(ex.problem, Newmark(DT), T, ex.sensors, "ibs-reduced", configuration_times=times,
                            show_progress=False)

    run(opened[0], 20 * DT)  # compiles the kernels
    for b in bodies:
        b["step_loop_s"] = []
    for _ in range(repeats):
        for b, body in zip(bodies, opened):
            _, out = run(body, duration)
            b["step_loop_s"].append(out.stats["wall_s"])
            b["steps"] = out.stats["steps"]
            b["tip_mid_deflection_max_m"] = float(abs(out.recorder.point("coupler_mid")["deflection"]).max())
            log(f"  {b['dofs']} dofs: step loop {out.stats['wall_s']:.3f} s")
    times = [duration * i / (FRAMES - 1) for i in range(FRAMES)]
    for b, body in zip(bodies, opened):
        ex, out = run(body, duration, times)
        start = time.perf_counter()
        paths = write_xdmf(folder / f"output-{b['dofs']}.h5", ex.problem, out.recorder)
        b["xdmf_s"] = time.perf_counter() - start
        b["xdmf_bytes"] = sum(p.stat().st_size + p.with_suffix(".h5").stat().st_size for p in paths)
        b["step_loop_median_s"] = statistics.median(b["step_loop_s"])
        log(f"  {b['dofs']} dofs: XDMF of {FRAMES} frames {b['xdmf_s']:.2f} s")
    for body in opened:
        body.close()
    return bodies


def table(bodies, ratio) -> str:
    rows = ["| dofs | nodes | file | build (wall, peak RSS) | read_body | step loop (median) | XDMF, 11 frames |",
            "|---|---|---|---|---|---|---|"]
    for b in bodies:
        rows.append(f"| {b['dofs']:,} | {b['nodes']:,} | {b['file_bytes'] / 1e6:.0f} MB | {b['build_wall_s']:.0f} s, "
                    f"{b['build_peak_rss_bytes'] / 2**30:.2f} GiB | {b['open_s']:.2f} s | "
                    f"{b['step_loop_median_s']:.3f} s ({b['steps']} steps) | {b['xdmf_s']:.2f} s |")
    return "\n".join(rows) + f"\n\nstep loop ratio (large / small): {ratio:.3f} (target <= {RATIO_TARGET})\n"


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path)
    p.add_argument("--sizes", default=",".join(map(str, SIZES)), help="element sizes, m (small mesh first)")
    p.add_argument("--duration", type=float, default=0.5, help="s: the run, and the IRFs' duration")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--bodies", type=Path, help="folder of the body files (default OUT/bodies)")
    p.add_argument("--build", type=float, help=argparse.SUPPRESS)  # internal: build one body file
    args = p.parse_args()
    if args.build is not None:
        return build(args.build, args.duration, args.bodies / f"coupler-h{args.build:g}-T{args.duration:g}.h5")
    if args.out is None:
        p.error("--out is required")
    folder = args.bodies or args.out / "bodies"
    folder.mkdir(parents=True, exist_ok=True)
    env = machine()
    bodies = [body_file(folder, float(h), args.duration) for h in args.sizes.split(",")]
    bodies = measure(bodies, args.duration, args.repeats, args.out)
    ratio = bodies[-1]["step_loop_median_s"] / bodies[0]["step_loop_median_s"]
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    write_json(args.out / "mesh_size.json", {"machine": env, "duration_s": args.duration, "dt_s": DT, "k": K,
                                             "bodies": bodies, "step_loop_ratio": ratio, "target": RATIO_TARGET,
                                             "measure_peak_rss_bytes": peak})
    text = table(bodies, ratio)
    (args.out / "mesh_size.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
