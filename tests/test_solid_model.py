"""3D solid beam model: mass, rigid modes, end-face weights, and bending against beam theory.

Every expected value comes from an analytic formula, from a mesh-only integral, or from the
independent planar beam model.
"""
import hashlib

import numpy as np
import pytest
import scipy.linalg as sl

pytestmark = pytest.mark.dolfinx

# Steel, the paper's slider-crank material (SI).
E, RHO, NU = 200e9, 7870.0, 0.3
# Short cylinders, small enough for dense eigenproblems of the whole free-free model, keyed by
# (degree, geometry order). Flat facets (order 1) lose area like an inscribed polygon, so that
# mesh needs element_size = r/5 to stay within 1% of pi r^2; curved order-2 facets do with r.
CASES = {(1, 1): dict(length=0.01, radius=0.01, element_size=0.002),
         (2, 2): dict(length=0.02, radius=0.01, element_size=0.01)}
VARIANTS = list(CASES)


@pytest.fixture(scope="module")
def stubby():
    from irf_gen.solid_model import solid_beam_model

    return {(deg, order): solid_beam_model(E=E, rho=RHO, nu=NU, degree=deg, order=order, **case)
            for (deg, order), case in CASES.items()}


def mesh_volume_and_hash(tmp_path, variant):
    """Volume (m^3) of a case's mesh by integrating 1 over it, and the .msh file's sha256."""
    import ufl

    from irf_gen import dolfinx_compat as dc
    from meshes.solid_beam import solid_beam_mesh

    case = CASES[variant]
    msh = solid_beam_mesh(case["length"], case["radius"], case["element_size"], tmp_path / "s.msh", variant[1])
    mesh = dc.read_msh(msh, gdim=3)[0]
    return dc.assemble_scalar(1.0 * ufl.dx(domain=mesh)), hashlib.sha256(msh.read_bytes()).hexdigest()


@pytest.mark.parametrize("variant", VARIANTS)
def test_total_mass_is_density_times_volume(stubby, tmp_path, variant):
    model = stubby[variant]
    volume, mesh_hash = mesh_volume_and_hash(tmp_path, variant)
    assert model.mesh_hash == mesh_hash, "test mesh differs from the model's; the volume would not apply"
    L, r = CASES[variant]["length"], CASES[variant]["radius"]
    for component in range(3):
        ones = (model.dof_component == component).astype(float)  # rigid unit translation
        mass = ones @ (model.M @ ones)
        assert mass == pytest.approx(RHO * volume, rel=1e-10)
        assert mass == pytest.approx(RHO * np.pi * r**2 * L, rel=0.01)


@pytest.mark.parametrize("variant", VARIANTS)
def test_free_free_matrices_have_six_rigid_modes(stubby, variant):
    model = stubby[variant]
    M, K = model.M.toarray(), model.K.toarray()
    assert np.abs(M - M.T).max() <= 1e-12 * np.abs(M).max()
    assert np.abs(K - K.T).max() <= 1e-12 * np.abs(K).max()
    assert np.linalg.eigvalsh(M).min() > 0
    lam = np.linalg.eigvalsh(K)
    zero = np.abs(lam) < 1e-8 * lam.max()
    assert zero.sum() == 6, f"{zero.sum()} near-zero stiffness eigenvalues, lowest {lam[:8] / lam.max()}"


@pytest.mark.parametrize("variant", VARIANTS)
def test_end_weights_are_face_areas(stubby, variant):
    model = stubby[variant]
    L, r = CASES[variant]["length"], CASES[variant]["radius"]
    x = model.node_coords[:, 0]
    for nodes, weights, x_face in ((model.end_a_nodes, model.end_a_weights, 0.0),
                                   (model.end_b_nodes, model.end_b_weights, L)):
        assert np.array_equal(np.sort(nodes), np.flatnonzero(np.abs(x - x_face) < 1e-9 * L))
        assert weights.sum() == pytest.approx(np.pi * r**2, rel=0.01)
        # The face's weighted centroid lies on the axis.
        yz = model.node_coords[nodes, 1:]
        assert np.abs(weights @ yz).max() < 1e-6 * r * weights.sum()


def pinned_roller_frequencies(model, count):
    """Lowest ``count`` frequencies (Hz) with the pinned-roller reference conditions."""
    from irf_gen.reference_conditions import constrained_basis, reference_constraints

    B = constrained_basis(reference_constraints(model, "pinned-roller"))
    M_ff, K_ff = (B.T @ model.M @ B).toarray(), (B.T @ model.K @ B).toarray()
    lam = sl.eigh(K_ff, M_ff, eigvals_only=True, subset_by_index=[0, count - 1])
    return np.sqrt(lam) / (2 * np.pi), lam


def test_slender_solid_bends_like_a_beam():
    from irf_gen.beam_model import planar_beam_model
    from irf_gen.solid_model import solid_beam_model

    # L/r = 20. Quadratic tets on curved geometry: linear tets lock in bending and flat
    # facets shrink the section's I/A (with element_size = r, f1 would be ~6% low).
    # element_size = r: 3099 constrained dofs, 0.2% from the beam model; about 12 s of
    # dense eigh with netlib BLAS.
    L, r = 0.3, 0.015
    solid = solid_beam_model(L, r, E, RHO, NU, element_size=r, degree=2, order=2)
    beam = planar_beam_model(L, r, E, RHO, NU, shear="timoshenko")

    A, I = np.pi * r**2, np.pi * r**4 / 4  # the circle's area and second moment
    f_euler_bernoulli = np.pi**2 / (2 * np.pi * L**2) * np.sqrt(E * I / (RHO * A))
    f_beam = pinned_roller_frequencies(beam, 1)[0][0]
    f_solid, lam = pinned_roller_frequencies(solid, 2)

    # The reference conditions remove all six rigid modes: the lowest eigenvalue is bending.
    assert lam[0] > 0.25 * (2 * np.pi * f_euler_bernoulli) ** 2
    # Bending in x-y and in x-z: equal by symmetry, both the beam's first frequency.
    for f in f_solid:
        assert f == pytest.approx(f_beam, rel=0.03)
        assert f == pytest.approx(f_euler_bernoulli, rel=0.03)


@pytest.mark.parametrize("variant", VARIANTS)
def test_element_wise_stiffness_action_is_the_assembled_k_s(stubby, variant):
    """FEModel.stiffness_times (K X summed cell by cell) against the assembled K times X, for
    random fields and the rigid modes: the same sums in another order, so they agree to a
    rounding per summed term of |K| |X|, entry by entry (the node order is the canonical one)."""
    from tolerances import EPS

    model = stubby[variant]
    X = np.hstack([np.random.default_rng(0).standard_normal((model.n_dofs, 3)), model.rigid_modes()])
    terms = np.diff(model.K.indptr).max()
    bound = terms * EPS * (abs(model.K) @ np.abs(X))
    assert np.all(np.abs(model.stiffness_times(X) - model.K @ X) <= bound)


@pytest.mark.parametrize("variant", VARIANTS)
def test_node_coordinates_are_the_mesh_s_own(stubby, tmp_path, variant):
    """Every node of these meshes is a Gmsh node, so its coordinates are Gmsh's, copied: the
    claim is bitwise (DOLFINx's tabulated ones are off by round-off that depends on the cell,
    so on the MPI partition)."""
    import gmsh

    from irf_gen.distributed import canonical_order
    from meshes.solid_beam import solid_beam_mesh

    case = CASES[variant]
    msh = solid_beam_mesh(case["length"], case["radius"], case["element_size"], tmp_path / "s.msh", variant[1])
    gmsh.initialize(readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(str(msh))
        _, xyz, _ = gmsh.model.mesh.getNodes(3, -1, includeBoundary=True, returnParametricCoord=False)
    finally:
        gmsh.finalize()
    nodes = np.unique(xyz.reshape(-1, 3), axis=0)  # the volume's nodes (boundary ones repeated)
    model = stubby[variant]
    assert model.mesh_hash == hashlib.sha256(msh.read_bytes()).hexdigest()
    np.testing.assert_array_equal(model.node_coords, nodes[canonical_order(nodes)])
