"""The jointed solid in a spatial scene (issue 24, acceptance 3's second half and 4's scene
response): the bar of 0.3 x 0.01 x 0.02 m with a rigid interface at each end, reduced by
Craig-Bampton, free in space beside the same bar as a beam3d (Timoshenko; an independent model),
each with SP1's tip loads (the solid's at its tip face: force and torque on the face's interface
point) in one scene (benchmarks/jointed_solid.py builds it and prints the full table).

- The solid is meshed coarsely (0.01 m, 4137 dofs) but still within 1 % of the beam on the
  first three frequencies (0.55 %, 0.37 %, 0.60 % above it).
- Tip response against the beam: position, velocity and angular velocity R^2 >= 0.999, and the
  acceleration below 400 Hz (rigid motion and the two lowest bending modes). The full-band acceleration is not:
  mode 3 (572 Hz) and up, 0.3-0.6 % stiffer in the solid, drift out of phase (2 pi f df/f t:
  7 rad at 572 Hz in 0.4 s); measured 1 - R^2 0.08 to 0.12.
- As the number m of fixed-interface modes grows the tip response converges on the largest m's:
  1 - R^2 falls with m for every quantity.
"""
import copy
import sys
from pathlib import Path

import numpy as np
import pytest

from stepper.scene.parse import parse_scene
from stepper.scene.schema import SceneError
from test_scenes import cache  # noqa: F401 (the private body-file cache, autouse)

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
from jointed_solid import (BAR, MATERIAL, bar_file, bar_model, bar_scene, generator, one_minus_r2,  # noqa: E402
                           run_scene, tip_agreement)

pytestmark = pytest.mark.dolfinx
SIZE = 0.01  # m: the coarse mesh
MODES = (3, 6, 12, 24)  # 24: the reference of the convergence


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("bar")


@pytest.fixture(scope="module")
def files(folder):
    model = bar_model(folder, SIZE)
    return {m: bar_file(model, m, folder / f"bar-{m}.h5") for m in MODES}


@pytest.fixture(scope="module")
def runs(files, folder):
    return {m: run_scene(bar_scene(path), folder) for m, path in files.items()}


def test_the_coarse_bar_is_within_one_percent_of_the_beam(files):
    from irf_gen.held import hold
    from irf_gen.sections import rectangular
    from irf_gen.spatial_beam_model import spatial_beam_model
    from stepper.io.body_file import read_body

    L, thin, wide = BAR
    beam = hold(spatial_beam_model(L, rectangular(thin, wide, MATERIAL["nu"]), MATERIAL["E"], MATERIAL["rho"],
                                   MATERIAL["nu"], elements=60), "clamped")
    beam_hz = np.sqrt(beam.lowest_modes(3)[0]) / (2 * np.pi)
    body = read_body(files[12])
    try:
        solid_hz = body.coordinates("reduction").frequencies_hz[:3]
    finally:
        body.close()
    assert np.abs(solid_hz / beam_hz - 1).max() < 0.01, (solid_hz, beam_hz)


def test_the_tip_response_agrees_with_the_beam(runs):
    """The tip face's motion against the beam's tip section: position, velocity and the
    acceleration below 400 Hz, and the angular velocity (the face's mean rotation rate, through
    its interface map, against the beam section's rotational dofs; measured 1 - R^2 2.4e-5, the
    twist's z-spin worst, peaks 10.5, 11.9, 18.7 rad/s)."""
    run = runs[12]
    fit = tip_agreement(run["beam_tip"], run["bar_tip"])
    assert fit["position"] <= 1e-3 and fit["velocity"] <= 1e-3 and fit["acceleration_low"] <= 1e-3, fit
    spin = one_minus_r2(run["beam_tip"]["angular_velocity"], run["bar_tip"]["angular_velocity"])
    assert spin <= 1e-4, spin


def test_the_tip_response_converges_as_the_modes_grow(runs):
    reference = runs[max(MODES)]["bar_tip"]
    fits = [tip_agreement(reference, runs[m]["bar_tip"]) for m in MODES[:-1]]
    for key in ("position", "velocity", "acceleration", "acceleration_low"):
        errors = [fit[key] for fit in fits]
        assert all(a > b for a, b in zip(errors, errors[1:])), (key, errors)
    assert fits[-1]["velocity"] <= 2e-6 and fits[-1]["acceleration_low"] <= 2e-5, fits[-1]


@pytest.mark.parametrize("edit, key, message", [
    (lambda raw: raw["loads"][3].update(face="wing"), "loads[3].face",
     "is 'wing', not an interface point of body 'bar' (bar-12.h5: hinge, tip)"),
    (lambda raw: raw["sensors"][1].update(point=[0.3, 0.0, 0.0]), "sensors[1].point",
     "is given beside face = 'tip'"),
    (lambda raw: raw["sensors"][0].update(face="tip") or raw["sensors"][0].pop("point"),
     "sensors[0].face", "is 'tip', not an interface point of body 'beam'"),
])
def test_a_face_that_is_not_an_interface_point_is_one_line(files, folder, edit, key, message):
    raw = copy.deepcopy(bar_scene(files[12]))
    edit(raw)
    with pytest.raises(SceneError) as err:
        parse_scene(raw, folder / "bar-scene.toml", generator)
    text = str(err.value)
    assert key in text and message in text and "\n" not in text, text
