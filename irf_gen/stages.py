"""Progress of `fibs irf` stage by stage (mesh, assembly, modes, ...): wall time and peak memory.

Each stage logs a line when it starts and one with its wall time and peak resident memory
when it ends (the records also keep its CPU time: on a loaded machine the wall time is
another job's as much as ours); the records go into the body file's provenance (root attribute ``stages``).
The peak is the stage's own: Linux resets a process's peak RSS (VmHWM) when "5" is written
to /proc/self/clear_refs. Where that is refused the peak is the process's so far, and the
record says so.
"""
import sys
import time
from contextlib import contextmanager
from dataclasses import dataclass, field


def peak_rss_bytes() -> int:
    """Peak resident set size of this process since the last reset (VmHWM), bytes; 0 if unknown."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


def reset_peak_rss() -> bool:
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return True
    except OSError:
        return False


@dataclass
class Stages:
    """``with stages("modes"): ...`` times one stage; ``records`` holds what was measured."""

    stream: object = None  # None: stderr; False: silent
    records: list = field(default_factory=list)
    label: str = "fibs irf"

    @contextmanager
    def __call__(self, name: str, detail: str = ""):
        own_peak = reset_peak_rss()
        self._say(f"{name}{f' ({detail})' if detail else ''} ...")
        start, cpu = time.perf_counter(), time.process_time()
        yield
        wall, cpu = time.perf_counter() - start, time.process_time() - cpu
        peak = peak_rss_bytes()
        self.records.append({"stage": name, "wall_s": round(wall, 3), "cpu_s": round(cpu, 3),
                             "peak_rss_bytes": int(peak), "peak_of": "stage" if own_peak else "process so far"})
        self._say(f"{name} done in {wall:.2f} s, peak RSS {peak / 2**20:.0f} MiB")

    def _say(self, text: str):
        if self.stream is False:
            return
        stream = sys.stderr if self.stream is None else self.stream
        stream.write(f"{self.label}: {text}\n")
        stream.flush()
