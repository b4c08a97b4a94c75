"""Joints as constraint equations C(Q, t) = 0 with analytic Jacobians (paper Eq. 23-24).

A joint is bound to a Problem (``bind``) to find its bodies' coordinate slices; then
``value(t, Q)`` gives C, ``jacobian(t, Q)`` gives C_Q (rows over all of Q) and
``time_derivatives(t)`` gives (C_t, C_tt) for drivers. Points on flexible bodies move with
the deformation: their Jacobian includes the elastic coordinates (Eq. 9).
"""
from dataclasses import dataclass
from typing import Callable

import numpy as np


@dataclass(frozen=True)
class BodyPoint:
    body: str
    point: tuple = (0.0, 0.0)  # body-frame reference coordinates, m


class _PointJoint:
    """Shared machinery: inertial positions and Jacobians of body points."""

    def bind(self, problem):
        names = [b.name for b in problem.bodies]
        self._where = []
        for bp in self.points():
            if bp.body not in names:
                raise ValueError(f"joint {self.name!r} names unknown body {bp.body!r}; bodies: {names}")
            i = names.index(bp.body)
            body = problem.bodies[i]
            self._where.append((body, problem.slices[i], body.point(*bp.point)))
        self.n_total = problem.n

    def _position(self, k, Q):
        body, sl, h = self._where[k]
        Qb = Q[sl]
        return body.point_state(h, Qb, np.zeros_like(Qb), np.zeros_like(Qb))[0]

    def _jacobian(self, k, Q):
        body, sl, h = self._where[k]
        J = np.zeros((2, self.n_total))
        J[:, sl] = body.point_jacobian(h, Q[sl])
        return J

    def time_derivatives(self, t):
        return np.zeros(self.n_eq), np.zeros(self.n_eq)


@dataclass
class Revolute(_PointJoint):
    """Point ``a`` coincides with point ``b`` of another body, or with ``ground`` (m)."""

    name: str
    a: BodyPoint
    b: BodyPoint | None = None
    ground: tuple = (0.0, 0.0)
    n_eq = 2

    def points(self):
        return [self.a] if self.b is None else [self.a, self.b]

    def value(self, t, Q):
        other = np.asarray(self.ground, float) if self.b is None else self._position(1, Q)
        return self._position(0, Q) - other

    def jacobian(self, t, Q):
        J = self._jacobian(0, Q)
        return J if self.b is None else J - self._jacobian(1, Q)


@dataclass
class PointOnLine(_PointJoint):
    """Slider: point ``a`` stays on the ground line through ``origin`` along ``direction``."""

    name: str
    a: BodyPoint
    origin: tuple = (0.0, 0.0)
    direction: tuple = (1.0, 0.0)
    n_eq = 1

    def __post_init__(self):
        d = np.asarray(self.direction, float)
        if not np.linalg.norm(d) > 0:
            raise ValueError(f"joint {self.name!r}: the line direction must be non-zero")
        self.normal = np.array([-d[1], d[0]]) / np.linalg.norm(d)

    def points(self):
        return [self.a]

    def value(self, t, Q):
        return np.array([self.normal @ (self._position(0, Q) - np.asarray(self.origin, float))])

    def jacobian(self, t, Q):
        return self.normal[None, :] @ self._jacobian(0, Q)


@dataclass
class AngleDriver:
    """Prescribes a body's frame angle theta(t) (rad); give its first two derivatives."""

    name: str
    body: str
    angle: Callable[[float], float]
    rate: Callable[[float], float]
    acceleration: Callable[[float], float]
    n_eq = 1

    def bind(self, problem):
        names = [b.name for b in problem.bodies]
        if self.body not in names:
            raise ValueError(f"driver {self.name!r} names unknown body {self.body!r}; bodies: {names}")
        i = names.index(self.body)
        self.index = problem.slices[i].start + 2  # theta of a floating or rigid body
        self.n_total = problem.n

    def value(self, t, Q):
        return np.array([Q[self.index] - self.angle(t)])

    def jacobian(self, t, Q):
        J = np.zeros((1, self.n_total))
        J[0, self.index] = 1.0
        return J

    def time_derivatives(self, t):
        return np.array([-self.rate(t)]), np.array([-self.acceleration(t)])


@dataclass
class Weld(_PointJoint):
    """Point ``a`` coincides with point ``b`` and the frames keep the relative angle ``angle``
    (rad): a clamp, e.g. an appendage on a hub."""

    name: str
    a: BodyPoint
    b: BodyPoint
    angle: float = 0.0
    n_eq = 3

    def points(self):
        return [self.a, self.b]

    def bind(self, problem):
        super().bind(problem)
        names = [b.name for b in problem.bodies]
        self._theta = [problem.slices[names.index(p.body)].start + 2 for p in (self.a, self.b)]
        for p in (self.a, self.b):
            if problem.bodies[names.index(p.body)].n_frame < 3:
                raise ValueError(f"weld {self.name!r}: body {p.body!r} has no frame angle (a point mass?)")

    def value(self, t, Q):
        return np.concatenate([self._position(0, Q) - self._position(1, Q),
                               [Q[self._theta[1]] - Q[self._theta[0]] - self.angle]])

    def jacobian(self, t, Q):
        J = np.zeros((3, self.n_total))
        J[:2] = self._jacobian(0, Q) - self._jacobian(1, Q)
        J[2, self._theta[1]], J[2, self._theta[0]] = 1.0, -1.0
        return J
