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


def rod_problem(length, radius, E, rho, nu):
    """A straight circular rod (m, m, Pa, kg/m^3, -): what the beam and solid models can mesh."""
    for key, value in (("radius", radius), ("E", E), ("rho", rho)):
        if not (math.isfinite(value) and value > 0):
            return key, f"is {value:g}; it must be > 0", "give a positive value (SI units)"
    # far shorter than its radius the rod is a disc: meshes and beam elements degenerate
    # (at length = radius / 2 the beam's M is still definite with exactly 3 rigid modes)
    if not (math.isfinite(length) and length >= radius):
        return "length", f"is {length:g}; it must be >= the radius = {radius:g} m", \
            "give a rod at least as long as its radius (m)"
    if not (-1.0 < nu < 0.5):  # outside, the shear modulus E / (2 (1 + nu)) or the bulk modulus breaks
        return "nu", f"is {nu:g}; Poisson's ratio must be > -1 and < 0.5", "give e.g. nu = 0.3 (metals)"
    return None


def stations_problem(k, nodes):
    """k interpolation stations (ends included) on a model with ``nodes`` distinct axial positions."""
    if k < 2:
        return "reduce", f"is {k}; the reduction needs k >= 2 stations (both ends)", "give k >= 2"
    if k > nodes:
        return "reduce", f"is {k}, more stations than the model's {nodes} nodes along its axis", \
            f"give k <= {nodes} or more elements"
    return None
