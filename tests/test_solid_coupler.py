"""The paper's slider-crank with a solid coupler (quadratic tetrahedra, a sparse body file
used through its k = 5 reduction) against the same mechanism with the beam coupler.

The two models share only the geometry and material: the solid's bending, section and mass
come from 3D elasticity on its mesh, the beam's from Euler-Bernoulli theory. Joints act on
the solid's end faces' area-weighted mean and the mid-span sensor reads the mid section's
mean (interfaces of the body file).
"""
import numpy as np
import pytest

from fibs.examples import paper_slider_crank
from fibs.presets import PAPER_COUPLER
from stepper.solve.newmark import Newmark
from stepper.simulate import simulate

pytestmark = pytest.mark.dolfinx

DT, T, K = 1e-4, 0.5, 5
# 32,000 dofs: the curved quadratic mesh's section is 0.02 % short of pi r^2 (0.11 % at
# element size r), which moves the crank by 5e-5 rad over 0.5 s; bending is within 0.1 %.
ELEMENT_SIZE = 0.002


@pytest.fixture(scope="module")
def couplers(tmp_path_factory):
    from irf_gen.body_builder import IRFSettings, build_body, write_body_file
    from irf_gen.solid_model import solid_beam_model
    from stepper.io.body_file import read_body
    from fibs.presets import build_fe_model

    c = PAPER_COUPLER
    models = {"beam": build_fe_model(c),
              "solid": solid_beam_model(c.length, c.radius, c.E, c.rho, c.nu, ELEMENT_SIZE, degree=2, order=2)}
    folder = tmp_path_factory.mktemp("couplers")
    bodies = {}
    for name, model in models.items():
        body = build_body(model, c.reference_conditions, IRFSettings(dt=DT, duration=T), reduce_k=K,
                          irf_sets=("reduction",), name=name)
        bodies[name] = read_body(write_body_file(folder / f"{name}.h5", body))
    yield bodies
    for b in bodies.values():
        b.close()


def test_solid_bends_at_the_beam_s_first_frequency(couplers):
    solid, beam = (couplers[k].coordinates("full").frequencies_hz for k in ("solid", "beam"))
    assert couplers["solid"].coordinates("full").sparse
    assert solid[0] == pytest.approx(beam[0], rel=0.01)
    assert solid[1] == pytest.approx(solid[0], rel=1e-3)  # x-y and x-z bending: equal by symmetry


def test_slider_crank_with_the_solid_coupler_moves_as_with_the_beam(couplers):
    runs = {}
    for name, body in couplers.items():
        ex = paper_slider_crank(body, "ibs-reduced", DT, T)
        out = simulate(ex.problem, Newmark(DT), T, ex.sensors, "ibs-reduced", show_progress=False)
        assert out.complete
        runs[name] = (out.recorder.angle("crank")["angle"], out.recorder.point("coupler_mid")["deflection"])
    (angle_s, defl_s), (angle_b, defl_b) = runs["solid"], runs["beam"]
    assert angle_b[-1] > 8.0  # more than a revolution: the comparison spans the motion
    assert np.abs(angle_s - angle_b).max() < 1e-4
    amplitude_s, amplitude_b = np.abs(defl_s).max(), np.abs(defl_b).max()
    assert amplitude_b > 5e-5  # the coupler does bend (0.1 mm)
    assert amplitude_s == pytest.approx(amplitude_b, rel=0.05)


def test_the_solid_s_load_cases_give_the_beam_s_pre_stress(couplers):
    """Geometric stiffening's load cases (issue 22) of the solid, from its 3D static stresses and
    the initial-stress form on the sparse pipeline's factorisation, against the beam's: with the
    same Lagrange stations the reduced coordinates are the same station values of u and v, so the
    K_G of a free spin about the centre (its centrifugal field and the frame's acceleration) and of
    an axial force at end b agree over the transverse coordinates to the solid's transverse stresses
    and mesh (1 %). (The solid's initial-stress form also stiffens u by N u'^2, which the beam leaves
    out: N / EA of the axial stiffness, 1e-7 here.)"""
    from stepper.io.load_case_layout import canonical_cases

    L = PAPER_COUPLER.length
    for loads in ({0: L / 2, 3: 1.0}, {"end b, x": 1.0}):
        K_G = {}
        for name, body in couplers.items():
            cases = canonical_cases(len(body.load_cases.points))
            end_b = body.load_cases.attachment(L, 0.0, L)
            c = np.zeros(len(cases))
            for i, case in enumerate(cases):
                c[i] = loads.get(i, 0.0) if "end b, x" not in loads else float(case == (3, 0, end_b))
            K_G[name] = np.tensordot(c, body.coordinates("reduction").K_G, axes=1)
        v = np.flatnonzero(np.abs(np.diag(K_G["beam"])) > 0)  # the transverse station values
        assert 0 < v.size < K_G["beam"].shape[0]
        bending = np.ix_(v, v)
        assert np.abs(K_G["solid"][bending] - K_G["beam"][bending]).max() <= 0.01 * np.abs(K_G["beam"]).max(), loads
