"""Physical limits of the inputs (the generator's, Newmark's parameters), in one place for
every caller: the scene checker (which names the scene key), the command line's option checks
and the offline generator (``fibs irf``, Python use). Each function returns None or (key,
problem, fix). Plain Python: the checks of an argument import nothing heavy."""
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


# Physical ranges of the generator's inputs (SI). Outside them the data are no material or rod
# a machine is made of, and the FE matrices under- or overflow (rho = 1e-308 gave a body file
# of NaNs; radius = 1e-150 a division by zero in the forms).
MATERIAL_RANGES = {"E": (1e3, 1e18, "Pa", "soft gels (1e3) to diamond (1.2e12), and up to 1e18 for a near-rigid "
                              "body (a rigid-limit check multiplies a metal's E by 1e4 to 1e6)"),
                   "rho": (0.1, 1e5, "kg/m^3", "the lightest aerogels (0.16) to beyond osmium (22,590)")}
# below 10 nm a rod is a few dozen atoms across (no continuum); beyond 1e6 m float64 resolves
# its section to worse than 1e-10 m (stepper.scene.schema's geometry limit)
SIZE_RANGE = (1e-8, 1e6)


def material_problem(E, rho, nu, model="solid"):
    """An isotropic linear-elastic material (Pa, kg/m^3, -) the models can take."""
    for key, value in (("E", E), ("rho", rho)):
        low, high, unit, span = MATERIAL_RANGES[key]
        if not (math.isfinite(value) and low <= value <= high):
            return key, f"is {value:g} {unit}; it must be within [{low:g}, {high:g}] {unit}", \
                f"give the material's value in {unit} (structural materials span {span})"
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
    low, high = SIZE_RANGE
    if not (math.isfinite(radius) and low <= radius <= high):
        return "radius", f"is {radius:g} m; it must be within [{low:g}, {high:g}] m", \
            "give the rod's radius in m (continuum mechanics needs more than a few atoms across)"
    bad = material_problem(E, rho, nu, model)
    if bad:
        return bad
    # beam theory needs a slender rod; the solid model meshes stubby cylinders too
    shortest = max(2 * radius if model == "beam" else 0.0, low)
    if not (math.isfinite(length) and shortest <= length <= high):
        return "length", f"is {length:g} m; it must be within [{shortest:g}, {high:g}] m" + \
            (" (at least the diameter for a beam)" if model == "beam" else ""), \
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


BASES = ("lagrange", "hermite", "modal", "craig-bampton")  # the reduction bases (irf_gen.reduction)
INTERFACE_KINDS = ("rigid", "averaged")  # how a solid's face carries its interface point (irf_gen.interfaces)
BEAM_DOFS_PER_NODE = {"beam": 3, "beam3d": 6}  # a planar and a spatial beam; as many are held
REFERENCE_CONDITIONS = ("pinned-roller", "clamped", "mean-axis")  # how the auxiliary structure is held
SECTIONS = ("circular", "rectangular")  # a beam's cross-sections (irf_gen.sections)
# Newmark's average acceleration rule: the IRFs' (irf_gen.irf), for which IBS's trapezoidal
# convolution is exact, so also the rule of every IBS run (parameter_problem)
IRF_BETA, IRF_GAMMA = 0.25, 0.5


def static_modes_max(model: str = "beam") -> int:
    """A beam's modal static correction at most: a unit force or moment per dof at both ends."""
    return 2 * BEAM_DOFS_PER_NODE[model]


STATIC_MODES_MAX = static_modes_max("beam")  # a planar beam's: unit loads in x, y and moments at both ends


def size_problem(basis, size, nodes, model="beam"):
    """The reduction's size for ``basis`` on a beam with ``nodes`` nodes (3 dofs each for a planar
    beam, 6 for a spatial one, as many held)."""
    if basis == "craig-bampton":
        return "basis", "is craig-bampton, a jointed solid's reduction", "use lagrange, hermite or modal on a beam"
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
    return {"lagrange": 2 * size - 3, "hermite": 3 * size - 3, "modal": size + static_modes,
            "craig-bampton": size + static_modes}[basis]


DEFAULTS_FIX = "use beta = 0.25, gamma = 0.5 (the defaults)"


def stability_problem(beta: float, gamma: float):
    """(parameter, problem) if Newmark's scheme is not unconditionally stable, else None."""
    if not gamma >= 0.5:
        return "gamma", f"is {gamma:g}; below 1/2 Newmark's scheme is not unconditionally stable"
    if not beta >= 0.25 * (gamma + 0.5) ** 2:
        return "beta", (f"is {beta:g}; with gamma = {gamma:g} Newmark's scheme is not unconditionally stable, "
                        f"which needs beta >= (gamma + 1/2)^2 / 4 = {0.25 * (gamma + 0.5) ** 2:g}")
    return None


def parameter_problem(dt: float, beta: float, gamma: float, method: str):
    """(parameter, problem, fix) for Newmark parameters (stepper.solve.newmark) a run of ``method``
    cannot use, or None. Beyond 1 the numerical damping swamps the physics; IBS convolves IRFs
    made with 1/4, 1/2."""
    for key, value in (("beta", beta), ("gamma", gamma)):
        if value > 1:
            return key, f"is {value:g}: above 1 the numerical damping swamps the physics", DEFAULTS_FIX
    bad = stability_problem(beta, gamma)
    if bad:
        return (*bad, DEFAULTS_FIX)
    for key, value, ibs_value in (("beta", beta, IRF_BETA), ("gamma", gamma, IRF_GAMMA)):
        if method.startswith("ibs") and value != ibs_value:
            return key, (f"is {value:g}, but IBS convolves IRFs made with beta = 1/4, gamma = 1/2"), \
                "use beta = 0.25, gamma = 0.5 with ibs methods"
    return None
