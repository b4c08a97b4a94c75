"""Spatial inertia data (irf_gen.spatial_inertia) against the rigid inertia of a beam (m L^2 / 3
about an end, rho I_p L about its axis) and of a solid cylinder, the planar data of
irf_gen.inertia as their in-plane restriction (on a solid, and on a planar and a spatial beam of
the same rod), and the kinetic energy 1/2 V^T M V of nodal velocity fields assembled directly
from the FE mass matrix, for random q, q', omega and frame velocities."""
import numpy as np
import pytest
import scipy.sparse as sp

from irf_gen.inertia import floating_frame_inertia
from irf_gen.held import hold
from irf_gen.reduction import reduction
from irf_gen.reference_conditions import constrained_basis, reference_constraints
from irf_gen.sections import circular, rectangular
from irf_gen.spatial_beam_model import spatial_beam_model
from irf_gen.spatial_inertia import spatial_inertia
from stepper.io.spatial_data import SPATIAL_KEYS, SpatialInertia

pytestmark = pytest.mark.dolfinx

E, RHO, NU, L = 70e9, 2780.0, 0.33, 1.0
SECTION = rectangular(6e-3, 3e-3, NU)
R_SOLID, L_SOLID, RHO_SOLID = 0.01, 0.06, 7870.0


@pytest.fixture(scope="module")
def beam():
    return spatial_beam_model(L, SECTION, E, RHO, NU, elements=12)


@pytest.fixture(scope="module")
def solid():
    from irf_gen.solid_model import solid_beam_model

    return solid_beam_model(L_SOLID, R_SOLID, 200e9, RHO_SOLID, 0.3, element_size=0.01, degree=2, order=2)


def held(model, kind="pinned-roller"):
    return constrained_basis(reference_constraints(model, kind))


def as_dataclass(d) -> SpatialInertia:
    return SpatialInertia(**{k: d.get(k) for k in SPATIAL_KEYS})


def test_beam_rigid_inertia_is_analytic(beam):
    """Free-free coordinates (identity basis): m = rho A L, I1 = (m L / 2, 0, 0), J about end a =
    diag(rho I_p L, m L^2 / 3 + rho I_y L, m L^2 / 3 + rho I_z L); exact for linear elements."""
    d = spatial_inertia(beam, np.eye(beam.n_dofs))
    m = RHO * SECTION.area * L
    assert d["mass"] == pytest.approx(m, rel=1e-12)
    assert np.allclose(d["I1"], [m * L / 2, 0, 0], rtol=1e-12, atol=1e-15 * m * L)
    J = as_dataclass(d).inertia_tensor(np.zeros(beam.n_dofs))
    want = np.diag([RHO * SECTION.I_p * L, m * L**2 / 3 + RHO * SECTION.I_y * L, m * L**2 / 3 + RHO * SECTION.I_z * L])
    assert np.allclose(J, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())
    assert d["J_rot"] == pytest.approx(RHO * L * np.diag([SECTION.I_p, SECTION.I_y, SECTION.I_z]), rel=1e-12)


def test_rigid_fields_as_coordinates_move_the_inertia_exactly(beam):
    """U(q) = X0 + q.(s_ij + s_ji) + q^T S_ij q is ∫rho (x0 + u)(x0 + u)^T: for a translation d,
    X0 + I1 d^T + d I1^T + m d d^T; for the linear field u = alpha e_z x x0 (points at (x, alpha x, 0)),
    (m L^2 / 3) [[1, alpha, 0], [alpha, alpha^2, 0], [0, 0, 0]]."""
    d = spatial_inertia(beam, np.eye(beam.n_dofs))
    inertia = as_dataclass(d)
    R = beam.rigid_modes()  # tx, ty, rz, tz, rx, ry
    m, J_rot = d["mass"], d["J_rot"]
    shift = np.array([0.3, -0.2, 0.5])
    q = R[:, 0] * shift[0] + R[:, 1] * shift[1] + R[:, 3] * shift[2]
    U = np.trace(inertia.inertia_tensor(q) - J_rot) / 2 * np.eye(3) - (inertia.inertia_tensor(q) - J_rot)
    I1 = d["I1"]
    want = d["X0"] + np.outer(I1, shift) + np.outer(shift, I1) + m * np.outer(shift, shift)
    assert np.allclose(U, want, rtol=0, atol=1e-12 * np.abs(want).max())
    alpha = 0.1
    q = alpha * R[:, 2]
    U = np.trace(inertia.inertia_tensor(q) - J_rot) / 2 * np.eye(3) - (inertia.inertia_tensor(q) - J_rot)
    want = m * L**2 / 3 * np.array([[1, alpha, 0], [alpha, alpha**2, 0], [0, 0, 0]])
    assert np.allclose(U, want, rtol=0, atol=1e-12 * m * L**2)


def test_solid_cylinder_inertia_to_the_mesh_s_accuracy(solid):
    """About the centre of end a: J = diag(m r^2 / 2, m (r^2 / 4 + L^2 / 3), same), I1 = (m L / 2, 0, 0).
    The curved mesh's section differs from the circle by its area error |dm| / m (7e-4 here), which
    bounds the errors of the second moments (each within 2 |dm| / m)."""
    d = spatial_inertia(solid, sp.identity(solid.n_dofs, format="csr"), square=False)
    m = d["mass"]
    dm = abs(m / (RHO_SOLID * np.pi * R_SOLID**2 * L_SOLID) - 1)
    assert 1e-5 < dm < 1e-3
    J = np.trace(d["X0"]) * np.eye(3) - d["X0"]
    want = np.diag([m * R_SOLID**2 / 2] + [m * (R_SOLID**2 / 4 + L_SOLID**2 / 3)] * 2)
    assert np.all(np.abs(np.diag(J) / np.diag(want) - 1) <= 2 * dm), np.diag(J) / np.diag(want) - 1
    assert np.abs(J - np.diag(np.diag(J))).max() <= 2 * dm * want.max()
    assert np.allclose(d["I1"], [m * L_SOLID / 2, 0, 0], rtol=0, atol=2 * dm * m * L_SOLID / 2)
    assert np.all(d["J_rot"] == 0) and np.all(d["C_rot"] == 0)  # no rotation dofs


def planar_restriction(d) -> dict:
    """The planar data (paper Eq. 12) the spatial tensors imply (their x-y restriction)."""
    s, S = d["s"], d.get("S")
    out = {"mass": d["mass"], "I0": d["I1"][:2], "S1": d["S_bar"][:2],
           "I02": d["X0"][0, 0] + d["X0"][1, 1] + d["J_rot"][2, 2],
           "I03": s[0, 0] + s[1, 1], "I04": s[0, 1] - s[1, 0] + d["C_rot"][2]}
    if S is not None:
        out.update(S2=S[0, 0] + S[1, 1], S3=S[0, 1] - S[1, 0])
    return out


def assert_planar_restriction(spatial, planar):
    for key, want in planar_restriction(spatial).items():
        got = planar[key]
        assert np.allclose(got, want, rtol=0, atol=1e-12 * max(np.abs(want).max(), 1e-300)), key


@pytest.mark.parametrize("which", ["pinned-roller", "clamped", "modal"])
def test_planar_data_are_the_in_plane_restriction_on_a_solid(solid, which):
    B = reduction(hold(solid, "clamped"), 6, "modal", True, True).T if which == "modal" else held(solid, which)
    square = which == "modal"  # the full set's square entries are left out, as a sparse set's are
    assert_planar_restriction(spatial_inertia(solid, B, square), floating_frame_inertia(solid, B, square))


def test_planar_data_are_the_in_plane_restriction_of_the_spatial_beam():
    """A planar and a spatial beam of the same circular rod: the spatial beam's u_x, u_y, theta_z
    block is the planar beam (M and K), and for the planar beam's coordinates embedded in the
    spatial dofs the spatial tensors restrict to the planar data."""
    from irf_gen.beam_model import planar_beam_model

    planar = planar_beam_model(L, 5e-3, E, RHO, NU, elements=12)
    spatial = spatial_beam_model(L, circular(5e-3, NU), E, RHO, NU, elements=12)
    nodes = planar.node_coords.shape[0]
    embed = sp.csr_matrix((np.ones(3 * nodes), (6 * planar.dof_node + np.array([0, 1, 5])[planar.dof_component],
                                                np.arange(3 * nodes))), shape=(spatial.n_dofs, planar.n_dofs))
    for A, A_planar in ((spatial.M, planar.M), (spatial.K, planar.K)):
        restricted = (embed.T @ A @ embed).toarray()
        assert np.abs(restricted - A_planar.toarray()).max() <= 1e-12 * np.abs(restricted).max()
    for B in (held(planar).toarray(), reduction(hold(planar, "pinned-roller"), 5).T):
        assert_planar_restriction(spatial_inertia(spatial, embed @ B), floating_frame_inertia(planar, B))


def levi_civita():
    e = np.zeros((3, 3, 3))
    for a, b, c in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        e[a, b, c], e[a, c, b] = 1.0, -1.0
    return e


def nodal_kinetic_energy(model, B, v, omega, q, q_dot):
    """1/2 V^T M V for the body frame velocities of every dof: a node's translation moves at
    v + omega x (x0 + u) + u', a section rotation dof about axis a at omega_a + theta_a' (built
    from the dof components by hand: translations first, then a spatial beam's rotations)."""
    u, u_dot = B @ q, B @ q_dot
    V = np.zeros(model.n_dofs)
    for node in range(model.node_coords.shape[0]):
        dofs = np.flatnonzero(model.dof_node == node)
        z = model.node_coords[node] + u[dofs[:3]]
        V[dofs[:3]] = v + np.cross(omega, z) + u_dot[dofs[:3]]
        if dofs.size == 6:
            V[dofs[3:]] = omega + u_dot[dofs[3:]]
    return 0.5 * V @ (model.M @ V)


def invariant_kinetic_energy(d, M_ff, v, omega, q, q_dot):
    """The same from the tensors alone (the spatial mass matrix's quadratic form)."""
    eps = levi_civita()
    inertia = as_dataclass(d)
    coupling = np.einsum("abc,bcn->an", eps, d["s"] + np.einsum("k,bckn->bcn", q, d["S"])) + d["C_rot"]
    return (0.5 * d["mass"] * v @ v + v @ np.cross(omega, d["I1"] + d["S_bar"] @ q) + v @ (d["S_bar"] @ q_dot)
            + 0.5 * omega @ inertia.inertia_tensor(q) @ omega + omega @ (coupling @ q_dot) + 0.5 * q_dot @ M_ff @ q_dot)


@pytest.mark.parametrize("name,basis", [("beam", "full"), ("beam", "hermite"), ("beam", "modal"), ("solid", "modal"),
                                        ("solid", "lagrange")])
def test_kinetic_energy_of_nodal_velocities_matches_the_invariants(request, name, basis):
    model = request.getfixturevalue(name)
    if basis == "full":
        B = held(model, "clamped").toarray()
    else:
        B = reduction(hold(model, "pinned-roller"), 4, basis, basis == "modal", spatial=True).T
    d = spatial_inertia(model, B)
    M_ff = B.T @ (model.M @ B)
    # the mass matrix of the coordinates: its translational part plus a beam's rotary part
    rotation = model.rotation_axis >= 0
    rotary = B[rotation].T @ (model.M.toarray()[np.ix_(rotation, rotation)] @ B[rotation])
    assert np.allclose(d["S"][0, 0] + d["S"][1, 1] + d["S"][2, 2] + rotary, M_ff, rtol=0,
                       atol=1e-12 * np.abs(M_ff).max())
    rng = np.random.default_rng(7)
    scale = model.length / np.abs(B).max()
    for _ in range(5):
        q, q_dot = 0.05 * scale * rng.standard_normal((2, B.shape[1]))
        v, omega = rng.standard_normal(3), 5 * rng.standard_normal(3)
        T_nodes = nodal_kinetic_energy(model, B, v, omega, q, q_dot)
        assert invariant_kinetic_energy(d, M_ff, v, omega, q, q_dot) == pytest.approx(T_nodes, rel=1e-12)
        for part in ((v, 0 * omega, 0 * q_dot), (0 * v, omega, 0 * q_dot), (0 * v, 0 * omega, q_dot)):
            assert invariant_kinetic_energy(d, M_ff, part[0], part[1], q, part[2]) == pytest.approx(
                nodal_kinetic_energy(model, B, part[0], part[1], q, part[2]), rel=1e-12)


def test_sparse_products_equal_dense_ones(beam):
    B = held(beam, "pinned-roller")
    sparse, dense = spatial_inertia(beam, B, square=False), spatial_inertia(beam, B.toarray())
    assert "S" not in sparse
    for key, value in sparse.items():
        assert np.allclose(value, dense[key], rtol=0, atol=1e-13 * max(np.abs(dense[key]).max(), 1e-300)), key
    S = dense["S"]
    assert np.abs(S - S.transpose(1, 0, 3, 2)).max() <= 1e-15 * np.abs(S).max()  # S[j, i] = S[i, j]^T


def test_a_planar_beam_has_no_spatial_inertia(paper_coupler):
    with pytest.raises(ValueError, match="moves in its plane only.*Fix: use a spatial model"):
        spatial_inertia(paper_coupler, np.eye(paper_coupler.n_dofs))
