"""Time histories of loads (SI: N, s) and point forces on bodies."""
from dataclasses import dataclass
from typing import Callable

from stepper.model.time_functions import TimeFunction


def paper_pulse(scale: float = 1.0) -> Callable[[float], float]:
    """Eq. 29: 1000 t up to 0.01 s, 20 - 1000 t up to 0.02 s (N); impulse 0.1 N s."""
    return TimeFunction("triangle", {"peak": 10.0 * scale, "rise": 0.01})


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


@dataclass(frozen=True)
class Torque:
    """A moment ``magnitude(t)`` (N m) about the out-of-plane axis, on a body's frame angle."""

    body: str
    magnitude: Callable[[float], float]
