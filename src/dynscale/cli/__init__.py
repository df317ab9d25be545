"""The ``dynscale`` command line.

Subcommands: ``paper`` (Section 5 of De Luca and Farina, 2002), ``scale`` (the trajectory of
a TOML job file, see ``examples/README.md``), ``verify`` (simulate a scaled trajectory, check
its limits on a dense grid), ``optimize`` (non-uniform time-optimal timing along the path
of a job or paper case) and ``sweep`` (many jobs on Dask).

Exit statuses:

=====  ===============================================================================
0      success (an empty Λ is a result, not an error)
1      a limit is broken or the links do not track (``verify``), no timing is certified
       (``optimize``)
2      bad input: a job file, field or argument dynscale cannot use (one line naming it)
3      output error: a file or folder cannot be written, a broken pipe, a full disk
4      internal error: a bug in dynscale (one line saying how to report it; the traceback
       with ``--debug`` or ``DYNSCALE_DEBUG=1``)
130    interrupted (Ctrl-C); 143: terminated (SIGTERM). Either way the files being written
       are left as they were, with no temporary file behind.
=====  ===============================================================================

Each subcommand is one module of this package (``paper``, ``scale``, ``verify``,
``optimize``, ``sweep``): ``add_parser`` builds its parser and ``run`` runs it; what they
share (exit statuses, output, argument types) is in ``common``. Heavy libraries (Pinocchio,
numba, scipy, matplotlib, casadi) are imported by the commands that use them, so
``dynscale --help`` starts at once.
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import gc
import os
import signal
import sys
import threading
import traceback
from collections.abc import Iterator, Sequence
from types import FrameType
from typing import Any, NoReturn

from ..errors import InputError, OutputError
from . import optimize, paper, scale, sweep, verify
from .common import (
    DEBUG_ENV,
    EXIT_INPUT,
    EXIT_INTERNAL,
    EXIT_LIMIT,
    EXIT_OK,
    EXIT_OUTPUT,
    stdout_error,
)

# Importable from ``dynscale.cli`` as before the package split.
from .common import PAPER_CASES as PAPER_CASES
from .common import emit as emit
from .common import emit_json as emit_json
from .common import lam_or_end as lam_or_end
from .common import write_text as write_text

__all__ = [
    "EXIT_INPUT",
    "EXIT_INTERNAL",
    "EXIT_LIMIT",
    "EXIT_OK",
    "EXIT_OUTPUT",
    "main",
]

#: The subcommands in the order of ``dynscale --help``.
COMMANDS = (paper, verify, scale, optimize, sweep)


def _version() -> str:
    from .. import __version__

    return __version__


class _Parser(argparse.ArgumentParser):
    """argparse, but a failed write of --help or --version is an error, not silence."""

    def _print_message(self, message: str, file: Any = None) -> None:
        if message:
            (file or sys.stderr).write(message)

    def error(self, message: str) -> NoReturn:
        """A usage error in one line (exit 2), like every other error of the command line."""
        _fail(f"{message} (see {self.prog} --help)".replace(f"{self.prog}: ", ""))
        raise SystemExit(EXIT_INPUT)


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="dynscale",
        description="Dynamic time scaling of robot trajectories.",
        epilog="Exit status: 0 success, 1 a limit is broken (verify), 2 bad input, "
        "3 output error (a file cannot be written, broken pipe, full disk), 4 internal error.",
    )
    parser.add_argument("--version", action="version", version=f"dynscale {_version()}")
    parser.add_argument(
        "--debug",
        action="store_true",
        help=f"show the traceback of an internal error (or set {DEBUG_ENV}=1)",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    for command in COMMANDS:
        command.add_parser(sub)
    return parser


def _debug(args: argparse.Namespace | None) -> bool:
    flag = os.environ.get(DEBUG_ENV, "")
    return bool(getattr(args, "debug", False)) or flag not in ("", "0")


def _fail(message: str) -> None:
    """One line on standard error (ignored when standard error itself is gone)."""
    try:
        print(f"dynscale: error: {message}", file=sys.stderr)
        sys.stderr.flush()
    except OSError:
        pass


def _silence_stdout() -> None:
    """Point standard output at /dev/null, so the interpreter's last flush cannot fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):
        pass


def _internal(e: BaseException, args: argparse.Namespace | None) -> int:
    if _debug(args):
        traceback.print_exc()
    what = f"{type(e).__name__}: {e}".replace("\n", " ")
    _fail(
        f"internal error ({what}). This is a bug in dynscale {_version()}: please report it "
        "on the dynscale issue tracker with the command line, the input files and this "
        f"message (rerun with --debug or {DEBUG_ENV}=1 for the traceback)."
    )
    return EXIT_INTERNAL


def _flush_stdout() -> None:
    try:
        sys.stdout.flush()
    except OSError as e:
        raise stdout_error(e) from e


def _parse(argv: Sequence[str] | None) -> argparse.Namespace:
    """Parse the command line; --help and --version print here (to a stdout that may fail)."""
    try:
        return _parser().parse_args(argv)
    except SystemExit as e:
        if e.code in (0, None):
            _flush_stdout()
        raise
    except OSError as e:
        raise stdout_error(e) from e


#: Exit status of a command ended by SIGTERM, as a shell reports it (128 + 15).
EXIT_TERMINATED = 128 + signal.SIGTERM


class _Terminated(SystemExit):
    """SIGTERM, raised where the command is, so that its cleanup runs (``finally``: the
    temporary file of an atomic write is removed) and ``except Exception`` cannot swallow it."""


def _terminate(signum: int, frame: FrameType | None) -> None:
    raise _Terminated(EXIT_TERMINATED)


@contextlib.contextmanager
def _cleanup_on_sigterm() -> Iterator[None]:
    """SIGTERM ends the command as Ctrl-C does (by default it kills the process at once,
    leaving the hidden temporary file of an export behind); the caller's handler is restored."""
    if threading.current_thread() is not threading.main_thread():
        yield  # only the main thread may set handlers
        return
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (see the module docstring)."""
    owned = gc.get_freeze_count() == 0  # else the caller manages the collector
    try:
        with _cleanup_on_sigterm():
            return _main(argv)
    finally:
        if owned:  # the objects a command's start-up froze (common.start_up), given back
            gc.unfreeze()
            _skip_the_last_collection()


def _skip_the_last_collection() -> None:
    """Freeze every object at exit, so that the interpreter's last full collection skips them.

    At exit the interpreter collects once more over every object still alive (numba's,
    numpy's, Pinocchio's: about 0.1 s of a warm ``dynscale scale``) only to free memory the
    process gives back anyway. Frozen, they are skipped; what is left undone is the
    finalizers of objects in reference cycles, on which no command relies (each writes and
    closes its files, closes its Dask cluster, and ``main`` flushes stdout). Registered once,
    at exit only: a caller's process keeps its collector as it was until then.
    """
    atexit.unregister(gc.freeze)
    atexit.register(gc.freeze)


def _check_job_file(args: argparse.Namespace) -> None:
    """The structure of a command's job file, checked before the command imports numpy,
    Pinocchio and numba: a mistyped field is reported in 0.1 s, not 2 s."""
    job = getattr(args, "job", None)
    if isinstance(job, str):
        from ..io.structure import check_job_file

        check_job_file(job)


def _main(argv: Sequence[str] | None) -> int:
    args = None
    try:
        args = _parse(argv)
        _check_job_file(args)
        code = args.run(args)
        _flush_stdout()
        return code
    except InputError as e:
        _fail(str(e).replace("\n", " "))
        return EXIT_INPUT
    except OutputError as e:
        _silence_stdout()
        _fail(str(e).replace("\n", " "))
        return EXIT_OUTPUT
    except KeyboardInterrupt:
        _fail("interrupted")
        return 130
    except _Terminated:
        _fail("terminated")
        return EXIT_TERMINATED
    except Exception as e:
        return _internal(e, args)
