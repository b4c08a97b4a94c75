"""Newmark's scheme in the paper's form (Eq. 19), shared by every integrator and the IRFs."""
from dataclasses import dataclass

import numpy as np

from stepper.compiled import kernel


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
        return history_terms(q, v, a, self.dt, self.beta, self.gamma)

    def new_rates(self, q_new, a_int, v_int):
        return new_rates(q_new, a_int, v_int, self.dt, self.beta, self.gamma)


DEFAULTS_FIX = "use beta = 0.25, gamma = 0.5 (the defaults)"


def parameter_problem(dt: float, beta: float, gamma: float, method: str):
    """(parameter, problem, fix) for Newmark parameters a run of ``method`` cannot use, or None.
    Beyond 1 the numerical damping swamps the physics; IBS convolves IRFs made with 1/4, 1/2."""
    for key, value in (("beta", beta), ("gamma", gamma)):
        if value > 1:
            return key, f"is {value:g}: above 1 the numerical damping swamps the physics", DEFAULTS_FIX
    try:
        Newmark(dt, beta, gamma)
    except ValueError as exc:
        return "beta", str(exc), DEFAULTS_FIX
    for key, value, ibs_value in (("beta", beta, 0.25), ("gamma", gamma, 0.5)):
        if method.startswith("ibs") and value != ibs_value:
            return key, (f"is {value:g}, but IBS convolves IRFs made with beta = 1/4, gamma = 1/2"), \
                "use beta = 0.25, gamma = 0.5 with ibs methods"
    return None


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
