#!/usr/bin/env python3
"""A compiled peer on paper example 4.1: Exudyn's planar ANCF cable (geometrically exact
Euler-Bernoulli beam, compiled C++), when it is installed, beside this project's `ffr`.

    benchmarks/peers.py --out DIR [--python PY]

Exudyn is no dependency of the project: install it in a separate venv (``python3 -m venv
/opt/exu && /opt/exu/bin/pip install exudyn``) and pass that interpreter with ``--python``
(default: $FIBS_EXUDYN_PYTHON, else this one). If it cannot import exudyn the benchmark says
so and skips the peer. Each peer point is a fresh process: the free beam (L = 1 m, r = 5 mm,
E = 70 GPa, rho = 2780 kg/m^3) hit at its tip by Eq. 29's triangle pulse, 0.8 s, trapezoidal
rule (generalised-alpha with spectral radius 1, Newmark beta = 1/4), at several element counts
and time steps. Its tip velocity and acceleration (y) are judged as `fibs pareto` judges every
point (fibs.signals.accuracy against data/reference/paper_beam_converged.csv).

Writes DIR/peers.json (one entry per point: elements, dt, wall time of the solve, R², RAAE),
which `fibs pareto paper-beam --peers DIR/peers.json` draws into the front.
"""
import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import log, machine, write_json  # noqa: E402

L, RADIUS, E, RHO = 1.0, 5e-3, 70e9, 2780.0  # m, m, Pa, kg/m^3 (paper section 4.1)
POINTS = [(8, 1e-4), (16, 1e-4), (41, 1e-4), (41, 5e-5), (16, 2e-4)]  # (elements, dt s)
DURATION = 0.8  # s


def pulse(t, peak=10.0, start=0.0):
    """Eq. 29's triangle (N, or N m for a torque), scaled to ``peak`` and delayed to ``start`` (s):
    rising for 0.01 s, falling for 0.01 s (peak 10: 1000 t up to 0.01 s, 20 - 1000 t up to 0.02 s)."""
    s = (t - start) / 0.01
    return peak * (s if 0.0 <= s <= 1.0 else (2.0 - s if 1.0 < s <= 2.0 else 0.0))


def exudyn_settings(exu, dt, duration=DURATION):
    """The peers' solver: the trapezoidal rule (generalised-alpha with spectral radius 1, Newmark
    beta = 1/4) at a fixed step ``dt`` (s), tight Newton tolerances, sensors stored every step."""
    s = exu.SimulationSettings()
    s.timeIntegration.endTime = duration
    s.timeIntegration.numberOfSteps = int(round(duration / dt))
    s.timeIntegration.generalizedAlpha.spectralRadius = 1.0
    s.timeIntegration.generalizedAlpha.useNewmark = True
    s.timeIntegration.verboseMode = 0
    s.timeIntegration.adaptiveStep = False
    s.timeIntegration.newton.relativeTolerance = 1e-8
    s.timeIntegration.newton.absoluteTolerance = 1e-6  # N: the axial forces round off at EA eps ~ 1e-9 N
    s.solution.file.write = False
    s.solution.sensors.writePeriod = dt
    return s


def exudyn_missing(python) -> str:
    """Why ``python`` cannot run a peer (one line), or '' when it imports exudyn."""
    probe = subprocess.run([python, "-c", "import exudyn"], capture_output=True, text=True)
    return (f"exudyn does not import with {python}; skipped (install it in a separate venv and pass --python or "
            "set FIBS_EXUDYN_PYTHON)") if probe.returncode else ""


def run_child(python, script, *args) -> dict:
    """Run ``script --child ARGS`` with ``python`` (a fresh process per peer point): its last line's JSON."""
    run = subprocess.run([python, str(script), "--out", "-", "--child", *map(str, args)],
                         capture_output=True, text=True)
    if run.returncode:
        tail = (run.stderr.strip().splitlines() or ["no output"])[-1]
        raise RuntimeError(f"{Path(script).name} --child {' '.join(map(str, args))} failed: {tail}")
    return json.loads(run.stdout.strip().splitlines()[-1])


def child(elements, dt):
    """One Exudyn run in this process; prints its JSON."""
    import time

    import exudyn as exu
    from exudyn.itemInterface import LoadForceVector, MarkerNodePosition, NodePoint2DSlope1, ObjectANCFCable2D, SensorNode

    area, second = np.pi * RADIUS**2, np.pi * RADIUS**4 / 4
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    h = L / elements
    nodes = [mbs.AddNode(NodePoint2DSlope1(referenceCoordinates=[i * h, 0.0, 1.0, 0.0])) for i in range(elements + 1)]
    for a, b in zip(nodes[:-1], nodes[1:]):
        mbs.AddObject(ObjectANCFCable2D(massPerLength=RHO * area, bendingStiffness=E * second,
                                        axialStiffness=E * area, length=h, nodeNumbers=[a, b]))
    tip = mbs.AddMarker(MarkerNodePosition(nodeNumber=nodes[-1]))
    mbs.AddLoad(LoadForceVector(markerNumber=tip, loadVector=[0.0, 0.0, 0.0],
                                loadVectorUserFunction=lambda mbs, t, load: [0.0, pulse(t), 0.0]))
    sensors = {kind: mbs.AddSensor(SensorNode(nodeNumber=nodes[-1], storeInternal=True,
                                              outputVariableType=getattr(exu.OutputVariableType, kind)))
               for kind in ("Velocity", "Acceleration")}
    mbs.Assemble()
    s = exudyn_settings(exu, dt)
    t0 = time.perf_counter()
    exu.SolveDynamic(mbs, s)
    wall = time.perf_counter() - t0
    v, a = (mbs.GetSensorStoredData(sensors[k]) for k in ("Velocity", "Acceleration"))
    print(json.dumps({"wall_s": wall, "time": v[:, 0].tolist(), "vy": v[:, 2].tolist(), "ay": a[:, 2].tolist(),
                      "exudyn": exu.config.Version(), "dofs": 4 * (elements + 1)}))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True)
    parser.add_argument("--python", default=os.environ.get("FIBS_EXUDYN_PYTHON", sys.executable))
    parser.add_argument("--child", nargs=2, type=float, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        return child(int(args.child[0]), args.child[1])
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    missing = exudyn_missing(args.python)
    if missing:
        log(f"peers: {missing}")
        write_json(out / "peers.json", {"machine": machine(), "skipped": "exudyn not importable", "points": []})
        return 0
    from fibs.reference import REFERENCE_SIGNALS, csv_path, read_histories
    from fibs.signals import accuracy

    reference = read_histories(csv_path("paper-beam"))
    points = []
    for elements, dt in POINTS:
        r = run_child(args.python, __file__, elements, dt)
        histories = {"time_s": np.asarray(r["time"]), "tip_velocity_y_m_per_s": np.asarray(r["vy"]),
                     "tip_acceleration_y_m_per_s2": np.asarray(r["ay"])}
        point = {"peer": f"exudyn {r['exudyn']} ANCFCable2D", "elements": elements, "dofs": r["dofs"], "dt": dt,
                 "wall_s": r["wall_s"], **accuracy(REFERENCE_SIGNALS["paper-beam"], reference, histories, band=True)}
        points.append(point)
        log(f"peers: {elements:3d} elements, dt {dt:g} s: {r['wall_s']:.3f} s, R²(V) {point['r2_v']:.6f}, "
            f"R²(A) {point['r2_a']:.5f}, below 500 Hz {point['r2_a_band']:.5f}")
    write_json(out / "peers.json", {"machine": machine(), "reference": csv_path("paper-beam").name, "points": points})
    return 0


if __name__ == "__main__":
    sys.exit(main())
