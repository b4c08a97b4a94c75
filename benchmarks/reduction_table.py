"""Lowest frequencies of the Lagrange-reduced auxiliary structure against the full model, k = 3..16.

    python benchmarks/reduction_table.py --out DIR

Prints the table and writes reduction_table.json (Hz) for both paper bodies.
"""
import argparse
import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _common import log, machine, write_json  # noqa: E402
from fibs.presets import BODIES, build_fe_model  # noqa: E402
from irf_gen.held import hold  # noqa: E402
from irf_gen.inertia import floating_frame_inertia  # noqa: E402
from irf_gen.irf import normal_modes  # noqa: E402
from irf_gen.reduction import reduction  # noqa: E402
from irf_gen.reference_conditions import constrained_basis, reference_constraints  # noqa: E402

KS = (3, 4, 5, 6, 8, 10, 12, 14, 16)


def frequencies(model, basis, count=4):
    d = floating_frame_inertia(model, basis)
    return normal_modes(d["M_ff"], d["K_ff"], count)[0] / (2 * np.pi)


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True)
    p.add_argument("--quick", action="store_true", help="(same sizes: it takes seconds)")
    args = p.parse_args(argv)
    started = machine()
    table = {}
    for name, spec in BODIES.items():
        model = build_fe_model(spec)
        full = frequencies(model, constrained_basis(reference_constraints(model, spec.reference_conditions)))
        rows = {"full": full.tolist()}
        log(f"{name} ({spec.reference_conditions}): lowest frequencies, Hz (relative error)")
        log(f"  {'full':>6} " + "  ".join(f"{f:12.5f}" for f in full))
        for k in KS:
            f = frequencies(model, reduction(hold(model, spec.reference_conditions), k).T)
            rows[f"k={k}"] = f.tolist()
            log(f"  {'k=' + str(k):>6} " + "  ".join(f"{fi:12.5f}" for fi in f) + "   ("
                + ", ".join(f"{e:.1e}" for e in f[: full.size] / full[: f.size] - 1) + ")")
        table[name] = rows
    result = {"benchmark": "reduction_table", "units": "Hz", "bodies": table, "machine": started,
              "load_average_at_end": list(os.getloadavg())}
    write_json(Path(args.out) / "reduction_table.json", result)
    return result


if __name__ == "__main__":
    main()
