"""Converged references of the paper's examples (data/reference/converged.py makes them):
the signals they store (fibs.signals), one run of an example at a chosen mesh and time step,
and the stored histories.
"""
import csv
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fibs.signals import chosen, histories

REFERENCE_DIR = Path(__file__).resolve().parent.parent / "data" / "reference"
STORED_DT = 5e-5  # s: the stored references' sampling, and the runs' histories kept to judge them
# the signals each stored reference holds (its CSV columns)
REFERENCE_SIGNALS = {"paper-beam": chosen("paper-beam", ("v", "a")),
                     "paper-slider-crank": chosen("paper-slider-crank", ("v", "a", "deflection", "omega"))}


def csv_path(example: str) -> Path:
    return REFERENCE_DIR / f"{example.replace('-', '_')}_converged.csv"


@dataclass(frozen=True)
class Run:
    signals: dict  # column -> history, with "time_s"
    wall_s: float  # of simulate: set-up and steps
    stats: dict
    M_ff: np.ndarray | None  # the elastic coordinates' matrices (None for linear)
    K_ff: np.ndarray | None


def run_example(example: str, method: str, dt: float, duration: float | None = None, size: int | None = None,
                **body_options) -> Run:
    """One run of a paper example. ``body_options`` replace fields of the preset body (elements,
    reference_conditions, basis, static_correction); ``size`` is the reduction's k or modes."""
    from fibs.body_sources import example_body
    from fibs.examples import EXAMPLES
    from stepper.solve.coupling import coordinate_set_of
    from stepper.solve.newmark import Newmark
    from stepper.simulate import simulate

    spec = EXAMPLES[example]
    duration = duration or spec.duration
    body = example_body(spec.body, method, size, dt, duration, **body_options)
    try:
        cs = body.sets[coordinate_set_of(method)]
        ex = spec.build(body, method, dt, duration)
        t0 = time.perf_counter()
        out = simulate(ex.problem, Newmark(dt), duration, ex.sensors, method, show_progress=False,
                       configuration_times=(0.0,))
        wall = time.perf_counter() - t0
        matrices = (np.array(cs.M_ff), np.array(cs.K_ff))
    finally:
        body.close()
    return Run(histories(REFERENCE_SIGNALS[example], out.recorder), wall, out.stats, *matrices)


def write_histories(path: Path, signals: dict, stride: int = 1):
    """Every ``stride``-th sample of the histories, 16 significant digits."""
    names = list(signals)
    rows = np.column_stack([signals[n] for n in names])[::stride]
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        w.writerows([[f"{v:.15e}" for v in row] for row in rows])


def read_histories(path: Path) -> dict:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    data = np.array(rows[1:], dtype=float)
    return {name: data[:, i] for i, name in enumerate(rows[0])}

