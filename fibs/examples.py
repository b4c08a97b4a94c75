"""The paper's examples as problems for the stepper."""
from dataclasses import dataclass

from stepper.integrator import Problem
from stepper.loads import PointForce, paper_pulse
from stepper.methods import flexible_body
from stepper.results import PointSensor


@dataclass
class Example:
    problem: Problem
    sensors: list
    duration: float  # s
    dt: float  # s


def paper_beam(body, method: str, dt: float = 1e-4, duration: float = 0.8, force_scale: float = 1.0,
               history="partitioned") -> Example:
    """Paper 4.1: the free-free beam along X, hit at its tip (x = L) in Y by Eq. 29's pulse."""
    n_steps = int(round(duration / dt))
    beam, coords = flexible_body(method, "beam", body, n_steps, history=history)
    beam.add_force(PointForce("beam", (body.length, 0.0), (0.0, 1.0), paper_pulse(force_scale)))
    return Example(Problem([beam], [coords]), [PointSensor("tip", "beam", (body.length, 0.0))], duration, dt)
