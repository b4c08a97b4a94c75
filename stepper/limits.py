"""Physical limits of the generator's inputs, in one place for every caller: the scene
checker (which names the scene key) and the offline generator (``fibs irf``, Python use).
Each function returns None or (key, problem, fix)."""
import math


def outside(value, low=None, high=None, open_low=False, open_high=False):
    """None if ``value`` lies in the range, else the range in words (">= 1 and < 0.5")."""
    too_low = low is not None and (value <= low if open_low else value < low)
    too_high = high is not None and (value >= high if open_high else value > high)
    if not (too_low or too_high or value != value):
        return None
    lo = "" if low is None else f"{'>' if open_low else '>='} {low:g}"
    hi = "" if high is None else f"{'<' if open_high else '<='} {high:g}"
    return " and ".join(x for x in (lo, hi) if x) or "a number"


def material_problem(E, rho, nu, model="solid"):
    """An isotropic linear-elastic material (Pa, kg/m^3, -) the models can take."""
    for key, value in (("E", E), ("rho", rho)):
        if not (math.isfinite(value) and value > 0):
            return key, f"is {value:g}; it must be > 0", "give a positive value (SI units: Pa, kg/m^3)"
    # outside, the shear modulus E / (2 (1 + nu)) or the bulk modulus breaks; the solid model
    # (irf_gen.solid_model) takes 0 <= nu only; at 0.5 its displacement formulation locks
    low = -1.0 if model == "beam" else 0.0
    if not (math.isfinite(nu) and (low < nu < 0.5 or (model != "beam" and nu == 0.0))):
        return "nu", f"is {nu:g}; Poisson's ratio must be {'> -1' if model == 'beam' else '>= 0'} and < 0.5", \
            "give e.g. nu = 0.3 (metals); a nearly incompressible solid (rubber) needs nu < 0.5 too"
    return None


def rod_problem(length, radius, E, rho, nu, model="beam"):
    """A straight circular rod (m, m, Pa, kg/m^3, -): what the beam and solid models can mesh.
    Only the beam model needs a slender rod; the solid one meshes a stubby cylinder too."""
    if not (math.isfinite(radius) and radius > 0):
        return "radius", f"is {radius:g}; it must be > 0", "give a positive value (SI units)"
    bad = material_problem(E, rho, nu, model)
    if bad:
        return bad
    # beam theory needs a slender rod; the solid model meshes stubby cylinders too
    shortest = 2 * radius if model == "beam" else 0.0
    if not (math.isfinite(length) and length > 0 and length >= shortest):
        return "length", f"is {length:g}; it must be > 0 and >= {shortest:g} m (2 radius for a beam)", \
            "give a slender rod for the beam model: a length of at least its diameter (m)"
    return None


def stations_problem(k, nodes):
    """k interpolation stations (ends included) on a model with ``nodes`` distinct axial positions."""
    if k < 2:
        return "reduce", f"is {k}; the reduction needs at least 2 stations (both ends)", "give k >= 2"
    if k > nodes:
        return "reduce", f"is {k}, more stations than the model's {nodes} nodes along its axis", \
            f"give k <= {nodes} or more elements"
    return None


BASES = ("lagrange", "hermite", "modal")  # the reduction bases (irf_gen.reduction)
BEAM_DOFS_PER_NODE = {"beam": 3, "beam3d": 6}  # a planar and a spatial beam; as many are held


def static_modes_max(model: str = "beam") -> int:
    """A beam's modal static correction at most: a unit force or moment per dof at both ends."""
    return 2 * BEAM_DOFS_PER_NODE[model]


STATIC_MODES_MAX = static_modes_max("beam")  # a planar beam's: unit loads in x, y and moments at both ends


def size_problem(basis, size, nodes, model="beam"):
    """The reduction's size for ``basis`` on a beam with ``nodes`` nodes (3 dofs each for a planar
    beam, 6 for a spatial one, as many held)."""
    if basis != "modal":
        return stations_problem(size, nodes)
    held = BEAM_DOFS_PER_NODE[model] * (nodes - 1)
    if not 1 <= size <= held:
        return "reduce", f"is {size}; the modal basis takes 1 to {held} modes of this beam", \
            f"give 1 <= modes <= {held} (or more elements)"
    return None


def reduced_coordinates(basis: str, size: int, static_modes: int = 0, model: str = "beam") -> int:
    """Elastic coordinates of a reduction: k stations or m modes (+ static modes). The station
    fields of a planar beam and a solid are u, v (2k - 3, 3k - 3 with Hermite's slopes), a
    spatial beam's (``model="beam3d"``) u, v, w and the twist phi (4k - 6; Hermite 6k - 6)."""
    if model == "beam3d":
        return {"lagrange": 4 * size - 6, "hermite": 6 * size - 6, "modal": size + static_modes}[basis]
    return {"lagrange": 2 * size - 3, "hermite": 3 * size - 3, "modal": size + static_modes}[basis]
