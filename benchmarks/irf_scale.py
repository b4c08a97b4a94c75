#!/usr/bin/env python3
"""How `fibs irf` scales with a solid's size: dofs against wall time and peak memory per stage.

    benchmarks/irf_scale.py --out DIR [--sizes 0.003,0.0015,0.0011,0.00085] [--ranks 1,2]

The paper's coupler (steel, L = 0.3 m, r = 3 mm) as a solid of quadratic tetrahedra on
curved geometry, meshed at each element size (m), each in a fresh process:
`fibs irf paper-coupler --model solid --element-size H --reduce 8 --no-full-irf` with
dt = 1e-4 s over 0.8 s (8000 IRF steps of the k = 8 reduction's 13 coordinates, 13 inputs
each), the lowest 12 frequencies of the full set, and the body file written. With
`--ranks 1,2` each size also runs under `mpirun -n 2` (the parallel stages: assembly,
factorisation, modes; the others run on rank 0).

Targets (issue 11), checked on the largest size of >= 100,000 dofs: serial wall <= 300 s,
peak RSS <= 8 GB; mpirun -n 2 >= 1.6x faster than serial on the parallel stages. Timings
on a shared machine are noisy: the JSON records the load average before each run, and the
speedup also by rank 0's CPU time in those stages (Open MPI's waiting spins count as CPU), a
guide to the wall time on a machine with a free core per rank.

Writes DIR/irf_scale.json, DIR/irf_scale.md (the table) and DIR/irf_scale.png.
"""
import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import ROOT, log, machine, save_figure, write_json  # noqa: E402

SIZES = (0.003, 0.0015, 0.0011, 0.00085)  # m: about 14k, 74k, 170k and 360k dofs
PARALLEL_STAGES = ("assembly", "factorisation", "modes")  # distributed over the ranks
TARGETS = {"min_dofs": 100_000, "serial_wall_s": 300.0, "peak_rss_bytes": 8 * 2**30, "speedup_parallel": 1.6}


def fibs_command(ranks: int, h: float, out: Path) -> list:
    fibs = [str(Path(sys.executable).with_name("fibs")), "irf", "paper-coupler", "--model", "solid",
            "--element-size", repr(h), "--reduce", "8", "--no-full-irf", "--dt", "1e-4", "--duration", "0.8",
            "--out", str(out)]
    return fibs if ranks == 1 else ["mpirun", "--allow-run-as-root", "-n", str(ranks), *fibs]


def run(ranks: int, h: float, folder: Path) -> dict:
    out = folder / f"coupler-h{h:g}-p{ranks}.h5"
    load = os.getloadavg()[0]
    start = time.perf_counter()
    proc = subprocess.run(fibs_command(ranks, h, out), capture_output=True, text=True, cwd=ROOT,
                          env=dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1"))
    wall = time.perf_counter() - start
    if proc.returncode:
        raise RuntimeError(f"{' '.join(fibs_command(ranks, h, out))} failed:\n{proc.stderr[-3000:]}")
    import h5py

    with h5py.File(out, "r") as f:
        dofs = int(f["dofs/node"].shape[0])
        stages = json.loads(f.attrs["stages"])
        freq = f["modal/frequencies_hz"][:4].tolist()
    size = out.stat().st_size
    out.unlink()  # bodies of 10^5 dofs are 100s of MB: the numbers are what we keep
    return {"element_size_m": h, "ranks": ranks, "dofs": dofs, "wall_s": wall, "stages": stages,
            "peak_rss_bytes": max(s["peak_rss_bytes"] for s in stages), "file_bytes": size,
            "lowest_frequencies_hz": freq, "load_average_before": load,
            "parallel_stages_s": sum(s["wall_s"] for s in stages if s["stage"] in PARALLEL_STAGES),
            "parallel_stages_cpu_s": sum(s["cpu_s"] for s in stages if s["stage"] in PARALLEL_STAGES)}


def verdict(results: list) -> dict:
    serial = [r for r in results if r["ranks"] == 1 and r["dofs"] >= TARGETS["min_dofs"]]
    if not serial:
        return {"checked": False, "why": f"no size with >= {TARGETS['min_dofs']} dofs"}
    big = max(serial, key=lambda r: r["dofs"])
    v = {"checked": True, "dofs": big["dofs"], "serial_wall_s": big["wall_s"], "peak_rss_bytes": big["peak_rss_bytes"],
         "serial_wall_ok": big["wall_s"] <= TARGETS["serial_wall_s"],
         "peak_rss_ok": big["peak_rss_bytes"] <= TARGETS["peak_rss_bytes"]}
    par = [r for r in results if r["ranks"] == 2 and r["element_size_m"] == big["element_size_m"]]
    if par:
        v["speedup_parallel_stages"] = big["parallel_stages_s"] / par[0]["parallel_stages_s"]
        v["speedup_ok"] = v["speedup_parallel_stages"] >= TARGETS["speedup_parallel"]
        # rank 0's CPU time (MPI's waiting spins included): what the wall would be with a core per rank
        v["speedup_parallel_stages_by_cpu"] = big["parallel_stages_cpu_s"] / par[0]["parallel_stages_cpu_s"]
    return v


def table(results: list) -> str:
    names = [s["stage"] for s in results[0]["stages"]]
    head = "| dofs | ranks | wall (s) | peak RSS (MiB) | " + " | ".join(f"{n} (s)" for n in names) + " | load |"
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in sorted(results, key=lambda r: (r["dofs"], r["ranks"])):
        by = {s["stage"]: s["wall_s"] for s in r["stages"]}
        lines.append(f"| {r['dofs']:,} | {r['ranks']} | {r['wall_s']:.1f} | {r['peak_rss_bytes'] / 2**20:.0f} | "
                     + " | ".join(f"{by.get(n, float('nan')):.2f}" for n in names) + f" | {r['load_average_before']:.1f} |")
    return "\n".join(lines)


def figure(results: list, path: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for ranks in sorted({r["ranks"] for r in results}):
        rows = sorted((r for r in results if r["ranks"] == ranks), key=lambda r: r["dofs"])
        ax.plot([r["dofs"] for r in rows], [r["wall_s"] for r in rows], "o-", label=f"total, {ranks} rank(s)")
        for stage in ("assembly", "modes"):
            ax.plot([r["dofs"] for r in rows], [next(s["wall_s"] for s in r["stages"] if s["stage"] == stage)
                                                for r in rows], ".--", label=f"{stage}, {ranks} rank(s)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("free-free dofs of the solid")
    ax.set_ylabel("wall time (s)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    save_figure(fig, path)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True, help="folder for irf_scale.json, .md and .png")
    p.add_argument("--sizes", default=",".join(map(str, SIZES)), help="element sizes, m, comma separated")
    p.add_argument("--ranks", default="1", help="MPI rank counts, comma separated (e.g. 1,2)")
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results = []
    for h in (float(x) for x in args.sizes.split(",")):
        for ranks in (int(x) for x in args.ranks.split(",")):
            r = run(ranks, h, out)
            log(f"irf_scale: h = {h:g} m, {r['dofs']:,} dofs, {ranks} rank(s): {r['wall_s']:.1f} s, peak "
                f"{r['peak_rss_bytes'] / 2**20:.0f} MiB, parallel stages {r['parallel_stages_s']:.1f} s "
                f"(rank 0 CPU {r['parallel_stages_cpu_s']:.1f} s)")
            results.append(r)
    summary = {"machine": machine(), "targets": TARGETS, "verdict": verdict(results), "results": results}
    write_json(out / "irf_scale.json", summary)
    (out / "irf_scale.md").write_text(table(results) + "\n")
    figure(results, out / "irf_scale.png")
    log(table(results))
    log(f"verdict: {json.dumps(summary['verdict'])}")
    return summary


if __name__ == "__main__":
    main()
