"""Recording sensors during a run and writing result files (docs/file-format.md). SI units."""
import csv
from dataclasses import dataclass

import numpy as np

from stepper.io.h5io import atomic_h5, replacing

RESULT_FORMAT, RESULT_VERSION = "floating-ibs result", 1
PLANAR_FRAME_COLUMNS = {"angle": 0, "angular_velocity": 1}  # of a body's observables after its energies and momenta


@dataclass(frozen=True)
class PointSensor:
    """Inertial position, velocity and acceleration of a material point of a body (in space also
    the angular velocity of the material there, inertial, where the body has an orientation); with
    ``chord`` (two body-frame points of the same body) also its signed distance from the
    chord through them (``deflection``, m, positive to the chord's left)."""

    name: str
    body: str
    point: tuple = (0.0, 0.0)  # body-frame reference coordinates, m
    chord: tuple | None = None


@dataclass
class Recorder:
    """Collects the run's states from the integrator's ``observe`` callback (times, and rows of
    Q, dQ, ddQ and the joint multipliers) into a buffer and derives the recorded series from a full
    buffer, or when asked, each body's in one call over the buffered states (bodies'
    ``observables`` and ``point_states``): the step loop only copies its state."""

    problem: object
    sensors: list
    configuration_times: tuple = ()
    buffer_states: int = 512

    def __post_init__(self):
        self.bodies = {b.name: (b, s) for b, s in zip(self.problem.bodies, self.problem.slices)}
        # (linear, angular) momentum components: planar (2, 1), spatial (3, 3); the frame's columns by name
        self.momentum_components = getattr(self.problem, "momentum_components", (2, 1))
        self.frame_columns = getattr(self.problem, "frame_columns", PLANAR_FRAME_COLUMNS)
        for s in self.sensors:
            if s.body not in self.bodies:
                raise ValueError(f"sensor {s.name!r} names unknown body {s.body!r}; bodies: {sorted(self.bodies)}")
        self.handles = [self.bodies[s.body][0].point(*s.point) for s in self.sensors]
        self.chords = {s.name: [self.bodies[s.body][0].point(*p) for p in s.chord] for s in self.sensors if s.chord}
        self.local = {s.name for s, h in zip(self.sensors, self.handles)
                      if h.N.shape[1] and h.N.shape[1] == self.bodies[s.body][0].n - self.bodies[s.body][0].n_frame}
        n, m = self.problem.n, self.problem.n_constraints
        self.columns = {"time": slice(0, 1), "Q": slice(1, 1 + n), "dQ": slice(1 + n, 1 + 2 * n),
                        "ddQ": slice(1 + 2 * n, 1 + 3 * n), "multipliers": slice(1 + 3 * n, 1 + 3 * n + m)}
        # then each weighed body's load-case coefficients (stepper.model.load_cases, Problem.case_bodies)
        self.case_columns = {self.problem.bodies[i].name: slice(1 + sl.start, 1 + sl.stop)
                             for i, sl in self.problem.case_bodies}
        # or the step loop's own series there (a spatial Problem's energy terms: name -> column)
        self.series_columns = {name: 1 + 3 * n + m + k for name, k in getattr(self.problem, "series_columns",
                                                                               {}).items()}
        self.buffer = np.empty((self.buffer_states, 1 + 3 * n + m + self.problem.n_coefficients))
        self.count = self.buffered = 0  # states recorded, and of those not yet derived
        self.derived = {}  # name -> list of arrays, one per derivation
        # per body the times and (Q, dQ) of its coordinates at configuration_times: copies only,
        # the nodal fields are derived after the run (configurations, stepper.io.xdmf)
        self.configuration_states = {name: ([], []) for name in self.bodies}
        self._positions = {name: [] for name in self.bodies}
        self._pending_times = sorted(self.configuration_times)

    def __call__(self, times, states):
        """Record states (rows [Q, dQ, ddQ, multipliers]) at ``times`` (s)."""
        at = 0
        while at < len(times):
            if self.buffered == self.buffer.shape[0]:
                self._derive()
            k = min(len(times) - at, self.buffer.shape[0] - self.buffered)
            self.buffer[self.buffered:self.buffered + k, 0] = times[at:at + k]
            self.buffer[self.buffered:self.buffered + k, 1:] = states[at:at + k]
            self.count += k
            self.buffered += k
            at += k
        n = self.problem.n
        while self._pending_times and times[-1] >= self._pending_times[0] - 1e-12:
            i = int(np.argmax(np.asarray(times) >= self._pending_times.pop(0) - 1e-12))
            for name, (body, sl) in self.bodies.items():
                self.configuration_states[name][0].append(times[i])
                self.configuration_states[name][1].append((states[i, :n][sl].copy(), states[i, n:2 * n][sl].copy()))

    @property
    def configurations(self) -> dict:
        """Per body the configuration times and inertial node positions (n_nodes x 2, m) there,
        each derived once, when first asked for."""
        for name, (_, states) in self.configuration_states.items():
            done = self._positions[name]
            done.extend(self.bodies[name][0].nodal_positions(Q) for Q, _ in states[len(done):])
        return {name: (times, self._positions[name]) for name, (times, _) in self.configuration_states.items()}

    def _derive(self):
        """The series of the buffered states, appended to ``derived``; empties the buffer."""
        new = self.buffer[:self.buffered]
        self.buffered = 0
        Q, dQ, ddQ = (new[:, self.columns[k]] for k in ("Q", "dQ", "ddQ"))
        parts = {"time": new[:, 0].copy()}  # the buffer is reused
        totals = 0.0
        linear, angular = self.momentum_components
        summed = 2 + linear + angular  # energies and momenta, then the frame's columns
        for name, (body, sl) in self.bodies.items():
            values = body.observables(np.ascontiguousarray(Q[:, sl]), np.ascontiguousarray(dQ[:, sl]))
            totals = totals + values[:, :summed]
            parts[f"angle/{name}"] = values[:, summed:]
        parts["kinetic"], parts["potential"] = totals[:, 0], totals[:, 1]
        parts["linear"], parts["angular"] = totals[:, 2:2 + linear], totals[:, 2 + linear:summed]
        if angular == 1:
            parts["angular"] = parts["angular"][:, 0]
        for sensor, h in zip(self.sensors, self.handles):
            body, sl = self.bodies[sensor.body]
            states = [np.ascontiguousarray(x[:, sl]) for x in (Q, dQ, ddQ)]
            parts[f"point/{sensor.name}"] = body.point_states(h, *states)
            if sensor.name in self.local:  # elastic displacement in the body frame
                parts[f"local/{sensor.name}"] = states[0][:, body.n_frame:] @ h.N.T
            if sensor.name in self.chords:
                a, b = (body.point_states(c, *states)[0] for c in self.chords[sensor.name])
                p, d = parts[f"point/{sensor.name}"][0] - a, b - a
                parts[f"deflection/{sensor.name}"] = (d[:, 0] * p[:, 1] - d[:, 1] * p[:, 0]) / np.hypot(d[:, 0], d[:, 1])
        multipliers = new[:, self.columns["multipliers"]]
        loads = getattr(self.problem, "joint_loads", None)  # a spatial Problem's: force and moment per joint
        if loads is not None and self.problem.joints:
            parts.update({f"reaction/{name}": value for name, value in loads(Q, multipliers).items()})
        else:
            for j, rows in zip(self.problem.joints, self.problem.joint_rows):  # force on the joint's first body, N
                parts[f"reaction/{j.name}"] = -multipliers[:, rows]
        for name, columns in self.case_columns.items():
            parts[f"load_cases/{name}"] = new[:, columns].copy()
        for name, column in self.series_columns.items():
            parts[name] = new[:, column].copy()
        for key, value in parts.items():
            self.derived.setdefault(key, []).append(value)

    def _series(self, key, axis=0):
        if self.buffered or not self.derived:
            self._derive()
        return np.concatenate(self.derived[key], axis=axis)

    def arrays(self) -> dict:
        """The run's series: time, energies (with a spatial Problem's energy terms,
        series_columns), momenta."""
        a = {k: self._series(k) for k in ("time", "kinetic", "potential", "linear", "angular", *self.series_columns)}
        a["total"] = a["kinetic"] + a["potential"]
        return a

    def point(self, name) -> dict:
        pos, vel, acc, *turning = self._series(f"point/{name}", axis=1)  # turning: a spatial body's (point_states)
        out = {"position": pos, "velocity": vel, "acceleration": acc}
        if turning:
            out["angular_velocity"] = turning[0]
        if name in self.chords:
            out["deflection"] = self._series(f"deflection/{name}")
        if name in self.local:
            out["displacement"] = self._series(f"local/{name}")
        return out

    def angle(self, body) -> dict:
        """The body frame's series: a planar body's angle and its rate, a spatial body's
        orientation quaternion and angular velocity (body frame)."""
        values = self._series(f"angle/{body}")
        return {key: values[:, columns] for key, columns in self.frame_columns.items()}

    def load_case_coefficients(self, body) -> np.ndarray | None:
        """The body's load-case coefficients at each state (states x cases, stepper.model.load_cases),
        or None where its cases are not weighed."""
        return self._series(f"load_cases/{body}") if body in self.case_columns else None

    @property
    def reactions(self) -> dict:
        """Per joint, the reaction on its first body (inertial, N), one row per state."""
        return {j.name: self._series(f"reaction/{j.name}") for j in self.problem.joints}


def write_result(path, rec: Recorder, attrs: dict) -> None:
    """Write the result file atomically; ``attrs['complete']`` says whether the run finished."""
    a = rec.arrays()
    with atomic_h5(path) as f:
        f.attrs.update({"format": RESULT_FORMAT, "version": RESULT_VERSION, "units": "SI", **attrs})
        f["time"] = a["time"]
        en = f.create_group("energy")
        for k in ("kinetic", "potential", "total"):
            en[k] = a[k]
        for k in rec.series_columns:  # a spatial Problem's own series, named by their paths
            f[k] = a[k]
        mom = f.create_group("momentum")
        rows = len(a["time"])
        mom["linear"], mom["angular"] = a["linear"].reshape(rows, -1), a["angular"]
        for s in rec.sensors:
            g = f.create_group(f"sensors/{s.name}")
            g.attrs["body"], g.attrs["point"] = s.body, s.point
            for k, v in rec.point(s.name).items():
                g[k] = v if k == "deflection" else v.reshape(rows, -1)
            if "angular_velocity" in g:
                g["angular_velocity"].attrs.update({"frame": "inertial", "units": "rad/s"})
        for name, values in rec.reactions.items():
            f[f"joints/{name}/reaction"] = values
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
    rows = len(a["time"])
    cols = {"time_s": a["time"], "kinetic_J": a["kinetic"], "potential_J": a["potential"], "total_J": a["total"]}
    linear, angular = a["linear"].reshape(rows, -1), a["angular"].reshape(rows, -1)
    for i in range(linear.shape[1]):
        cols[f"momentum_{'xyz'[i]}_Ns"] = linear[:, i]
    for i in range(angular.shape[1]):
        cols["angular_momentum_Nms" if angular.shape[1] == 1 else f"angular_momentum_{'xyz'[i]}_Nms"] = angular[:, i]
    frame_units = {"angle": "rad", "angular_velocity": "rad_per_s", "orientation": "1"}
    for name in rec.bodies:
        for k, v in rec.angle(name).items():
            v = v.reshape(rows, -1)
            for i in range(v.shape[1]):
                cols[f"{name}.{k}{'' if v.shape[1] == 1 else f'_{i}'}_{frame_units[k]}"] = v[:, i]
    units = {"position": "m", "velocity": "m_per_s", "acceleration": "m_per_s2", "angular_velocity": "rad_per_s"}
    for s in rec.sensors:
        for k, v in rec.point(s.name).items():
            if k == "deflection":
                cols[f"{s.name}.deflection_m"] = v
                continue
            v = v.reshape(rows, -1)
            for i in range(v.shape[1]):
                cols[f"{s.name}.{k}_{'xyz'[i]}_{units.get(k, 'm')}"] = v[:, i]
    for name, values in rec.reactions.items():
        for i, column in enumerate(np.asarray(values).T):
            cols[f"{name}.reaction_{i}_N"] = column
    with replacing(path) as tmp, open(tmp, "w", newline="") as fh:  # atomically, as the result file
        w = csv.writer(fh)
        w.writerow(cols)
        w.writerows(zip(*cols.values()))
