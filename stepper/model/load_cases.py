"""Geometric stiffening by load cases (design notes section 10): the stepper's side.

A body's pre-stress is linear in the loads it carries, so its geometric stiffness is
K_G(t) = sum_i c_i(t) K_G,i, with K_G,i the geometric stiffness of the static stress of the
held (auxiliary) structure under unit load case i, made offline (irf_gen/load_cases, one
module per kind) and stored per coordinate set (docs/file-format.md). The cases, in the body
frame (origin the frame's, reference geometry):

- ``translation`` (x, y): the d'Alembert field -rho e_i of a unit acceleration of the frame;
- ``angular_acceleration`` (about z): the field -rho e_z x r;
- ``angular_velocity_squared`` (the product omega_z omega_z): the centrifugal field rho (x, y);
- ``point_force`` (x, y) at each attachment point p: a unit force there.

The coefficients are those of inertia relief: the forces f_p on the attachment points (the
applied ones and the joints' reactions, in the body frame) and the torques T on the frame angle
(applied, angle drivers, a weld's angle) give the body's mean rigid acceleration, a_c = sum f_p / m
of its centre of mass r_c and alpha = (sum (p - r_c) x f_p + T) / I_c; with omega its mean
angular velocity H_c / I_c (stepper.model.frames.planar.mean_angular_velocity) the rigid field's
acceleration at the frame origin is a_o = a_c - alpha e_z x r_c + omega^2 r_c, so

    c = [a_o (2), alpha, omega^2, f_p (2 per point)].

This load set is self-equilibrated (its resultant vanishes; its moment is the torque T, which acts
where the reference conditions hold the body and stresses nothing else), so its stress does not
depend on where the reference conditions hold the body; a single case's does, and need not.
Gravity pulls every particle alike and gives the acceleration that balances it: it adds nothing.
Neither do the elastic motions: their own d'Alembert field is self-equilibrated to first order
and its pre-stress times q is second order; what the frame's acceleration carries of them (a
frame fixed at a material point, pinned-roller, follows that point's vibration) is left out with
them. (Taken from the frame's kinematics, c = A^T R'' would put the axial vibration of end a into
the pre-stress: on the spinning paper beam 529 +- 263 m/s^2 about the true 531, a spurious
compression of 0.47 of the critical load at 60 rad/s; the rate of a clamped frame follows the
free end's slope: theta'^2 put a load ratio of 0.013 on the paper beam, whose spin gives 3.5e-4.
docs/accuracy.md has the measurements.)

In space the same kinds gain components (3 translations, 3 angular accelerations, the 6
products omega_i omega_j in Voigt order xx, yy, zz, yz, xz, xy, 3 force components per point):
the component codes (stepper.io.load_case_layout) are already the spatial ones, the plane uses the subset.
"""
import numpy as np

from stepper.runtime.compiled import kernel


@kernel
def coefficients_into(c, dc, theta, omega, mass, I0, I02, points, point_forces, torque, c_v):
    """The coefficients c (canonical_cases order) of a body of ``mass`` (kg), first moment ``I0``
    (2, kg m) and second moment ``I02`` (kg m^2) about the frame origin (Eq. 12; its centre of mass
    r_c = I0 / mass, I_c = I02 - mass |r_c|^2), at frame angle theta (rad) and mean angular velocity
    omega (rad/s), loaded by the inertial forces ``point_forces`` (p x 2, N) on its attachment
    points ``points`` (p x 2, body frame, m) and by ``torque`` on its frame angle (N m), into c;
    and into dc (cases x 3) their derivatives over Newton's frame unknowns (R_x, R_y, theta)
    through omega (d omega / d theta' = 1; c_v = dQ'/dQ): the dependence on the multipliers, the
    elastic rates and the angle in A^T left out."""
    cos, sin = np.cos(theta), np.sin(theta)
    x, y = I0[0] / mass, I0[1] / mass  # r_c
    F0 = F1 = 0.0
    moment = torque
    for p in range(point_forces.shape[0]):
        f0, f1 = point_forces[p, 0], point_forces[p, 1]
        b0, b1 = cos * f0 + sin * f1, -sin * f0 + cos * f1  # A^T f
        c[4 + 2 * p], c[5 + 2 * p] = b0, b1
        F0, F1 = F0 + b0, F1 + b1
        moment += (points[p, 0] - x) * b1 - (points[p, 1] - y) * b0
    alpha, w2 = moment / (I02 - mass * (x**2 + y**2)), omega**2
    c[0] = F0 / mass + alpha * y + w2 * x  # a_c - alpha e_z x r_c + omega^2 r_c
    c[1] = F1 / mass - alpha * x + w2 * y
    c[2], c[3] = alpha, w2
    dc[:] = 0.0
    dc[0, 2], dc[1, 2], dc[3, 2] = 2 * c_v * omega * x, 2 * c_v * omega * y, 2 * c_v * omega


def combined(stack: np.ndarray, c: np.ndarray) -> np.ndarray:
    """K_G(c) = sum_i c_i K_G,i of a stack (cases, n, n), N/m."""
    return np.tensordot(c, stack, axes=1)


def buckled(K_ff: np.ndarray, stack: np.ndarray, c: np.ndarray) -> bool:
    """Whether K_ff + K_G(c) has lost positive definiteness: buckling (a Cholesky fails)."""
    try:
        np.linalg.cholesky(K_ff + combined(stack, c))
    except np.linalg.LinAlgError:
        return True
    return False


def compressive_ratio(K_ff: np.ndarray, stack: np.ndarray, c: np.ndarray) -> float:
    """The load ratio P/P_cr of the loads c: the largest eigenvalue of -K_G(c) against K_ff
    (1 at buckling; <= 0 where the pre-stress only stiffens)."""
    import scipy.linalg as sl

    n = K_ff.shape[0]
    return float(sl.eigh(-combined(stack, c), K_ff, eigvals_only=True, subset_by_index=[n - 1, n - 1])[0])


RITZ_MODES = 6  # lowest modes of the held structure in which the advisor measures load ratios


class LoadRatios:
    """Load ratios of many load states at once, in the lowest RITZ_MODES modes of (K_ff, M_ff):
    the eigenvalues of K_G(c) against K_ff there (Rayleigh-Ritz: the low modes are the ones the
    pre-stress shifts, by about half the ratio in frequency, and the buckling modes)."""

    def __init__(self, M_ff: np.ndarray, K_ff: np.ndarray, stack: np.ndarray):
        import scipy.linalg as sl

        n = K_ff.shape[0]
        m = min(n, RITZ_MODES)
        w2, Phi = sl.eigh(K_ff, M_ff, subset_by_index=[0, m - 1])
        scaled = Phi / np.sqrt(w2)  # Phi^T K_ff Phi = I in these coordinates
        self.projected = np.einsum("ia,kij,jb->kab", scaled, stack, scaled)  # (cases, m, m)

    def __call__(self, c: np.ndarray) -> np.ndarray:
        """(states, 2): the largest |eigenvalue| of K_G(c) against K_ff (stiffening or softening)
        and the largest of -K_G(c) (compression, 1 at buckling), per row of c (states x cases)."""
        G = np.tensordot(np.atleast_2d(c), self.projected, axes=1)
        lam = np.linalg.eigvalsh(G)
        return np.column_stack([np.abs(lam).max(axis=1), -lam[:, 0]])
