#!/usr/bin/env python3
"""Floating IBS through truncated realizations: R² against FFR as the order grows.

    benchmarks/realization_orders.py --out DIR

The paper beam (123 held dofs, 0.8 s, dt = 1e-4 s): the exact Newmark realization in the
lowest m modes of the held structure (order 2m, stepper.solve.realization.newmark_realization with
``modes``), coupled by the recursive history; tip Y velocity and acceleration against `ffr`
on all 123 dofs. Writes DIR/realization_orders.json.
"""
import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import log, machine, write_json  # noqa: E402

MODES = (2, 4, 8, 16, 32, 64, 123)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True)
    args = p.parse_args(argv)
    from fibs.body_sources import example_body
    from fibs.examples import paper_beam
    from stepper.solve.integrator import ConvolutionCoordinates
    from fibs.metrics import r_squared
    from stepper.solve.newmark import Newmark
    from stepper.solve.realization import newmark_realization
    from stepper.simulate import simulate

    dt, T = 1e-4, 0.8
    body = example_body("paper-beam", "ffr", None, dt, T)

    def tip(ex):
        out = simulate(ex.problem, Newmark(dt), T, ex.sensors, show_progress=False)
        return {k: out.recorder.point("tip")[k][:, 1] for k in ("velocity", "acceleration")}, out.stats["wall_s"]

    reference, _ = tip(paper_beam(body, "ffr", dt, T))
    rows = []
    for m in MODES:
        ex = paper_beam(body, "ibs", dt, T, history="recursive")
        beam = ex.problem.bodies[0]
        realization = newmark_realization(beam.M_ff, beam.K_ff, dt, modes=m)
        ex.problem.coordinates[0] = ConvolutionCoordinates(beam, realization, dt, "recursive")
        t0 = time.perf_counter()
        got, wall = tip(ex)
        row = {"modes": m, "order": realization.order, "wall_s": wall,
               **{f"r2_{k[0]}": r_squared(reference[k], got[k]) for k in reference}}
        rows.append(row)
        log(f"realization_orders: {m:3d} modes (order {2 * m}): R2 v {row['r2_v']:.7f}, R2 a {row['r2_a']:.7f}, "
            f"{wall:.2f} s ({time.perf_counter() - t0:.1f} s with set-up)")
    body.close()
    write_json(Path(args.out) / "realization_orders.json", {"machine": machine(), "dt_s": dt, "duration_s": T,
                                                             "rows": rows})


if __name__ == "__main__":
    main()
