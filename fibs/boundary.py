"""The command line's outer edge: signals, and errors turned into one line (plus a log file
with the traceback for errors that are not the user's input).

Exit codes: 0 done, 2 bad input (the message names the file, key or dataset and the fix),
1 an internal error (the log file has the traceback), 130 SIGINT, 143 SIGTERM. Temporary
files are removed on the way out: SIGTERM raises ``Terminated`` so every ``finally`` (the
atomic writers in stepper.h5io) runs, as it does for Ctrl-C's KeyboardInterrupt. During a
time-stepping run (stepper.simulate) both signals instead end the run after the steps in progress,
with the result file written and marked incomplete.
"""
import os
import signal
import sys
import traceback
import warnings
from contextlib import contextmanager
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from stepper.body_file import BodyFileError


class Terminated(BaseException):
    """SIGTERM, raised in the main thread (BaseException: no library ``except Exception`` eats it)."""


@contextmanager
def terminate_as_exception():
    def handler(signum, frame):
        raise Terminated()

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def log_dir() -> Path:
    """$FIBS_LOG_DIR, else logs/ in the body-file cache."""
    from fibs.presets import cache_dir

    return Path(os.environ.get("FIBS_LOG_DIR") or cache_dir() / "logs")


def write_log(argv, exc) -> Path | None:
    """The traceback of ``exc`` in a new log file; None if even that cannot be written."""
    stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    try:
        folder = log_dir()
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / f"fibs-{stamp}-{os.getpid()}.log"
        text = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
        path.write_text(f"fibs {' '.join(argv)}\n{stamp}\n\n{text}")
        return path
    except OSError:
        return None


def guarded(func, args, argv) -> int:
    """Run ``func(args)``; map every way out to an exit code and at most one stderr line."""
    from stepper.compiled import quiet_compile_hints
    from stepper.integrator import NewtonFailure
    from stepper.simulate import Interrupted

    try:
        with terminate_as_exception(), warnings.catch_warnings():
            warnings.simplefilter("default")
            quiet_compile_hints()
            warnings.showwarning = _one_line_warning  # restored on leaving catch_warnings
            func(args)
        return 0
    except Terminated:
        print("fibs: terminated (SIGTERM); temporary files removed", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print("fibs: interrupted (Ctrl-C); temporary files removed", file=sys.stderr)
        return 130
    except Interrupted as exc:  # a run stopped by a signal after a whole step, its result written
        print(f"fibs: {exc}", file=sys.stderr)
        return exc.exit_code
    except np.linalg.LinAlgError as exc:  # a ValueError in spirit, but never a user's message
        return _internal(argv, exc)
    except (BodyFileError, ValueError, FileNotFoundError, NewtonFailure) as exc:
        print(f"fibs: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # the machine's, not the code's: permissions, disk space, a path
        where = exc.filename or "a file"
        print(f"fibs: error: {where}: {exc.strerror or exc}. Fix: check the path, its permissions and the free "
              "disk space", file=sys.stderr)
        return 2
    except Exception as exc:  # incl. MemoryError: one line, the traceback in the log
        return _internal(argv, exc)


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    print(f"fibs: warning: {message}", file=sys.stderr)


def _internal(argv, exc) -> int:
    log = write_log(argv, exc)
    where = f"traceback in {log}" if log else "no log file could be written"
    first = str(exc).splitlines()[0] if str(exc) else ""
    print(f"fibs: internal error: {type(exc).__name__}: {first} ({where}; please report it with the command line)",
          file=sys.stderr)
    return 1
