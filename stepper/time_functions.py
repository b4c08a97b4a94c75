"""Time functions for loads and drivers (SI). Each gives value, rate and acceleration."""
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TimeFunction:
    kind: str
    params: dict

    def __call__(self, t: float) -> float:
        return self.value(t)

    def value(self, t):
        return _EVAL[self.kind](self.params, t)[0]

    def rate(self, t):
        return _EVAL[self.kind](self.params, t)[1]

    def acceleration(self, t):
        return _EVAL[self.kind](self.params, t)[2]


def _constant(p, t):
    return p["value"], 0.0, 0.0


def _step(p, t):
    return (p["value"] if t >= p.get("start", 0.0) else 0.0), 0.0, 0.0


def _ramp(p, t):
    """0 before start, linear to ``value`` at end, constant after."""
    t0, t1 = p.get("start", 0.0), p["end"]
    if t < t0:
        return 0.0, 0.0, 0.0
    if t >= t1:
        return p["value"], 0.0, 0.0
    slope = p["value"] / (t1 - t0)
    return slope * (t - t0), slope, 0.0


def _triangle(p, t):
    """Peak at start + rise, zero outside [start, start + 2 rise] (paper Eq. 29: peak 10 N, rise 0.01 s)."""
    s = (t - p.get("start", 0.0)) / p["rise"]
    if not 0.0 < s < 2.0:
        return 0.0, 0.0, 0.0
    return p["peak"] * (1.0 - abs(s - 1.0)), p["peak"] / p["rise"] * (1.0 if s < 1.0 else -1.0), 0.0


def _sine(p, t):
    t0 = p.get("start", 0.0)
    if t < t0:
        return 0.0, 0.0, 0.0
    w, a, ph = 2 * np.pi * p["frequency"], p["amplitude"], p.get("phase", 0.0)
    x = w * (t - t0) + ph
    return a * np.sin(x), a * w * np.cos(x), -a * w**2 * np.sin(x)


def _half_sine(p, t):
    """An impact: peak * sin(pi (t - start) / duration) during [start, start + duration]."""
    s = (t - p.get("start", 0.0)) / p["duration"]
    if not 0.0 < s < 1.0:
        return 0.0, 0.0, 0.0
    w = np.pi / p["duration"]
    return p["peak"] * np.sin(np.pi * s), p["peak"] * w * np.cos(np.pi * s), -p["peak"] * w**2 * np.sin(np.pi * s)


def _table(p, t):
    times, values = np.asarray(p["times"], float), np.asarray(p["values"], float)
    i = np.searchsorted(times, t) - 1
    slope = 0.0 if i < 0 or i >= times.size - 1 else (values[i + 1] - values[i]) / (times[i + 1] - times[i])
    return float(np.interp(t, times, values, left=0.0, right=0.0)), slope, 0.0


def _spin_up(p, t):
    """Kane, Ryan & Banerjee (1987): smooth spin-up to ``rate`` (rad/s) over ``time`` (s)."""
    W, T = p["rate"], p["time"]
    if t >= T:
        return W * (t - T / 2), W, 0.0
    c = 2 * np.pi / T
    return (W / T * (t**2 / 2 + (np.cos(c * t) - 1) / c**2), W / T * (t - np.sin(c * t) / c),
            W / T * (1 - np.cos(c * t)))


_EVAL = {"constant": _constant, "step": _step, "ramp": _ramp, "triangle": _triangle, "sine": _sine,
         "half_sine": _half_sine, "table": _table, "spin_up": _spin_up}
# required and optional parameters of each kind (all SI)
PARAMETERS = {"constant": ({"value"}, set()), "step": ({"value"}, {"start"}), "ramp": ({"value", "end"}, {"start"}),
              "triangle": ({"peak", "rise"}, {"start"}), "sine": ({"amplitude", "frequency"}, {"phase", "start"}),
              "half_sine": ({"peak", "duration"}, {"start"}), "table": ({"times", "values"}, set()),
              "spin_up": ({"rate", "time"}, set())}
