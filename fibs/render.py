"""``fibs render RESULT.<body>.xdmf --out DIR``: PNG frames of an XDMF time series of ``fibs run``
(stepper/io/xdmf.py) through ParaView's ``pvbatch``, offscreen. Debian's ParaView renders through
X only, so where no display is set pvbatch runs on a virtual X server (``Xvfb``)."""
import contextlib
import importlib.util
import json
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

# run by pvbatch (ParaView's own Python): argv = xdmf, out folder, field; prints the frames as JSON
FRAMES_SCRIPT = r'''
import json, sys
from paraview.simple import (ColorBy, GetActiveViewOrCreate, GetColorTransferFunction, GetScalarBar, OpenDataFile,
                             Render, SaveScreenshot, Show)
source, out, field = sys.argv[1:4]
reader = OpenDataFile(source)
times = list(reader.TimestepValues) or [0.0]
reader.UpdatePipeline(times[0])  # the arrays are known once data is read
names = list(reader.PointData.keys())
field = field if field in names else ("displacement" if "displacement" in names else None)
bounds = [float("inf"), -float("inf")] * 3
for t in times:  # the box the body moves through, for one camera over all frames
    reader.UpdatePipeline(t)
    b = reader.GetDataInformation().GetBounds()
    bounds = [min(bounds[i], b[i]) if i % 2 == 0 else max(bounds[i], b[i]) for i in range(6)]
view = GetActiveViewOrCreate("RenderView")
view.ViewSize = [1280, 720]
view.UseColorPaletteForBackground = 0
view.Background = [1.0, 1.0, 1.0]
view.OrientationAxesVisibility = 1
display = Show(reader, view)
if field:
    ColorBy(display, ("POINTS", field, "Magnitude"))
    lut = GetColorTransferFunction(field)
    lut.AutomaticRescaleRangeMode = "Never"  # one range over all frames
    lo, hi = float("inf"), -float("inf")
    for t in times:
        reader.UpdatePipeline(t)
        r = reader.PointData[field].GetRange(-1)
        lo, hi = min(lo, r[0]), max(hi, r[1])
    lut.RescaleTransferFunction(lo, hi if hi > lo else lo + 1e-30)
    display.SetScalarBarVisibility(view, True)
    bar = GetScalarBar(lut, view)
    bar.Title, bar.ComponentTitle = field, ""
    bar.TitleColor = bar.LabelColor = [0.0, 0.0, 0.0]
Render(view)  # the first render resets the camera: set it after
centre = [(bounds[2 * i] + bounds[2 * i + 1]) / 2 for i in range(3)]
size = max(bounds[2 * i + 1] - bounds[2 * i] for i in range(3)) or 1.0
# looking across the axis the body moves least along (z for a planar mechanism), x or y to the right
axis = min(range(3), key=lambda i: bounds[2 * i + 1] - bounds[2 * i])
right, up = [i for i in range(3) if i != axis]
position = list(centre)
position[axis] += (-1) ** axis * 2.0 * size
position[right] += 0.2 * size
position[up] -= 0.4 * size
view.CameraFocalPoint = centre
view.CameraPosition = position
view.CameraViewUp = [float(i == up) for i in range(3)]
view.CameraParallelProjection = 1
view.CameraParallelScale = 0.6 * size
written = []
for i, t in enumerate(times):
    view.ViewTime = t
    Render(view)
    path = f"{out}/frame_{i:04d}.png"
    SaveScreenshot(path, view, ImageResolution=[1280, 720])
    written.append(path)
print("FRAMES " + json.dumps(written))
'''


def pvbatch_command() -> tuple[list | None, str]:
    """How to run pvbatch here, ``["pvbatch"]``, or ``["Xvfb", "pvbatch"]`` where it needs a
    virtual display; None and why where it cannot run."""
    if shutil.which("pvbatch") is None:
        return None, "pvbatch is not installed (Debian: apt-get install paraview python3-paraview xvfb)"
    if importlib.util.find_spec("paraview") is None:  # Debian's pvbatch runs the system Python's modules
        return None, "pvbatch is installed but ParaView's Python modules are not (Debian: apt-get install python3-paraview)"
    if os.environ.get("DISPLAY"):
        return ["pvbatch"], ""
    if shutil.which("Xvfb") is None:
        return None, "pvbatch renders through X and no display is set: install xvfb (apt-get install xvfb) or set DISPLAY"
    return ["Xvfb", "pvbatch"], ""


DISPLAYS = (20000, 60000)  # X display numbers tried for Xvfb: away from the :0, :99 ... others pick
X_FAILED = "bad X server connection"  # pvbatch's words where the display did not serve it


@contextlib.contextmanager
def _display(command, attempt: int = 0):
    """The environment pvbatch runs in: with a virtual X server for ``["Xvfb", ...]`` on a display
    of this process's own (a shared :0 failed one run in six here), which says when it is ready
    (-displayfd)."""
    if command[0] != "Xvfb":
        yield dict(os.environ)
        return
    low, high = DISPLAYS
    for k in range(8):  # a number in use: Xvfb exits at once, the next is tried
        number = low + (os.getpid() * 8 + attempt * 64 + k) % (high - low)
        read, write = os.pipe()
        server = subprocess.Popen(["Xvfb", f":{number}", "-displayfd", str(write), "-screen", "0", "1920x1080x24",
                                   "-nolisten", "tcp"], pass_fds=(write,), stdout=subprocess.DEVNULL,
                                  stderr=subprocess.DEVNULL)
        os.close(write)
        with os.fdopen(read) as ready:
            if ready.readline().strip():
                break
        server.wait(10)
    else:
        raise ValueError("pvbatch: Xvfb did not start on any of 8 displays. Fix: set DISPLAY to an X display")
    try:
        yield {**os.environ, "DISPLAY": f":{number}"}
    finally:
        server.terminate()
        server.wait(10)


def run_pvbatch(script: str, *args, timeout: float = 600.0) -> str:
    """Run ``script`` (Python for ParaView) in pvbatch with ``args``; its standard output. One line
    (ValueError) where pvbatch is absent or fails."""
    command, why = pvbatch_command()
    if command is None:
        raise ValueError(f"pvbatch: {why}")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "script.py"
        path.write_text(script)
        for attempt in range(3):  # a display that did not serve: another server, another display
            with _display(command, attempt) as env:
                done = subprocess.run(["pvbatch", str(path), *map(str, args)], capture_output=True, text=True,
                                      timeout=timeout, env=env)
            if X_FAILED not in done.stderr:
                break
    if done.returncode != 0:
        errors = [line for line in (done.stderr + done.stdout).splitlines() if "ERR|" in line or "Error" in line]
        last = errors[-1:] or [line for line in done.stderr.splitlines() if line.strip()][-1:] or ["no output"]
        raise ValueError(f"pvbatch failed (exit {done.returncode}): {last[0].strip()}")
    return done.stdout


def render(xdmf, out, field: str = "von_mises") -> list:
    """Frames of every time step of ``xdmf`` as ``out/frame_NNNN.png``, coloured by the point data
    ``field`` (its magnitude), else by the displacement; the paths written."""
    xdmf, out = Path(xdmf), Path(out)
    if not xdmf.is_file():
        raise ValueError(f"{xdmf}: does not exist. Fix: give the RESULT.<body>.xdmf of `fibs run` with output.xdmf = true")
    out.mkdir(parents=True, exist_ok=True)
    stdout = run_pvbatch(FRAMES_SCRIPT, xdmf.resolve(), out.resolve(), field)
    line = next((line for line in stdout.splitlines() if line.startswith("FRAMES ")), None)
    if line is None:
        raise ValueError(f"pvbatch wrote no frames of {xdmf}")
    return [Path(p) for p in json.loads(line[len("FRAMES "):])]
