"""XDMF time series of the deformed bodies for ParaView (meshio): one file per body, the
reference configuration as the mesh and the inertial displacement as point data (m)."""
import contextlib
from pathlib import Path

import numpy as np


def write_xdmf(result_path, problem, recorder) -> list:
    import meshio

    written = []
    for body in problem.bodies:
        times, positions = recorder.configurations[body.name]
        if not times:
            continue
        ref = np.asarray(positions[0])
        pad = np.zeros((ref.shape[0], 3 - ref.shape[1]))  # a planar body's z = 0
        points = np.hstack([ref, pad])
        cells = [("line", np.column_stack([np.arange(len(ref) - 1), np.arange(1, len(ref))]))] if len(ref) > 1 \
            else [("vertex", np.zeros((1, 1), dtype=int))]
        path = Path(result_path).with_suffix(f".{body.name}.xdmf").resolve()
        with contextlib.chdir(path.parent), meshio.xdmf.TimeSeriesWriter(path.name) as writer:
            # (meshio 5 writes its .h5 companion into the working directory)
            writer.write_points_cells(points, cells)
            for t, pos in zip(times, positions):
                disp = np.hstack([np.asarray(pos) - ref, pad])
                writer.write_data(float(t), point_data={"displacement": disp})
        written.append(path)
    return written
