"""What the subcommands share: exit statuses, output to standard output, argument types, job
loading and the report/figure paths.

Light on purpose: it imports nothing numerical, so ``dynscale --help`` starts at once.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import json
import math
import sys
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from ..errors import InputError, OutputError, renamed_fields

__all__ = [
    "DEBUG_ENV",
    "EXIT_INPUT",
    "EXIT_INTERNAL",
    "EXIT_LIMIT",
    "EXIT_OK",
    "EXIT_OUTPUT",
    "EXPORT_FLAGS",
    "PAPER_CASES",
    "about_job",
    "add_export",
    "count_at_least",
    "emit",
    "emit_json",
    "export_options",
    "flag_names",
    "lam_or_end",
    "load_job",
    "plots_folder",
    "positions_broken",
    "positive",
    "positive_lam_or_end",
    "rate",
    "report_paths",
    "samples_count",
    "scaling_json",
    "stdout_error",
    "write_text",
]

EXIT_OK = 0
EXIT_LIMIT = 1
EXIT_INPUT = 2
EXIT_OUTPUT = 3
EXIT_INTERNAL = 4

#: Setting this environment variable to a non-empty value other than 0 shows tracebacks.
DEBUG_ENV = "DYNSCALE_DEBUG"

PAPER_CASES = ("I", "II", "III")


#: The flags of ``--export`` and its options, by the field of
#: :class:`~dynscale.io.export.ExportOptions` that an error names.
EXPORT_FLAGS = {
    "path": "--export",
    "lam": "--lam",
    "model": "--model",
    "rate": "--rate",
    "lam, rate": "--lam, --rate",
}


def flag_names(flags: Mapping[str, str]) -> contextlib.AbstractContextManager[None]:
    """Errors about an argument of the API, raised again naming the command-line flag that
    gave it: ``scheduler: expected ...`` becomes ``--scheduler: expected ...``."""
    return renamed_fields(flags)


def export_options(args: argparse.Namespace, **fields: Any) -> Any:
    """The :class:`~dynscale.io.export.ExportOptions` of ``--export FILE`` and its options
    (``fields`` override them), or None without ``--export``."""
    if args.export is None:
        return None
    from ..io.export import ExportOptions

    given = {
        "lam": getattr(args, "lam", "max"),
        "model": getattr(args, "model", None),
        "rate": args.rate,
        **fields,
    }
    with flag_names(EXPORT_FLAGS):
        return ExportOptions(Path(args.export), **given)


def emit(text: str = "") -> None:
    """Print a line to standard output; a write error becomes an :class:`OutputError`."""
    try:
        sys.stdout.write(text + "\n")
    except OSError as e:
        raise stdout_error(e) from e


def emit_json(data: Any) -> None:
    """Print ``data`` as indented JSON to standard output."""
    emit(json.dumps(data, indent=2))


def stdout_error(e: OSError) -> OutputError:
    """The :class:`OutputError` of a failed write to standard output."""
    if isinstance(e, BrokenPipeError):
        return OutputError("standard output: closed early (broken pipe)")
    return OutputError(f"standard output: cannot write: {e.strerror or e}")


def write_text(path: Path, text: str) -> Path:
    """Write a report (or any text file) atomically; see :func:`dynscale._files.write_atomic`."""
    from .._files import write_atomic

    return write_atomic(path, text)


def count_at_least(minimum: int):
    """An argparse type: an int ≥ ``minimum`` (a bad value is a usage error)."""

    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if n < minimum:
            raise argparse.ArgumentTypeError(f"expected at least {minimum}, got {n}")
        return n

    return parse


#: ``--samples``: an int ≥ 2.
samples_count = count_at_least(2)


def positive(text: str, what: str) -> float:
    """A finite float > 0 (argparse type helper); ``what`` is the expected value in words."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
    return value


def lam_or_end(text: str) -> str | float:
    """``--lam``: ``max``, ``min`` (an end of Λ) or a number (argparse type; the command
    checks its range)."""
    if text in ("max", "min"):
        return text
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a number > 0, max or min, got {text!r} (invalid float value: {text!r})"
        ) from None


def positive_lam_or_end(text: str) -> str | float:
    """``--lam`` of an export: ``max``, ``min`` or a number > 0 (argparse type)."""
    lam = lam_or_end(text)
    return lam if isinstance(lam, str) else positive(text, "a number > 0, max or min")


@contextlib.contextmanager
def start_up() -> Iterator[None]:
    """A command's imports and set-up, with Python's cyclic garbage collector paused.

    Importing numpy, numba, Pinocchio and dynscale makes some 60,000 long-lived objects,
    and none of them is garbage: the collector would traverse them again and again (about
    50 ms of a warm ``dynscale scale``). So it is paused while they are made, and resumes
    with them frozen (out of its way; :func:`dynscale.cli.main` gives them back when the
    command ends). numba's target, which its first kernel call would initialise, is
    initialised here too when the imports brought in dynscale's kernels
    (:func:`dynscale._numba.load_target`). The command's own work runs with the collector
    on. Left alone when the caller manages the collector (disabled, or objects already
    frozen).
    """
    if not gc.isenabled() or gc.get_freeze_count():
        yield
        return
    gc.disable()
    try:
        yield
        kernels = sys.modules.get("dynscale._numba")  # imported: the command runs kernels
        if kernels is not None:
            kernels.load_target()  # numba's own long-lived objects, frozen with the rest
    finally:
        gc.freeze()
        gc.enable()


@contextlib.contextmanager
def drawing() -> Iterator[None]:
    """A command's figures (matplotlib's import and drawing), with the collector paused.

    The import makes some 100,000 long-lived objects and each figure thousands more (its
    artists, transforms, texts), in cycles that only the collector frees; with it on, the
    figures of ``dynscale scale examples/panda.toml --plots`` ran some 180 collections, one
    of them through every object of the process (measured: 0.09-0.10 s of CPU of the 1.8 s
    the figures add). Paused, the figures' garbage waits for the first collection after
    them (a few MB per figure, for the command's last seconds; that one young pass through
    everything the figures made costs about 0.035 s, so the net saving is about 0.06 s).
    The collector is left alone when the caller manages it (disabled).
    """
    if not gc.isenabled():
        yield
        return
    gc.disable()
    try:
        yield
    finally:
        gc.enable()


@contextlib.contextmanager
def about_job(path: str) -> Iterator[None]:
    """Name the job file in a bad-input error found while solving its job (the library,
    which raises it, does not know the file)."""
    try:
        yield
    except InputError as e:
        if str(e).startswith(f"{path}:"):
            raise
        raise InputError(f"{path}: {e}") from e


def rate(text: str) -> float:
    """``--rate``: samples per second > 0 (argparse type)."""
    return positive(text, "a rate > 0 in Hz")


def add_export(cmd: argparse.ArgumentParser, *, scaling: bool) -> None:
    """``--export FILE`` and ``--rate HZ``; for ``scale`` also ``--lam`` and ``--model``."""
    cmd.add_argument(
        "--export",
        type=Path,
        metavar="FILE",
        help="write the motion as it will run (q, q̇, q̈, θ, θ̇, u, spring torque per joint) "
        "to FILE, format by extension: .csv, .npz, .yaml, .mcap or .db3 (a ROS 2 bag folder: "
        "out/run.mcap writes out/run/, out/run.db3 writes out/run_db3/)",
    )
    cmd.add_argument(
        "--rate",
        type=rate,
        default=None,
        metavar="HZ",
        help="samples per second of the exported motion (default 1000)",
    )
    if scaling:
        cmd.add_argument(
            "--lam",
            type=positive_lam_or_end,
            default="max",
            metavar="X|max|min",
            help="scaling λ of the exported motion: a number > 0, or λ_max or λ_min of the "
            "model (default max)",
        )
        cmd.add_argument(
            "--model",
            choices=["elastic", "rigid"],
            default=None,
            help="model of the exported motion (default: elastic if the job has it)",
        )


def load_job(path: str):
    """The job of a job file, refusing a robot without joints (nothing to scale or draw)."""
    from ..jobs import load_job as read_job

    job = read_job(path)
    if job.robot.dof == 0:
        raise InputError(f"{path}: robot: expected at least one moving joint, got 0")
    return job


def plots_folder(folder: str | Path | None) -> Path | None:
    """The ``--plots`` folder, refused (OutputError) before anything is computed when a file
    is in its way (the folder itself or a parent): else the work was done, then lost."""
    from .._files import check_parent

    if not folder:
        return None
    check_parent(Path(folder) / "figure.png")  # the folder itself, not only its parent
    return Path(folder)


def positions_broken(args: argparse.Namespace, label: str, why: str) -> int:
    """Say that the trajectory leaves its position limits (``why``); exit status 1."""
    if args.json:
        emit_json({"problem": label, "ok": False, "success": False, "message": why})
    else:
        emit(f"{label}: position limits broken: {why}")
    return EXIT_LIMIT


def report_paths(args: argparse.Namespace) -> tuple[Path | None, Path | None]:
    """(report file, figure folder) of ``--report`` and ``--plots``.

    Without ``--plots`` the figures of a report go to ``FILE_figures/`` beside it. A report
    path naming an existing folder, or either path under a file, is refused before anything
    is computed (else the figures were written, and then the report failed).
    """
    from .._files import check_parent

    report = Path(args.report) if args.report else None
    if report is not None and report.is_dir():
        raise OutputError(f"{report}: cannot write the report: it is a folder, expected a file")
    plots = plots_folder(args.plots)
    if plots is None and report is not None:
        plots = plots_folder(report.parent / f"{report.stem}_figures")
    if report is not None:
        check_parent(report)
    return report, plots


def scaling_json(results: dict, robot) -> dict:
    """Per model, the JSON of a scaling result with the robot's joint names."""
    from ..report import scaling_json as one

    return {m: one(r, robot.joint_names) for m, r in results.items()}
