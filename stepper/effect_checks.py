"""After a run: effects a scene left out that the motion shows to matter, as warnings with
the numbers (once per body and effect)."""
import warnings

import numpy as np

from stepper.bodies import FloatingBody, LinearFEBody

SPIN_FRACTION = 0.3  # of the first frequency of the held structure: centrifugal stiffening matters
LINEAR_ANGLE = 0.1  # rad: the linearised rotation of Eq. 28 stretches the body by ~angle^2 / 2


def effect_warnings(problem, recorder) -> list[str]:
    messages = []
    for body in problem.bodies:
        angle, rate = recorder.angle(body.name).values()
        if isinstance(body, FloatingBody) and body.coords.n and body.K_spin is None and body.floating:
            w1 = 2 * np.pi * body.coords.frequencies_hz[0]
            spin = float(np.nanmax(np.abs(rate)))
            if spin > SPIN_FRACTION * w1:
                messages.append(f"body {body.name!r}: the spin reached {spin:.4g} rad/s, {100 * spin / w1:.0f} % of "
                                f"its first frequency ({w1:.4g} rad/s), without geometric stiffening; add "
                                "'geometric_stiffening' to the scene's effects")
        if isinstance(body, LinearFEBody):
            turned = float(np.nanmax(np.abs(angle - angle[0])))
            if turned > LINEAR_ANGLE:
                messages.append(f"body {body.name!r}: turned by {turned:.3g} rad in the linear model (Eq. 28), "
                                f"which stretches it by about {100 * (1 / np.cos(min(turned, 1.5)) - 1):.0f} %; "
                                "use a floating-frame method (ffr, ibs)")
    for message in messages:
        warnings.warn(message, stacklevel=2)
    return messages
