"""Time histories of loads (SI: N, s) and point forces on bodies."""
from dataclasses import dataclass
from typing import Callable

import numpy as np


def triangle_pulse(peak: float, rise: float, start: float = 0.0) -> Callable[[float], float]:
    """Peak ``peak`` (N) at ``start + rise``, zero outside [start, start + 2 rise]; impulse peak*rise."""
    def f(t):
        s = (t - start) / rise
        return peak * max(0.0, 1.0 - abs(s - 1.0)) if 0.0 < s < 2.0 else 0.0
    return f


def paper_pulse(scale: float = 1.0) -> Callable[[float], float]:
    """Eq. 29: 1000 t up to 0.01 s, 20 - 1000 t up to 0.02 s (N); impulse 0.1 N s."""
    return triangle_pulse(10.0 * scale, 0.01)


def table(times, values) -> Callable[[float], float]:
    """Piecewise linear through (times, values), zero outside."""
    times, values = np.asarray(times, float), np.asarray(values, float)
    if times.ndim != 1 or times.shape != values.shape or np.any(np.diff(times) <= 0):
        raise ValueError("a load table needs increasing times and one value per time")
    return lambda t: float(np.interp(t, times, values, left=0.0, right=0.0))


@dataclass(frozen=True)
class PointForce:
    """Force ``magnitude(t) * direction`` at body point (x, y), direction fixed in ``frame``."""

    body: str
    point: tuple[float, float]
    direction: tuple[float, float]
    magnitude: Callable[[float], float]
    frame: str = "inertial"  # or "body"

    def __post_init__(self):
        if self.frame not in ("inertial", "body"):
            raise ValueError(f"force frame must be 'inertial' or 'body', got {self.frame!r}")
