"""Reference result: bending frequencies of a uniform cantilever spinning about an axis
perpendicular to it through its root (SP2; Southwell's rotating-beam problem), by a Galerkin
(Rayleigh-Ritz) solution independent of the stepper.

The Euler-Bernoulli cantilever (EI, rho A, length L, no hub radius) at steady spin Omega
carries the centrifugal tension T(x) = rho A Omega^2 (L^2 - x^2) / 2. Its flapwise
(out-of-plane) bending obeys EI w'''' - (T w')' + rho A w_tt = 0; its lead-lag (in-plane)
bending the same with the centrifugal softening - rho A Omega^2 v added (the particles' pull
away from the axis as they move sideways), so that omega_lag^2 = omega_flap^2 - Omega^2 mode by
mode. In lambda = omega / sqrt(EI / (rho A L^4)) and Omega_bar = Omega sqrt(rho A L^4 / EI),
with xi = x / L, the weak form is

    int w_i'' w_j'' + (Omega_bar^2 / 2) int (1 - xi^2) w_i' w_j'  =  lambda^2 int w_i w_j

(minus Omega_bar^2 int w_i w_j on the left in the lead-lag plane). The trial functions
satisfy the clamped root, w = w' = 0: w_i'' is the i-th shifted Legendre polynomial on [0, 1]
(i = 0 .. terms-1), so the bending block is diagonal, 1 / (2 i + 1), and the others are
integrated exactly by Gauss-Legendre quadrature; the free tip's conditions w'' = 0,
EI w''' - T w' = 0 are natural. Polynomial trial functions converge exponentially here
(convergence()): 12 terms give the first three lambdas at rest to 1.2e-11 relative of the
roots of cos(beta) cosh(beta) = -1; more terms add round-off through the mass matrix's
conditioning (2e-10 at 16 terms). Published flapwise first
modes (e.g. Wright, Smith, Thresher & Wang, J. Appl. Mech. 49 (1982); Hodges & Rutkowski,
AIAA J. 19 (1981)): lambda = 3.5160, 3.6817, 4.1373, 5.5850 at Omega_bar = 0, 1, 2, 4.

    python data/reference/southwell.py   # the convergence table and the published values
"""
import numpy as np
from numpy.polynomial import Legendre
from scipy.linalg import eigh

TERMS = 12  # converged to 1e-11 (convergence())
# Omega_bar: the first flapwise lambda published (at 1 the exact 3.681647, rounded twice: 3.68165, 3.6817)
PUBLISHED_FLAP = {0.0: 3.5160, 1.0: 3.6817, 2.0: 4.1373, 4.0: 5.5850}


def galerkin_matrices(terms: int):
    """Bending, tension shape and mass matrices (terms x terms) of the trial functions:
    int w_i'' w_j'', int (1 - xi^2) w_i' w_j' / 2, int w_i w_j over [0, 1]."""
    second = [Legendre.basis(i, domain=[0.0, 1.0]) for i in range(terms)]
    first = [p.integ(lbnd=0.0) for p in second]
    shapes = [p.integ(lbnd=0.0) for p in first]
    xi, weight = np.polynomial.legendre.leggauss(terms + 4)  # exact for the degree 2 terms + 2 integrands
    xi, weight = 0.5 * (xi + 1.0), 0.5 * weight
    d1 = np.array([p(xi) for p in first])
    w = np.array([p(xi) for p in shapes])
    bending = np.diag(1.0 / (2.0 * np.arange(terms) + 1.0))
    tension = (d1 * weight * 0.5 * (1.0 - xi**2)) @ d1.T
    mass = (w * weight) @ w.T
    return bending, tension, mass


def lambdas(omega_bar: float, plane: str = "flap", modes: int = 3, terms: int = TERMS) -> np.ndarray:
    """The lowest ``modes`` nondimensional frequencies lambda = omega sqrt(rho A L^4 / EI) at spin
    Omega_bar = Omega sqrt(rho A L^4 / EI), flapwise (``plane`` "flap") or lead-lag ("lag")."""
    if plane not in ("flap", "lag"):
        raise ValueError(f"southwell: plane must be 'flap' or 'lag', got {plane!r}")
    bending, tension, mass = galerkin_matrices(terms)
    stiffness = bending + omega_bar**2 * tension - (omega_bar**2 * mass if plane == "lag" else 0.0)
    squares = eigh(stiffness, mass, eigvals_only=True)[:modes]
    return np.sqrt(squares)


def frequencies(E, I, rho, A, L, Omega, plane="flap", modes=3) -> np.ndarray:
    """The lowest bending frequencies (rad/s) of the cantilever (SI: Pa, m^4, kg/m^3, m^2, m, rad/s)."""
    scale = np.sqrt(E * I / (rho * A * L**4))
    return scale * lambdas(Omega / scale, plane, modes)


def convergence(omega_bar: float, counts=(2, 3, 4, 6, 8, 10, 12, 16, 20)) -> list:
    """(terms, first three flapwise lambdas) per number of trial functions."""
    return [(n, lambdas(omega_bar, "flap", 3, n)) for n in counts]


if __name__ == "__main__":
    for omega_bar, published in PUBLISHED_FLAP.items():
        print(f"Omega_bar = {omega_bar:g} (published first flapwise lambda {published}):")
        for n, values in convergence(omega_bar):
            print(f"  {n:2d} terms: " + "  ".join(f"{x:.12f}" for x in values))
        print("  lead-lag: " + "  ".join(f"{x:.12f}" for x in lambdas(omega_bar, "lag")))
