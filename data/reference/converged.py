"""Converged references of the paper's examples 4.1 (paper-beam) and 4.2 (paper-slider-crank).

The floating-frame FE equations (Eq. 12, 15; the stepper's ffr) in the coordinates of the
lowest m free-free elastic modes (mean-axis frame, basis modal) of a fine mesh, with Newmark at
a small step: ``ffr-reduced`` on m modes is the Ritz model of full ffr, and its cost per step
does not grow with the mesh, so mesh and step can be refined far beyond what full ffr affords
(full ffr on 164 elements at dt = 2.5e-5 s still changes the beam's tip acceleration by 7 % from
the level before: data/reference/paper_beam_converged.json, "full_ffr").

Studies, each over three levels refining one parameter up to the reference level (the last):
- modes: m = 20, 40, 80 of the finest mesh at the finest step (slider-crank: 10, 20, 40),
- mesh: 164, 328, 656 elements, 16x the paper's 41 (slider-crank: 82, 164, 328),
- time: dt = 2.5e-5, 1.25e-5, 6.25e-6 s, 1/16 of the paper's 1e-4 s (slider-crank: 1e-4 ... 2.5e-5),
and two comparisons at single levels: the frame (the same model held pinned-roller instead of
mean-axis) and full ffr at 164 (slider-crank: 82) elements and dt = 2.5e-5 s against the modal
model there (``plan``).
For each signal the change between successive levels is measured on the sample times they
share as e = ||y_coarse - y_fine|| / ||y_fine - mean|| (e² is 1 - R² of the coarser level
against the finer); the observed order p = log2(e_1 / e_2) (Newmark and the mesh: p -> 2 once
asymptotic), and e_2² / (e_1 - e_2) estimates the finest level's own error (geometric series).

The stored CSV holds the reference's sensor histories every 5e-5 s (16 significant digits);
the JSON the convergence table. Each level's run is kept in $FIBS_CACHE/converged/ so an
interrupted study resumes.

    python data/reference/converged.py paper-beam           # about 15 min on one core
    python data/reference/converged.py paper-slider-crank   # about 20 min
"""
import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent.parent))
from fibs.presets import cache_dir  # noqa: E402
from fibs.reference import (REFERENCE_SIGNALS, STORED_DT, csv_path, read_histories, run_example,  # noqa: E402
                            write_histories)
from fibs.signals import BAND_HZ, band_split, on_common_times  # noqa: E402
from stepper.io.h5io import replacing  # noqa: E402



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


def plan(example: str) -> tuple:
    """(reference level, studies, comparisons) of an example. The slider-crank's step costs 5-10x
    the beam's (three bodies, four joints, more Newton iterations at small steps), so its levels
    stop earlier."""
    if example == "paper-beam":
        elements, dt, modes, full_elements = 656, 6.25e-6, 80, 164
    else:
        elements, dt, modes, full_elements = 328, 2.5e-5, 40, 82
    finest = Level(elements, dt, modes)
    studies = {"modes": [Level(elements, dt, modes // d) for d in (4, 2, 1)],
               "mesh": [Level(elements // d, dt, modes) for d in (4, 2, 1)],
               "time": [Level(elements, dt * d, modes) for d in (4, 2, 1)]}
    comparisons = {"frame": (Level(elements, dt, modes, "pinned-roller"), finest),
                   "full_ffr": (Level(full_elements, 2.5e-5, None, "pinned-roller"), Level(full_elements, 2.5e-5, modes))}
    return finest, studies, comparisons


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
        with replacing(path) as tmp:
            write_histories(tmp, run.signals)
    return read_histories(path)


def change(coarse: dict, fine: dict, column: str, below_hz: float | None = None) -> float:
    """||y_coarse - y_fine|| / ||y_fine - mean(y_fine)|| on their shared sample times; with
    ``below_hz`` of the difference's content below that frequency only (still over the whole signal)."""
    c, f = on_common_times(coarse, fine)
    y, d = f[column], c[column] - f[column]
    if below_hz is not None:
        d = band_split(d, f["time_s"][1] - f["time_s"][0], below_hz)[0]
    return float(np.linalg.norm(d) / np.linalg.norm(y - y.mean()))


def high_share(histories: dict, column: str) -> float:
    """||content above BAND_HZ|| / ||y - mean||: the part of the signal a band-limited check leaves out."""
    y = histories[column] - histories[column].mean()
    return float(np.linalg.norm(band_split(y, histories["time_s"][1] - histories["time_s"][0])[1]) / np.linalg.norm(y))


def study(example: str, log=print) -> dict:
    finest, studies, comparisons = plan(example)
    levels = {lv for lvs in studies.values() for lv in lvs} | {lv for pair in comparisons.values() for lv in pair}
    runs = {lv: level(example, lv, log=log) for lv in sorted(levels, key=lambda lv: lv.name)}
    table = {}
    for name, signal in REFERENCE_SIGNALS[example].items():
        table[name] = {"share_above_band": high_share(runs[finest], signal.column)}
        for kind, lvs in studies.items():
            table[name][kind] = {"levels": [lv.name for lv in lvs]}
            for band, below in (("", None), ("_below_band", BAND_HZ)):
                e = [change(runs[a], runs[b], signal.column, below) for a, b in zip(lvs, lvs[1:])]
                table[name][kind].update({f"changes{band}": e, f"observed_order{band}": float(np.log2(e[0] / e[1])),
                                          f"estimated_error_of_finest{band}": e[1] ** 2 / (e[0] - e[1])
                                          if e[0] > e[1] else None})
        for kind, (a, b) in comparisons.items():
            table[name][kind] = {"levels": [a.name, b.name], "changes": [change(runs[a], runs[b], signal.column)],
                                 "changes_below_band": [change(runs[a], runs[b], signal.column, BAND_HZ)]}
    return {"example": example, "method": "ffr-reduced, basis modal", "reference": finest.name,
            "reference_level": {"elements": finest.elements, "dt_s": finest.dt, "modes": finest.modes,
                                "reference_conditions": finest.reference_conditions},
            "stored_dt_s": STORED_DT, "band_hz": BAND_HZ, "signals": {n: s.column for n, s in REFERENCE_SIGNALS[example].items()},
            "measure": "e = ||y_coarse - y_fine|| / ||y_fine - mean||; e^2 = 1 - R^2", "convergence": table,
            "reference_histories": runs[finest]}


def table_text(result: dict) -> str:
    band = f"{result['band_hz']:g} Hz"
    rows = [f"{result['example']}: reference {result['reference']}; change e between successive levels "
            f"(e² = 1 - R²), observed order p, estimated error of the finest level; all content / below {band}",
            f"{'signal':<8}{'study':<10}{'e(1->2)':>10}{'e(2->3)':>10}{'p':>6}{'err':>10}   |"
            f"{'e(1->2)':>10}{'e(2->3)':>10}{'p':>6}{'err':>10}  levels"]
    for name, studies in result["convergence"].items():
        rows.append(f"{name:<8}share of the signal's norm above {band}: {studies['share_above_band']:.3e}")
        for kind, s in studies.items():
            if kind == "share_above_band":
                continue
            cells = []
            for suffix in ("", "_below_band"):
                e = s["changes" + suffix]
                if len(e) == 1:
                    cells.append(f"{e[0]:10.3e}{'':>26}")
                    continue
                err = s["estimated_error_of_finest" + suffix]
                cells.append(f"{e[0]:10.3e}{e[1]:10.3e}{s['observed_order' + suffix]:6.2f}"
                             + (f"{err:10.2e}" if err else f"{'-':>10}"))
            rows.append(f"{'':<8}{kind:<10}{cells[0]}   |{cells[1]}  {' -> '.join(s['levels'])}")
    return "\n".join(rows)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("example", choices=list(REFERENCE_SIGNALS))
    args = p.parse_args(argv)
    result = study(args.example, log=lambda m: print(m, file=sys.stderr, flush=True))
    histories = result.pop("reference_histories")
    write_histories(csv_path(args.example), histories, int(round(STORED_DT / plan(args.example)[0].dt)))
    csv_path(args.example).with_suffix(".json").write_text(json.dumps(result, indent=2) + "\n")
    print(table_text(result))


if __name__ == "__main__":
    main()
