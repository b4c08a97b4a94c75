"""Time functions for loads and drivers (SI). Each gives value, rate and acceleration."""
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TimeFunction:
    """Each kind's formula works on a time or an array of times (one pass for a run's table)."""
    kind: str
    params: dict

    def __call__(self, t):
        return self.value(t)

    def value(self, t):
        return _evaluate(self, t, 0)

    def rate(self, t):
        return _evaluate(self, t, 1)

    def acceleration(self, t):
        return _evaluate(self, t, 2)


def _evaluate(f, t, which):
    out = np.broadcast_to(_EVAL[f.kind](f.params, np.asarray(t, float))[which], np.shape(t))
    return float(out) if out.ndim == 0 else np.array(out)


def series(f, times: np.ndarray) -> np.ndarray:
    """f at each of ``times``: one array evaluation for a TimeFunction or its value, rate or
    acceleration; a call per time for any other callable."""
    if isinstance(f, TimeFunction) or isinstance(getattr(f, "__self__", None), TimeFunction):
        return f(times)
    return np.array([f(t) for t in times], float)


def pulses(f) -> list:
    """The pulses of ``f``: intervals [a, b] (s) outside which it is zero around them (a
    triangle, a half sine, each run of non-zero segments of a table); none for the kinds that
    keep acting once started (constant, step, ramp, sine, spin_up)."""
    p = f.params
    if f.kind == "triangle":
        return [(p.get("start", 0.0), p.get("start", 0.0) + 2 * p["rise"])]
    if f.kind == "half_sine":
        return [(p.get("start", 0.0), p.get("start", 0.0) + p["duration"])]
    if f.kind != "table":
        return []
    times, values = p["times"], p["values"]
    out, first = [], None
    for i in range(len(times) - 1):
        if values[i] or values[i + 1]:  # non-zero inside the segment
            first = i if first is None else first
            if i + 2 == len(times) or not (values[i + 1] or values[i + 2]):
                out.append((times[first], times[i + 1]))
                first = None
    return out


def rise(f) -> tuple | None:
    """[a, b] (s) over which a ramp or a spin-up goes to its final value, else None."""
    if f.kind == "ramp":
        return f.params.get("start", 0.0), f.params["end"]
    if f.kind == "spin_up":
        return 0.0, f.params["time"]
    return None


def _constant(p, t):
    return p["value"], 0.0, 0.0


def _step(p, t):
    return np.where(t >= p.get("start", 0.0), p["value"], 0.0), 0.0, 0.0


def _ramp(p, t):
    """0 before start, linear to ``value`` at end, constant after."""
    t0, t1 = p.get("start", 0.0), p["end"]
    slope = p["value"] / (t1 - t0)
    rising = (t >= t0) & (t < t1)
    return (np.where(t < t0, 0.0, np.where(t >= t1, p["value"], slope * (t - t0))), np.where(rising, slope, 0.0),
            0.0)


def _triangle(p, t):
    """Peak at start + rise, zero outside [start, start + 2 rise] (paper Eq. 29: peak 10 N, rise 0.01 s)."""
    s = (t - p.get("start", 0.0)) / p["rise"]
    inside = (0.0 < s) & (s < 2.0)
    return (np.where(inside, p["peak"] * (1.0 - np.abs(s - 1.0)), 0.0),
            np.where(inside, p["peak"] / p["rise"] * np.where(s < 1.0, 1.0, -1.0), 0.0), 0.0)


def _sine(p, t):
    t0 = p.get("start", 0.0)
    on = t >= t0
    w, a, ph = 2 * np.pi * p["frequency"], p["amplitude"], p.get("phase", 0.0)
    x = w * (t - t0) + ph
    return np.where(on, a * np.sin(x), 0.0), np.where(on, a * w * np.cos(x), 0.0), np.where(on, -a * w**2 * np.sin(x), 0.0)


def _half_sine(p, t):
    """An impact: peak * sin(pi (t - start) / duration) during [start, start + duration]."""
    s = (t - p.get("start", 0.0)) / p["duration"]
    inside = (0.0 < s) & (s < 1.0)
    w = np.pi / p["duration"]
    return (np.where(inside, p["peak"] * np.sin(np.pi * s), 0.0), np.where(inside, p["peak"] * w * np.cos(np.pi * s), 0.0),
            np.where(inside, -p["peak"] * w**2 * np.sin(np.pi * s), 0.0))


def _table(p, t):
    times, values = np.asarray(p["times"], float), np.asarray(p["values"], float)
    i = np.searchsorted(times, t) - 1
    inside = (i >= 0) & (i < times.size - 1)
    j = np.clip(i, 0, times.size - 2)
    slopes = np.diff(values) / np.diff(times)
    return np.interp(t, times, values, left=0.0, right=0.0), np.where(inside, slopes[j], 0.0), 0.0


def _spin_up(p, t):
    """Kane, Ryan & Banerjee (1987): smooth spin-up to ``rate`` (rad/s) over ``time`` (s)."""
    W, T = p["rate"], p["time"]
    c = 2 * np.pi / T
    after = t >= T
    return (np.where(after, W * (t - T / 2), W / T * (t**2 / 2 + (np.cos(c * t) - 1) / c**2)),
            np.where(after, W, W / T * (t - np.sin(c * t) / c)), np.where(after, 0.0, W / T * (1 - np.cos(c * t))))


_EVAL = {"constant": _constant, "step": _step, "ramp": _ramp, "triangle": _triangle, "sine": _sine,
         "half_sine": _half_sine, "table": _table, "spin_up": _spin_up}
# required and optional parameters of each kind (all SI)
PARAMETERS = {"constant": ({"value"}, set()), "step": ({"value"}, {"start"}), "ramp": ({"value", "end"}, {"start"}),
              "triangle": ({"peak", "rise"}, {"start"}), "sine": ({"amplitude", "frequency"}, {"phase", "start"}),
              "half_sine": ({"peak", "duration"}, {"start"}), "table": ({"times", "values"}, set()),
              "spin_up": ({"rate", "time"}, set())}
