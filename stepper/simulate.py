"""Run a problem, record its sensors, write the result file (complete or marked incomplete)."""
from dataclasses import dataclass

import numpy as np

from stepper.integrator import NewtonFailure, NewtonSettings, run
from stepper.newmark import Newmark
from stepper.progress import Progress
from stepper.results import Recorder, write_csv, write_result


class SingularStep(NewtonFailure):
    """A step whose Newton matrix became singular (numpy's LinAlgError): the motion left what
    the model can follow, e.g. loads far beyond the structure's strength. Handled as a Newton
    failure: the steps done are kept, the result is marked incomplete."""

    def __init__(self, step, t, detail):
        self.step, self.t, self.residual_norm = step, t, float("nan")
        RuntimeError.__init__(self, f"the Newton matrix became singular at step {step} (t = {t:.6g} s): {detail}. "
                              "Fix: check the loads, gravity and initial conditions for unphysical sizes, or reduce "
                              "dt (a partial result file is kept, marked incomplete)")


@dataclass
class Outcome:
    recorder: Recorder
    stats: dict
    complete: bool
    error: str = ""


def simulate(problem, nm: Newmark, duration: float, sensors=(), method: str = "", out=None, csv=None,
             configuration_times=(), newton=NewtonSettings(), label="run", show_progress=True,
             raise_on_failure=True) -> Outcome:
    rec = Recorder(problem, list(sensors), tuple(configuration_times))
    n_steps = int(round(duration / nm.dt))
    progress = Progress(label, n_steps, dt=nm.dt) if show_progress else None
    try:
        stats = run(problem, nm, duration, newton, observe=rec, progress=progress)
        outcome = Outcome(rec, stats, True)
    except (NewtonFailure, np.linalg.LinAlgError) as exc:
        if isinstance(exc, np.linalg.LinAlgError):
            step = len(rec.series["time"])  # observed so far: the initial state and steps 1 .. step - 1
            exc = SingularStep(step, step * nm.dt, str(exc))
        failure = exc
        outcome = Outcome(rec, {"steps": max(exc.step - 1, 0), "failed_step": exc.step, "failed_time": exc.t,
                                "residual_norm": exc.residual_norm}, False, str(exc))
    attrs = {"method": method, "dt": nm.dt, "newmark_beta": nm.beta, "newmark_gamma": nm.gamma,
             "duration": duration, "complete": outcome.complete, "error": outcome.error,
             **{k: v for k, v in outcome.stats.items()}}
    if out:
        write_result(out, rec, attrs)
    if csv:
        write_csv(csv, rec)
    if not outcome.complete and raise_on_failure:
        raise failure
    return outcome
