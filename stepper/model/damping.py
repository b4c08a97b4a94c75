"""Damping of the elastic coordinates: Rayleigh (alpha M + beta K) or modal ratios (SI)."""
import numpy as np
import scipy.linalg as sl


def damping_matrix(M, K, spec: dict | None) -> np.ndarray | None:
    """C for ``{"kind": "rayleigh", "alpha": 1/s, "beta": s}`` or ``{"kind": "modal", "ratio": zeta}``."""
    if not spec or spec.get("kind", "none") == "none":
        return None
    if spec["kind"] == "rayleigh":
        return spec.get("alpha", 0.0) * np.asarray(M) + spec.get("beta", 0.0) * np.asarray(K)
    if spec["kind"] == "modal":
        w2, phi = sl.eigh(K, M)
        w = np.sqrt(np.clip(w2, 0.0, None))
        Mphi = np.asarray(M) @ phi
        return Mphi @ np.diag(2 * spec["ratio"] * w) @ Mphi.T
    raise ValueError(f"damping kind must be 'rayleigh', 'modal' or 'none', got {spec['kind']!r}")


def describe(spec: dict | None) -> str:
    """A canonical text for a damping spec: the body file's IRFs record it."""
    if not spec or spec.get("kind", "none") == "none":
        return "none"
    keys = ("alpha", "beta") if spec["kind"] == "rayleigh" else ("ratio",)
    return spec["kind"] + "(" + ", ".join(f"{k}={float(spec.get(k, 0.0)):.12g}" for k in keys) + ")"
