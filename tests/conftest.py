"""Shared fixtures: the paper's two beams (fibs.presets, SI units), each built once per
session, and a maker of body files in a temporary folder.

Paper example 4.1: free-free beam, L = 1 m, r = 5 mm, E = 70 GPa, rho = 2780 kg/m^3
(Timoshenko element, nu = 0.33). Paper example 4.2: slider-crank coupler AB, L = 0.3 m,
r = 3 mm, E = 200 GPa, rho = 7870 kg/m^3, Euler-Bernoulli as the paper says.
Both on 41 two-node elements: 42 nodes x 3 dofs = 126 free-free dofs.
"""
import dataclasses
import os
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as fibs does: small dense solves
# hypothesis keeps caches in .hypothesis/ of the working directory: not in the source tree
from hypothesis.configuration import set_hypothesis_home_dir  # noqa: E402

set_hypothesis_home_dir(os.path.join(tempfile.gettempdir(), "floating-ibs-hypothesis"))
sys.path.insert(0, str(Path(__file__).parent.parent / "data" / "reference"))  # independent references

import pytest  # noqa: E402

from fibs.presets import PAPER_BEAM, PAPER_COUPLER, build_fe_model  # noqa: E402


@pytest.fixture(scope="session")
def paper_beam():
    return build_fe_model(PAPER_BEAM)


@pytest.fixture(scope="session")
def paper_coupler():
    return build_fe_model(PAPER_COUPLER)


@pytest.fixture(scope="session")
def small_coupler():
    """The coupler on 6 elements: 21 dofs, 18 after the reference conditions (cheap IRFs)."""
    return build_fe_model(dataclasses.replace(PAPER_COUPLER, elements=6))


@pytest.fixture(scope="session")
def coupler_8():
    """The coupler on 8 elements (27 dofs): small enough for a quick body file."""
    return build_fe_model(dataclasses.replace(PAPER_COUPLER, elements=8))


@pytest.fixture(scope="session")
def cli_body_file(tmp_path_factory):
    """``make(name, args)``: run `fibs irf ARGS --out NAME.h5` in a temporary folder and reopen the
    body file (closed at the session's end)."""
    from fibs.cli import main
    from stepper.io.body_file import read_body

    opened = []

    def make(name, args):
        out = tmp_path_factory.mktemp("bodies") / f"{name}.h5"
        assert main(["irf", *args, "--out", str(out)]) == 0
        opened.append(read_body(out))
        return opened[-1]

    yield make
    for body in opened:
        body.close()


@pytest.fixture(scope="session")
def make_body_file(tmp_path_factory):
    """``make(name, spec, dt, duration, reduce_k=None, irf_sets=...)``: write and reopen a
    body file of a fibs.presets.BeamSpec (offline side, DOLFINx)."""
    from irf_gen.body_builder import IRFSettings, build_body, write_body_file
    from stepper.io.body_file import read_body

    def make(name, spec, dt, duration, reduce_k=None, irf_sets=("full", "reduction")):
        path = tmp_path_factory.mktemp("bodies") / f"{name}.h5"
        body = build_body(build_fe_model(spec), spec.reference_conditions, IRFSettings(dt=dt, duration=duration),
                          reduce_k=reduce_k, irf_sets=irf_sets, basis=spec.basis,
                          static_correction=spec.static_correction)
        write_body_file(path, body)
        return read_body(path)

    return make
