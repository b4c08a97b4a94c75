"""Time functions (SI): one formula serves a time and a run's array of times, and each kind's
rate and acceleration are the derivatives of its value."""
import numpy as np
import pytest

from stepper.model.loads import paper_pulse
from stepper.model.time_functions import PARAMETERS, TimeFunction, series

KINDS = {"constant": {"value": 2.0}, "step": {"value": 3.0, "start": 0.3}, "ramp": {"value": 1.5, "start": 0.2, "end": 0.7},
         "triangle": {"peak": 10.0, "rise": 0.25, "start": 0.1}, "sine": {"amplitude": 0.5, "frequency": 2.0, "phase": 0.3,
                                                                             "start": 0.05},
         "half_sine": {"peak": 4.0, "duration": 0.4, "start": 0.2},
         "table": {"times": [0.0, 0.3, 0.5, 0.9], "values": [1.0, -2.0, 0.5, 0.0]}, "spin_up": {"rate": 6.0, "time": 0.6}}
TIMES = np.linspace(-0.1, 1.1, 1201)  # s, past every switch


def test_every_kind_is_covered():
    assert set(KINDS) == set(PARAMETERS)


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_array_equals_pointwise(kind):
    f = TimeFunction(kind, KINDS[kind])
    for g in (f.value, f.rate, f.acceleration):
        pointwise = np.array([g(t) for t in TIMES])
        assert isinstance(g(0.4), float)
        scale = max(np.max(np.abs(pointwise)), 1.0)
        np.testing.assert_allclose(series(g, TIMES), pointwise, rtol=0, atol=1e-14 * scale)


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_rates_are_derivatives(kind):
    """Central differences of value and rate, away from the kinks where one side jumps."""
    f, h = TimeFunction(kind, KINDS[kind]), 1e-6
    params = KINDS[kind]
    kinks = [params.get(k, None) for k in ("start", "end", "time")] + list(params.get("times", []))
    if kind == "triangle":
        kinks += [params["start"] + params["rise"], params["start"] + 2 * params["rise"]]
    if kind == "half_sine":
        kinks += [params["start"] + params["duration"]]
    smooth = [t for t in TIMES if all(k is None or abs(t - k) > 10 * h for k in kinks)]
    t = np.array(smooth)
    for value, rate in ((f.value, f.rate), (f.rate, f.acceleration)):
        difference = (series(value, t + h) - series(value, t - h)) / (2 * h)
        scale = max(np.max(np.abs(series(rate, t))), 1.0)
        np.testing.assert_allclose(difference, series(rate, t), rtol=0, atol=1e-6 * scale)


def test_paper_pulse_impulse():
    """Eq. 29: 1000 t N up to 0.01 s, then 20 - 1000 t N up to 0.02 s: impulse 0.1 N s."""
    t = np.linspace(0.0, 0.03, 30001)
    f = series(paper_pulse(), t)
    assert f[np.argmin(np.abs(t - 0.005))] == pytest.approx(5.0)
    assert np.trapz(f, t) == pytest.approx(0.1, rel=1e-6)


def test_other_callables_are_called_per_time():
    values = series(lambda t: 1.0 if t < 0.5 else 2.0, TIMES)
    assert values[0] == 1.0 and values[-1] == 2.0
