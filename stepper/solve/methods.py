"""The solution methods of a flexible body, as (body dynamics, coordinate strategy) pairs.

- ``linear``: Eq. 28, the linear free-free FE model.
- ``ffr``: Eq. 12/15, the floating-frame FE equations in the full elastic coordinates.
- ``ffr-reduced``: the same in the Lagrange-reduced coordinates (Eq. 21).
- ``ibs``: floating IBS, Eq. 17-20, with the full IRFs.
- ``ibs-reduced``: floating IBS with the reduced IRFs (Eq. 21-22).
"""
from __future__ import annotations

import warnings

import numpy as np

from stepper.solve.history import AUTO

# the bodies, the step loop's coordinates and the realizations load numba: imported by the
# functions that build a body, so that the names below serve the option checks without it

METHODS = ("linear", "ffr", "ffr-reduced", "ibs", "ibs-reduced")
# a stored Newmark IRF against its exact realization, relative to its largest value: the two
# marches agree to 2e-10 over the paper beam's 8000 steps; another dt, damping or beta differs
# in the leading digits, and R^2 >= 0.9999999 of a run allows 3e-4
REPRODUCED = 1e-6
CHECKED_LAGS = 8  # per window: the IRF's first lags, its middle and its last


def coordinate_set_of(method: str) -> str:
    return "reduction" if method.endswith("-reduced") else "full"


def flexible_body(method: str, name: str, body: Body, n_steps: int, R0=(0.0, 0.0), theta0=0.0,
                  dR0=(0.0, 0.0), dtheta0=0.0, history=AUTO, effects=None, gravity=(0.0, 0.0),
                  damping=None, irf_source="computed", dt=None):
    """A flexible body solved by ``method``; ``effects`` as FloatingBody's, ``damping`` a spec
    (stepper.model.damping) applied by FFR directly and by IBS through its (damped) IRFs.
    ``history`` (IBS): see stepper.solve.history and history_for; ``recursive`` couples through a
    realization (coupling_realization), which needs the run's time step ``dt`` (s)."""
    from stepper.model.bodies import FloatingBody, LinearFEBody
    from stepper.io.body_file import load_irf
    from stepper.model.damping import damping_matrix
    from stepper.solve.integrator import ConvolutionCoordinates, DirectCoordinates

    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; use one of {', '.join(METHODS)}")
    if method == "linear":
        if any(dR0) or dtheta0:
            raise ValueError("the linear model starts at rest; give initial velocities to a floating method")
        b = LinearFEBody(name, body, R0, theta0)
        return b, DirectCoordinates(b)
    cs = coordinate_set_of(method)
    coords = body.coordinates(cs)
    coords.require_matrices(body.path, f"method {method!r}")
    extra = {} if effects is None else {"effects": frozenset(effects)}
    C = damping_matrix(coords.M_ff, coords.K_ff, damping) if damping and not method.startswith("ibs") else None
    b = FloatingBody(name, body, coords, R0, theta0, dR0, dtheta0, gravity=gravity, damping=C, **extra)
    history = history_for(method, history, irf_source, coords.irf)
    if method.startswith("ibs") and history == "recursive":
        realization = coupling_realization(body, cs, irf_source, damping, dt)
        return b, ConvolutionCoordinates(b, realization, realization.dt, history)
    if method.startswith("ibs"):
        H, irf_dt = load_irf(body, cs, n_steps + 1, irf_source, in_memory=history == "direct")
        _warn_if_not_newmark(name, body, cs, irf_source)
        return b, ConvolutionCoordinates(b, H, irf_dt, history)
    return b, DirectCoordinates(b)


def history_for(method: str, history: str, irf_source: str, irf) -> str:
    """The history sum a run uses: a named one as given; ``auto`` the IRFs' exact realization
    (recursive: O(N) work, no IRF in memory) where the IRFs are computed by Newmark's rule,
    stored (``irf``, then checked against it) or not made (None), and the stored IRF's
    partitioned FFT sum where they are measured or modal, convolved as they are."""
    if history != AUTO:
        return history
    newmark = irf_source == "computed" and (irf is None or irf.method == "newmark")
    return "recursive" if method.startswith("ibs") and newmark else "partitioned"


def _warn_if_not_newmark(name: str, body: Body, coordinates: str, irf_source: str) -> None:
    """Convolved directly, IRFs that are not Newmark's are stable only while the frame is driven:
    Newmark's rate recursion (Eq. 19) grows their difference at the Nyquist frequency, and a free
    or jointed frame feeds it back (tests/test_history.py)."""
    made = "measured" if irf_source == "measured" else body.coordinates(coordinates).irf.method
    if made != "newmark":
        warnings.warn(f"body {name!r}: its {coordinates} IRFs are {made}, not Newmark's; convolved directly they "
                      "are stable only while its frame motion is prescribed. Fix for a free or jointed body: "
                      f"`fibs identify {body.path} --irf {irf_source} --order R` and the recursive history",
                      stacklevel=3)


def coupling_realization(body: Body, coordinates: str, irf_source: str, damping, dt) -> Realization:
    """The realization the recursive history advances: for computed Newmark IRFs the exact one
    (order 2n), built from the constrained structure's M_ff, K_ff and damping, the data the IRFs
    were made from; for measured IRFs, and computed ones that are not Newmark's (modal), the one
    `fibs identify` stored."""
    from stepper.io.body_file import BodyFileError, realization_group
    from stepper.solve.realization import identified_realization
    from stepper.model.damping import damping_matrix
    from stepper.solve.realization import newmark_realization

    coords = body.coordinates(coordinates)
    coords.require_matrices(body.path, "the recursive history")
    irf = coords.irf
    if irf_source == "measured" or (irf is not None and irf.method != "newmark"):
        realization = identified_realization(body, coordinates, irf_source)
        if not dt or abs(realization.dt - dt) > 1e-12 * dt:
            raise BodyFileError(body.path, f"group /{realization_group(irf_source, coordinates)}", f"is sampled at dt = "
                                f"{realization.dt} s, the run at {dt} s", "identify it from IRFs at the run's rate, "
                                "or run at their dt")
        return realization
    dt = irf.dt if dt is None and irf is not None else dt  # as the stored IRF's history would run
    if not dt or (irf is not None and abs(irf.dt - dt) > 1e-12 * dt):
        raise ValueError(f"{body.path}: the recursive history needs the run's time step, equal to the IRFs' "
                         f"(dt = {None if irf is None else irf.dt} s)")
    # in all the modes: the same realization in decoupled coordinates, advanced in O(n) plus two
    # n x n products per step, where the physical [q, q'] form costs 8 n^2 multiply-adds
    realization = newmark_realization(coords.M_ff, coords.K_ff, dt,
                                      damping_matrix(coords.M_ff, coords.K_ff, damping), modes=coords.n)
    if irf is not None:  # it stands in for the stored IRF in Eq. 18: the same to round-off
        _check_reproduces(realization, body, coordinates)
    return realization


def _check_reproduces(realization: Realization, body: Body, coordinates: str) -> None:
    """The stored computed IRF is the realization's, in windows of lags at its start, middle
    and end (a few MB read, where the whole is 0.97 GB for the paper beam)."""
    from stepper.io.body_file import BodyFileError, load_irf

    H, _ = load_irf(body, coordinates, source="computed", in_memory=False)
    n = H.shape[2]
    for start in sorted({s for s in (1, n // 2, n - CHECKED_LAGS) if 1 <= s < n}):  # H_0 = 0 is no lag
        stored = H[:, :, start:start + CHECKED_LAGS]
        worst, largest = np.abs(realization.samples(stored.shape[2], start) - stored).max(), np.abs(stored).max()
        if not worst <= REPRODUCED * largest:
            raise BodyFileError(body.path, H.where, f"is not the exact Newmark realization of its M_ff, K_ff at the "
                                f"run's dt = {realization.dt} s and damping: at lags {start} to "
                                f"{start + stored.shape[2] - 1} they differ by {worst:.3g} m/(N s), its largest value "
                                f"there being {largest:.3g}",
                                "regenerate the IRFs with `fibs irf` at the run's dt and damping, or convolve them as "
                                "stored with solver.history = \"partitioned\" (fibs run --history partitioned)")
