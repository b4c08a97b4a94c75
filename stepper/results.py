"""Recording sensors during a run and writing result files (docs/file-format.md). SI units."""
import csv
from dataclasses import dataclass, field

import numpy as np

from stepper.h5io import atomic_h5

RESULT_FORMAT, RESULT_VERSION = "floating-ibs result", 1


@dataclass(frozen=True)
class PointSensor:
    """Inertial position, velocity and acceleration of a material point of a body; with
    ``chord`` (two body-frame points of the same body) also its signed distance from the
    chord through them (``deflection``, m, positive to the chord's left)."""

    name: str
    body: str
    point: tuple = (0.0, 0.0)  # body-frame reference coordinates, m
    chord: tuple | None = None


@dataclass
class Recorder:
    """Collects time series from the integrator's ``observe`` callback."""

    problem: object
    sensors: list
    configuration_times: tuple = ()
    rows: dict = field(default_factory=dict)

    def __post_init__(self):
        self.bodies = {b.name: (b, s) for b, s in zip(self.problem.bodies, self.problem.slices)}
        for s in self.sensors:
            if s.body not in self.bodies:
                raise ValueError(f"sensor {s.name!r} names unknown body {s.body!r}; bodies: {sorted(self.bodies)}")
        self.handles = [self.bodies[s.body][0].point(*s.point) for s in self.sensors]
        self.chords = {s.name: [self.bodies[s.body][0].point(*p) for p in s.chord] for s in self.sensors if s.chord}
        self.deflections = {name: [] for name in self.chords}
        self.local = {s.name: [] for s, h in zip(self.sensors, self.handles)
                      if h.N.shape[1] and h.N.shape[1] == self.bodies[s.body][0].n - self.bodies[s.body][0].n_frame}
        self.reactions = {j.name: [] for j in self.problem.joints}
        self.series = {k: [] for k in ("time", "kinetic", "potential", "linear", "angular")}
        self.points = {s.name: ([], [], []) for s in self.sensors}
        self.angles = {name: ([], []) for name in self.bodies}
        self.configurations = {name: ([], []) for name in self.bodies}
        self._pending_times = sorted(self.configuration_times)

    def __call__(self, step, t, Q, dQ, ddQ):
        self.series["time"].append(t)
        kin = potential = 0.0
        lin, ang = np.zeros(2), 0.0
        for name, (body, sl) in self.bodies.items():
            k, s = body.energies(Q[sl], dQ[sl])
            p, L = body.momenta(Q[sl], dQ[sl])
            kin, potential, lin, ang = kin + k, potential + s, lin + p, ang + L
            a, w = body.angle(Q[sl], dQ[sl])
            self.angles[name][0].append(a)
            self.angles[name][1].append(w)
        for key, value in zip(("kinetic", "potential", "linear", "angular"), (kin, potential, lin, ang)):
            self.series[key].append(value)
        for sensor, h in zip(self.sensors, self.handles):
            body, sl = self.bodies[sensor.body]
            for store, value in zip(self.points[sensor.name], body.point_state(h, Q[sl], dQ[sl], ddQ[sl])):
                store.append(value)
            if sensor.name in self.local:  # elastic displacement in the body frame
                self.local[sensor.name].append(h.N @ Q[sl][body.n_frame:])
            if sensor.name in self.chords:
                a, b = (body.point_state(c, Q[sl], dQ[sl], ddQ[sl])[0] for c in self.chords[sensor.name])
                p, d = self.points[sensor.name][0][-1] - a, b - a
                self.deflections[sensor.name].append((d[0] * p[1] - d[1] * p[0]) / np.hypot(*d))
        i = 0
        for j in self.problem.joints:  # force on the joint's first body, inertial, N
            self.reactions[j.name].append(-self.problem.multipliers[i:i + j.n_eq].copy())
            i += j.n_eq
        while self._pending_times and t >= self._pending_times[0] - 1e-12:
            self._pending_times.pop(0)
            for name, (body, sl) in self.bodies.items():
                self.configurations[name][0].append(t)
                self.configurations[name][1].append(body.nodal_positions(Q[sl]))

    def arrays(self) -> dict:
        a = {k: np.asarray(v) for k, v in self.series.items()}
        a["total"] = a["kinetic"] + a["potential"]
        return a

    def point(self, name) -> dict:
        pos, vel, acc = (np.asarray(v) for v in self.points[name])
        out = {"position": pos, "velocity": vel, "acceleration": acc}
        if name in self.deflections:
            out["deflection"] = np.asarray(self.deflections[name])
        if name in self.local:
            out["displacement"] = np.asarray(self.local[name])
        return out

    def angle(self, body) -> dict:
        return {"angle": np.asarray(self.angles[body][0]), "angular_velocity": np.asarray(self.angles[body][1])}


def write_result(path, rec: Recorder, attrs: dict) -> None:
    """Write the result file atomically; ``attrs['complete']`` says whether the run finished."""
    a = rec.arrays()
    with atomic_h5(path) as f:
        f.attrs.update({"format": RESULT_FORMAT, "version": RESULT_VERSION, "units": "SI", **attrs})
        f["time"] = a["time"]
        en = f.create_group("energy")
        for k in ("kinetic", "potential", "total"):
            en[k] = a[k]
        mom = f.create_group("momentum")
        mom["linear"], mom["angular"] = a["linear"].reshape(-1, 2), a["angular"]
        for s in rec.sensors:
            g = f.create_group(f"sensors/{s.name}")
            g.attrs["body"], g.attrs["point"] = s.body, s.point
            for k, v in rec.point(s.name).items():
                g[k] = v if k == "deflection" else v.reshape(-1, 2)
        for name, values in rec.reactions.items():
            f[f"joints/{name}/reaction"] = np.asarray(values)
        for name in rec.bodies:
            g = f.create_group(f"bodies/{name}")
            for k, v in rec.angle(name).items():
                g[k] = v
            times, pos = rec.configurations[name]
            if times:
                c = g.create_group("configurations")
                c["time"], c["positions"] = np.asarray(times), np.asarray(pos)


def write_csv(path, rec: Recorder) -> None:
    """The same time series as CSV, one column per component (SI units in the header)."""
    a = rec.arrays()
    cols = {"time_s": a["time"], "kinetic_J": a["kinetic"], "potential_J": a["potential"], "total_J": a["total"],
            "momentum_x_Ns": a["linear"].reshape(-1, 2)[:, 0], "momentum_y_Ns": a["linear"].reshape(-1, 2)[:, 1],
            "angular_momentum_Nms": a["angular"]}
    for name in rec.bodies:
        for k, v in rec.angle(name).items():
            cols[f"{name}.{k}_{'rad' if k == 'angle' else 'rad_per_s'}"] = v
    units = {"position": "m", "velocity": "m_per_s", "acceleration": "m_per_s2"}
    for s in rec.sensors:
        for k, v in rec.point(s.name).items():
            if k == "deflection":
                cols[f"{s.name}.deflection_m"] = v
                continue
            for i, axis in enumerate("xy"):
                cols[f"{s.name}.{k}_{axis}_{units.get(k, 'm')}"] = v.reshape(-1, 2)[:, i]
    for name, values in rec.reactions.items():
        for i, column in enumerate(np.asarray(values).T):
            cols[f"{name}.reaction_{i}_N"] = column
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        w.writerows(zip(*cols.values()))
