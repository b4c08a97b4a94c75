"""``angular_velocity_squared``: the centrifugal field of the frame's rotation, -rho omega x
(omega x r) = rho (|omega|^2 I - omega omega^T) r about the frame origin, linear in the products
omega_a omega_b (Voigt order xx, yy, zz, yz, xz, xy: stepper.io.load_case_layout.VOIGT). Case
(a, a) is the field of omega_a^2 = 1, rho (I - e_a e_a^T) r (for zz: rho (x, y, 0)); case (a, b),
a != b, the field of the pair's two terms omega_a omega_b + omega_b omega_a at omega_a omega_b = 1,
-rho (e_a e_b^T + e_b e_a^T) r (for xy: -rho (y, x, 0)). The consistent nodal loads are M times
the field at the nodes' reference positions, on the translation dofs (a beam's sections get no
moment: omega x J omega of a section is a bending load, which the axial force that a beam's K_G
weighs does not see). A planar body has the zz case alone, M times its reference positions
(unchanged since issue 22: for a solid its z slots too, rho z e_z, a self-equilibrated
through-thickness field of relative size (thickness / length)^2)."""
import numpy as np

from irf_gen.fe_model import FEModel
from stepper.io.load_case_layout import ANGULAR_VELOCITY_SQUARED, PLANAR_COMPONENTS, VOIGT


def loads(model: FEModel, points: np.ndarray, spatial: bool = False) -> list:
    if not spatial:
        (component,) = PLANAR_COMPONENTS[ANGULAR_VELOCITY_SQUARED]
        return [(component, -1, model.M @ model.reference_positions())]
    t = model.translation_axis
    on = t >= 0
    x0 = model.node_coords[model.dof_node[on]]  # each translation dof's node
    out = []
    for component, (a, b) in enumerate(VOIGT):
        # the field along each dof's axis t: (I - e_a e_a^T) x0 if a == b, -(e_a e_b^T + e_b e_a^T) x0 otherwise
        field = np.zeros(model.n_dofs)
        if a == b:
            field[on] = np.where(t[on] == a, 0.0, x0[np.arange(x0.shape[0]), t[on]])
        else:
            field[on] = -np.where(t[on] == a, x0[:, b], 0.0) - np.where(t[on] == b, x0[:, a], 0.0)
        out.append((component, -1, model.M @ field))
    return out
