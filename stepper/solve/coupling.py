"""How a flexible body couples to the run: one decision per body, made in one place (``couple``).

A ``Coupling`` answers the three questions the scene checks and the build ask of a body:
- which coordinates: the coordinate set its method solves in (``coordinate_set_of``);
- which IRF source: the body file's computed IRFs or its measured-style ones (``SOURCES``);
- which history evaluates Eq. 18 (stepper.solve.history), and what that history sums
  (``kernel``): the stored IRFs (``IRF``); the exact realization of Newmark IRFs, built from
  M_ff, K_ff and the damping they were made from (``EXACT``: O(N) work, no IRF in memory,
  checked against the stored IRF where there is one); or the realization `fibs identify` stored
  from the source's IRFs where they are not Newmark's (``IDENTIFIED``: measured, modal).
``couple`` reads and checks what that coupling needs (the IRF's dt, length and damping; the
realization built, or loaded with its stability checked) once, and keeps it: the scene checks
make each body's Coupling and the build uses it. ``plan`` is the rule alone, for callers that
have no body file yet (what a generated body's IRFs must be).

Only the coordinate set's size, M_ff, K_ff and IRFs are read: nothing here depends on the
body's kinematics (planar or spatial). A new history is one module and a line of
stepper.solve.history's registry; a new IRF source is its reader and a line of ``SOURCES``.
"""
import warnings
from dataclasses import dataclass
from typing import Callable, NamedTuple

import numpy as np

from stepper.io.body_file import IRF as FileIRF, Body, BodyFileError, load_irf, measured_irf, realization_group
from stepper.solve.history import AUTO, IRF_IN_MEMORY, KERNELS, REALIZATION

IRF, EXACT, IDENTIFIED = "irf", "exact", "identified"  # what a coupling's history sums
# a stored Newmark IRF against its exact realization, relative to its largest value: the two
# marches agree to 2e-10 over the paper beam's 8000 steps; another dt, damping or beta differs
# in the leading digits, and R^2 >= 0.9999999 of a run allows 3e-4
REPRODUCED = 1e-6
CHECKED_LAGS = 8  # per window: the IRF's first lags, its middle and its last


def coordinate_set_of(method: str) -> str:
    return "reduction" if method.endswith("-reduced") else "full"


@dataclass(frozen=True)
class Source:
    """An IRF source: ``stored(body, coordinates)`` its IRF of a coordinate set (None where
    the file has none; a BodyFileError where it cannot have been meant), ``made(method)`` how
    its IRFs were made from the stored IRF's method (None: none stored), ``"newmark"`` where
    their exact realization stands in for them; ``where(coordinates)`` the dataset, for
    messages; ``key`` the scene key that supplies it; ``damping_recorded``: its IRFs record the
    damping they were made with, which must be the run's."""

    stored: Callable
    made: Callable
    where: Callable
    key: str
    damping_recorded: bool


SOURCES = {
    "computed": Source(lambda body, cs: body.coordinates(cs).irf, lambda method: method or "newmark",
                       lambda cs: "dataset /irf/H" if cs == "full" else f"dataset /{cs}/irf/H", "body_file", True),
    "measured": Source(measured_irf, lambda method: "measured", lambda cs: "dataset /measured/irf/H", "measured",
                       False),
}


class CouplingError(BodyFileError):
    """A body file that cannot couple as asked. ``setting`` names what to change: "dt",
    "duration", "history", "damping" or the source's key ("body_file", "measured")."""

    def __init__(self, setting, path, where, problem, fix):
        self.setting = setting
        super().__init__(path, where, problem, fix)


class Plan(NamedTuple):
    coordinates: str  # "full" or "reduction"
    history: str | None  # a stepper.solve.history name; None: the method couples no IRFs
    kernel: str | None  # IRF, EXACT or IDENTIFIED


def plan(method: str, history: str = AUTO, source: str = "computed", irf_method: str | None = None) -> Plan:
    """The rule: ``auto`` couples through the exact realization where the IRFs are Newmark's
    (computed by Newmark's rule, or not stored: ``irf_method`` None), and convolves the stored
    IRFs as they are (partitioned) where they are not; a named history as given."""
    coordinates = coordinate_set_of(method)
    if source not in SOURCES or history not in (AUTO, *KERNELS):
        raise ValueError(f"IRF source {source!r}, history {history!r}: use a source of {', '.join(SOURCES)} and a "
                         f"history of {AUTO}, {', '.join(KERNELS)}")
    if not method.startswith("ibs"):
        return Plan(coordinates, None, None)
    newmark = SOURCES[source].made(irf_method) == "newmark"
    if history == AUTO:
        history = "recursive" if newmark else "partitioned"
    if KERNELS[history] != REALIZATION:
        return Plan(coordinates, history, IRF)
    return Plan(coordinates, history, EXACT if newmark else IDENTIFIED)


@dataclass(frozen=True)
class Coupling:
    body: Body
    source: str  # the IRF source (SOURCES)
    plan: Plan
    irf: FileIRF | None  # the source's IRF of the coordinate set, where one is read or checked
    realization: object | None  # stepper.solve.realization.Realization, for EXACT and IDENTIFIED

    @property
    def coordinates(self) -> str:
        return self.plan.coordinates

    @property
    def history(self) -> str | None:
        return self.plan.history

    @property
    def kernel(self) -> str | None:
        return self.plan.kernel

    def history_kernel(self, n_steps: int):
        """(kernel, dt) of the history: the realization, or the stored IRF's first n_steps + 1
        samples (in memory where the history sums them so, else read as it goes)."""
        if self.realization is not None:
            return self.realization, self.realization.dt
        return load_irf(self.body, self.coordinates, n_steps + 1, self.source,
                        in_memory=KERNELS[self.history] == IRF_IN_MEMORY)


def couple(body: Body, method: str, history: str = AUTO, source: str = "computed", dt: float | None = None,
           damping: dict | None = None, n_steps: int | None = None) -> Coupling:
    """The coupling of ``body`` solved by ``method`` with ``history`` through the ``source`` IRFs,
    at the run's time step ``dt`` (s) over ``n_steps`` steps, ``damping`` a spec
    (stepper.model.damping) or None; checked, with its realization made once. A CouplingError
    names the dataset and the setting to change."""
    if method == "linear":  # the free-free FE model (Eq. 28): no floating frame, no IRFs
        return Coupling(body, source, Plan("full", None, None), None, None)
    chosen = plan(method, history, source)  # the choices checked before the file is read
    body.coordinates(chosen.coordinates).require_matrices(body.path, f"method {method!r}")
    if chosen.history is None:
        return Coupling(body, source, chosen, None, None)
    coordinates, rule = chosen.coordinates, SOURCES[source]
    try:
        irf = rule.stored(body, coordinates)
    except BodyFileError as exc:
        raise CouplingError(rule.key, exc.path, exc.where, exc.problem, exc.fix) from None
    chosen = plan(method, history, source, None if irf is None else irf.method)
    if irf is not None:
        _check_irf(body, chosen, rule, irf, dt, damping, n_steps)
    elif chosen.kernel != EXACT:
        raise CouplingError(rule.key, body.path, rule.where(coordinates), f"is missing: the {coordinates} IRFs that "
                            f"method {method!r} couples through", "regenerate the body file with `fibs irf` (with "
                            "--reduce K for *-reduced), or choose method = \"ffr\"")
    realization = None
    if chosen.kernel == EXACT:
        realization = _exact_realization(body, coordinates, irf, dt, damping)
    elif chosen.kernel == IDENTIFIED:
        realization = _identified_realization(body, coordinates, source, dt)
    else:
        _warn_if_not_newmark(body, coordinates, source, rule.made(irf.method))
    return Coupling(body, source, chosen, irf, realization)


def _check_irf(body, chosen, rule, irf, dt, damping, n_steps):
    """The stored IRF a coupling convolves, identifies from or stands its realization in for is
    the run's: its dt, its damping, and (convolved) its length."""
    from stepper.model.damping import describe

    where = rule.where(chosen.coordinates)
    if dt is not None and abs(irf.dt - dt) > 1e-12 * dt:
        raise CouplingError("dt", body.path, where, f"is sampled at dt = {irf.dt} s, the run at {dt} s",
                            f"run at dt = {irf.dt} s, or regenerate the IRFs with `fibs irf --dt {dt}`")
    if rule.damping_recorded and str(irf.attrs.get("damping", "none")) != describe(damping):
        raise CouplingError("damping", body.path, where, f"was made with damping {irf.attrs.get('damping', 'none')}, "
                            f"the run has {describe(damping)}", "generate the IRFs with the run's damping")
    if chosen.kernel == IRF and n_steps is not None and irf.H.shape[2] < n_steps + 1:
        raise CouplingError("duration", body.path, where, f"covers {(irf.H.shape[2] - 1) * irf.dt:g} s, the run "
                            f"{n_steps * irf.dt:g} s", "shorten the run, regenerate with a longer `fibs irf "
                            "--duration`, or couple through a realization (solver.history = \"recursive\")")


def _warn_if_not_newmark(body: Body, coordinates: str, source: str, made: str) -> None:
    """Convolved directly, IRFs that are not Newmark's are stable only while the frame is driven:
    Newmark's rate recursion (Eq. 19) grows their difference at the Nyquist frequency, and a free
    or jointed frame feeds it back (tests/test_history.py)."""
    if made != "newmark":
        warnings.warn(f"{body.path}: its {coordinates} IRFs are {made}, not Newmark's; convolved directly they "
                      "are stable only while its frame motion is prescribed. Fix for a free or jointed body: "
                      f"`fibs identify {body.path} --irf {source} --order R` and the recursive history",
                      stacklevel=4)


def _identified_realization(body, coordinates, source, dt):
    """The realization `fibs identify` stored, loaded and checked (stable, at the run's dt) once."""
    from stepper.solve.realization import identified_realization

    try:
        realization = identified_realization(body, coordinates, source)
    except BodyFileError as exc:
        raise CouplingError("history", exc.path, exc.where, exc.problem, f"{exc.fix}, or convolve the IRFs as "
                            "stored (solver.history = \"partitioned\", stable while the frame motion is prescribed)"
                            ) from None
    if dt is not None and abs(realization.dt - dt) > 1e-12 * dt:
        raise CouplingError("dt", body.path, f"group /{realization_group(source, coordinates)}", f"is sampled at dt = {realization.dt} s, "
                            f"the run at {dt} s", "identify it from IRFs at the run's rate, or run at their dt")
    return realization


def _exact_realization(body, coordinates, irf, dt, damping):
    """The exact realization of the Newmark IRFs (order 2n, in all the modes: the same
    realization in decoupled coordinates, advanced in O(n) plus two n x n products per step,
    where the physical [q, q'] form costs 8 n^2 multiply-adds), built from M_ff, K_ff and the
    damping, the data the IRFs were made from; a stored IRF it stands in for is checked."""
    from stepper.model.damping import damping_matrix
    from stepper.solve.realization import newmark_realization

    dt = irf.dt if dt is None and irf is not None else dt  # as the stored IRF's history would run
    if not dt:
        raise ValueError(f"{body.path}: the recursive history needs the run's time step")
    coords = body.coordinates(coordinates)
    realization = newmark_realization(coords.M_ff, coords.K_ff, dt,
                                      damping_matrix(coords.M_ff, coords.K_ff, damping), modes=coords.n)
    if irf is not None:  # it stands in for the stored IRF in Eq. 18: the same to round-off
        _check_reproduces(realization, body, coordinates)
    return realization


def _check_reproduces(realization, body: Body, coordinates: str) -> None:
    """The stored computed IRF is the realization's, in windows of lags at its start, middle
    and end (a few MB read, where the whole is 0.97 GB for the paper beam)."""
    H, _ = load_irf(body, coordinates, source="computed", in_memory=False)
    n = H.shape[2]
    for start in sorted({s for s in (1, n // 2, n - CHECKED_LAGS) if 1 <= s < n}):  # H_0 = 0 is no lag
        stored = H[:, :, start:start + CHECKED_LAGS]
        worst, largest = np.abs(realization.samples(stored.shape[2], start) - stored).max(), np.abs(stored).max()
        if not worst <= REPRODUCED * largest:
            raise CouplingError("history", body.path, H.where, f"is not the exact Newmark realization of its M_ff, "
                                f"K_ff at the run's dt = {realization.dt} s and damping: at lags {start} to "
                                f"{start + stored.shape[2] - 1} they differ by {worst:.3g} m/(N s), its largest value "
                                f"there being {largest:.3g}",
                                "regenerate the IRFs with `fibs irf` at the run's dt and damping, or convolve them as "
                                "stored with solver.history = \"partitioned\" (fibs run --history partitioned)")
