"""Converged references of the paper's examples 4.1 (paper-beam) and 4.2 (paper-slider-crank).

The floating-frame FE equations (Eq. 12, 15; the stepper's ffr) in the coordinates of the
lowest m free-free elastic modes (mean-axis frame, basis modal) of a fine mesh, with Newmark at
a small step: ``ffr-reduced`` on m modes is the Ritz model of full ffr, and its cost per step
does not grow with the mesh, so mesh and step can be refined far beyond what full ffr affords
(full ffr on 164 elements at dt = 2.5e-5 s still changes the beam's tip acceleration by 7 % from
the level before: data/reference/paper_beam_converged.json, "full_ffr").

Studies, each over three levels refining one parameter from the reference level (the last):
- modes: m = 20, 40, 80 of the finest mesh at the finest step,
- mesh: 164, 328, 656 elements (16x the paper's 41),
- time: dt = 2.5e-5, 1.25e-5, 6.25e-6 s (1/16 of the paper's 1e-4 s),
and two comparisons at single levels: the frame (the same model held pinned-roller instead of
mean-axis) and full ffr at 164 elements and dt = 2.5e-5 s against the modal model there.
For each signal the change between successive levels is measured on the sample times they
share as e = ||y_coarse - y_fine|| / ||y_fine - mean|| (e² is 1 - R² of the coarser level
against the finer); the observed order p = log2(e_1 / e_2) (Newmark and the mesh: p -> 2 once
asymptotic), and e_2² / (e_1 - e_2) estimates the finest level's own error (geometric series).

The stored CSV holds the reference's sensor histories every 5e-5 s (16 significant digits);
the JSON the convergence table. Each level's run is kept in $FIBS_CACHE/converged/ so an
interrupted study resumes.

    python data/reference/converged.py paper-beam           # about 15 min on one core
    python data/reference/converged.py paper-slider-crank
"""
import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent.parent))
from fibs.presets import cache_dir  # noqa: E402
from fibs.reference import SIGNALS, csv_path, on_common_times, read_histories, run_example, write_histories  # noqa: E402

STORE_DT = 5e-5  # s, the stored sampling


@dataclass(frozen=True)
class Level:
    elements: int
    dt: float  # s
    modes: int | None = None  # None: full ffr
    reference_conditions: str = "mean-axis"

    @property
    def name(self) -> str:
        basis = f"modal{self.modes}" if self.modes else "full"
        return f"{self.elements}el-dt{self.dt:g}-{basis}-{self.reference_conditions}"


FINEST = Level(656, 6.25e-6, 80)
STUDIES = {
    "modes": [Level(656, 6.25e-6, m) for m in (20, 40, 80)],
    "mesh": [Level(e, 6.25e-6, 80) for e in (164, 328, 656)],
    "time": [Level(656, dt, 80) for dt in (2.5e-5, 1.25e-5, 6.25e-6)],
}
COMPARISONS = {  # (level, against): single changes, no order
    "frame": (Level(656, 6.25e-6, 80, "pinned-roller"), FINEST),
    "full_ffr": (Level(164, 2.5e-5, None, "pinned-roller"), Level(164, 2.5e-5, 80)),
}


def level(example: str, lv: Level, duration: float | None = None, log=print) -> dict:
    """The histories of one level (kept on disk: the study resumes; partial runs are not kept)."""
    method, options = ("ffr", {}) if lv.modes is None else ("ffr-reduced", {"basis": "modal"})
    options.update(elements=lv.elements, reference_conditions=lv.reference_conditions)
    if duration is not None:
        return run_example(example, method, lv.dt, duration, lv.modes, **options).signals
    path = cache_dir() / "converged" / f"{example}-{lv.name}.csv"
    if not path.exists():
        log(f"{example}: {method} {lv.name} ...")
        run = run_example(example, method, lv.dt, None, lv.modes, **options)
        log(f"  {run.wall_s:.1f} s, {run.stats['steps']} steps")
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
    levels = {lv for lvs in STUDIES.values() for lv in lvs} | {lv for pair in COMPARISONS.values() for lv in pair}
    runs = {lv: level(example, lv, log=log) for lv in sorted(levels, key=lambda lv: lv.name)}
    table = {}
    for name, signal in SIGNALS[example].items():
        table[name] = {}
        for kind, lvs in STUDIES.items():
            e = [change(runs[a], runs[b], signal.column) for a, b in zip(lvs, lvs[1:])]
            table[name][kind] = {"levels": [lv.name for lv in lvs], "changes": e,
                                 "observed_order": float(np.log2(e[0] / e[1])),
                                 "estimated_error_of_finest": e[1] ** 2 / (e[0] - e[1]) if e[0] > e[1] else None}
        for kind, (a, b) in COMPARISONS.items():
            table[name][kind] = {"levels": [a.name, b.name], "changes": [change(runs[a], runs[b], signal.column)]}
    return {"example": example, "method": "ffr-reduced, basis modal", "reference": FINEST.name,
            "reference_level": {"elements": FINEST.elements, "dt_s": FINEST.dt, "modes": FINEST.modes,
                                "reference_conditions": FINEST.reference_conditions},
            "stored_dt_s": STORE_DT, "signals": {n: s.column for n, s in SIGNALS[example].items()},
            "measure": "e = ||y_coarse - y_fine|| / ||y_fine - mean||; e^2 = 1 - R^2", "convergence": table,
            "reference_histories": runs[FINEST]}


def table_text(result: dict) -> str:
    rows = [f"{result['example']}: reference {result['reference']}; change e between successive levels "
            "(e² = 1 - R²), observed order p, estimated error of the finest level",
            f"{'signal':<12}{'study':<10}{'e(1->2)':>11}{'e(2->3)':>11}{'p':>7}{'err(finest)':>13}  levels"]
    for name, studies in result["convergence"].items():
        for kind, s in studies.items():
            e = s["changes"]
            cells = (f"{e[0]:11.3e}{e[1]:11.3e}{s['observed_order']:7.2f}"
                     + (f"{s['estimated_error_of_finest']:13.2e}" if s["estimated_error_of_finest"] else f"{'-':>13}")
                     if len(e) == 2 else f"{e[0]:11.3e}{'':>11}{'':>7}{'':>13}")
            rows.append(f"{name:<12}{kind:<10}{cells}  {' -> '.join(s['levels'])}")
    return "\n".join(rows)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("example", choices=list(SIGNALS))
    args = p.parse_args(argv)
    result = study(args.example, log=lambda m: print(m, file=sys.stderr, flush=True))
    histories = result.pop("reference_histories")
    write_histories(csv_path(args.example), histories, int(round(STORE_DT / FINEST.dt)))
    csv_path(args.example).with_suffix(".json").write_text(json.dumps(result, indent=2) + "\n")
    print(table_text(result))


if __name__ == "__main__":
    main()
