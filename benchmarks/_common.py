"""Small helpers shared by the benchmark scripts: progress to stderr, JSON output, machine record."""
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def machine() -> dict:
    """What the numbers were measured on (they mean little without it)."""
    blas = Path("/usr/lib/x86_64-linux-gnu/libblas.so.3")
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                             cwd=ROOT, timeout=5).stdout.strip()
        dirty = bool(subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True,
                                    text=True, cwd=ROOT, timeout=5).stdout.strip())
    except (OSError, subprocess.SubprocessError):
        rev, dirty = "", False
    return {"platform": platform.platform(), "processor": platform.processor() or platform.machine(),
            "cpu_count": os.cpu_count(), "python": platform.python_version(), "numpy": np.__version__,
            "blas": str(blas.resolve()) if blas.exists() else "unknown",
            "code_revision": rev + ("+dirty" if dirty else ""),
            "load_average": list(os.getloadavg()),  # 1, 5, 15 min; above cpu_count: timings are contended
            "date": time.strftime("%Y-%m-%dT%H:%M:%S%z")}


def child_json(cmd: list, env: dict | None = None, cwd: Path = ROOT, timeout: float | None = None):
    """Run ``cmd`` (a benchmark's fresh child process) and return its last stdout line's JSON; its
    command and the tail of its stderr in a RuntimeError where it fails."""
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=cwd, timeout=timeout)
    if proc.returncode:
        raise RuntimeError(f"{' '.join(map(str, cmd))} failed:\n{proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def write_json(path: Path, data: dict) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2) + "\n")
    log(f"wrote {path}")
    return path


def save_figure(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    log(f"wrote {path}")
    return path
