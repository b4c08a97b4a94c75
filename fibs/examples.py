"""The paper's examples as problems for the stepper."""
from dataclasses import dataclass

import numpy as np

from stepper.solve.history import AUTO
from stepper.model.loads import PointForce, paper_pulse
from stepper.solve.methods import flexible_body
from stepper.io.results import PointSensor


def _effects(stiffening: bool) -> set:
    """A flexible body's effects (stepper.model.bodies): Eq. 12's, and geometric stiffening if asked."""
    return {"floating_frame", "centrifugal", "coriolis"} | ({"geometric_stiffening"} if stiffening else set())


@dataclass
class Example:
    problem: object  # stepper.solve.integrator.Problem (which loads numba: imported by the builders)
    sensors: list
    duration: float  # s
    dt: float  # s


def paper_beam(body, method: str, dt: float = 1e-4, duration: float = 0.8, force_scale: float = 1.0,
               history=AUTO, stiffening: bool = False) -> Example:
    """Paper 4.1: the free-free beam along X, hit at its tip (x = L) in Y by Eq. 29's pulse; with
    ``stiffening`` also geometric stiffening (not in the paper's Eq. 12)."""
    from stepper.solve.integrator import Problem

    n_steps = int(round(duration / dt))
    beam, coords = flexible_body(method, "beam", body, n_steps, history=history, dt=dt, effects=_effects(stiffening))
    beam.add_force(PointForce("beam", (body.length, 0.0), (0.0, 1.0), paper_pulse(force_scale)))
    return Example(Problem([beam], [coords]), [PointSensor("tip", "beam", (body.length, 0.0))], duration, dt)


def paper_slider_crank(coupler_body, method: str, dt: float = 1e-4, duration: float = 0.5,
                       crank_rate: float = 25.0, rigid_coupler: bool = False, history=AUTO,
                       stiffening: bool = False) -> Example:
    """Paper 4.2: rigid crank OA (0.15 m), flexible coupler AB (0.3 m), slider B on the X axis
    with the crank's mass; revolute joints at O, A, B; crank along X at 25 rad/s; no gravity;
    with ``stiffening`` the coupler's geometric stiffening (not in the paper's Eq. 12)."""
    from stepper.model.bodies import PointMass, rigid_body
    from stepper.solve.integrator import DirectCoordinates, Problem
    from stepper.model.joints import BodyPoint, PointOnLine, Revolute

    r_oa, l_ab, radius, rho = 0.15, 0.3, 3e-3, 7870.0
    if coupler_body is not None and abs(coupler_body.length - l_ab) > 1e-12:
        raise ValueError(f"{coupler_body.path}: the slider-crank needs the 0.3 m coupler (paper-coupler)")
    m_oa = rho * np.pi * radius**2 * r_oa
    n_steps = int(round(duration / dt))
    crank = rigid_body("crank", m_oa, m_oa * r_oa**2 / 12, centre=(r_oa / 2, 0.0), dtheta0=crank_rate)
    if rigid_coupler:
        m_ab = rho * np.pi * radius**2 * l_ab
        coupler = rigid_body("coupler", m_ab, m_ab * l_ab**2 / 12, centre=(l_ab / 2, 0.0), R0=(r_oa, 0.0))
        coords = DirectCoordinates(coupler)
    else:
        coupler, coords = flexible_body(method, "coupler", coupler_body, n_steps, R0=(r_oa, 0.0), history=history,
                                        dt=dt, effects=_effects(stiffening))
    slider = PointMass("slider", m_oa, R0=(r_oa + l_ab, 0.0))
    joints = [Revolute("O", BodyPoint("crank", (0.0, 0.0)), ground=(0.0, 0.0)),
              Revolute("A", BodyPoint("crank", (r_oa, 0.0)), BodyPoint("coupler", (0.0, 0.0))),
              Revolute("B", BodyPoint("coupler", (l_ab, 0.0)), BodyPoint("slider")),
              PointOnLine("slider_guide", BodyPoint("slider"), origin=(0.0, 0.0), direction=(1.0, 0.0))]
    problem = Problem([crank, coupler, slider], [DirectCoordinates(crank), coords, DirectCoordinates(slider)],
                      joints, independent_velocities=(("crank", 2),))
    sensors = [PointSensor("slider", "slider"),
               PointSensor("coupler_mid", "coupler", (l_ab / 2, 0.0), chord=((0.0, 0.0), (l_ab, 0.0)))]
    return Example(problem, sensors, duration, dt)


@dataclass(frozen=True)
class ExampleSpec:
    """What a named example needs: its flexible body, its builder and its defaults."""

    body: str  # preset body file name (fibs.presets.BODIES)
    build: object  # (body, method, dt, duration, **options) -> Example
    duration: float  # s
    dt: float = 1e-4  # s
    methods: tuple = ("ffr", "ibs", "ibs-reduced")


EXAMPLES = {
    "paper-beam": ExampleSpec("paper-beam", paper_beam, 0.8, methods=("ffr", "ibs", "ibs-reduced", "linear")),
    "paper-slider-crank": ExampleSpec("paper-coupler", paper_slider_crank, 0.5),
}
