"""`fibs identify`: structural modes identified from a body file's measured IRFs (ERA, its
lightly damped poles refined in least squares against the whole record, then a reciprocal modal
fit), stored beside them in /measured/realization as the Newmark realization
of that modal model, with its provenance, so that a run can couple through it (solver.irf =
"measured", solver.history = "recursive"). Computed IRFs that are not Newmark's (modal) are
identified the same way into /[reduction/]irf/realization. docs/file-format.md lists the datasets.

Coupling a free floating body through the raw ERA realization diverges: its residues are not
reciprocal, so the inertia it implies does not match the frame coupling's. Through the modal
fit, Newmark-consistent, it is FFR of the identified modal model."""
from pathlib import Path

import numpy as np

from irf_gen.era import (Identified, ModalFit, era, mass_orthonormal, modal_fit, stabilisation,
                         stabilisation_figure)
from stepper.io.body_file import BodyFileError, measured_irf, read_body, realization_group
from stepper.io.h5io import atomic_h5_edit, write_array
from stepper.solve.realization import modal_newmark_realization


FILTER_PERIODS = 4  # of the low-pass corner: a 4th-order Butterworth's slowest pole decays by e^-9.6 in them


def first_sample(dt: float, lowpass_hz: float | None) -> int:
    """The first sample the modal refinement fits: past the anti-alias filter's transient
    (FILTER_PERIODS periods of its corner), which no structural mode describes; H_0 is unused."""
    return 1 if not lowpass_hz else max(1, int(np.ceil(FILTER_PERIODS / (lowpass_hz * dt))))


def identify_body_file(path, order: int, block_rows: int | None = None, plot=None,
                       source: str = "measured") -> tuple[Identified, ModalFit]:
    """Identify a realization of ``order`` from ``path``'s measured IRFs (or, ``source =
    "computed"``, the IRFs of its reduction, else its full set: e.g. modal IRFs, which Newmark's
    rate recursion cannot use directly) and store it there (the file is rewritten atomically;
    nothing is written if identification fails). ``plot``: a folder for the stabilisation
    diagram of orders 2, 4, ..., twice ``order``."""
    path = Path(path)
    body = read_body(path)
    dataset = "measured/irf/H"
    try:
        if source == "measured":
            coordinates = str(body._file["measured/irf/H"].attrs.get("coordinates", "")) if body._file else ""
            coordinates = coordinates or "reduction"
            irf = measured_irf(body, coordinates)
        else:
            coordinates = "reduction" if "reduction" in body.sets else "full"
            dataset = "irf/H" if coordinates == "full" else f"{coordinates}/irf/H"
            irf = body.coordinates(coordinates).irf
            if irf is None:
                raise BodyFileError(path, f"dataset /{dataset}", "is missing", "generate IRFs with `fibs irf`")
        H = np.asarray(irf.H[()])
        lowpass = float(irf.attrs.get("lowpass_hz", 0.0)) or None
        ident = era(H, irf.dt, order, block_rows, max_frequency_hz=lowpass)
        first = first_sample(irf.dt, lowpass)
        fit = modal_fit(ident, record=(H, first))
        M = None if coordinates == "points" else body.coordinates(coordinates).M_ff
        if M is not None:
            fit = mass_orthonormal(fit, M)
        if plot:
            Path(plot).mkdir(parents=True, exist_ok=True)
            diagram = stabilisation(H, irf.dt, range(2, 2 * order + 1, 2), block_rows, lowpass)
            measured_set = str(irf.attrs.get("set", coordinates))  # measured at points: of that set
            stabilisation_figure(diagram, body.coordinates(measured_set).frequencies_hz,
                                 Path(plot) / "stabilisation.png", f"{path.name}: {source} IRFs, ERA")
    except ValueError as exc:
        if isinstance(exc, BodyFileError):
            raise
        problem, _, fix = str(exc).rpartition(": ")
        raise BodyFileError(path, f"dataset /{dataset}", problem or str(exc), fix) from None
    finally:
        body.close()
    _store(path, realization_group(source, coordinates), ident, fit, coordinates, H.shape[2], first, M is not None)
    return ident, fit


def _store(path: Path, group: str, ident: Identified, fit: ModalFit, coordinates: str, samples: int,
           first: int, orthonormal: bool) -> None:
    r = modal_newmark_realization(fit.omega, fit.damping_ratios, fit.shapes, ident.realization.dt)
    with atomic_h5_edit(path) as f:
        if group in f:
            del f[group]
        g = f.create_group(group)
        for name, data in (("A", r.A), ("B", r.B), ("C", r.C), ("frequencies_hz", fit.omega / (2 * np.pi)),
                           ("damping_ratios", fit.damping_ratios), ("mode_shapes", fit.shapes),
                           ("rejected_hz", fit.rejected_hz), ("singular_values", ident.singular_values),
                           ("fit_error", ident.fit_error)):
            write_array(g, name, data)
        g.attrs.update({"method": "era, refined + modal fit, Newmark", "order": r.order, "era_order": ident.realization.order,
                        "block_rows": ident.block_rows, "dt": r.dt, "coordinates": coordinates,
                        "record_samples": samples, "refined_from_sample": first,
                        "shapes": "M_ff-orthonormal" if orthonormal else "as identified", "units": "B: m/(N s) per state; frequencies Hz; dt s"})
