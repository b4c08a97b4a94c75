"""Converged references of the paper's examples 4.1 (paper-beam) and 4.2 (paper-slider-crank):
ffr, the floating-frame FE equations with Newmark, on refined meshes and time steps.

Two refinement studies, each over three levels halving one parameter:
- mesh: 41, 82, 164 elements at the finest step dt = 2.5e-5 s,
- time: dt = 1e-4, 5e-5, 2.5e-5 s on the finest mesh, 164 elements,
so the reference (164 elements, dt = 2.5e-5 s) has 4x the paper's elements and a quarter of its
step. For each signal the change between successive levels is measured on the sample times they
share, as e = ||y_coarse - y_fine|| / ||y_fine - mean|| (e² is 1 - R² of the coarser level against
the finer), and the observed order is p = log2(e_1 / e_2). Newmark is second order in dt (p -> 2).
The last change bounds the reference's own error from that parameter when the levels converge
geometrically (the error of the finest level is about e_2 / (2^p - 1)).

The stored CSV holds the reference's sensor histories every 5e-5 s (16 significant digits);
the JSON the convergence table. Each level's run is kept in $FIBS_CACHE/converged/ so an
interrupted study resumes.

    python data/reference/converged.py paper-beam           # about 8 min on one core
    python data/reference/converged.py paper-slider-crank
"""
import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent.parent))
from fibs.presets import cache_dir  # noqa: E402
from fibs.reference import SIGNALS, csv_path, on_common_times, read_histories, run_example, write_histories  # noqa: E402

ELEMENTS = (41, 82, 164)
DTS = (1e-4, 5e-5, 2.5e-5)  # s
STORE_DT = 5e-5  # s, the stored sampling
FINEST = (ELEMENTS[-1], DTS[-1])


def level(example: str, elements: int, dt: float, duration: float | None = None, log=print) -> dict:
    """The histories of one level (kept on disk: the full study resumes; partial runs are not kept)."""
    if duration is not None:
        return run_example(example, "ffr", dt, duration, elements=elements).signals
    path = cache_dir() / "converged" / f"{example}-{elements}el-dt{dt:g}.csv"
    if not path.exists():
        log(f"{example}: ffr on {elements} elements, dt = {dt:g} s ...")
        run = run_example(example, "ffr", dt, elements=elements)
        log(f"  {run.wall_s:.1f} s")
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".part")
        write_histories(tmp, run.signals)
        tmp.replace(path)
    return read_histories(path)


def change(coarse: dict, fine: dict, column: str) -> float:
    """||y_coarse - y_fine|| / ||y_fine - mean(y_fine)|| on their shared sample times."""
    c, f = on_common_times(coarse, fine)
    y = f[column]
    return float(np.linalg.norm(c[column] - y) / np.linalg.norm(y - y.mean()))


def study(example: str, log=print) -> dict:
    runs = {("mesh", e): level(example, e, DTS[-1], log=log) for e in ELEMENTS}
    runs.update({("time", dt): level(example, ELEMENTS[-1], dt, log=log) for dt in DTS})
    table = {}
    for name, signal in SIGNALS[example].items():
        table[name] = {}
        for kind, values in (("mesh", ELEMENTS), ("time", DTS)):
            e = [change(runs[(kind, a)], runs[(kind, b)], signal.column) for a, b in zip(values, values[1:])]
            table[name][kind] = {"levels": list(values), "changes": e, "observed_order": float(np.log2(e[0] / e[1])),
                                 "last_change": e[1], "estimated_error_of_finest": e[1] ** 2 / (e[0] - e[1])}
    return {"example": example, "method": "ffr", "reference": {"elements": FINEST[0], "dt_s": FINEST[1]},
            "stored_dt_s": STORE_DT, "signals": {n: s.column for n, s in SIGNALS[example].items()},
            "measure": "e = ||y_coarse - y_fine|| / ||y_fine - mean||; e^2 = 1 - R^2", "convergence": table,
            "reference_histories": runs[("mesh", FINEST[0])]}


def table_text(result: dict) -> str:
    rows = [f"{result['example']}: ffr, change e between successive levels (e² = 1 - R²), observed order p",
            f"{'signal':<12}{'study':<7}{'levels':<26}{'e(1->2)':>11}{'e(2->3)':>11}{'p':>7}{'err(finest)':>13}"]
    for name, studies in result["convergence"].items():
        for kind, s in studies.items():
            lv = ", ".join(f"{v:g}" for v in s["levels"]) + (" el" if kind == "mesh" else " s")
            rows.append(f"{name:<12}{kind:<7}{lv:<26}{s['changes'][0]:11.3e}{s['changes'][1]:11.3e}"
                        f"{s['observed_order']:7.2f}{s['estimated_error_of_finest']:13.2e}")
    return "\n".join(rows)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("example", choices=list(SIGNALS))
    args = p.parse_args(argv)
    result = study(args.example, log=lambda m: print(m, file=sys.stderr, flush=True))
    histories = result.pop("reference_histories")
    stride = int(round(STORE_DT / FINEST[1]))
    write_histories(csv_path(args.example), histories, stride)
    csv_path(args.example).with_suffix(".json").write_text(json.dumps(result, indent=2) + "\n")
    print(table_text(result))


if __name__ == "__main__":
    main()
