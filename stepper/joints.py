"""Joints as constraint equations C(Q, t) = 0 with analytic Jacobians (paper Eq. 23-24).

A joint is bound to a Problem (``bind``) to find its bodies' coordinate slices; then
``value(t, Q)`` gives C, ``add_jacobian(out, t, Q)`` adds C_Q into its rows ``out`` (over
all of Q, zero where it has no entries) and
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
            self._where.append((body, problem.slices[i], body.point(*bp.point), np.zeros(body.n)))

    def _position(self, k, Q):
        body, sl, h, at_rest = self._where[k]
        return body.point_state(h, Q[sl], at_rest, at_rest)[0]

    def _add_point_jacobian(self, out, k, Q, sign=1.0, direction=None):
        """out[:, body's columns] += sign * d(point k)/dQ, or its component along ``direction``."""
        body, sl, h, _ = self._where[k]
        J = body.point_jacobian(h, Q[sl])
        out[:, sl] += sign * (J if direction is None else direction @ J)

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

    def add_jacobian(self, out, t, Q):
        self._add_point_jacobian(out, 0, Q)
        if self.b is not None:
            self._add_point_jacobian(out, 1, Q, -1.0)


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

    def add_jacobian(self, out, t, Q):
        self._add_point_jacobian(out, 0, Q, direction=self.normal)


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

    def value(self, t, Q):
        return np.array([Q[self.index] - self.angle(t)])

    def add_jacobian(self, out, t, Q):
        out[0, self.index] += 1.0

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

    def add_jacobian(self, out, t, Q):
        self._add_point_jacobian(out[:2], 0, Q)
        self._add_point_jacobian(out[:2], 1, Q, -1.0)
        out[2, self._theta[1]] += 1.0
        out[2, self._theta[0]] -= 1.0
