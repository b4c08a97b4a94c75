"""Where a solid's held structure should stop being dense (irf_gen.held.DENSE_LIMIT): build_body
of a steel cylinder (L = 60 mm, r = 10 mm, quadratic tetrahedra) at several mesh sizes, its
full set forced dense and forced sparse, each in a fresh process.

    python benchmarks/dense_limit.py --out DIR [--sizes 0.01,0.006]

For each size, reference conditions (pinned-roller, mean-axis) and reduction (lagrange k = 5;
modal 4 with static correction): wall time and peak RSS of build_body (reduced IRFs over
10 ms). Writes dense_limit.json.
"""
import argparse
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

from _common import log, machine, write_json  # noqa: E402

SIZES = (0.01, 0.008, 0.007, 0.006)  # element sizes, m: 1341, 1680, 2334, 3873 dofs
CHILD = """
import json, resource, sys, time
from irf_gen.body_builder import IRFSettings, build_body
from irf_gen.solid_model import solid_beam_model
size, kind, algebra, basis = float(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4]
model = solid_beam_model(0.06, 0.01, 200e9, 7870.0, 0.3, element_size=size, degree=2, order=2)
modal = basis == "modal"
t0 = time.perf_counter()
build_body(model, kind, IRFSettings(dt=1e-4, duration=0.01), reduce_k=4 if modal else 5, irf_sets=("reduction",),
           algebra=algebra, basis=basis, static_correction=modal)
wall = time.perf_counter() - t0
print(json.dumps({"dofs": model.n_dofs, "wall_s": wall, "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def point(size, kind, algebra, basis) -> dict:
    run = subprocess.run([sys.executable, "-c", CHILD, str(size), kind, algebra, basis], capture_output=True,
                         text=True, cwd=ROOT, timeout=1800)
    if run.returncode:
        raise RuntimeError(run.stderr[-2000:])
    return json.loads(run.stdout.strip().splitlines()[-1])


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True, help="folder for dense_limit.json")
    p.add_argument("--sizes", default=",".join(map(str, SIZES)), help="element sizes, m, comma separated")
    args = p.parse_args(argv)
    started, rows = machine(), []
    log(f"{'dofs':>6} {'conditions':<14} {'basis':<8} {'dense s':>8} {'sparse s':>9} {'dense MiB':>10} {'sparse MiB':>11}")
    for size in (float(s) for s in args.sizes.split(",")):
        for kind in ("pinned-roller", "mean-axis"):
            for basis in ("lagrange", "modal"):
                d, s = (point(size, kind, algebra, basis) for algebra in ("dense", "sparse"))
                rows.append({"element_size_m": size, "dofs": d["dofs"], "reference_conditions": kind, "basis": basis,
                             "dense": d, "sparse": s})
                log(f"{d['dofs']:>6} {kind:<14} {basis:<8} {d['wall_s']:8.2f} {s['wall_s']:9.2f} "
                    f"{d['peak_rss_mib']:10.0f} {s['peak_rss_mib']:11.0f}")
    result = {"machine": started, "machine_after": machine(), "points": rows}
    write_json(Path(args.out) / "dense_limit.json", result)
    return result


if __name__ == "__main__":
    main()
