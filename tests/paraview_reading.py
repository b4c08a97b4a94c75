"""An XDMF time series read by ParaView itself (pvbatch, headless; fibs.render runs it): what the
tests of the deformed-mesh output check there. Skipped with the reason where pvbatch cannot run."""
import json

import pytest

from fibs.render import pvbatch_command, run_pvbatch

PVBATCH, NO_PVBATCH = pvbatch_command()
needs_pvbatch = pytest.mark.skipif(PVBATCH is None, reason=f"ParaView's pvbatch cannot run here: {NO_PVBATCH}")

PARAVIEW_READ = r'''
import json, sys
from paraview import servermanager
from paraview.simple import OpenDataFile
reader = OpenDataFile(sys.argv[1])
node = int(sys.argv[2])
out = {"reader": reader.GetXMLName(), "times": list(reader.TimestepValues), "steps": []}
for t in out["times"]:
    reader.UpdatePipeline(t)
    data = servermanager.Fetch(reader)
    if data.IsA("vtkMultiBlockDataSet"):
        data = data.GetBlock(0)
    out["steps"].append({"points": data.GetNumberOfPoints(), "cells": data.GetNumberOfCells(),
                         "cell_type": data.GetCellType(0), "position": list(data.GetPoint(node)),
                         "displacement": list(data.GetPointData().GetArray("displacement").GetTuple3(node))})
print("PARAVIEW " + json.dumps(out))
'''


def paraview_steps(xdmf, node: int) -> dict:
    """ParaView's reader name, time steps and, per step, the point and cell counts, the first
    cell's VTK type and node ``node``'s position and displacement."""
    stdout = run_pvbatch(PARAVIEW_READ, xdmf, node, timeout=300)
    return json.loads(next(line for line in stdout.splitlines() if line.startswith("PARAVIEW "))[len("PARAVIEW "):])
