#!/usr/bin/env python3
"""An independent peer for SP1 (issue 23, the paper beam in space): Exudyn's geometrically
exact 3D beam (ObjectBeamGeometricallyExact: a shear-deformable Simo-Reissner beam, two rigid-
body nodes per element, compiled C++), refined in elements and time step until it converges,
stored as data/reference/sp1_exudyn.csv (+ .json) for tests/test_spatial_peer.py.

    benchmarks/spatial_peers.py --out DIR [--python PY] [--store]

Why this element: load (c) is a torque about the beam's axis, so the peer must carry torsion
and the section's polar inertia; Exudyn's 3D ANCF cable (ObjectANCFCable) has no torsion dof.
The beam has 6 dofs per node (position, and Euler parameters NodeRigidBodyEP; the Lie-group node
NodeRigidBodyRotVecLG fails in the first step of Exudyn's implicit solver), its section is the
project's circle (EA, kappa G A with kappa = 6 (1 + nu) / (7 + 6 nu), G J with J = I_p, E I,
rotary inertia rho diag(I_p, I, I), rho A), and it is solved as peers.py solves the planar
cable (the trapezoidal rule at a fixed step, peers.exudyn_settings). Exudyn is no dependency
of the project: install it in a separate venv and pass its interpreter (peers.py says how).

SP1: free, no gravity, at rest along +X from the origin (L = 1 m, r = 5 mm, E = 70 GPa,
rho = 2780 kg/m^3, nu = 0.33); at the tip, directions fixed in the inertial frame: (a) Eq. 29's
triangle along +Y, 10 N peak at 0.01 s; (b) along +Z, 5 N peak, from 0.2 s; (c) a torque about
+X, 0.005 N m peak, from 0; 0.8 s. Each level is a fresh process (kept in DIR, so an
interrupted study resumes). Studies as data/reference/converged.py's: the change between
successive levels e = ||y_coarse - y_fine|| / ||y_fine - mean|| of the worst of the three
components (e^2 = 1 - R^2 of that component), observed order p = log2(e_1 / e_2), estimated
error of the finest level e_2^2 / (e_1 - e_2):
- mesh: ELEMENTS at MESH_DT; time: STEPS on TIME_ELEMENTS elements. The step converges slowly:
  the bending modes up to 500 Hz keep their phase over 0.8 s only below dt ~ 2.5e-5 s (at
  1e-4 s the trapezoidal rule's period error of the 400 Hz mode, (omega dt)^2 / 12 = 0.5 %,
  is 1.6 periods by the end), as for the planar reference (converged.py refines to 6.25e-6 s);
- stored: the finest mesh at MESH_DT or TIME_ELEMENTS at the finest step, whichever has the
  smaller estimated error (mesh + step), both over 0.8 s and over the first WINDOW s;
- planar: load (a) alone on the stored level's mesh and step; its in-plane tip velocity against
  the planar converged reference data/reference/paper_beam_converged.csv (a check of the
  peer's set-up), stored beside SP1's histories as planar_tip_velocity_y_m_per_s; and its mesh
  study at PLANAR_DT.
Writes DIR/spatial_peers.json; with --store also data/reference/sp1_exudyn.{csv,json}.
"""
import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import ROOT, log, machine, write_json  # noqa: E402
from peers import DURATION, E, RADIUS, RHO, L, exudyn_missing, exudyn_settings, pulse, run_child  # noqa: E402

NU = 0.33
ELEMENTS = (32, 64, 128)  # the mesh study, at MESH_DT
STEPS = (1e-4, 5e-5, 2.5e-5)  # s: the time study, on TIME_ELEMENTS
# Newton stalls (relative error ~2e-5 after 25 iterations) on 256 elements in the first steps and on
# 128 elements at 2.5e-5 s later in the run: the finest mesh is run at the middle step, the finest
# step on the middle mesh
MESH_DT, TIME_ELEMENTS = STEPS[1], ELEMENTS[1]
PLANAR_DT = 1e-4  # s: the planar limit's mesh study (load (a) alone)
WINDOW = 0.4  # s: the errors also over [0, WINDOW] (all three loads act in it), for shorter comparisons
LOADS = {"a": ("force", 1, 10.0, 0.0), "b": ("force", 2, 5.0, 0.2), "c": ("torque", 0, 0.005, 0.0)}  # axis, peak, start
VECTORS = {"position": ("Position", "m"), "velocity": ("Velocity", "m_per_s"),
           "acceleration": ("Acceleration", "m_per_s2"), "angular_velocity": ("AngularVelocity", "rad_per_s")}
STORED_DT = 1e-4  # s: the stored histories' sampling (SP1's step)
STORE = ROOT / "data" / "reference" / "sp1_exudyn"


def column(quantity, axis):
    return f"tip_{quantity}_{'xyz'[axis]}_{VECTORS[quantity][1]}"


def child(elements, dt, loads, path):
    """One Exudyn run of SP1 with ``loads`` (a subset of "abc") in this process: the tip's
    histories to ``path`` (npz), its wall time and set-up as JSON on stdout."""
    import exudyn as exu
    from exudyn.itemInterface import (LoadForceVector, LoadTorqueVector, MarkerNodeRigid, NodeRigidBodyEP,
                                      ObjectBeamGeometricallyExact, SensorNode)

    area, second = np.pi * RADIUS**2, np.pi * RADIUS**4 / 4
    polar, shear_modulus, kappa = 2 * second, E / (2 * (1 + NU)), 6 * (1 + NU) / (7 + 6 * NU)
    section = exu.BeamSection()
    section.stiffnessMatrix = np.diag([E * area, kappa * shear_modulus * area, kappa * shear_modulus * area,
                                       shear_modulus * polar, E * second, E * second])
    section.inertia = RHO * np.diag([polar, second, second])
    section.massPerLength = RHO * area
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    h = L / elements
    nodes = [mbs.AddNode(NodeRigidBodyEP(referenceCoordinates=[i * h, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]))
             for i in range(elements + 1)]
    for a, b in zip(nodes[:-1], nodes[1:]):
        mbs.AddObject(ObjectBeamGeometricallyExact(nodeNumbers=[a, b], length=h, sectionData=section))
    tip = mbs.AddMarker(MarkerNodeRigid(nodeNumber=nodes[-1]))

    def vector(kind):
        active = [LOADS[k][1:] for k in loads if LOADS[k][0] == kind]
        return lambda mbs, t, load: [sum(pulse(t, peak, start) for axis, peak, start in active if axis == i)
                                     for i in range(3)]

    mbs.AddLoad(LoadForceVector(markerNumber=tip, loadVector=[0.0] * 3, bodyFixed=False,
                                loadVectorUserFunction=vector("force")))
    mbs.AddLoad(LoadTorqueVector(markerNumber=tip, loadVector=[0.0] * 3, bodyFixed=False,
                                 loadVectorUserFunction=vector("torque")))
    sensors = {q: mbs.AddSensor(SensorNode(nodeNumber=nodes[-1], storeInternal=True,
                                           outputVariableType=getattr(exu.OutputVariableType, kind)))
               for q, (kind, _) in VECTORS.items()}
    mbs.Assemble()
    t0 = time.perf_counter()
    settings = exudyn_settings(exu, dt)
    settings.linearSolver.solverType = exu.LinearSolverType.EigenSparse  # 6 (n + 1) + n + 1 coordinates, banded
    settings.timeIntegration.newton.relativeTolerance = 1e-6  # 1e-8 stalls at 2.9e-8 (128 elements, t = 0.316 s)
    exu.SolveDynamic(mbs, settings)
    wall = time.perf_counter() - t0
    data = {q: mbs.GetSensorStoredData(s) for q, s in sensors.items()}
    np.savez(path, time_s=data["position"][:, 0],
             **{column(q, i): d[:, 1 + i] for q, d in data.items() for i in range(3)})
    print(json.dumps({"wall_s": wall, "exudyn": exu.config.Version(), "coordinates": mbs.systemData.ODE2Size(),
                      "steps": int(round(DURATION / dt))}))


def level(python, out, elements, dt, loads="abc"):
    """The histories of one level (kept in ``out``) and its run's record."""
    path = Path(out) / f"sp1-{loads}-{elements}el-dt{dt:g}.npz"
    meta = path.with_suffix(".json")
    if not path.exists():
        log(f"spatial peers: {loads} {elements} elements, dt {dt:g} s ...")
        meta.write_text(json.dumps(run_child(python, __file__, elements, dt, loads, path)))
    with np.load(path) as z:
        histories = {k: z[k] for k in z.files}
    return histories, {"elements": elements, "dt_s": dt, "loads": loads, **json.loads(meta.read_text())}


def change(coarse, fine, columns, until=DURATION):
    """The largest e of ``columns`` (each against its own norm about its mean) on the sample
    times the two levels share up to ``until`` (s)."""
    from fibs.signals import on_common_times

    c, f = on_common_times(coarse, fine)
    keep = f["time_s"] <= until + 1e-9
    return max(float(np.linalg.norm(c[k][keep] - f[k][keep]) / np.linalg.norm(f[k][keep] - f[k][keep].mean()))
               for k in columns)


def study_table(runs, columns, until=DURATION):
    """Changes, observed order and estimated error of the finest level for each quantity."""
    out = {"levels": [f"{r[1]['elements']}el-dt{r[1]['dt_s']:g}" for r in runs]}
    for name, cols in columns.items():
        e = [change(a[0], b[0], cols, until) for a, b in zip(runs, runs[1:])]
        out[name] = {"changes": e, "observed_order": float(np.log2(e[0] / e[1])),
                     "estimated_error_of_finest": e[1] ** 2 / (e[0] - e[1]) if e[0] > e[1] else None}
    return out


def estimated(table):
    """A study's estimated error of its finest level, or its last change where the changes do not fall."""
    return table["estimated_error_of_finest"] or table["changes"][-1]


def short_of_finest(table, index):
    """The estimated error of a study's level ``index``: its changes from there on plus the finest's error."""
    return sum(table["changes"][index:]) + estimated(table)


def planar_check(histories):
    """R² of the peer's in-plane tip velocity and acceleration (load (a) alone) against the
    planar converged reference, all content and below its 500 Hz band."""
    from fibs.reference import REFERENCE_SIGNALS, csv_path, read_histories
    from fibs.signals import accuracy

    run = {"time_s": histories["time_s"], "tip_velocity_y_m_per_s": histories[column("velocity", 1)],
           "tip_acceleration_y_m_per_s2": histories[column("acceleration", 1)]}
    return accuracy(REFERENCE_SIGNALS["paper-beam"], read_histories(csv_path("paper-beam")), run, band=True)


def every_stored_dt(histories, name):
    times = histories["time_s"]
    return histories[name][np.abs(times / STORED_DT - np.rint(times / STORED_DT)) < 1e-6]


def store(histories, planar, record):
    """The converged level's histories every STORED_DT (8 significant digits: the peer's error is
    above 1e-3), the planar limit's in-plane tip velocity, and how they were made."""
    names = ["time_s"] + [column(q, i) for q in VECTORS for i in range(3)]
    rows = np.column_stack([every_stored_dt(histories, n) for n in names]
                           + [every_stored_dt(planar, column("velocity", 1))])
    np.savetxt(STORE.with_suffix(".csv"), rows, fmt="%.7e", delimiter=",",
               header=",".join(names + ["planar_tip_velocity_y_m_per_s"]), comments="")
    write_json(STORE.with_suffix(".json"), record)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True)
    parser.add_argument("--python", default=os.environ.get("FIBS_EXUDYN_PYTHON", sys.executable))
    parser.add_argument("--store", action="store_true", help="write data/reference/sp1_exudyn.{csv,json}")
    parser.add_argument("--child", nargs=4, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        return child(int(args.child[0]), float(args.child[1]), args.child[2], args.child[3])
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    missing = exudyn_missing(args.python)
    if missing:
        log(f"spatial peers: {missing}")
        write_json(out / "spatial_peers.json", {"machine": machine(), "skipped": "exudyn not importable"})
        return 0
    columns = {q: [column(q, i) for i in range(3)] for q in ("velocity", "acceleration", "angular_velocity")}
    mesh = [level(args.python, out, n, MESH_DT) for n in ELEMENTS]
    steps = [level(args.python, out, TIME_ELEMENTS, dt) for dt in STEPS]
    convergence, error = {}, {}
    for window, until in (("0.8 s", DURATION), (f"first {WINDOW:g} s", WINDOW)):
        studies = convergence[window] = {"mesh": study_table(mesh, columns, until),
                                         "time": study_table(steps, columns, until)}
        # the finest mesh at MESH_DT: its own mesh error, and the step error from MESH_DT down
        fine_mesh = {q: estimated(studies["mesh"][q]) + short_of_finest(studies["time"][q], STEPS.index(MESH_DT))
                     for q in columns}
        # TIME_ELEMENTS at the finest step: the mesh error from TIME_ELEMENTS up, and its step error
        fine_step = {q: short_of_finest(studies["mesh"][q], ELEMENTS.index(TIME_ELEMENTS))
                     + estimated(studies["time"][q]) for q in columns}
        error[window] = {"finest mesh": fine_mesh, "finest step": fine_step}
    candidates = {"finest mesh": (mesh[-1], ELEMENTS[-1], MESH_DT),
                  "finest step": (steps[-1], TIME_ELEMENTS, STEPS[-1])}
    chosen = min(candidates, key=lambda c: error["0.8 s"][c]["velocity"])
    (stored_histories, stored_record), elements, dt = candidates[chosen]
    planar_mesh = [level(args.python, out, n, PLANAR_DT, "a") for n in ELEMENTS]
    convergence["planar mesh"] = study_table(planar_mesh, {"planar_velocity": [column("velocity", 1)]})
    planar_histories, planar_record = level(args.python, out, elements, dt, "a")
    planar = {**planar_check(planar_histories), "level": planar_record,  # SP1's error there bounds the planar's
              "estimated_error_velocity": error["0.8 s"][chosen]["velocity"]}
    record = {"benchmark": "SP1 (issue 23): the paper beam in space, loads (a), (b), (c)",
              "peer": f"exudyn {stored_record['exudyn']} ObjectBeamGeometricallyExact, NodeRigidBodyEP",
              "command": "benchmarks/spatial_peers.py --out DIR --python PY --store",
              "elements": stored_record["elements"], "dt_s": stored_record["dt_s"], "stored_dt_s": STORED_DT,
              "integrator": "trapezoidal rule (generalised-alpha, spectral radius 1, Newmark), fixed step",
              "section": {"kappa": "6 (1 + nu) / (7 + 6 nu)", "J": "I_p = pi r^4 / 2",
                          "rotary_inertia": "rho diag(I_p, I, I)"},
              "measure": "e = ||y_coarse - y_fine|| / ||y_fine - mean||, the largest of the 3 components; "
                         "e^2 = 1 - R^2 of that component",
              "convergence": convergence,
              "estimated_error": {**error["0.8 s"][chosen], "stored": chosen, "candidates": error,
                                  "how": "a study's estimated error of its finest level is e_2^2 / (e_1 - e_2) (or "
                                         "e_2 where the changes do not fall); a level short of a study's finest "
                                         "adds the study's last change"},
              "planar_limit": planar, "stored_run": stored_record, "machine": machine()}
    write_json(out / "spatial_peers.json", record)
    for window, studies in convergence.items():
        for study, table in (studies.items() if window != "planar mesh" else [("mesh", studies)]):
            for q, t in table.items():
                if q != "levels":
                    log(f"{window:<11} {study:<5} {q:<17} e {t['changes'][0]:.3e} {t['changes'][1]:.3e}  "
                        f"p {t['observed_order']:.2f}  err {t['estimated_error_of_finest'] or float('nan'):.2e}  "
                        f"({' -> '.join(table['levels'])})")
    log(f"stored: {chosen} ({stored_record['elements']} elements, dt {stored_record['dt_s']:g} s), estimated "
        f"error {json.dumps(error['0.8 s'][chosen])}")
    log(f"planar limit (load (a) alone) against {Path('data/reference/paper_beam_converged.csv')}: "
        f"R²(V) {planar['r2_v']:.7f}, R²(A) {planar['r2_a']:.5f}, below 500 Hz {planar['r2_a_band']:.6f}")
    if args.store:
        store(stored_histories, planar_histories, record)
    return 0


if __name__ == "__main__":
    sys.exit(main())
