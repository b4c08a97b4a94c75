"""Newmark's scheme in the paper's form (Eq. 19), shared by every integrator and the IRFs."""
from dataclasses import dataclass

import numpy as np

from stepper.runtime.compiled import kernel
from stepper.runtime.limits import stability_problem


@dataclass(frozen=True)
class Newmark:
    dt: float  # s
    beta: float = 0.25
    gamma: float = 0.5

    def __post_init__(self):
        if not self.dt > 0:
            raise ValueError(f"Newmark: time step dt must be > 0 s, got {self.dt}")
        bad = stability_problem(self.beta, self.gamma)
        if bad:
            raise ValueError(f"Newmark: {bad[0]} {bad[1]}")

    @property
    def c_a(self) -> float:
        """d(acceleration)/d(displacement) at the new step: 1 / (beta dt^2)."""
        return 1.0 / (self.beta * self.dt**2)

    @property
    def c_v(self) -> float:
        """d(velocity)/d(displacement) at the new step: gamma / (beta dt)."""
        return self.gamma / (self.beta * self.dt)

    def history_terms(self, q, v, a):
        return history_terms(q, v, a, self.dt, self.beta, self.gamma)

    def new_rates(self, q_new, a_int, v_int):
        return new_rates(q_new, a_int, v_int, self.dt, self.beta, self.gamma)


# The step loop's forms write into given (1-D) arrays; the others serve any shape.
@kernel
def history_terms_into(q, v, a, dt, b, g, a_int, v_int):
    """Eq. 19: the parts of the new acceleration and velocity known from step n."""
    for i in range(q.size):
        a_int[i] = -q[i] / (b * dt**2) - v[i] / (b * dt) - (1 / (2 * b) - 1) * a[i]
        v_int[i] = -q[i] * g / (b * dt) + (1 - g / b) * v[i] + (1 - g / (2 * b)) * a[i] * dt


@kernel
def new_rates_into(q_new, a_int, v_int, dt, b, g, a_new, v_new):
    """Eq. 19: acceleration and velocity at step n+1 from its displacement."""
    for i in range(q_new.size):
        a_new[i] = q_new[i] / (b * dt**2) + a_int[i]
        v_new[i] = g / (b * dt) * q_new[i] + v_int[i]


@kernel
def predictor_into(q, v, a, dt, q_new):
    """Displacement guess for step n+1 with zero new acceleration increment (a_{n+1} = a_n)."""
    for i in range(q.size):
        q_new[i] = q[i] + dt * v[i] + dt**2 * 0.5 * a[i]


def _flat(*arrays):
    return [np.ascontiguousarray(x, float).ravel() for x in arrays]


def history_terms(q, v, a, dt, b, g):
    a_int, v_int = np.empty(np.shape(q)), np.empty(np.shape(q))
    history_terms_into(*_flat(q, v, a), dt, b, g, a_int.reshape(-1), v_int.reshape(-1))
    return a_int, v_int


def new_rates(q_new, a_int, v_int, dt, b, g):
    a_new, v_new = np.empty(np.shape(q_new)), np.empty(np.shape(q_new))
    new_rates_into(*_flat(q_new, a_int, v_int), dt, b, g, a_new.reshape(-1), v_new.reshape(-1))
    return a_new, v_new
