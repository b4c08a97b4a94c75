"""The compiled step loop (stepper.solve.step_kernel.advance) allocates nothing per step: every
array a step fills is a view of the workspace its caller passes, and the views it takes are
borrowed (stepper.runtime.compiled.borrowed). A kernel that made a fresh array per step or per
Newton iteration (a temporary of an array's +=, a product into a new array, a small solve by
np.linalg) would pay an allocation and its atomic reference counts each time: this counts
numba's allocations over 100 steps against 300 steps, free (the paper beam's set-up) and jointed
(the slider-crank's). Products of stepper.runtime.dense.BLAS_FROM entries or more go through BLAS,
whose result numba allocates (it costs little beside such a product): the partitioned history's
near sum is one (its window holds a few thousand entries by design), so it is not counted here."""
from pathlib import Path

import pytest

from stepper.runtime import compiled

pytestmark = pytest.mark.skipif(not compiled.ENABLED, reason="numba not available or FIBS_NO_JIT set")
BODY = Path(__file__).resolve().parents[1] / "data" / "bodies" / "coupler-8el-k5.h5"
DT = 1e-4  # s


@pytest.fixture(scope="module")
def body():
    from stepper.io.body_file import read_body

    body = read_body(BODY)
    yield body
    body.close()


@pytest.mark.parametrize("example, method, history", [
    ("paper-beam", "ffr", "auto"), ("paper-beam", "ibs-reduced", "auto"), ("paper-beam", "ibs", "auto"),
    ("paper-slider-crank", "ffr", "auto"), ("paper-slider-crank", "ibs-reduced", "auto")])
def test_a_step_allocates_nothing(body, example, method, history, monkeypatch):
    from numba.core.runtime import rtsys

    import stepper.solve.integrator as integrator
    from fibs.examples import EXAMPLES
    from stepper.simulate import simulate
    from stepper.solve.newmark import Newmark

    # no refactoring of the frozen blocks after the first step (its inverse allocates, as it may)
    newton = integrator.NewtonSettings(refresh_after=integrator.NewtonSettings.max_iterations)
    advance, counted = integrator.advance, [0]

    def counting(*args):  # the step loop's allocations only (the recorder's kernels allocate per call)
        before = rtsys.get_allocation_stats().alloc
        advance(*args)
        counted[0] += rtsys.get_allocation_stats().alloc - before

    monkeypatch.setattr(integrator, "advance", counting)
    # two calls in either run, 16 steps and then the rest: a call's own allocations (numba's record
    # of each array argument) cancel in the difference
    monkeypatch.setattr(integrator, "CHUNK_SECONDS", 1e9)

    def allocations(steps):
        counted[0] = 0
        ex = EXAMPLES[example].build(body, method, DT, steps * DT, history=history)
        out = simulate(ex.problem, Newmark(DT), steps * DT, ex.sensors, method, newton=newton, show_progress=False)
        assert out.complete and out.stats["mean_iterations"] >= 1
        return counted[0]

    allocations(2)  # compiled or loaded
    assert allocations(300) - allocations(100) == 0
