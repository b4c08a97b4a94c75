#!/usr/bin/env python3
"""What geometric stiffening by load cases changes (issue 22, docs/accuracy.md): the paper's two
examples with and without the effect, judged against their converged references (which have no
pre-stress: linear FFR), and against each other; the load ratios the advisor sees.

    python benchmarks/stiffening.py --out DIR [--quick]

- Example 4.1 on Euler-Bernoulli elements: the paper's 41 elements (`ffr`, dt = 1e-4 s) and the
  issue's 164 elements in 12 free-free modes (`ffr-reduced`, modal, mean-axis, dt = 2.5e-5 s).
- Example 4.2: the slider-crank as its scene (`ibs`, 41 elements, dt = 1e-4 s), energy included.

Writes DIR/stiffening.json and prints the table docs/accuracy.md quotes.
"""
import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import log, machine, write_json  # noqa: E402
from fibs.reference import SIGNALS, csv_path, on_common_times, read_histories  # noqa: E402
from stepper.model.load_cases import LoadRatios  # noqa: E402
from fibs.metrics import r_squared  # noqa: E402

BEAM_CASES = {"41 el, ffr, dt 1e-4": dict(method="ffr", dt=1e-4, elements=41),
              "164 el, 12 modes, dt 2.5e-5": dict(method="ffr-reduced", dt=2.5e-5, elements=164, size=12,
                                                  basis="modal", reference_conditions="mean-axis")}


def run(example, case, stiffening, duration):
    from fibs.body_sources import example_body
    from fibs.examples import EXAMPLES
    from stepper.solve.newmark import Newmark
    from stepper.simulate import simulate

    options = dict(case)
    method, dt, size = options.pop("method"), options.pop("dt"), options.pop("size", 5)
    spec = EXAMPLES[example]
    body = example_body(spec.body, method, size, dt, duration, shear="euler-bernoulli", **options)
    ex = spec.build(body, method, dt, duration, stiffening=stiffening)
    out = simulate(ex.problem, Newmark(dt), duration, ex.sensors, method, show_progress=False)
    signals = {"time_s": out.recorder.arrays()["time"]}
    signals.update({s.column: s.get(out.recorder) for s in SIGNALS[example].values()})
    name = "beam" if example == "paper-beam" else "coupler"
    b = next(b for b in ex.problem.bodies if b.name == name)
    ratios = LoadRatios(b.M_ff, b.K_ff, b.K_G)(out.recorder.load_case_coefficients(name))
    a = out.recorder.arrays()
    return signals, {"wall_s": out.stats["wall_s"], "mean_iterations": out.stats["mean_iterations"],
                     "load_ratio_max": float(ratios[:, 0].max()), "compressive_ratio_max": float(ratios[:, 1].max()),
                     # after the loads (the pulse ends at 0.02 s): no work in or out
                     "energy_ptp_over_peak_kinetic": float(np.ptp(a["total"][a["time"] > 0.03]) / a["kinetic"].max())}


def compare(example, on, off):
    reference = read_histories(csv_path(example))
    out = {}
    for key, signal in SIGNALS[example].items():
        ref, with_ = on_common_times(reference, on)
        _, without = on_common_times(reference, off)
        out[key] = {"r2_with": r_squared(ref[signal.column], with_[signal.column]),
                    "r2_without": r_squared(ref[signal.column], without[signal.column]),
                    "r2_with_against_without": r_squared(off[signal.column], on[signal.column])}
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True)
    p.add_argument("--quick", action="store_true", help="0.1 s of each run")
    args = p.parse_args(argv)
    results = {}
    cases = [("paper-beam", name, case) for name, case in BEAM_CASES.items()]
    cases.append(("paper-slider-crank", "41 el, ibs, dt 1e-4", dict(method="ibs", dt=1e-4, elements=41)))
    for example, name, case in cases:
        duration = 0.1 if args.quick else (0.8 if example == "paper-beam" else 0.5)
        log(f"stiffening: {example} {name}, {duration:g} s, with and without the effect ...")
        (on, stats_on), (off, stats_off) = (run(example, case, s, duration) for s in (True, False))
        results[f"{example} {name}"] = {"with": stats_on, "without": stats_off, "signals": compare(example, on, off)}
    rows = [f"{'run':<44}{'signal':<12}{'R2 with':>14}{'R2 without':>14}{'R2 w/ vs w/o':>14}{'r max':>10}"
            f"{'P/Pcr max':>11}{'it w/':>7}{'it w/o':>7}"]
    for key, r in results.items():
        for signal, v in r["signals"].items():
            rows.append(f"{key:<44}{signal:<12}{v['r2_with']:14.8f}{v['r2_without']:14.8f}"
                        f"{v['r2_with_against_without']:14.8f}{r['with']['load_ratio_max']:10.2e}"
                        f"{r['with']['compressive_ratio_max']:11.2e}{r['with']['mean_iterations']:7.2f}"
                        f"{r['without']['mean_iterations']:7.2f}")
    table = "\n".join(rows)
    print(table)
    Path(args.out).mkdir(parents=True, exist_ok=True)
    write_json(Path(args.out) / "stiffening.json", {"machine": machine(), "results": results, "table": table})


if __name__ == "__main__":
    main()
