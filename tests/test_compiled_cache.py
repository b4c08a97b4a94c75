"""The kernels' cache follows every source it compiles in: numba alone would keep running a
cached kernel whose callee, in another file, has changed (stepper.runtime.compiled)."""
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from stepper.runtime import compiled

pytestmark = pytest.mark.skipif(not compiled.ENABLED, reason="numba not available or FIBS_NO_JIT set")

CALLER = """from package.runtime.compiled import kernel
from package.callee import g


@kernel
def f(x):
    return g(x) + 1.0
"""


def _run(root: Path, cache_dir: Path | None) -> float:
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = str(cache_dir)
    out = subprocess.run([sys.executable, "-c", "from package.caller import f; print(f(2.0))"], cwd=root,
                         env=env, capture_output=True, text=True, check=True)
    return float(out.stdout)


@pytest.mark.parametrize("user_dir", [False, True], ids=["__pycache__", "NUMBA_CACHE_DIR"])
def test_a_changed_callee_in_another_file_is_recompiled(tmp_path, user_dir):
    """In the package's __pycache__, or under the user's NUMBA_CACHE_DIR (versioned there too: a
    benchmark's fresh cache per tree, a user's cache on another disk)."""
    cache_dir = tmp_path / "user-cache" if user_dir else None
    caches = cache_dir or tmp_path / "package" / "__pycache__"
    run = lambda: _run(tmp_path, cache_dir)  # noqa: E731
    package = tmp_path / "package"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "runtime").mkdir()  # stepper's layout: the cache covers the package above runtime/
    (package / "runtime" / "__init__.py").write_text("")
    shutil.copy(compiled.__file__, package / "runtime" / "compiled.py")
    (package / "caller.py").write_text(CALLER)
    callee = package / "callee.py"
    callee.write_text("from package.runtime.compiled import kernel\n\n\n@kernel\ndef g(x):\n    return x * x\n")
    assert run() == 5.0
    assert run() == 5.0  # from the cache
    (first,) = caches.glob("numba-*")
    callee.write_text("from package.runtime.compiled import kernel\n\n\n@kernel\ndef g(x):\n    return x * x * x\n")
    assert run() == 9.0
    assert first.exists()  # another version's, recently used: kept
    hour_ago = time.time() - 2 * compiled.STALE_AFTER_S
    os.utime(first, (hour_ago, hour_ago))
    assert run() == 9.0
    assert list(caches.glob("numba-*")) != [first] and not first.exists()  # stale: removed


def test_the_warm_up_runs_every_method_and_history():
    """make setup's warm-up (fibs.warm_up) compiles what any run calls only if it runs them all."""
    from fibs.warm_up import RUNS
    from stepper.solve.history import HISTORIES
    from stepper.solve.coupling import plan
    from stepper.solve.methods import METHODS

    assert {method for _, method, _ in RUNS} == set(METHODS)
    assert {plan(m, h).history for _, m, h in RUNS if m.startswith("ibs")} == set(HISTORIES)
    assert {example for example, _, _ in RUNS} == {"paper-beam", "paper-slider-crank"}  # free and jointed


def test_the_warm_up_runs_the_spatial_loop_on_its_bundled_body():
    """The spatial loop's kernels too (a first spatial run compiled about a minute of CPU): every
    method on a free beam, the stiffened path, and a jointed scene with every body kind and every
    force element kind, on a small sealed spatial body file that needs no DOLFINx."""
    from fibs.warm_up import SPATIAL_BODY, SPATIAL_RUNS, jointed_beam
    from stepper.io.body_file import read_body
    from stepper.io.h5io import check_seal
    from stepper.solve.methods import METHODS

    assert {method for make, method, _ in SPATIAL_RUNS if make.__name__ == "free_beam"} == set(METHODS)
    assert any("geometric_stiffening" in make(m, h)["effects"] for make, m, h in SPATIAL_RUNS)
    jointed = jointed_beam("ffr", "auto")
    assert {b["kind"] for b in jointed["bodies"]} == {"flexible", "rigid", "point_mass"}
    assert {e["kind"] for e in jointed["elements"]} == {"translational", "rotational", "stop"}
    assert check_seal(SPATIAL_BODY) and SPATIAL_BODY.stat().st_size < 200_000
    body = read_body(SPATIAL_BODY)
    try:
        assert body.kinematics == ("spatial",) and {"full", "reduction"} <= set(body.sets)
    finally:
        body.close()


def test_the_warm_up_runs_once_per_version(tmp_path, monkeypatch):
    """It writes its marker after a whole warm-up; with the marker there it returns at once."""
    import fibs.warm_up as warm

    done = tmp_path / "warm-marker"
    monkeypatch.setattr(warm, "marker", lambda: done)
    monkeypatch.setattr(warm, "RUNS", warm.RUNS[:2])  # the rest: as the whole suite runs them
    monkeypatch.setattr(warm, "SPATIAL_RUNS", warm.SPATIAL_RUNS[:1])
    assert warm.main() == 0 and done.exists()
    monkeypatch.setattr(warm, "warm_up", lambda: pytest.fail("warmed up again"))
    assert warm.main() == 0


def test_the_warm_up_writes_the_bytecode_python_would_not(tmp_path, monkeypatch):
    """Where PYTHONDONTWRITEBYTECODE is set every command compiled its modules from source; the
    warm-up writes their bytecode (also with the kernels current), and Python reads it."""
    import importlib.util

    import fibs.warm_up as warm

    (tmp_path / "package").mkdir()
    (tmp_path / "package" / "module.py").write_text("X = 1\n")
    monkeypatch.setattr(warm, "ROOT", tmp_path)
    monkeypatch.setattr(warm, "PACKAGES", ("package",))
    monkeypatch.setattr(warm, "marker", lambda: tmp_path / "warm-marker")
    (tmp_path / "warm-marker").write_text("")
    monkeypatch.setattr(sys, "dont_write_bytecode", True)
    assert warm.main() == 0
    assert Path(importlib.util.cache_from_source(str(tmp_path / "package" / "module.py"))).is_file()
