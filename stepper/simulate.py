"""Run a problem, record its sensors, write the result file (complete or marked incomplete)."""
from dataclasses import dataclass

from stepper.integrator import NewtonFailure, NewtonSettings, run
from stepper.newmark import Newmark
from stepper.progress import Progress
from stepper.results import Recorder, write_csv, write_result


@dataclass
class Outcome:
    recorder: Recorder
    stats: dict
    complete: bool
    error: str = ""
    failure: Exception | None = None


def simulate(problem, nm: Newmark, duration: float, sensors=(), method: str = "", out=None, csv=None,
             configuration_times=(), newton=NewtonSettings(), label="run", show_progress=True,
             raise_on_failure=True) -> Outcome:
    rec = Recorder(problem, list(sensors), tuple(configuration_times))
    n_steps = int(round(duration / nm.dt))
    progress = Progress(label, n_steps, dt=nm.dt) if show_progress else None
    try:
        stats = run(problem, nm, duration, newton, observe=rec, progress=progress)
        outcome = Outcome(rec, stats, True)
    except NewtonFailure as exc:
        outcome = Outcome(rec, {"steps": exc.step - 1, "failed_step": exc.step, "failed_time": exc.t,
                                "residual_norm": exc.residual_norm}, False, str(exc), exc)
    attrs = {"method": method, "dt": nm.dt, "newmark_beta": nm.beta, "newmark_gamma": nm.gamma,
             "duration": duration, "complete": outcome.complete, "error": outcome.error,
             **{k: v for k, v in outcome.stats.items()}}
    if out:
        write_result(out, rec, attrs)
    if csv:
        write_csv(csv, rec)
    if not outcome.complete and raise_on_failure:
        raise outcome.failure
    return outcome
