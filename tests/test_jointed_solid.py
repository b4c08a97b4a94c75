"""A jointed solid (issue 24, acceptance 3's offline part): a bar of 0.3 x 0.01 x 0.02 m with a
rigid interface at each end (irf_gen.interfaces), reduced by Craig-Bampton (irf_gen.reduction)
and held clamped at one interface: its first three frequencies against the same bar as the
spatial Timoshenko beam (irf_gen.spatial_beam_model, an independent model) and against the
analytic Euler-Bernoulli cantilever, within 1 %; the interface maps it stores, against rigid
motions; and the bad inputs' one line each.

Expected values: a cantilever's f_n = (beta_n L)^2 / (2 pi L^2) sqrt(E I / (rho A)), beta_n L =
1.8751, 4.6941; the thin direction (y, 0.01 m) gives modes 1 and 3, the wide one (z) mode 2.
Shear and rotary inertia lower mode 3 by about 0.4 % (L / h = 30), the rigid clamp of the
solid's section (no Poisson contraction there) stiffens by about as much.
"""
import math

import numpy as np
import pytest
import scipy.linalg as sl

pytestmark = pytest.mark.dolfinx

L, THIN, WIDE, H = 0.3, 0.01, 0.02, 0.005  # m: length, y and z sides, element size
E, RHO, NU = 70e9, 2700.0, 0.33
MODES = 12  # fixed-interface modes of the reduction


def cantilever_hz(n: int, side: float, other: float) -> float:
    beta_l = (1.8751040687, 4.6940911330)[n]
    return beta_l**2 / (2 * math.pi * L**2) * math.sqrt(E * side**2 / (12 * RHO))


ANALYTIC = sorted([cantilever_hz(0, THIN, WIDE), cantilever_hz(0, WIDE, THIN), cantilever_hz(1, THIN, WIDE)])


@pytest.fixture(scope="module")
def bar(tmp_path_factory):
    from irf_gen.user_mesh import MeshBody, mesh_model
    from meshes.panel import panel_mesh

    msh = panel_mesh(L, WIDE, THIN, H, tmp_path_factory.mktemp("bar") / "bar.msh")
    return mesh_model(MeshBody(msh, {"E": E, "rho": RHO, "nu": NU}, "clamped", frame="hinge",
                               kinds={"hinge": "rigid", "tip": "rigid"}))


@pytest.fixture(scope="module")
def reduced(bar):
    from irf_gen.held import hold
    from irf_gen.reduction import reduction

    return reduction(hold(bar, "clamped"), MODES, "craig-bampton")


def frequencies_hz(model, T) -> np.ndarray:
    K, M = T.T @ model.stiffness_times(T), T.T @ (model.M @ T)
    return np.sqrt(sl.eigh((K + K.T) / 2, (M + M.T) / 2, eigvals_only=True)) / (2 * math.pi)


def test_three_frequencies_against_the_beam_and_the_analytic_cantilever(bar, reduced):
    from irf_gen.held import hold
    from irf_gen.sections import rectangular
    from irf_gen.spatial_beam_model import spatial_beam_model

    solid = frequencies_hz(bar, reduced.T)[:3]
    beam = hold(spatial_beam_model(L, rectangular(THIN, WIDE, NU), E, RHO, NU, elements=60), "clamped")
    beam_hz = np.sqrt(beam.lowest_modes(3)[0]) / (2 * math.pi)
    assert reduced.T.shape[1] == MODES + 6  # the tip's 6 constraint modes; the clamp holds the hinge's
    assert np.abs(solid / beam_hz - 1).max() < 0.01, (solid, beam_hz)
    assert np.abs(solid / np.array(ANALYTIC) - 1).max() < 0.01, (solid, ANALYTIC)


def test_rigid_faces_move_rigidly_and_the_maps_read_rigid_motions(bar, reduced):
    from irf_gen.interfaces import face, point_map, rigid_motion

    for name in ("hinge", "tip"):
        point, D = point_map(bar, *face(bar, name))
        G = rigid_motion(bar, face(bar, name)[0], point)
        units = np.kron([[1, 1 / L], [L, 1]], np.ones((3, 3)))  # rad per m, m per rad
        assert np.abs(((D @ G).toarray() - np.eye(6)) * units).max() < 1e-12  # a rigid motion of the face reads as itself
        on_face = np.isin(bar.dof_node, face(bar, name)[0])
        moved = G @ (D @ reduced.T)  # each column's face motion rebuilt from its interface point
        scale = np.abs(reduced.T[on_face]).max()
        assert np.abs(moved[on_face] - reduced.T[on_face]).max() <= 1e-10 * scale
        assert (scale == 0) == (name == "hinge")  # held clamped there; the tip moves


@pytest.fixture(scope="module")
def bar_file(bar, tmp_path_factory):
    from irf_gen.body_builder import build_body, write_body_file

    body = build_body(bar, "clamped", irf=None, reduce_k=MODES, basis="craig-bampton", spatial=True, modes=3)
    return write_body_file(tmp_path_factory.mktemp("file") / "bar.h5", body)


def test_the_body_file_stores_the_interface_points(bar_file):
    from stepper.io.body_file import read_body

    stored = read_body(bar_file)
    try:
        red = stored.coordinates("reduction")
        assert (red.basis_name, red.size, red.n) == ("craig-bampton", MODES, MODES + 6)
        assert np.abs(red.frequencies_hz[:3] / np.array(ANALYTIC) - 1).max() < 0.01
        tip = stored.interfaces["tip"]
        assert tip.kind == "rigid" and abs(tip.point[0] - L) < 1e-12 * L
        # the tip point's translation per reduced coordinate, read through the stored map
        assert (tip.map @ red.basis).shape == (6, red.n)
    finally:
        stored.close()


@pytest.mark.parametrize("edit, message", [
    (lambda f: f["interfaces/tip/map/data"].__setitem__(Ellipsis, 1.01 * f["interfaces/tip/map/data"][()]),
     "dataset interfaces/tip/map: moves the interface point by 0.01"),
    (lambda f: f["interfaces/tip"].attrs.__setitem__("kind", "glued"),
     "group /interfaces/tip attribute 'kind': is 'glued', not one of rigid, averaged"),
    (lambda f: f["interfaces/tip/point"].__setitem__(0, 0.2), "dataset interfaces/tip/point: is [0.2"),
])
def test_the_reader_refuses_interface_points_that_are_not_the_faces(bar_file, tmp_path, edit, message):
    import shutil

    import h5py

    from stepper.io.body_file import BodyFileError, read_body
    from stepper.io.h5io import seal

    path = shutil.copy(bar_file, tmp_path / "edited.h5")
    with h5py.File(path, "r+") as f:
        edit(f)
    seal(path)
    with pytest.raises(BodyFileError) as err:
        read_body(path).close()
    assert message in str(err.value) and "\n" not in str(err.value)


def test_averaged_interfaces_converge_on_the_full_solid_from_above(bar):
    """The tip averaged (it deforms freely; its point follows its means): the full solid is then
    the bar clamped on its rigid hinge face only. Ritz bounds from above, nested spaces: the
    errors are positive and fall with m."""
    import dataclasses

    from irf_gen.held import hold
    from irf_gen.reduction import reduction
    from irf_gen.reduction.craig_bampton import fixed_interface, fixed_interface_modes

    model = dataclasses.replace(bar, interface_kinds={"hinge": "rigid", "tip": "averaged"})
    full = np.sqrt(fixed_interface_modes(model, fixed_interface(model, ["hinge"])[0], 6)[0]) / (2 * math.pi)
    held = hold(model, "clamped")
    errors = np.array([frequencies_hz(model, reduction(held, m, "craig-bampton").T)[:6] / full - 1
                       for m in (3, 6, 12, 24)])
    assert np.all(errors > -1e-9) and np.all(np.diff(errors, axis=0) < 1e-9), errors
    assert errors[-1].max() < 2e-4 and errors[0].max() > 10 * errors[-1].max(), errors


@pytest.mark.parametrize("change, message", [
    (dict(kinds={"tip": "welded"}), "the kind 'welded' is unknown"),
    (dict(kinds={"tipp": "rigid"}), "physical group 'tipp' (--interfaces): is not in the mesh (it has: hinge"),
])
def test_bad_interfaces_get_one_line(bar, tmp_path, change, message):
    import dataclasses

    from irf_gen.interfaces import parse_interfaces
    from irf_gen.user_mesh import MeshBody, check_groups
    from meshes.panel import panel_mesh

    with pytest.raises(ValueError) as err:
        kinds = change["kinds"]
        parse_interfaces([f"{k}={v}" for k, v in kinds.items()])
        msh = panel_mesh(L, WIDE, THIN, 0.02, tmp_path / "coarse.msh")
        check_groups(dataclasses.replace(MeshBody(msh, {"E": E, "rho": RHO, "nu": NU}, "clamped", frame="hinge"),
                                         kinds=kinds))
    assert message in str(err.value) and "\n" not in str(err.value)


def test_craig_bampton_refuses_a_model_without_interface_kinds(bar):
    import dataclasses

    from irf_gen.held import hold
    from irf_gen.reduction import reduction

    with pytest.raises(ValueError, match="needs a solid with interfaces of a kind .* has faces: hinge, tip"):
        reduction(hold(dataclasses.replace(bar, interface_kinds={}), "clamped"), MODES, "craig-bampton")


def test_measured_irfs_at_the_interface_points_identify_to_the_noise_level(bar, tmp_path):
    """Issue 24 item 5: a triaxial accelerometer and a hammer in x, y, z at each interface point of
    the reduced bar (3 fixed-interface modes + the tip's constraint modes: 9 modes, to 6.4 kHz),
    2 % modal damping, 20 kHz, 0.2 s, 40 dB of noise; `fibs identify`'s ERA and modal fit. The
    identified modal model reproduces the noise-free IRFs to within the noise (1 % RMS), and the
    three bending modes' frequencies within 0.1 %. The tip point's translations do not see the
    torsion mode (its centroid does not move), so ERA does not find it; the hinge point is held."""
    from irf_gen.body_builder import IRFSettings, MeasuredSettings, build_body, write_body_file
    from irf_gen.identify import identify_body_file
    from irf_gen.interfaces import point_translations
    from irf_gen.irf import measured_style_irf
    from stepper.io.body_file import measured_irf, read_body

    rate, record, zeta = 20e3, 0.2, 0.02
    irf = IRFSettings(dt=1 / rate, duration=record, method="modal", damping={"kind": "modal", "ratio": zeta})
    body = build_body(bar, "clamped", irf, reduce_k=3, basis="craig-bampton", irf_sets=(), modes=3, spatial=True,
                      measured=MeasuredSettings(coordinates="points", snr_db=40.0, seed=3))
    path = write_body_file(tmp_path / "measured.h5", body)
    stored = read_body(path)
    try:
        assert measured_irf(stored, "points").H.shape[:2] == (6, 6)  # 3 channels at the hinge and the tip
    finally:
        stored.close()
    ident, fit = identify_body_file(path, 18)
    cs = body["reduction"]
    O = point_translations(bar, cs["basis"], ["hinge", "tip"])
    clean, _ = measured_style_irf(cs["M_ff"], cs["K_ff"], O, O.T, rate, record, None, damping_ratio=zeta)
    noisy = body["measured"]["H"]
    t = np.concatenate([[0.0], (np.arange(1, clean.shape[2]) - 0.5) / rate])
    wd = fit.omega * np.sqrt(1 - fit.damping_ratios**2)
    g = np.exp(-np.outer(t, fit.damping_ratios * fit.omega)) * np.sin(np.outer(t, wd)) / wd
    identified = np.einsum("om,tm,im->oit", fit.shapes, g, fit.shapes)
    identified[:, :, 0] = 0.0
    noise = np.linalg.norm(noisy - clean) / np.linalg.norm(clean)
    assert 0.005 < noise < 0.02  # 40 dB of each channel's RMS
    assert np.linalg.norm(identified - clean) / np.linalg.norm(clean) < noise
    bending = cs["frequencies_hz"][:3]
    assert np.abs(fit.omega[:3] / (2 * np.pi) / bending - 1).max() < 1e-3
