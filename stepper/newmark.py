"""Newmark's scheme in the paper's form (Eq. 19), shared by every integrator and the IRFs."""
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Newmark:
    dt: float  # s
    beta: float = 0.25
    gamma: float = 0.5

    def __post_init__(self):
        if not self.dt > 0:
            raise ValueError(f"Newmark: time step dt must be > 0 s, got {self.dt}")
        if not (self.gamma >= 0.5 and self.beta >= 0.25 * (self.gamma + 0.5) ** 2):
            raise ValueError(f"Newmark: beta = {self.beta}, gamma = {self.gamma} is not unconditionally "
                             "stable; use gamma >= 1/2 and beta >= (gamma + 1/2)^2 / 4")

    @property
    def c_a(self) -> float:
        """d(acceleration)/d(displacement) at the new step: 1 / (beta dt^2)."""
        return 1.0 / (self.beta * self.dt**2)

    @property
    def c_v(self) -> float:
        """d(velocity)/d(displacement) at the new step: gamma / (beta dt)."""
        return self.gamma / (self.beta * self.dt)

    def history_terms(self, q, v, a):
        """Eq. 19: the parts of the new acceleration and velocity known from step n."""
        b, g, dt = self.beta, self.gamma, self.dt
        a_int = -q / (b * dt**2) - v / (b * dt) - (1 / (2 * b) - 1) * a
        v_int = -q * g / (b * dt) + (1 - g / b) * v + (1 - g / (2 * b)) * a * dt
        return a_int, v_int

    def new_rates(self, q_new, a_int, v_int):
        """Eq. 19: acceleration and velocity at step n+1 from its displacement."""
        return self.c_a * q_new + a_int, self.c_v * q_new + v_int

    def predictor(self, q, v, a) -> np.ndarray:
        """Displacement guess for step n+1 with zero new acceleration increment (a_{n+1} = a_n)."""
        return q + self.dt * v + self.dt**2 * 0.5 * a
