"""``rigid`` (RBE2-like): the face moves as one rigid piece with its interface point P. Fixing
the interface fixes every dof of the face; a unit coordinate of P moves the face rigidly
(``rigid_motion``): the master-slave transformation of the face's dofs onto P's 6."""
import numpy as np
import scipy.sparse as sp

from irf_gen.interfaces._common import face_point, rigid_motion


def conditions(model, nodes, weights) -> tuple:
    dofs = np.sort(np.concatenate([model.dofs(nodes, c) for c in range(3)]))
    rows = sp.csr_matrix((np.ones(dofs.size), (np.arange(dofs.size), dofs)), shape=(dofs.size, model.n_dofs))
    return rows, rigid_motion(model, nodes, face_point(model, nodes, weights))[dofs].toarray()
