"""After a run: effects a scene left out that the motion shows to matter, as warnings with
the numbers (once per body and effect)."""
import warnings

import numpy as np

from stepper.model.bodies import FloatingBody, LinearFEBody
from stepper.model.load_cases import LoadRatios

# Geometric stiffening: the load ratio r (the largest |eigenvalue| of K_G(c) against K_ff, in the
# lowest modes) shifts those frequencies by about r/2. Above 1e-2 that is 0.5 %: over ten periods
# a phase error of 0.3 rad, far beyond the R^2 of 0.9999 this project holds its methods to. The
# paper beam at 2.75 rad/s (r = 3.5e-4) moves by 1 - R^2 = 3.6e-5 over its 36 periods, less than
# its models' own distance from the converged reference (docs/accuracy.md): silent.
STIFFENING_RATIO = 1e-2
NEAR_BUCKLING = 0.8  # compressive load ratio P/P_cr worth a warning before the run buckles
LINEAR_ANGLE = 0.1  # rad: the linearised rotation of Eq. 28 stretches the body by ~angle^2 / 2


class EffectWarning(UserWarning):
    """What a run's motion says of a modelling choice (an effect left out, the linear model):
    a caller that made the choice on purpose (fibs compare's baselines) reports it so."""


def stiffening_messages(body: FloatingBody, times, coefficients) -> list[str]:
    """What the load ratios of a body's recorded load-case coefficients say (stepper.model.load_cases)."""
    ratios = LoadRatios(body.M_ff, body.K_ff, body.K_G)(coefficients)
    messages = []
    largest, compressive = np.argmax(ratios[:, 0]), np.argmax(ratios[:, 1])
    if not body.stiffening and ratios[largest, 0] > STIFFENING_RATIO:
        messages.append(f"body {body.name!r}: its pre-stress reached a load ratio of {ratios[largest, 0]:.3g} at t = "
                        f"{times[largest]:.4g} s (K_G of its loads against K_ff), which shifts its lowest frequencies "
                        f"by about {50 * ratios[largest, 0]:.2g} %, without geometric stiffening; add "
                        "'geometric_stiffening' to the scene's effects (the paper's presets leave it out, as its "
                        "Eq. 12 does; their scene files in data/scenes take it)")
    if ratios[compressive, 1] > NEAR_BUCKLING:
        messages.append(f"body {body.name!r}: its compressive load reached {ratios[compressive, 1]:.2f} of the "
                        f"critical one (P/P_cr) at t = {times[compressive]:.4g} s: it is near buckling"
                        + ("" if body.stiffening else ", which the run without geometric stiffening does not see"))
    return messages


def effect_warnings(problem, recorder) -> list[str]:
    messages = []
    times = recorder.arrays()["time"]
    for body in problem.bodies:
        coefficients = recorder.load_case_coefficients(body.name)
        if isinstance(body, FloatingBody) and coefficients is not None:
            messages += stiffening_messages(body, times, coefficients)
        if isinstance(body, LinearFEBody):
            angle = recorder.angle(body.name)["angle"]
            turned = float(np.nanmax(np.abs(angle - angle[0])))
            if turned > LINEAR_ANGLE:
                messages.append(f"body {body.name!r}: turned by {turned:.3g} rad in the linear model (Eq. 28), "
                                f"which stretches it by about {100 * (1 / np.cos(min(turned, 1.5)) - 1):.0f} %; "
                                "use a floating-frame method (ffr, ibs)")
    for message in messages:
        warnings.warn(EffectWarning(message), stacklevel=2)
    return messages
