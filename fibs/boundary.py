"""The command line's outer edge: signals, and errors turned into one line (plus a log file
with the traceback for errors that are not the user's input).

Exit codes: 0 done, 2 bad input (the message names the file, key or dataset and the fix),
1 an internal error (the log file has the traceback), 130 SIGINT, 143 SIGTERM.

Signals, from the first line fibs runs (``install``, before the heavy imports) to its exit:
within the command (``guarded``, argument parsing included) SIGINT raises KeyboardInterrupt
and SIGTERM ``Terminated``, so every ``finally`` runs (the atomic writers remove their
temporary files); during a time-stepping run (stepper.simulate) both instead end the run after
the steps in progress, with the result file written and marked incomplete. While a module is
being imported (numpy, numba, DOLFINx: the first seconds of a command, and DOLFINx again when a
body is generated), an exception raised into the import would come back as an ImportError of
an extension's initialisation, or leave the import half done; there, and outside the command,
the signal removes the temporary files of the writes in progress (stepper.io.h5io) and exits at
once with its line. Once the exit code is known both are ignored (``finish``). Nothing here
imports numpy: `fibs --help` stays light.
"""
import gc
import os
import signal
import sys
import traceback
import warnings
from contextlib import contextmanager
from datetime import datetime, timezone
from pathlib import Path

LINES = {signal.SIGINT: "interrupted (Ctrl-C)", signal.SIGTERM: "terminated (SIGTERM)"}


class Terminated(BaseException):
    """SIGTERM, raised in the main thread (BaseException: no library ``except Exception`` eats it)."""


def _importing(frame) -> bool:
    """Whether ``frame`` (where a signal arrived) runs inside an import."""
    while frame is not None:
        if frame.f_code.co_filename.startswith("<frozen importlib._bootstrap"):
            return True
        frame = frame.f_back
    return False


def exit_now(signum) -> None:
    """Remove this process's temporary files, say why in one line and exit 128 + signum."""
    # loaded by every writer; never imported from a handler. A signal inside its own import finds
    # it half made, without the function: then no write through it has begun
    remove_own_partials = getattr(sys.modules.get("stepper.io.h5io"), "remove_own_partials", None)
    if remove_own_partials is not None:
        remove_own_partials()
    try:
        sys.stdout.flush()
    except (OSError, ValueError, RuntimeError):  # a closed pipe, or a write the signal interrupted
        pass
    os.write(2, f"fibs: {LINES[signum]}; temporary files removed\n".encode())
    os._exit(128 + signum)


_RAISING = False  # within ``guarded``'s command, where an exception reaches its handlers


def _handler(signum, frame):
    if _importing(frame) or not _RAISING:  # outside the command (its start, its end): nothing to unwind
        exit_now(signum)
    if signum == signal.SIGTERM:
        raise Terminated()
    raise KeyboardInterrupt()


def install() -> dict:
    """SIGINT and SIGTERM as the module docstring says; returns the handlers they replace."""
    return {signum: signal.signal(signum, _handler) for signum in LINES}


def finish(code) -> int:
    """The end of a process that is fibs, once ``code`` is known and the files are written and
    closed. A signal now changes nothing, so it is ignored: the interpreter's shutdown sets the
    handlers of Python functions back to the default, which would end a finished command by the
    signal (exit -2, -15), and leaves an ignored one ignored. A command a signal ended exits
    without the interpreter's shutdown: what the signal interrupted (numba loading a kernel, say)
    may not survive it (2 of 900 trials segfaulted there, after their line)."""
    for signum in LINES:
        signal.signal(signum, signal.SIG_IGN)
    if code in tuple(128 + signum for signum in LINES):
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):
                pass
        os._exit(code)
    gc.freeze()  # what is left goes with the process: the shutdown's collection of numba's objects took 0.4-2 s
    return code


def restore(previous: dict) -> None:
    for signum, handler in previous.items():
        signal.signal(signum, handler)


@contextmanager
def terminate_as_exception():
    """SIGTERM raises ``Terminated`` within (SIGINT raises KeyboardInterrupt, Python's default)."""
    previous = signal.signal(signal.SIGTERM, _handler)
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


def _loaded(module, name):
    """A class of a module if that module was imported, else None: an exception of a module
    never imported cannot have been raised (and importing it here would load numba)."""
    return getattr(sys.modules.get(module), name, None)


def _signal_behind(exc) -> int | None:
    """SIGINT or SIGTERM if ``exc`` is, or was raised while handling, one (an extension's
    ImportError from its initialisation, say)."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        seen.add(id(exc))
        if isinstance(exc, KeyboardInterrupt):
            return signal.SIGINT
        if isinstance(exc, Terminated):
            return signal.SIGTERM
        exc = exc.__cause__ or exc.__context__
    return None


def guarded(func, args, argv) -> int:
    """Run ``func(args)``; map every way out to an exit code and at most one stderr line."""
    global _RAISING
    try:
        _RAISING = True
        with terminate_as_exception(), warnings.catch_warnings():
            warnings.simplefilter("default")
            for category in (DeprecationWarning, PendingDeprecationWarning):  # the libraries' notes to their users'
                warnings.filterwarnings("ignore", category=category)          # developers (llvmlite's, numba's)
            compiled = sys.modules.get("stepper.runtime.compiled")
            if compiled:  # numba's hints, hidden where it loads, would show again under "default"
                compiled.quiet_compile_hints()
            warnings.showwarning = _one_line_warning  # restored on leaving catch_warnings
            func(args)
        return 0
    except BaseException as exc:  # noqa: BLE001 - every way out gets its code and one line
        _RAISING = False
        return _exit_code(exc, argv)
    finally:
        _RAISING = False


def _exit_code(exc, argv) -> int:
    if isinstance(exc, SystemExit):  # argparse's, after the usage or the help
        raise exc
    signum = _signal_behind(exc)
    if signum is not None:
        print(f"fibs: {LINES[signum]}; temporary files removed", file=sys.stderr)
        return 128 + signum
    interrupted = _loaded("stepper.simulate", "Interrupted")
    if interrupted and isinstance(exc, interrupted):  # a run stopped by a signal after a whole step, its result written
        print(f"fibs: {exc}", file=sys.stderr)
        return exc.exit_code
    if not isinstance(exc, Exception):
        raise exc
    from stepper.io.body_file import BodyFileError  # h5py: only once something failed

    linalg = _loaded("numpy.linalg", "LinAlgError")
    if linalg and isinstance(exc, linalg):  # a ValueError in spirit, but never a user's message
        return _internal(argv, exc)
    newton = _loaded("stepper.solve.integrator", "NewtonFailure")
    if isinstance(exc, (BodyFileError, ValueError, FileNotFoundError) + ((newton,) if newton else ())):
        print(f"fibs: error: {exc}", file=sys.stderr)
        return 2
    if isinstance(exc, OSError):  # the machine's, not the code's: permissions, disk space, a path
        where = exc.filename or "a file"
        print(f"fibs: error: {where}: {exc.strerror or exc}. Fix: check the path, its permissions and the free "
              "disk space", file=sys.stderr)
        return 2
    return _internal(argv, exc)  # incl. MemoryError: one line, the traceback in the log


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    print(f"fibs: warning: {message}", file=sys.stderr)


def _internal(argv, exc) -> int:
    log = write_log(argv, exc)
    where = f"traceback in {log}" if log else "no log file could be written"
    first = str(exc).splitlines()[0] if str(exc) else ""
    print(f"fibs: internal error: {type(exc).__name__}: {first} ({where}; please report it with the command line)",
          file=sys.stderr)
    return 1
