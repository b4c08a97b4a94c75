"""Geometric stiffening in space (issue 23): the spatial load cases and their online coefficients,
each against an independent result. The coefficient kernel against a body worked by hand, and its
derivatives against differences; the cases' loads weighed by it against the rigid-body balance
of the FE model's own mass matrix (resultant zero, moment the torque); the spatial beam's K_G of a
spin and of an end force against the axial forces N(x) assembled here (both bending planes and
the torsion's I_p / A); SP2, the Southwell cantilever spinning about an axis through its root,
against the published table (data/reference/southwell.py), with the rotating frame's softening
and Coriolis terms from the body file's spatial inertia data; a solid's planar cases, read from a
file that serves both kinematics, equal to its planar file's; and one clear line for a damaged
spatial case. SI units throughout."""
import shutil

import h5py
import numpy as np
import pytest
import scipy.linalg as sl

from southwell import PUBLISHED_FLAP
from stepper.io.body_file import BodyFileError, read_body
from stepper.io.h5io import seal, write_array
from stepper.io.load_case_layout import canonical_cases
from stepper.model.spatial_load_cases import spatial_coefficients

pytestmark = pytest.mark.dolfinx
E, RHO, NU, L, R = 70e9, 2780.0, 0.33, 1.0, 5e-3  # the paper beam's aluminium and size: L / r = 200
ELEMENTS = 20  # SP2's mesh: 4e-4 off the published values at most (docs/accuracy.md's table)


# --- the online coefficients -------------------------------------------------------------------

def hand_body():
    """m = 2 kg with its centre at r_c = (1, 0, 0) m and I_c = diag(1, 2, 3) kg m^2 (so J about the
    origin is diag(1, 4, 5)), turned 90 degrees about z; forces (0, 2, 0) N at the origin and
    (-3, 0, 0) N at (2, 0, 0) m, a torque (1, 0, 0) N m, all inertial."""
    A = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    return dict(A=A, mass=2.0, I1=[2.0, 0.0, 0.0], J=np.diag([1.0, 4.0, 5.0]), points=[[0, 0, 0], [2, 0, 0]],
                point_forces=[[0.0, 2.0, 0.0], [-3.0, 0.0, 0.0]], torque=[1.0, 0.0, 0.0])


@pytest.mark.parametrize("omega,alpha,products", [
    # body-frame forces (2, 0, 0), (0, 3, 0), torque (0, -1, 0): a_c = (1, 1.5, 0), moment about r_c (0, -1, 3);
    # about z: no gyroscopic moment, alpha = I_c^-1 (0, -1, 3); a_o = a_c - alpha x r_c - omega x (omega x r_c)
    ([0.0, 0.0, 1.0], [0.0, -0.5, 1.0], [0, 0, 1, 0, 0, 0]),
    # about (1, 0, 1): I_c omega = (1, 0, 3), omega x I_c omega = (0, -2, 0), alpha = I_c^-1 (0, 1, 3)
    ([1.0, 0.0, 1.0], [0.0, 0.5, 1.0], [1, 0, 1, 0, 1, 0]),
])
def test_the_coefficients_of_a_body_worked_by_hand(omega, alpha, products):
    c, _ = spatial_coefficients(omega=omega, **hand_body())
    expected = [2.0, 0.5, -0.5, *alpha, *products, 2.0, 0.0, 0.0, 0.0, 3.0, 0.0]
    np.testing.assert_allclose(c, expected, rtol=0, atol=1e-14)


def test_the_coefficient_derivatives_are_the_differences_over_omega():
    rng = np.random.default_rng(7)
    body = hand_body()
    body["J"] = body["J"] + 0.3 * np.array([[0, 1, 0.5], [1, 0, -0.2], [0.5, -0.2, 0]])  # off-diagonal products
    omega = rng.normal(size=3)
    _, dc = spatial_coefficients(omega=omega, **body)
    h = 1e-6
    for k in range(3):
        step = np.eye(3)[k] * h
        difference = (spatial_coefficients(omega=omega + step, **body)[0]
                      - spatial_coefficients(omega=omega - step, **body)[0]) / (2 * h)
        np.testing.assert_allclose(dc[:, k], difference, rtol=0, atol=1e-8)


@pytest.fixture(scope="module")
def free_beam():
    from irf_gen.sections import rectangular
    from irf_gen.spatial_beam_model import spatial_beam_model

    return spatial_beam_model(L, rectangular(8e-3, 5e-3, NU), E, RHO, NU, elements=10)


def test_the_weighed_cases_are_self_equilibrated(free_beam):
    """sum_i c_i f_i of the FE model's cases (irf_gen.load_cases), at a random state and loads:
    its resultant vanishes and its moment about the frame origin is -A^T T, which the torque on the
    body balances, plus the sections' own gyroscopic moment omega x J_rot omega (no case carries
    it: docs/file-format.md); mass, first moment and inertia tensor from the FE mass matrix here."""
    from irf_gen.load_cases import attachment_points, unit_loads
    from stepper.model.frames.spatial import exp_rotation

    model = free_beam
    points = attachment_points(model, [(0.4, 0.0, 3e-3)], spatial=True)
    F, cases = unit_loads(model, points, spatial=True)
    assert [tuple(case) for case in cases] == canonical_cases(3, spatial=True)
    rigid = model.rigid_modes()[:, [0, 1, 3, 4, 5, 2]]  # translations x, y, z, rotations about x, y, z
    M = model.M
    mass = rigid[:, 0] @ (M @ rigid[:, 0])
    I1 = rigid[:, :3].T @ (M @ model.reference_positions())
    J = rigid[:, 3:].T @ (M @ rigid[:, 3:])
    rotation = np.column_stack([model.rotation_axis == a for a in range(3)]).astype(float)
    J_rot = rotation.T @ (M @ rotation)
    rng = np.random.default_rng(3)
    A, omega = exp_rotation(rng.normal(size=3)), rng.normal(size=3)
    forces, torque = rng.normal(size=(3, 3)), rng.normal(size=3)
    c, _ = spatial_coefficients(A, omega, mass, I1, J, points, forces, torque)
    resultant = rigid.T @ (F @ c)
    scale = np.abs(forces).sum() + np.abs(torque).sum()
    np.testing.assert_allclose(resultant[:3], 0.0, atol=1e-12 * scale)
    np.testing.assert_allclose(resultant[3:], -A.T @ torque + np.cross(omega, J_rot @ omega), atol=1e-12 * scale)


def test_the_mean_angular_velocity_is_the_nodal_angular_momentum_over_the_central_inertia(free_beam):
    """omega = I_c^-1 H_c from the frame module's mass rows against the same from the nodes here:
    the deformed free-free beam (identity basis, u = x0 + q), its nodal velocities in the body
    frame, omega_f x u + q' (the sections: omega_f + q'_rot) plus A^T R', its momentum about the
    centre of mass and inertia tensor there from M; a rigid motion's mean rate is the frame's."""
    from irf_gen.spatial_inertia import spatial_inertia
    from stepper.model.frames.spatial import exp_rotation, mass_rows_into, mass_work_size
    from stepper.model.spatial_load_cases import mean_angular_velocity

    model = free_beam
    n = model.n_dofs
    d = spatial_inertia(model, np.eye(n))
    rng = np.random.default_rng(11)
    A, q = exp_rotation(rng.normal(size=3)), 1e-3 * rng.normal(size=n)
    v = np.concatenate([rng.normal(size=3), rng.normal(size=3), 0.1 * rng.normal(size=n)])
    rows = np.empty((6, 6 + n))
    mass_rows_into(rows, np.empty(mass_work_size(n)), d["mass"], d["I1"], d["X0"], d["S_bar"], d["s"], d["S"],
                   d["J_rot"], d["C_rot"], A, q)
    omega, d_omega = mean_angular_velocity(rows, A, d["mass"], v)
    # the nodes: translation modes T, rotation modes about the deformed positions, the velocity field
    t = model.translation_axis
    u = model.reference_positions() + q  # along each translation dof's axis (0 on the rotations)
    x = np.zeros((model.node_coords.shape[0], 3))
    x[model.dof_node[t >= 0], t[t >= 0]] = u[t >= 0]
    T = np.column_stack([t == a for a in range(3)]).astype(float)
    turn = np.column_stack([np.where(t >= 0, np.cross(np.eye(3)[a], x[model.dof_node])[np.arange(n), np.maximum(t, 0)],
                                     0.0) + (model.rotation_axis == a) for a in range(3)])
    field = T @ (A.T @ v[:3]) + turn @ v[3:6] + v[6:]
    M = model.M
    mass = T[:, 0] @ (M @ T[:, 0])
    r_c = T.T @ (M @ u) / mass
    H_c = turn.T @ (M @ field) - np.cross(r_c, T.T @ (M @ field))
    I_c = turn.T @ (M @ turn) - mass * (r_c @ r_c * np.eye(3) - np.outer(r_c, r_c))
    np.testing.assert_allclose(omega, np.linalg.solve(I_c, H_c), rtol=1e-10)
    np.testing.assert_allclose(d_omega @ v, omega, rtol=1e-10)  # linear in v
    rigid = np.concatenate([v[:6], np.zeros(n)])
    np.testing.assert_allclose(mean_angular_velocity(rows, A, d["mass"], rigid)[0], v[3:6], rtol=1e-10)


# --- the spatial beam's geometric stiffness ----------------------------------------------------

def axial_force_stiffness(model, integral) -> np.ndarray:
    """int N (v' dv' + w' dw' + I_p / A phi' dphi') dx of linear elements for the axial force with
    ``integral(a, b)`` = int_a^b N dx, on the free-free dofs: u_y, u_z and the twist phi."""
    from irf_gen.spatial_beam_model import RX, UY, UZ

    K = np.zeros((model.n_dofs,) * 2)
    x = model.node_coords[:, 0]
    section = model.material
    for component, factor in ((UY, 1.0), (UZ, 1.0), (RX, section["polar_moment"] / section["area"])):
        dofs = model.dofs(np.arange(len(x)), component)
        for j in range(len(x) - 1):
            h = x[j + 1] - x[j]
            K[np.ix_(dofs[j:j + 2], dofs[j:j + 2])] += factor * integral(x[j], x[j + 1]) / h**2 * np.array(
                [[1.0, -1.0], [-1.0, 1.0]])
    return K


def cantilever_file(folder, elements=ELEMENTS, shear="timoshenko"):
    """SP2's beam: the paper beam in space, clamped at its root x = 0 (its frame's origin): its FE
    model and its body file, read back."""
    from irf_gen.body_builder import build_body, write_body_file
    from irf_gen.sections import circular
    from irf_gen.spatial_beam_model import spatial_beam_model

    model = spatial_beam_model(L, circular(R, NU), E, RHO, NU, elements=elements, shear=shear)
    path = write_body_file(folder / f"cantilever-{elements}-{shear}.h5", build_body(model, "clamped", None))
    return model, read_body(path)


@pytest.fixture(scope="module")
def cantilever(tmp_path_factory):
    return cantilever_file(tmp_path_factory.mktemp("sp2"))


def test_a_spin_and_an_end_force_give_the_axial_forces_in_both_planes_and_the_torsion(cantilever):
    """Clamped at the root, a unit omega_z^2 (and omega_y^2) carries N(x) = rho A (L^2 - x^2) / 2,
    a unit frame acceleration along x N(x) = -rho A (L - x), a unit force along x at the tip N = 1;
    the spin about x and the other cases stress no axial force."""
    model, body = cantilever
    cs = body.coordinates("full")
    B = cs.basis.toarray()
    rhoA = RHO * np.pi * R**2
    spin = B.T @ axial_force_stiffness(model, lambda a, b: rhoA / 2 * (L**2 * (b - a) - (b**3 - a**3) / 3)) @ B
    pull = B.T @ axial_force_stiffness(model, lambda a, b: b - a) @ B
    hang = B.T @ axial_force_stiffness(model, lambda a, b: -rhoA * (L * (b - a) - (b**2 - a**2) / 2)) @ B
    expected = {(0, 0, -1): hang, (2, 1, -1): spin, (2, 2, -1): spin, (3, 0, 1): pull}
    for case, K_G in zip(canonical_cases(2, spatial=True), cs.K_G_spatial):
        want = expected.get(case, 0.0 * spin)
        assert np.abs(K_G - want).max() <= 1e-9 * np.abs(spin).max(), case


@pytest.mark.parametrize("kind", ["pinned-roller", "clamped", "mean-axis"])
def test_a_free_tumble_gives_the_free_beam_tension_whatever_the_reference_conditions(free_beam, kind):
    """Tumbling freely (no loads) at a random omega, not about a principal axis (so the gyroscopic
    moment turns it: alpha != 0), the cases weighed by the online coefficients sum to the free
    beam's tension N(s) = rho A (omega_y^2 + omega_z^2) (L^2/4 - s^2) / 2, s from the centre, zero
    at both ends, for any held structure; the full set and a modal reduction alike."""
    from irf_gen.body_builder import build_body

    model = free_beam
    body = build_body(model, kind, None, reduce_k=6, basis="modal")
    d = body["full"]["spatial_inertia"]
    J = d["X0"].trace() * np.eye(3) - d["X0"] + d["J_rot"]  # about the frame origin, at q = 0
    omega = np.random.default_rng(5).normal(size=3) * [3.0, 20.0, 20.0]
    points = body["load_cases"]["points"]
    c, _ = spatial_coefficients(np.eye(3), omega, d["mass"], d["I1"], J, points, np.zeros_like(points), np.zeros(3))
    assert np.abs(c[3:6]).max() > 1.0  # the gyroscopic moment accelerates it
    rhoA = RHO * model.material["area"]
    spin = omega[1]**2 + omega[2]**2
    F = lambda s: rhoA * spin / 2 * (L**2 / 4 * s - s**3 / 3)  # noqa: E731  (antiderivative of N)
    exact = axial_force_stiffness(model, lambda a, b: F(b - L / 2) - F(a - L / 2))
    for name in ("full", "reduction"):
        B = body[name]["basis"]
        B = B.toarray() if hasattr(B, "toarray") else B
        reference = B.T @ exact @ B
        K_G = np.tensordot(c, body[name]["K_G"], axes=1)
        assert np.abs(K_G - reference).max() <= 1e-9 * np.abs(reference).max(), name


def test_in_its_plane_the_spatial_beam_has_the_planar_beam_s_cases(cantilever):
    """The planar paper beam on the same mesh, clamped: its K_G of every planar case equals the
    spatial beam's same case over the in-plane coordinates (u_x, u_y, theta_z of each node)."""
    import dataclasses

    from fibs.presets import PAPER_BEAM, build_fe_model
    from irf_gen.body_builder import build_body
    from irf_gen.spatial_beam_model import RZ, UX, UY

    planar = build_body(build_fe_model(dataclasses.replace(PAPER_BEAM, elements=ELEMENTS)), "clamped", None)
    _, body = cantilever
    cs = body.coordinates("full")
    component = coordinate_components(body, cs)
    node = body.dof_node[abs(cs.basis.tocsc()).indices]
    in_plane = np.flatnonzero(np.isin(component, (UX, UY, RZ)))
    in_plane = in_plane[np.lexsort((component[in_plane], node[in_plane]))]  # per node: u_x, u_y, theta_z
    spatial_cases = canonical_cases(2, spatial=True)
    for i, case in enumerate(canonical_cases(2)):
        K_G = cs.K_G_spatial[spatial_cases.index(case)][np.ix_(in_plane, in_plane)]
        scale = np.abs(planar["full"]["K_G"]).max()
        assert np.abs(K_G - planar["full"]["K_G"][i]).max() <= 1e-9 * scale, case


# --- SP2: the Southwell cantilever ------------------------------------------------------------

def coordinate_components(body, cs) -> np.ndarray:
    """The dof component each full-set coordinate is (a clamped full set selects dofs)."""
    B = abs(cs.basis.tocsc())
    assert np.all(np.diff(B.indptr) == 1)  # one dof per coordinate
    return body.dof_component[B.indices]


def spinning_frequencies(body, omega_bar):
    """The first flapwise and lead-lag bending frequencies (rad/s) of the body file's cantilever
    in the frame turning with its root at Omega about z (the hub's axis, through the root), and
    the frequency scale sqrt(EI / (rho A L^4)). Linearised about the undeformed beam in that frame,
    with its elastic coordinates q (the sections' own spin terms, of order (r / L)^2, left out):

        M_ff q'' + G q' + (K_ff + K_G(c) - Omega^2 (S_xx + S_yy)) q = 0,

    the d'Alembert forces of the frame's steady rotation on the displacement u = N q:
    -rho Omega x (Omega x u) = rho Omega^2 (u_x, u_y, 0), the softening int rho (N_x^T N_x + N_y^T N_y)
    = S_xx + S_yy, and -2 rho Omega x u', G = 2 Omega (S_yx - S_xy), from S[a, b] = int rho N_a^T N_b
    (stepper.io.spatial_data); K_G(c) the cases' stack weighed by the online coefficients of the
    steady spin: the root's reaction -m Omega^2 r_c the only force, omega = (0, 0, Omega)."""
    from irf_gen.spatial_beam_model import RY, RZ, UX, UY, UZ

    cs = body.coordinates("full")
    s = cs.spatial
    scale = np.sqrt(E * (np.pi * R**4 / 4) / (RHO * np.pi * R**2 * L**4))
    Omega = omega_bar * scale
    points = body.load_cases.points
    root = np.flatnonzero(np.all(points == 0.0, axis=1))
    forces = np.zeros((len(points), 3))
    forces[root] = -Omega**2 * s.I1  # m a_c = -m Omega^2 r_c
    c, _ = spatial_coefficients(np.eye(3), [0.0, 0.0, Omega], s.mass, s.I1, s.inertia_tensor(np.zeros(cs.n)),
                                points, forces, np.zeros(3))
    assert np.abs(c[:6]).max() <= 1e-9 * max(Omega**2 * L, 1e-300)  # the root on the axis: a_o = alpha = 0
    K = cs.K_ff + np.tensordot(c, cs.K_G_spatial, axes=1) - Omega**2 * (s.S[0, 0] + s.S[1, 1])
    G = 2 * Omega * (s.S[1, 0] - s.S[0, 1])
    M = cs.M_ff
    component = coordinate_components(body, cs)
    flap, lag = np.isin(component, (UZ, RY)), np.isin(component, (UX, UY, RZ))
    for X in (K, G, M):  # the planes decouple: flap from lead-lag (with the axial motion) and torsion
        assert np.abs(X[np.ix_(flap, ~flap)]).max() <= 1e-12 * np.abs(X).max()
    w_flap = np.sqrt(sl.eigh(K[np.ix_(flap, flap)], M[np.ix_(flap, flap)], eigvals_only=True)[0])
    K_l, G_l, M_l = (X[np.ix_(lag, lag)] for X in (K, G, M))
    n = K_l.shape[0]
    state = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M_l, K_l), -np.linalg.solve(M_l, G_l)]])
    lam = np.linalg.eigvals(state)  # a gyroscopic system: pairs +-i omega
    w_lag = np.sort(lam.imag[lam.imag > 1e-9 * scale])[0]
    return w_flap, w_lag, scale


@pytest.mark.parametrize("omega_bar", sorted(PUBLISHED_FLAP))
def test_sp2_the_spinning_cantilever_has_southwell_s_frequencies_in_both_planes(cantilever, omega_bar):
    """SP2 (acceptance 4): lambda = omega / sqrt(EI / (rho A L^4)) of the first flapwise mode is
    the published 3.5160, 3.6817, 4.1373, 5.5850 at Omega-bar 0, 1, 2, 4 to 0.5 %, and the first
    lead-lag one has omega_lag^2 = omega_flap^2 - Omega^2 to 0.5 %, against the table and against
    the model's own flapwise frequency."""
    _, body = cantilever
    w_flap, w_lag, scale = spinning_frequencies(body, omega_bar)
    published = PUBLISHED_FLAP[omega_bar]
    Omega = omega_bar * scale
    assert w_flap / scale == pytest.approx(published, rel=5e-3)
    assert w_lag / scale == pytest.approx(np.sqrt(published**2 - omega_bar**2), rel=5e-3)
    assert w_lag**2 == pytest.approx(w_flap**2 - Omega**2, rel=5e-3)


# --- the body file ------------------------------------------------------------------------------

def test_a_solid_serving_both_kinematics_keeps_its_planar_cases(tmp_path):
    """A solid's file with spatial data stores the spatial cases (12 + 3 per point); its planar
    cases, read from them, are the planar file's, but for the spin about z: the planar case's
    field is rho (x, y, z) (issue 22's, kept), the spatial one's the exact rho (x, y, 0)."""
    from irf_gen.body_builder import build_body, write_body_file
    from irf_gen.solid_model import solid_beam_model

    model = solid_beam_model(0.06, 0.01, 200e9, 7870.0, 0.3, element_size=0.01, degree=2, order=2)
    bodies = {spatial: read_body(write_body_file(tmp_path / f"solid-{spatial}.h5",
                                                 build_body(model, "clamped", None, spatial=spatial)))
              for spatial in (False, True)}
    planar, both = (bodies[k].coordinates("full") for k in (False, True))
    points = len(bodies[True].load_cases.points)
    assert both.K_G_spatial.shape[0] == 12 + 3 * points and both.K_G.shape == planar.K_G.shape
    assert bodies[True].geometric_stiffness("full", "spatial") is both.K_G_spatial
    spin = canonical_cases(points).index((2, 2, -1))
    scale = np.abs(planar.K_G).max()
    for i in range(planar.K_G.shape[0]):
        gap = np.abs(both.K_G[i] - planar.K_G[i]).max()
        assert (gap > 1e-6 * scale) if i == spin else (gap <= 1e-12 * scale), i


def test_a_spatial_scene_finds_its_points_in_three_dimensions(cantilever):
    cases = cantilever[1].load_cases
    assert cases.attachment(L, 0.0, L) == cases.attachment(L, 0.0, L, z=0.0) == 1
    assert cases.attachment(L, 0.0, L, z=1e-3) == -1  # off the stored tip by 1 mm along z


def test_a_spatial_case_s_bad_component_is_refused_in_one_line(cantilever, tmp_path):
    path = tmp_path / "edited.h5"
    shutil.copyfile(cantilever[1].path, path)
    with h5py.File(path, "r+") as f:
        component = f["load_cases/component"][()]
        component[0] = 7
        del f["load_cases/component"]
        write_array(f, "load_cases/component", component)
    seal(path)
    with pytest.raises(BodyFileError) as e:
        read_body(path)
    message = str(e.value)
    assert "dataset load_cases/component" in message and "not a spatial load case's component" in message
    assert "Fix:" in message and "\n" not in message


def convergence_table(counts=(5, 10, 20, 40, 80)):
    """SP2's first flapwise and lead-lag lambda per mesh, against the published table and against
    the Euler-Bernoulli Galerkin reference (data/reference/southwell.py); the last row the
    Euler-Bernoulli limit of the element (shear rigid, rotary inertia kept)."""
    import tempfile
    from pathlib import Path

    from southwell import lambdas

    print("elements  Omega-bar  flap lambda  vs published  vs Galerkin   lag lambda  "
          "vs sqrt(pub^2 - Ob^2)  vs Galerkin")
    with tempfile.TemporaryDirectory() as folder:
        for elements, shear in [(n, "timoshenko") for n in counts] + [(counts[-1], "euler-bernoulli")]:
            body = cantilever_file(Path(folder), elements, shear)[1]
            for omega_bar, published in PUBLISHED_FLAP.items():
                w_flap, w_lag, scale = spinning_frequencies(body, omega_bar)
                flap, lag = w_flap / scale, w_lag / scale
                print(f"{elements:5d}{' EB' if shear != 'timoshenko' else '   '} {omega_bar:6g}     {flap:.5f}     "
                      f"{flap / published - 1:+.2e}     {flap / lambdas(omega_bar, 'flap', 1)[0] - 1:+.2e}     "
                      f"{lag:.5f}     {lag / np.sqrt(published**2 - omega_bar**2) - 1:+.2e}             "
                      f"{lag / lambdas(omega_bar, 'lag', 1)[0] - 1:+.2e}")


if __name__ == "__main__":  # docs/accuracy.md's SP2 table
    convergence_table()
