"""Shared fixtures: the paper's two beams (SI units), each built once per test session.

Paper example 4.1: free-free beam, L = 1 m, r = 5 mm, E = 70 GPa, rho = 2780 kg/m^3
(Timoshenko element, nu = 0.33). Paper example 4.2: slider-crank coupler AB, L = 0.3 m,
r = 3 mm, E = 200 GPa, rho = 7870 kg/m^3, Euler-Bernoulli as the paper says.
Both on 41 two-node elements: 42 nodes x 3 dofs = 126 free-free dofs.
"""
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as fibs does: small dense solves

import pytest  # noqa: E402

PAPER_BEAM = dict(length=1.0, radius=5e-3, E=70e9, rho=2780.0, nu=0.33, elements=41)
PAPER_COUPLER = dict(length=0.3, radius=3e-3, E=200e9, rho=7870.0, nu=0.3, elements=41, shear="euler-bernoulli")


def _build(**kw):
    from irf_gen.beam_model import planar_beam_model

    return planar_beam_model(**kw)


@pytest.fixture(scope="session")
def paper_beam():
    return _build(**PAPER_BEAM)


@pytest.fixture(scope="session")
def paper_coupler():
    return _build(**PAPER_COUPLER)


@pytest.fixture(scope="session")
def small_coupler():
    """The coupler on 6 elements: 21 dofs, 18 after the reference conditions (cheap IRFs)."""
    return _build(**{**PAPER_COUPLER, "elements": 6})


@pytest.fixture(scope="session")
def coupler_8():
    """The coupler on 8 elements (27 dofs): small enough for a quick body file."""
    return _build(**{**PAPER_COUPLER, "elements": 8})

