"""The solution methods of a flexible body, as (body dynamics, coordinate strategy) pairs.

- ``linear``: Eq. 28, the linear free-free FE model.
- ``ffr``: Eq. 12/15, the floating-frame FE equations in the full elastic coordinates.
- ``ffr-reduced``: the same in the Lagrange-reduced coordinates (Eq. 21).
- ``ibs``: floating IBS, Eq. 17-20, with the full IRFs.
- ``ibs-reduced``: floating IBS with the reduced IRFs (Eq. 21-22).
"""
from __future__ import annotations

from stepper.solve.coupling import couple
from stepper.solve.history import AUTO

# the bodies and the step loop's coordinates load numba: imported by the function that builds
# a body, so that the names below serve the option checks without it

METHODS = ("linear", "ffr", "ffr-reduced", "ibs", "ibs-reduced")


def flexible_body(method: str, name: str, body: Body, n_steps: int, R0=(0.0, 0.0), theta0=0.0,
                  dR0=(0.0, 0.0), dtheta0=0.0, history=AUTO, effects=None, gravity=(0.0, 0.0),
                  damping=None, irf_source="computed", dt=None, coupling=None):
    """A flexible body solved by ``method``; ``effects`` as FloatingBody's, ``damping`` a spec
    (stepper.model.damping) applied by FFR directly and by IBS through its (damped) IRFs.
    ``coupling``: the body's stepper.solve.coupling.Coupling as the scene checks made it;
    without it, made here from ``history`` (stepper.solve.history), ``irf_source`` and the run's
    time step ``dt`` (s)."""
    from stepper.model.bodies import FloatingBody, LinearFEBody
    from stepper.model.damping import damping_matrix
    from stepper.solve.integrator import ConvolutionCoordinates, DirectCoordinates

    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; use one of {', '.join(METHODS)}")
    if method == "linear":
        if any(dR0) or dtheta0:
            raise ValueError("the linear model starts at rest; give initial velocities to a floating method")
        b = LinearFEBody(name, body, R0, theta0)
        return b, DirectCoordinates(b)
    coupling = coupling or couple(body, method, history, irf_source, dt, damping, n_steps)
    coords = body.coordinates(coupling.coordinates)
    extra = {} if effects is None else {"effects": frozenset(effects)}
    C = damping_matrix(coords.M_ff, coords.K_ff, damping) if damping and coupling.history is None else None
    b = FloatingBody(name, body, coords, R0, theta0, dR0, dtheta0, gravity=gravity, damping=C, **extra)
    if coupling.history is None:
        return b, DirectCoordinates(b)
    return b, ConvolutionCoordinates(b, *coupling.history_kernel(n_steps), coupling.history)
