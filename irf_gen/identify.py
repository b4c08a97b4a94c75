"""`fibs identify`: a realization identified from a body file's measured IRFs (ERA), stored
beside them in /measured/realization with its provenance, so that a run can couple through it
(solver.irf = "measured", solver.history = "recursive"). docs/file-format.md lists the datasets."""
from pathlib import Path

import numpy as np

from irf_gen.era import Identified, era, stabilisation, stabilisation_figure
from stepper.body_file import BodyFileError, measured_irf, read_body
from stepper.h5io import atomic_h5_edit, write_array

GROUP = "measured/realization"


def identify_body_file(path, order: int, block_rows: int | None = None, plot=None) -> Identified:
    """Identify a realization of ``order`` from ``path``'s measured IRFs and store it there
    (the file is rewritten atomically; nothing is written if identification fails). ``plot``:
    a folder for the stabilisation diagram of orders 2, 4, ..., twice ``order``."""
    path = Path(path)
    body = read_body(path)
    try:
        coordinates = str(body._file["measured/irf/H"].attrs.get("coordinates", "")) if body._file else ""
        irf = measured_irf(body, coordinates or "reduction")
        H = np.asarray(irf.H[()])
        lowpass = float(irf.attrs.get("lowpass_hz", 0.0)) or None
        ident = era(H, irf.dt, order, block_rows, max_frequency_hz=lowpass)
        if plot:
            Path(plot).mkdir(parents=True, exist_ok=True)
            diagram = stabilisation(H, irf.dt, range(2, 2 * order + 1, 2), block_rows, lowpass)
            stabilisation_figure(diagram, body.coordinates(coordinates or "reduction").frequencies_hz,
                                 Path(plot) / "stabilisation.png", f"{path.name}: measured IRFs, ERA")
    except ValueError as exc:
        if isinstance(exc, BodyFileError):
            raise
        raise BodyFileError(path, "dataset /measured/irf/H", str(exc).split(": ")[0], str(exc).split(": ")[-1]) from None
    finally:
        body.close()
    _store(path, ident, coordinates, H.shape[2])
    return ident


def _store(path: Path, ident: Identified, coordinates: str, samples: int) -> None:
    with atomic_h5_edit(path) as f:
        if GROUP in f:
            del f[GROUP]
        g = f.create_group(GROUP)
        r = ident.realization
        for name, data in (("A", r.A), ("B", r.B), ("C", r.C), ("singular_values", ident.singular_values),
                           ("fit_error", ident.fit_error), ("frequencies_hz", ident.frequencies_hz),
                           ("damping_ratios", ident.damping_ratios)):
            write_array(g, name, data)
        g.attrs.update({"method": "era", "order": r.order, "block_rows": ident.block_rows, "dt": r.dt,
                        "coordinates": coordinates, "record_samples": samples,
                        "units": "B: m/(N s) per state; frequencies Hz; dt s"})
