"""Memory a run or a body-file generation will need, checked before anything is allocated.

The estimates are deliberately simple upper-bound-ish formulas (bytes); ``refuse_if_too_big``
compares them with the machine's available memory (/proc/meminfo MemAvailable) so a run that
cannot fit stops at once with the number instead of ending in a MemoryError hours later.
"""
from pathlib import Path

DOUBLE = 8  # bytes
# per recorded step: time, energies, momenta (~10 floats) and a few floats per body, sensor
# and joint: upper bounds of what the Recorder keeps (its derived series; it buffers the raw
# states of a few hundred steps only)
STEP_BYTES, BODY_STEP_BYTES, SENSOR_STEP_BYTES, JOINT_STEP_BYTES = 400, 250, 700, 150


def irf_history_bytes(n_out: int, n_in: int, n_steps: int) -> int:
    """The partitioned IBS history of one body (stepper.solve.history): the kept spectra of the
    segments used more than once, bounded by one IRF's size, n_out x n_in x n_steps doubles
    (PartitionedHistory's default budget); a long segment's block being transformed (at most
    384 MB) comes on top while it lasts."""
    return n_out * n_in * n_steps * DOUBLE


def irf_generation_bytes(n: int, n_samples: int) -> int:
    """Generating one IRF set: H (n x n x n_samples doubles) plus dense n x n work matrices."""
    return n * n * n_samples * DOUBLE + 20 * n * n * DOUBLE


def sparse_modes_bytes(n_dofs: int) -> int:
    """The sparse full set of a solid of quadratic tetrahedra: the matrices and MUMPS's
    Cholesky factor of K - sigma M, whose fill grows like n^(4/3) in 3D. Fitted above the
    measured peaks of benchmarks/irf_scale.py (8 kB per dof at 77,000 dofs, 10 kB at
    339,000, on top of the process's 0.25 GB)."""
    return int(12e3 * n_dofs * max(1.0, n_dofs / 3e5) ** (1 / 3))


def recorder_bytes(n_steps: int, n_bodies: int, n_sensors: int, n_joints: int) -> int:
    return (n_steps + 1) * (STEP_BYTES + n_bodies * BODY_STEP_BYTES + n_sensors * SENSOR_STEP_BYTES
                            + n_joints * JOINT_STEP_BYTES)


def available_bytes(meminfo="/proc/meminfo") -> int | None:
    """MemAvailable in bytes, or None where the kernel does not say (then nothing is refused)."""
    try:
        for line in Path(meminfo).read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def too_big(needed: int, available: int | None = None) -> str | None:
    """A sentence saying why ``needed`` bytes cannot fit, or None if they can."""
    available = available_bytes() if available is None else available
    if available is None or needed <= available:
        return None
    return f"needs about {_human(needed)} of memory but {_human(available)} is available"


def _human(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if n < 1000:
            return f"{n:.3g} {unit}"
        n /= 1000
    return f"{n:.3g} EB"
