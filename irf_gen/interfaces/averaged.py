"""``averaged`` (RBE3-like): the face deforms freely and its interface point P follows the face's
area-weighted mean translation and mean rotation (``point_map``'s D). Fixing the interface
holds those 6 means; a unit coordinate of P sets one of them to 1."""
import numpy as np

from irf_gen.interfaces._common import point_map


def conditions(model, nodes, weights) -> tuple:
    return point_map(model, nodes, weights)[1], np.eye(6)
