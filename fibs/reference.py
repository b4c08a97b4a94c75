"""Converged references of the paper's examples (data/reference/converged.py makes them):
their signals, one run of an example at a chosen mesh and time step, and the stored histories.

Each signal is a function of a run's Recorder with its kind (position, velocity, acceleration:
the derivative order decides how Newton's tolerance shows in it) and a label with its unit.
"""
import csv
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

REFERENCE_DIR = Path(__file__).resolve().parent.parent / "data" / "reference"
BAND_HZ = 500.0  # the paper's spectra (Fig. 7) end here; above it the pulse leaves undamped ringing
STORED_DT = 5e-5  # s: the stored references' sampling, and the runs' histories kept to judge them


def band_split(y: np.ndarray, dt: float, hz: float = BAND_HZ) -> tuple[np.ndarray, np.ndarray]:
    """y's content at and below ``hz`` and above it (FFT over the record, no window)."""
    spectrum = np.fft.rfft(y)
    high = np.fft.rfftfreq(y.size, dt) > hz
    low = np.fft.irfft(np.where(high, 0.0, spectrum), y.size)
    return low, y - low


@dataclass(frozen=True)
class Signal:
    column: str  # CSV column, with its unit
    kind: str  # "position" | "velocity" | "acceleration"
    get: object  # Recorder -> array


SIGNALS = {
    "paper-beam": {
        "v": Signal("tip_velocity_y_m_per_s", "velocity", lambda r: r.point("tip")["velocity"][:, 1]),
        "a": Signal("tip_acceleration_y_m_per_s2", "acceleration", lambda r: r.point("tip")["acceleration"][:, 1])},
    "paper-slider-crank": {
        "v": Signal("coupler_mid_velocity_y_m_per_s", "velocity",
                    lambda r: r.point("coupler_mid")["velocity"][:, 1]),
        "a": Signal("coupler_mid_acceleration_y_m_per_s2", "acceleration",
                    lambda r: r.point("coupler_mid")["acceleration"][:, 1]),
        "deflection": Signal("coupler_mid_deflection_m", "position", lambda r: r.point("coupler_mid")["deflection"]),
        "omega": Signal("crank_rate_rad_per_s", "velocity", lambda r: r.angle("crank")["angular_velocity"])},
}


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
    from stepper.methods import coordinate_set_of
    from stepper.newmark import Newmark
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
    signals = {"time_s": out.recorder.arrays()["time"]}
    signals.update({s.column: s.get(out.recorder) for s in SIGNALS[example].values()})
    return Run(signals, wall, out.stats, *matrices)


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


def on_common_times(reference: dict, run: dict) -> tuple[dict, dict]:
    """Both histories at the sample times they share (multiples of the finer step, to 1e-6 of it)."""
    t_ref, t_run = reference["time_s"], run["time_s"]
    step = min(t_ref[1] - t_ref[0], t_run[1] - t_run[0])
    index = []
    for t in (t_ref, t_run):
        n = np.rint(t / step).astype(np.int64)
        index.append(np.where(np.abs(t - n * step) <= 1e-6 * step, n, -1))
    _, i_ref, i_run = np.intersect1d(index[0][index[0] >= 0], index[1][index[1] >= 0], return_indices=True)
    i_ref, i_run = np.flatnonzero(index[0] >= 0)[i_ref], np.flatnonzero(index[1] >= 0)[i_run]
    if i_ref.size < 2:
        raise ValueError("the reference and the run share fewer than 2 sample times")
    return {k: v[i_ref] for k, v in reference.items()}, {k: v[i_run] for k, v in run.items()}
