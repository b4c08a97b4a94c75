"""stepper/ is in layers (README, "The pipeline"): runtime -> io -> model -> solve -> scene ->
simulate.py. A module may import from its own layer or a lower one, never from a higher one,
and stepper never imports the offline half (irf_gen) or the command line (fibs)."""
import ast
from pathlib import Path

STEPPER = Path(__file__).resolve().parents[1] / "stepper"
LAYERS = ("runtime", "io", "model", "solve", "scene")  # lowest first; stepper/*.py above them all


def _layer(module: str) -> int:
    parts = module.split(".")
    return LAYERS.index(parts[1]) if len(parts) > 1 and parts[1] in LAYERS else len(LAYERS)


def _imports(path: Path):
    for node in ast.walk(ast.parse(path.read_text())):  # lazy imports inside functions too
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module
        elif isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)


def test_no_module_of_stepper_imports_upward_or_outside():
    upward = []
    for path in sorted(STEPPER.rglob("*.py")):
        me = ".".join(path.relative_to(STEPPER.parent).with_suffix("").parts)
        for target in _imports(path):
            top = target.split(".")[0]
            if top in ("fibs", "irf_gen") or (top == "stepper" and _layer(target) > _layer(me)):
                upward.append(f"{me} imports {target}")
    assert not upward, upward
