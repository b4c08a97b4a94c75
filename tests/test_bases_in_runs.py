"""Each reduction basis through the pipeline: body files that record it (old files without the
record are Lagrange), and reduced floating IBS equal to reduced FFR on its coordinates, so the
basis's error is the reduction's alone."""
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from fibs.examples import paper_beam
from fibs.presets import PAPER_BEAM, build_fe_model
from stepper.io.body_file import read_body
from fibs.metrics import r_squared
from stepper.solve.newmark import Newmark
from stepper.simulate import simulate

pytestmark = pytest.mark.dolfinx

DT, DURATION = 1e-4, 0.1  # s: the pulse (0.02 s) and five periods of the first held mode
CASES = {"hermite": (dict(basis="hermite"), 4, "pinned-roller"),
         "modal+static": (dict(basis="modal", static_correction=True), 4, "mean-axis")}


@pytest.fixture(scope="module", params=list(CASES))
def reduced_body(request, tmp_path_factory):
    from irf_gen.body_builder import IRFSettings, build_body, write_body_file

    options, size, kind = CASES[request.param]
    spec = dataclasses.replace(PAPER_BEAM, reference_conditions=kind)
    body = build_body(build_fe_model(spec), kind, IRFSettings(dt=DT, duration=DURATION), reduce_k=size,
                      irf_sets=("reduction",), **options)
    path = write_body_file(tmp_path_factory.mktemp("bases") / f"{request.param}.h5", body)
    b = read_body(path)
    yield request.param, size, body, b
    b.close()


def test_the_body_file_records_the_basis(reduced_body):
    name, size, body, b = reduced_body
    red = b.coordinates("reduction")
    assert red.basis_name == name.split("+")[0] and red.size == size
    assert np.array_equal(red.M_ff, body["reduction"]["M_ff"])
    if name == "hermite":  # 3k - 3 coordinates at k equidistant stations
        assert red.n == 3 * size - 3 and np.allclose(red.stations, np.linspace(0, 1, size), rtol=0, atol=1e-15)
    else:  # the modes and the six static correction modes of the free ends
        assert red.stations is None and red.n == size + 6
    assert b.coordinates("full").basis_name is None


def test_a_file_from_before_the_bases_reads_as_lagrange():
    old = Path(__file__).parent / "data" / "coupler-8el-k5-before-checksums.h5"
    with pytest.warns(UserWarning):  # written before checksums
        b = read_body(old)
    try:
        red = b.coordinates("reduction")
        assert (red.basis_name, red.size, red.n, red.stations.size) == ("lagrange", 5, 7, 5)
    finally:
        b.close()


def test_reduced_ibs_reproduces_reduced_ffr(reduced_body):
    _, _, _, b = reduced_body
    runs = {}
    for method in ("ffr-reduced", "ibs-reduced"):
        ex = paper_beam(b, method, DT, DURATION)
        runs[method] = simulate(ex.problem, Newmark(DT), DURATION, ex.sensors, method, show_progress=False,
                                configuration_times=(0.0,)).recorder.point("tip")
    for key in ("velocity", "acceleration"):
        assert r_squared(runs["ffr-reduced"][key][:, 1], runs["ibs-reduced"][key][:, 1]) >= 0.999999
