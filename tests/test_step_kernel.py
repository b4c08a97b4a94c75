"""The compiled step loop (stepper.solve.step_kernel.advance) against the same source run by the
interpreter, and against itself called in steps of other lengths: a miscompiled loop (numba
once wrote an inverse into a temporary instead of the problem's buffer) or a state lost between
calls would show here, not only as a physics test failing somewhere else."""
from pathlib import Path

import numpy as np
import pytest

import stepper.solve.integrator as integrator
from fibs.examples import paper_slider_crank
from stepper.io.body_file import read_body
from stepper.solve.newmark import Newmark

BODIES = Path(__file__).parent.parent / "data" / "bodies"


def states(ex, dt, duration):
    rows = []
    integrator.run(ex.problem, Newmark(dt), duration, observe=lambda t, s: rows.append(s.copy()))
    return np.concatenate(rows)


def examples():
    coupler = read_body(BODIES / "coupler-8el-k5.h5")
    yield "slider-crank ibs-reduced", lambda: paper_slider_crank(coupler, "ibs-reduced", 1e-4, 0.03)
    yield "slider-crank ffr-reduced", lambda: paper_slider_crank(coupler, "ffr-reduced", 1e-4, 0.03)


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("name, make", list(examples()), ids=[n for n, _ in examples()])
def test_the_compiled_loop_equals_its_source_run_by_the_interpreter(monkeypatch, name, make):
    ex = make()
    compiled = states(ex, 1e-4, 0.03)
    monkeypatch.setattr(integrator, "advance", integrator.advance.py_func)
    interpreted = states(make(), 1e-4, 0.03)
    n, nm, newton = ex.problem.n, Newmark(1e-4), integrator.NewtonSettings()
    # The same operations, rounded differently by the compiler (contracted a * b + c, its math
    # library), so the Newton iterates differ and each run stops within its convergence
    # threshold: positions agree to a few thresholds, rates to c_v and c_a times that.
    threshold = newton.tolerance + newton.relative * np.max(np.abs(compiled[:, :n]))
    bounds = (100 * threshold, 100 * nm.c_v * threshold, 100 * nm.c_a * threshold)
    for i, bound in enumerate(bounds):
        block = slice(i * n, (i + 1) * n)
        assert np.max(np.abs(compiled[:, block] - interpreted[:, block])) <= bound, (i, bound)
    relative = bounds[2] / np.max(np.abs(compiled[:, 2 * n:3 * n]))  # reactions follow the accelerations
    reactions = slice(3 * n, None)
    assert np.max(np.abs(compiled[:, reactions] - interpreted[:, reactions])) <= relative * np.max(
        np.abs(compiled[:, reactions]))


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("name, make", list(examples()), ids=[n for n, _ in examples()])
def test_the_steps_per_call_do_not_change_the_result(monkeypatch, name, make):
    """Calls of 16 steps (the shortest) against calls of up to MAX_CHUNK: bitwise equal, as the
    loop carries its whole state (Newmark's, Newton's frozen blocks, the histories) between calls."""
    monkeypatch.setattr(integrator, "CHUNK_SECONDS", 1e-9)
    short = states(make(), 1e-4, 0.03)
    monkeypatch.setattr(integrator, "CHUNK_SECONDS", 1e9)
    long = states(make(), 1e-4, 0.03)
    assert np.array_equal(short, long)
