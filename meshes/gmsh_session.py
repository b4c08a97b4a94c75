"""One place that imports, opens and closes the Gmsh API, so builders stay plain geometry."""
import signal
import sys
import threading
from contextlib import contextmanager
from pathlib import Path


def gmsh_api():
    """The ``gmsh`` module, imported so that the process keeps its own Ctrl-C: Gmsh 4.8 sets
    SIGINT to the default action when imported (Ctrl-C then kills the process outright, its
    temporary files left behind) and restores the handler it found only in gmsh.finalize. So
    SIGINT is held back during the import, and a Ctrl-C that came meanwhile reaches the process's
    own handler once it is back."""
    if "gmsh" not in sys.modules:
        if threading.current_thread() is not threading.main_thread():  # signals are the main thread's
            import gmsh  # noqa: F401
            return sys.modules["gmsh"]
        previous = signal.getsignal(signal.SIGINT)
        mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            import gmsh  # noqa: F401
        finally:
            if previous is not None:
                signal.signal(signal.SIGINT, previous)
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)
    return sys.modules["gmsh"]


@contextmanager
def gmsh_model(name: str):
    """Yield an initialised ``gmsh`` module with a fresh model; always finalise."""
    gmsh = gmsh_api()
    gmsh.initialize(readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add(name)
        yield gmsh
    finally:
        gmsh.finalize()


def write_msh(gmsh, path: Path) -> Path:
    """Write the current model as MSH 4.1 atomically (temporary name, then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.msh")
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    gmsh.write(str(tmp))
    tmp.replace(path)
    return path


def add_physical_group(gmsh, dim: int, entities, name: str, tag: int) -> int:
    """Named physical group (Gmsh 4.8 takes the name in a separate call)."""
    gmsh.model.addPhysicalGroup(dim, list(entities), tag)
    gmsh.model.setPhysicalName(dim, tag, name)
    return tag


DIMENSION_NAMES = {0: "point", 1: "curve", 2: "surface", 3: "volume"}


def physical_groups(path: Path) -> dict:
    """{name: (dimension, tag)} of the physical groups in a Gmsh file; unnamed groups as
    ``"<dimension> <tag>"``. Raises ValueError naming the file if Gmsh cannot open it."""
    gmsh = gmsh_api()

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: file: does not exist. Fix: check the path of the Gmsh mesh (.msh)")
    gmsh.initialize(readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        try:
            gmsh.open(str(path))
        except Exception as exc:  # gmsh raises a bare Exception with its log line
            raise ValueError(f"{path}: file: Gmsh cannot read it ({exc}). Fix: pass a mesh written by Gmsh "
                             "(MSH 2 or 4)") from None
        groups = {}
        for dim, tag in gmsh.model.getPhysicalGroups():
            name = gmsh.model.getPhysicalName(dim, tag) or f"{DIMENSION_NAMES[dim]} {tag}"
            groups[name] = (dim, tag)
        return groups
    finally:
        gmsh.finalize()
