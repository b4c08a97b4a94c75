"""Cross-sections of straight beams: area, second moments, Saint-Venant torsion constant and
Cowper's shear factors (SI: m^2, m^4). The beam axis is x; y and z are the section's axes.

- ``I_y = ∫ z^2 dA`` resists bending in the x-z plane (u_z), ``I_z = ∫ y^2 dA`` in the x-y
  plane (u_y); the polar moment ``I_p = I_y + I_z`` carries the section's torsional inertia.
- ``J``: the Saint-Venant torsion constant (torque = G J twist per length). For a circle
  J = I_p; for a rectangle it is the series of the Prandtl stress function (Timoshenko and
  Goodier, Theory of Elasticity, section 109).
- Shear factors (Cowper 1966, J. Appl. Mech. 33, 335): circle 6(1 + nu)/(7 + 6 nu), rectangle
  10(1 + nu)/(12 + 11 nu), the same for shear along y and along z.
"""
import math
from dataclasses import asdict, dataclass

import numpy as np

from stepper.runtime.limits import SECTIONS as SHAPES  # noqa: E402 - the names the CLI offers without numpy


@dataclass(frozen=True)
class Section:
    shape: str  # "circular" or "rectangular"
    dimensions: dict  # {"radius"} or {"width" (along y), "height" (along z)}, m
    area: float  # m^2
    I_y: float  # ∫ z^2 dA, m^4
    I_z: float  # ∫ y^2 dA, m^4
    J: float  # Saint-Venant torsion constant, m^4
    k_y: float  # shear factor for shear along y (bending in x-y)
    k_z: float  # shear factor for shear along z (bending in x-z)

    @property
    def I_p(self) -> float:
        """Polar second moment about the axis, m^4."""
        return self.I_y + self.I_z

    @property
    def size(self) -> float:
        """The section's largest extent, m (a beam must be longer than it)."""
        d = self.dimensions
        return 2 * d["radius"] if self.shape == "circular" else max(d["width"], d["height"])

    def record(self) -> dict:
        """The body file's ``material`` entries of the section (SI)."""
        data = asdict(self)
        return {"section": data.pop("shape"), **data.pop("dimensions"), **data, "polar_moment": self.I_p}


def _positive(name, value):
    if not (isinstance(value, (int, float, np.floating)) and math.isfinite(value) and value > 0):
        raise ValueError(f"section: {name} is {value!r}. Fix: give a finite {name} > 0 (m)")


def circular(radius: float, nu: float) -> Section:
    """A solid circle of ``radius`` (m)."""
    _positive("radius", radius)
    area, I = math.pi * radius**2, math.pi * radius**4 / 4
    k = 6 * (1 + nu) / (7 + 6 * nu)
    return Section("circular", {"radius": float(radius)}, area, I, I, 2 * I, k, k)


def rectangle_torsion_constant(a: float, b: float, terms: int = 5000) -> float:
    """Saint-Venant's J (m^4) of an a x b rectangle: with a >= b,
    J = a b^3 [1/3 - 64 / pi^5 (b / a) sum_{n odd} tanh(n pi a / (2 b)) / n^5]
    (the series' tail past ``terms`` odd n is below 1e-17 of J)."""
    a, b = max(a, b), min(a, b)
    n = 2.0 * np.arange(terms) + 1
    series = np.sum(np.tanh(n * math.pi * a / (2 * b)) / n**5)
    return a * b**3 * (1 / 3 - 64 / math.pi**5 * (b / a) * series)


def rectangular(width: float, height: float, nu: float) -> Section:
    """A solid rectangle, ``width`` along y and ``height`` along z (m)."""
    _positive("width", width)
    _positive("height", height)
    k = 10 * (1 + nu) / (12 + 11 * nu)
    return Section("rectangular", {"width": float(width), "height": float(height)}, width * height,
                   width * height**3 / 12, height * width**3 / 12, rectangle_torsion_constant(width, height), k, k)


def section(shape: str, nu: float, radius=None, width=None, height=None) -> Section:
    """The section ``shape`` of the given dimensions (m), each checked."""
    if shape == "circular":
        return circular(radius, nu)
    if shape == "rectangular":
        return rectangular(width, height, nu)
    raise ValueError(f"section: shape is {shape!r}. Fix: use one of {', '.join(SHAPES)}")
