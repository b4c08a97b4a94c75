"""One place that opens and closes the Gmsh API, so builders stay plain geometry."""
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def gmsh_model(name: str):
    """Yield an initialised ``gmsh`` module with a fresh model; always finalise."""
    import gmsh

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
