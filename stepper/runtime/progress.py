"""A small progress line on stderr for anything that runs longer than a few seconds."""
import sys
import time


class Progress:
    """``Progress(label, total, unit)``; call with the count done. Quiet for short jobs."""

    def __init__(self, label: str, total: int, unit: str = "steps", dt: float | None = None,
                 stream=None, every: float = 1.0):
        self.label, self.total, self.unit, self.dt = label, total, unit, dt
        self.stream = sys.stderr if stream is None else stream  # the current one, not the one at import
        self.tty = hasattr(stream, "isatty") and stream.isatty()
        self.every = every if self.tty else max(every, 10.0)  # logs get a line every 10 s
        self.start = self.last = time.perf_counter()
        self.shown = False

    def __call__(self, done: int, total: int | None = None) -> None:
        now = time.perf_counter()
        total = total or self.total
        if done < total and now - self.last < self.every:
            return
        if done >= total and not self.shown:
            return  # finished before the first report: stay quiet
        self.last, self.shown = now, True
        rate = done / max(now - self.start, 1e-9)
        sim = f"  t = {done * self.dt:.4g} s" if self.dt else ""
        start, end = ("\r", "\n" if done >= total else "") if self.tty else ("", "\n")
        self.stream.write(f"{start}{self.label}: {done}/{total} {self.unit} ({100 * done / total:3.0f}%){sim}"
                          f"  {rate:,.0f} {self.unit}/s{end}")
        self.stream.flush()
