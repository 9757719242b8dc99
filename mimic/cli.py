"""What the command-line programs share: one-line errors instead of tracebacks, the run's log, no leftovers.

* :func:`run_program` runs a program's body as its ``main`` does (``--debug`` taken out, user errors in one line,
  an exit status).
* :func:`one_line_errors` turns the errors a user can act on (``mimic.errors.UserError``: config values and
  keys, checkpoints, budgets, non-finite training; missing files; malformed clips) into one message on stderr and
  exit status 1, and Ctrl-C into a message and status 130. ``--debug`` (:func:`take_debug_flag`),
  ``MIMIC_DEBUG=1`` or ``HYDRA_FULL_ERROR=1`` keep the traceback.
* :func:`run_logging` sends the ``mimic`` loggers to the terminal and to the run's ``train.log``, and what Warp and
  MuJoCo say (``mimic.native``) to ``train.log`` only.
* :func:`remove_empty_run_dir` deletes a run directory that a failed or empty invocation left with nothing in it.

Only the standard library is imported here, so a program can install these before torch loads.
"""

from __future__ import annotations

import contextlib
import logging
import os
import shutil
import sys
import warnings
from collections.abc import Callable
from pathlib import Path

from mimic.errors import UserError

DEBUG_ENV = ("MIMIC_DEBUG", "HYDRA_FULL_ERROR")
LOG_FILE = "train.log"
# What mimic and Hydra write into a run directory; a directory holding anything else is never removed.
_RUN_FILES = {".hydra", LOG_FILE, "config.yaml", "metrics.csv", "tb", "checkpoints"}
log = logging.getLogger("mimic")
_configured = False


def debug_requested() -> bool:
    return any(os.environ.get(k, "") not in ("", "0") for k in DEBUG_ENV)


def take_debug_flag(argv: list[str]) -> list[str]:
    """``argv`` without ``--debug``; if it was there, tracebacks are kept (sets ``MIMIC_DEBUG=1``)."""
    if "--debug" in argv:
        os.environ["MIMIC_DEBUG"] = "1"
        argv = [a for a in argv if a != "--debug"]
    return argv


def _user_error_types() -> tuple[type, ...]:
    types: list[type] = [UserError, FileNotFoundError, NotADirectoryError, IsADirectoryError, PermissionError]
    clip = sys.modules.get("mimic.motion.clip")
    if clip is not None:
        types.append(clip.ClipFormatError)
    return tuple(types)


def report(message: str) -> None:
    """An error message: through the run's log when it is set up (terminal and train.log), else on stderr."""
    if _configured:
        log.error(message)
    else:
        print(message, file=sys.stderr, flush=True)


def run_program(body: Callable[[list[str]], object], argv: list[str] | None = None) -> int:
    """``body(argv)`` as a program's ``main`` runs it: ``argv`` (None: the command line) without ``--debug``, user
    errors as one message and exit status 1 (:func:`one_line_errors`). The exit status is what ``body`` returns
    when that is an int, else 0."""
    argv = take_debug_flag(list(sys.argv[1:] if argv is None else argv))
    with one_line_errors():
        status = body(argv)
    return status if isinstance(status, int) and not isinstance(status, bool) else 0


@contextlib.contextmanager
def one_line_errors():
    """User errors -> one message and ``SystemExit(1)``; Ctrl-C -> its message and ``SystemExit(130)``."""
    try:
        yield
    except SystemExit:
        raise
    except KeyboardInterrupt as exc:
        if debug_requested():
            raise
        report(str(exc) or "interrupted by Ctrl-C")
        raise SystemExit(130) from None
    except Exception as exc:
        if debug_requested() or not isinstance(exc, _user_error_types()):
            raise
        report(f"error: {exc}")
        raise SystemExit(1) from None


class _Console(logging.Handler):
    """Info on stdout, warnings and errors on stderr, through tqdm so that a progress bar stays intact."""

    _PREFIX = {logging.WARNING: "warning: ", logging.ERROR: "", logging.CRITICAL: ""}

    def __init__(self, prefix: str = ""):
        super().__init__(logging.INFO)
        self.prefix = prefix

    def emit(self, record: logging.LogRecord) -> None:
        try:
            from tqdm.auto import tqdm

            text = self.prefix + self._PREFIX.get(record.levelno, "") + record.getMessage()
            stream = sys.stderr if record.levelno >= logging.WARNING else sys.stdout
            tqdm.write(text, file=stream)
            stream.flush()  # a pipe (a log file, a supervisor) sees each line when it happens
        except Exception:  # noqa: BLE001  (logging must never raise)
            self.handleError(record)


class RunLog:
    """The handlers :func:`run_logging` installed; :meth:`close` removes them (jobs of a sweep share a process)."""

    def __init__(self, handlers: dict[str, list[logging.Handler]], showwarning):
        self.handlers = handlers
        self._showwarning = showwarning

    def close(self) -> None:
        global _configured
        for name, handlers in self.handlers.items():
            logger = logging.getLogger(name)
            for handler in handlers:
                logger.removeHandler(handler)
                handler.close()
        warnings.showwarning = self._showwarning
        _configured = False


def run_logging(run_dir: str | os.PathLike | None, rank: int = 0) -> RunLog:
    """``mimic.*`` messages to the terminal (info on stdout, warnings on stderr) and to ``run_dir/train.log``
    (appended, with times; debug included); ``mimic.native`` (Warp, MuJoCo) to train.log only; Python warnings
    like ``mimic`` warnings. Ranks other than 0 (``rank``) write no file and print only warnings, marked."""
    global _configured
    handlers: dict[str, list[logging.Handler]] = {"mimic": [], "mimic.native": []}
    console = _Console(prefix=f"[rank {rank}] " if rank else "")
    if rank:
        console.setLevel(logging.WARNING)
    handlers["mimic"].append(console)
    if run_dir is not None and rank == 0:
        Path(run_dir).mkdir(parents=True, exist_ok=True)
        file = logging.FileHandler(Path(run_dir) / LOG_FILE, mode="a", delay=True)
        file.setLevel(logging.DEBUG)
        file.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
        handlers["mimic"].append(file)
        handlers["mimic.native"].append(file)
    elif rank:
        native = _Console(prefix=f"[rank {rank}] ")
        native.setLevel(logging.WARNING)
        handlers["mimic.native"].append(native)
    for name, hs in handlers.items():
        logger = logging.getLogger(name)
        logger.setLevel(logging.DEBUG)
        logger.propagate = False
        for handler in hs:
            logger.addHandler(handler)
    if not handlers["mimic.native"]:
        logging.getLogger("mimic.native").addHandler(logging.NullHandler())

    previous = warnings.showwarning

    def showwarning(message, category, filename, lineno, file=None, line=None):
        logging.getLogger("mimic.warnings").warning("%s", message)

    warnings.showwarning = showwarning
    _configured = True
    return RunLog(handlers, previous)


def remove_empty_run_dir(run_dir: str | os.PathLike | None, empty_parents: int = 0) -> bool:
    """Delete ``run_dir`` if it holds no checkpoint and nothing but what mimic or Hydra write there (what a failed
    or empty invocation leaves), then up to ``empty_parents`` of its parents that are left empty (Hydra's
    ``outputs/<date>`` and ``outputs``). Returns whether it was deleted."""
    if run_dir is None:
        return False
    path = Path(run_dir)
    if not path.is_dir():
        return False
    names = {p.name for p in path.iterdir()}
    checkpoints = path / "checkpoints"
    if not names <= _RUN_FILES or (checkpoints.is_dir() and any(checkpoints.iterdir())):
        return False
    shutil.rmtree(path, ignore_errors=True)
    parent = path.parent
    for _ in range(empty_parents):
        try:
            parent.rmdir()  # only succeeds when empty
        except OSError:
            break
        parent = parent.parent
    return not path.exists()
