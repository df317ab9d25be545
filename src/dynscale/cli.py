"""The ``dynscale`` command line.

Subcommands: ``paper`` (Section 5 of De Luca and Farina, 2002), ``scale`` (the trajectory of
a TOML job file, see ``examples/README.md``), ``verify`` (simulate a scaled trajectory, check
its limits on a dense grid) and ``optimize`` (non-uniform time-optimal timing along the path
of a job or paper case).

Exit statuses:

=====  ===============================================================================
0      success (an empty Λ is a result, not an error)
1      a limit is broken or the links do not track (``verify``), no timing is certified
       (``optimize``)
2      bad input: a job file, field or argument dynscale cannot use (one line naming it)
3      output error: a file or folder cannot be written, a broken pipe, a full disk
4      internal error: a bug in dynscale (one line saying how to report it; the traceback
       with ``--debug`` or ``DYNSCALE_DEBUG=1``)
=====  ===============================================================================

Each subcommand is one section of this module: ``_add_<command>`` builds its parser and
``_<command>`` runs it. Heavy libraries (Pinocchio, numba, scipy, matplotlib, casadi) are
imported by the commands that use them, so ``dynscale --help`` starts at once.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

from .errors import InputError, OutputError

if TYPE_CHECKING:
    from .timing import ToppraResult

__all__ = [
    "EXIT_INPUT",
    "EXIT_INTERNAL",
    "EXIT_LIMIT",
    "EXIT_OK",
    "EXIT_OUTPUT",
    "main",
]

EXIT_OK = 0
EXIT_LIMIT = 1
EXIT_INPUT = 2
EXIT_OUTPUT = 3
EXIT_INTERNAL = 4

#: Setting this environment variable to a non-empty value other than 0 shows tracebacks.
DEBUG_ENV = "DYNSCALE_DEBUG"

PAPER_CASES = ("I", "II", "III")


# -- shared by the commands ----------------------------------------------------------------


def emit(text: str = "") -> None:
    """Print a line to standard output; a write error becomes an :class:`OutputError`."""
    try:
        sys.stdout.write(text + "\n")
    except OSError as e:
        raise _stdout_error(e) from e


def emit_json(data: Any) -> None:
    """Print ``data`` as indented JSON to standard output."""
    emit(json.dumps(data, indent=2))


def _stdout_error(e: OSError) -> OutputError:
    if isinstance(e, BrokenPipeError):
        return OutputError("standard output: closed early (broken pipe)")
    return OutputError(f"standard output: cannot write: {e.strerror or e}")


def write_text(path: Path, text: str) -> Path:
    """Write a report (or any text file) atomically; see :func:`dynscale._files.write_atomic`."""
    from ._files import write_atomic

    return write_atomic(path, text)


def _samples(text: str) -> int:
    """``--samples``: an int ≥ 2 (argparse type, so a bad value is a usage error)."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if n < 2:
        raise argparse.ArgumentTypeError(f"expected at least 2, got {n}")
    return n


def _load_job(path: str):
    """The job of a job file, refusing a robot without joints (nothing to scale or draw)."""
    from .jobfile import load_job

    job = load_job(path)
    if job.robot.dof == 0:
        raise InputError(f"{path}: robot: expected at least one moving joint, got 0")
    return job


def _report_paths(args: argparse.Namespace) -> tuple[Path | None, Path | None]:
    """(report file, figure folder) of ``--report`` and ``--plots``.

    Without ``--plots`` the figures of a report go to ``FILE_figures/`` beside it. A report
    path naming an existing folder is refused before anything is computed.
    """
    report = Path(args.report) if args.report else None
    if report is not None and report.is_dir():
        raise OutputError(f"{report}: cannot write the report: it is a folder, expected a file")
    plots = Path(args.plots) if args.plots else None
    if plots is None and report is not None:
        plots = report.parent / f"{report.stem}_figures"
    return report, plots


def _scaling_json(results: dict, robot) -> dict:
    from .report import scaling_json

    return {m: scaling_json(r, robot.joint_names) for m, r in results.items()}


# -- paper -----------------------------------------------------------------------------------


def _paper(args: argparse.Namespace) -> int:
    from . import report
    from .paper import paper_case
    from .scaling import scale

    names = PAPER_CASES if args.case == "all" else (args.case,)
    out: dict = {"samples": args.samples, "cases": {}}
    texts = []
    for name in names:
        case = paper_case(name)
        results = {
            model: scale(
                case.robot, case.trajectory, case.limits, samples=args.samples, model=model
            )
            for model in ("elastic", "rigid")
        }
        out["cases"][name] = _scaling_json(results, case.robot)
        texts.append(report.paper_case_text(case, results))
        if args.plots:
            from .plots import paper_figures

            files = paper_figures(case, results, Path(args.plots))
            texts.append(f"case {name}: wrote " + ", ".join(str(f) for f in files))
    if args.json:
        emit_json(out)
    else:
        for text in texts:
            emit(text)
            emit()
    return EXIT_OK


def _add_paper(sub: argparse._SubParsersAction) -> None:
    paper = sub.add_parser("paper", help="run Section 5 of De Luca and Farina (2002)")
    paper.add_argument("--case", default="all", choices=[*PAPER_CASES, "all"])
    paper.add_argument(
        "--samples", type=_samples, default=51, help="samples on [0, T] (default 51)"
    )
    paper.add_argument("--json", action="store_true", help="print JSON only")
    paper.add_argument("--plots", metavar="DIR", help="write PNG figures to DIR")
    paper.set_defaults(run=_paper)


# -- export (scale and optimize) -------------------------------------------------------------


def _positive(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
    return value


def lam_or_end(text: str) -> str | float:
    """``--lam``: ``max``, ``min`` (an end of Λ) or a number > 0 (argparse type)."""
    if text in ("max", "min"):
        return text
    try:
        float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a number > 0, max or min, got {text!r} (invalid float value: {text!r})"
        ) from None
    return _positive(text, "a number > 0, max or min")


def _rate(text: str) -> float:
    return _positive(text, "a rate > 0 in Hz")


def _add_export(cmd: argparse.ArgumentParser, *, scaling: bool) -> None:
    """``--export FILE`` and ``--rate HZ``; for ``scale`` also ``--lam`` and ``--model``."""
    cmd.add_argument(
        "--export",
        type=Path,
        metavar="FILE",
        help="write the motion as it will run (q, q̇, q̈, θ, θ̇, u, spring torque per joint) "
        "to FILE, format by extension: .csv, .npz, .yaml, .mcap or .db3 (a ROS 2 bag folder "
        "named FILE without its extension)",
    )
    cmd.add_argument(
        "--rate",
        type=_rate,
        default=None,
        metavar="HZ",
        help="samples per second of the exported motion (default 1000)",
    )
    if scaling:
        cmd.add_argument(
            "--lam",
            type=lam_or_end,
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


# -- scale -----------------------------------------------------------------------------------


def _scale(args: argparse.Namespace) -> int:
    from . import report

    report_path, plots = _report_paths(args)
    job = _load_job(args.job)
    if args.export is not None:
        from .io.export import check_target

        check_target(args.export)
    result = job.run(samples=args.samples)
    files: list[Path] = []
    if plots is not None:
        from .plots import job_figures

        files = job_figures(
            result.results,
            plots,
            name=job.name,
            title=job.description or None,
            joint_names=job.robot.joint_names,
        )
    if report_path is not None:
        text = report.markdown_report(job, result, files, base=report_path.parent)
        write_text(report_path, text)
    from .io.export import export_scaled

    exported = export_scaled(args, job, result.results)
    if args.json:
        out = {
            "samples": result.samples,
            "certified": result.certified,
            "cases": {job.name: _scaling_json(result.results, job.robot)},
        }
        if files:
            out["plots"] = [str(f) for f in files]
        if report_path is not None:
            out["report"] = str(report_path)
        if exported is not None:
            out["export"] = exported
        emit_json(out)
        return EXIT_OK
    emit(report.job_text(result))
    if files:
        emit(f"\nwrote {len(files)} figures to {plots}")
    if exported is not None:
        emit(f"wrote {exported['path']} ({exported['model']} model, λ = {exported['lam']:.6g})")
    if report_path is not None:
        emit(f"wrote {report_path}")
    return EXIT_OK


def _add_scale(sub: argparse._SubParsersAction) -> None:
    scale_cmd = sub.add_parser(
        "scale",
        help="scale the trajectory of a TOML job file",
        description="Feasible uniform time scalings of the trajectory in a TOML job file, for "
        "the elastic and the rigid model (see examples/README.md for the format). Without "
        "--samples (or samples in the file) the sets are certified on the whole trajectory.",
    )
    scale_cmd.add_argument("job", metavar="JOB", help="job file (.toml)")
    scale_cmd.add_argument(
        "--samples",
        type=_samples,
        default=None,
        help="equally spaced samples on [0, T] instead of certified scaling",
    )
    scale_cmd.add_argument(
        "--json", action="store_true", help="print JSON only, in the shape of dynscale paper --json"
    )
    scale_cmd.add_argument("--plots", metavar="DIR", help="write PNG figures to DIR")
    scale_cmd.add_argument(
        "--report",
        metavar="FILE.md",
        help="write a Markdown report with the figures (to --plots DIR, or "
        "FILE_figures/ beside the report)",
    )
    _add_export(scale_cmd, scaling=True)
    scale_cmd.set_defaults(run=_scale)


# -- verify ----------------------------------------------------------------------------------


def _verify_problem(args: argparse.Namespace) -> tuple[str, Any, Any, Any]:
    """(label, robot, trajectory, limits) of a verify run: a job file or a paper case."""
    if args.job is not None and args.case is not None:
        raise InputError("verify: expected a JOB file or --case, got both")
    if args.job is not None:
        job = _load_job(args.job)
        return job.name, job.robot, job.trajectory, job.limits
    if args.case is None:
        raise InputError("verify: expected a JOB file or --case I|II|III, got neither")
    from .paper import paper_case

    case = paper_case(args.case)
    return f"case_{case.name}", case.robot, case.trajectory, case.limits


def _certified_end(args: argparse.Namespace, robot, trajectory, limits) -> float:
    """The exact upper (max) or lower (min) end of the certified feasible set."""
    from .certify import scale_certified

    rtol = 1e-6
    if args.job is not None:
        from .jobfile import load_job

        rtol = load_job(args.job).rtol
    result = scale_certified(robot, trajectory, limits, model=args.model, rtol=rtol)
    feasible = result.feasible
    end = 0.0 if feasible.is_empty else feasible.sup if args.lam == "max" else feasible.inf
    if not result.certified or not 0.0 < end < float("inf"):
        why = "not certified" if not result.certified else f"{feasible}"
        which = "a finite upper" if args.lam == "max" else "a positive lower"
        raise InputError(
            f"--lam {args.lam}: expected a certified feasible set with {which} end, got "
            f"{why}; give λ as a number"
        )
    return float(end)


def _verify(args: argparse.Namespace) -> int:
    from .verify import verify

    label, robot, trajectory, limits = _verify_problem(args)
    if isinstance(args.lam, str):
        args.lam = _certified_end(args, robot, trajectory, limits)
    result = verify(
        robot,
        trajectory,
        limits,
        args.lam,
        model=args.model,
        samples=args.samples,
        rtol=args.rtol,
        tracking_tolerance=args.tracking_tolerance,
        mode=args.mode,
        method=args.method,
    )
    out = {"problem": label, **result.to_dict()}
    if args.plots:
        from .plots import verification_figures

        # Written before the verdict is printed: a folder that cannot be written is an
        # output error (exit 3), never "OK" followed by a failure status.
        files = verification_figures(
            result, args.plots, stem=f"verify_{label}_{args.model}", joint_names=robot.joint_names
        )
        out["plots"] = [str(f) for f in files]
    if args.json:
        emit_json(out)
    else:
        emit(f"{label}: {result}")
        if args.plots:
            emit("wrote " + ", ".join(out["plots"]))
    return EXIT_OK if result.ok else EXIT_LIMIT


def _add_verify(sub: argparse._SubParsersAction) -> None:
    verify = sub.add_parser(
        "verify",
        help="simulate a scaled trajectory and check its limits on a dense grid",
        description="Exit status 0 when the motion tracks and stays within every limit, 1 "
        "when a limit is broken or the links do not track, 2 for bad input, 3 when an output "
        "cannot be written.",
    )
    verify.add_argument("job", nargs="?", metavar="JOB", help="job file (.toml)")
    verify.add_argument("--case", choices=PAPER_CASES, help="a paper case instead of a job file")
    verify.add_argument(
        "--lam",
        type=lam_or_end,
        required=True,
        help="scaling factor λ > 0, or max/min: the exact end of the certified feasible set",
    )
    verify.add_argument("--model", default="elastic", choices=["elastic", "rigid"])
    verify.add_argument(
        "--mode",
        default="auto",
        choices=["auto", "open", "closed"],
        help="simulate open loop, closed loop (motor-side PD around the feed-forward), or "
        "auto: closed under gravity or when open loop diverges (default)",
    )
    verify.add_argument("--method", default="DOP853", choices=["DOP853", "Radau"])
    verify.add_argument(
        "--samples", type=int, default=20001, help="grid points on [0, T] (default 20001)"
    )
    verify.add_argument(
        "--rtol", type=float, default=1e-6, help="relative tolerance on the limits (default 1e-6)"
    )
    verify.add_argument(
        "--tracking-tolerance",
        type=float,
        default=1e-6,
        help="largest link tracking error accepted, rad (default 1e-6)",
    )
    verify.add_argument("--json", action="store_true", help="print JSON only")
    verify.add_argument("--plots", metavar="DIR", help="write PNG figures to DIR")
    verify.set_defaults(run=_verify)


# -- optimize --------------------------------------------------------------------------------


def _optimize_problem(
    args: argparse.Namespace,
) -> tuple[str, Any, Any, tuple, tuple[str, ...]]:
    """(label, robot, path, limits, models) of an optimize run: a job file or a paper case."""
    if args.job is not None and args.case is not None:
        raise InputError("optimize: expected a JOB file or --case, got both")
    if args.job is None:
        from .paper import paper_case
        from .polynomials import MODELS

        case = paper_case(args.case or "I")
        return f"case_{case.name}", case.robot, case.trajectory, (case.limits,), MODELS
    job = _load_job(args.job)
    return job.name, job.robot, job.trajectory, tuple(job.limits), tuple(job.models)


def _torque_ratio_series(results: dict, topp: ToppraResult | None) -> dict:
    """Per model, the normalized torques the timing figures draw (computed here, not there)."""
    from .timing import toppra_torque_ratios, torque_ratios

    out = {}
    for model, res in results.items():
        series = torque_ratios(res)
        if series and topp and topp.get("success") and model == "rigid":
            extra = toppra_torque_ratios(res, topp)
            if extra is not None:
                series["toppra"] = extra
        out[model] = series
    return out


def _optimize(args: argparse.Namespace) -> int:
    from . import report
    from ._progress import reporter
    from .timing import elastic_ratio, optimize_timing, toppra_json, toppra_timing

    report_path, plots = _report_paths(args)
    label, robot, path, lims, models = _optimize_problem(args)
    if args.model != "both":
        models = (args.model,)
    say = reporter(not args.quiet)
    results = {}
    for model in models:
        results[model] = optimize_timing(
            robot,
            path,
            lims,
            model=model,
            degree=args.degree,
            initial_intervals=args.intervals,
            levels=args.levels,
            rest=args.rest,
            time_limit=args.time_limit,
            progress=say,
        )
    out: dict = {"problem": label}
    for model, res in results.items():
        d = res.to_dict()
        if res.motion is not None and model == "rigid":
            d["elastic_max_ratio"] = elastic_ratio(robot, res.motion, lims)
        out[model] = d
    out["uniform"] = {m: {"T": r.to_dict()["uniform_T"]} for m, r in results.items()}
    topp = toppra_timing(robot, path, lims)
    out["toppra"] = toppra_json(topp)
    if args.export is not None or args.csv:
        from .io.export import export_timings

        out["export"] = export_timings(args, label, results)
    figures: list[Path] = []
    ratios = _torque_ratio_series(results, topp) if plots else {}
    if plots:
        from .plots import optimize_figures

        figures = optimize_figures(
            results, plots, stem=label, toppra=topp, ratios=ratios, joint_names=robot.joint_names
        )
        out["plots"] = [str(f) for f in figures]
    if report_path is not None:
        text = report.optimize_markdown(
            label, results, out, figures, base=report_path.parent, ratios=ratios
        )
        write_text(report_path, text)
        out["report"] = str(report_path)
    if args.json:
        emit_json(out)
    else:
        emit(report.optimize_text(label, results, out))
        if report_path is not None:
            emit(f"wrote {report_path}")
    return EXIT_OK if all(r.certified for r in results.values()) else EXIT_LIMIT


def _add_optimize(sub: argparse._SubParsersAction) -> None:
    cmd = sub.add_parser(
        "optimize",
        help="non-uniform time-optimal timing along the path of a job or paper case",
        description="Rest-to-rest timing of least total time along the path (the trajectory "
        "read as a path), for the elastic and the rigid model, certified on a dense grid and "
        "checked by forward simulation. Exit status 0 when every timing is certified, 1 "
        "when none is feasible or the check fails, 2 for bad input, 3 when an output cannot "
        "be written.",
    )
    cmd.add_argument("job", metavar="JOB", nargs="?", default=None, help="job file (.toml)")
    cmd.add_argument(
        "--case",
        choices=list(PAPER_CASES),
        default=None,
        help="a paper case instead of a job file (default I)",
    )
    cmd.add_argument("--model", choices=["elastic", "rigid", "both"], default="both")
    cmd.add_argument("--degree", type=int, choices=[5, 7], default=5)
    cmd.add_argument("--intervals", type=int, default=8, help="knot intervals of level 1")
    cmd.add_argument("--levels", type=int, default=4, help="refinement levels (default 4)")
    # The choices are dynscale.optimize.RESTS, checked by optimize_timing (not imported here:
    # casadi and scipy would load for every command).
    cmd.add_argument(
        "--rest",
        default="auto",
        help="how the rest at the ends is imposed: auto or timing (default auto)",
    )
    cmd.add_argument(
        "--time-limit",
        type=float,
        default=None,
        help="seconds per model after which no new level is started (default: none; levels "
        "stop when one shortens T by less than 0.1 %%)",
    )
    cmd.add_argument("--json", action="store_true", help="print JSON only")
    cmd.add_argument("--csv", metavar="DIR", help="deprecated: use --export FILE.csv")
    cmd.add_argument("--plots", metavar="DIR", help="write PNG figures to DIR")
    cmd.add_argument(
        "--report",
        metavar="FILE.md",
        help="write a Markdown report with the figures (to --plots DIR, or "
        "FILE_figures/ beside the report)",
    )
    cmd.add_argument("--quiet", action="store_true", help="no progress on stderr")
    _add_export(cmd, scaling=False)
    cmd.set_defaults(run=_optimize)


# -- sweep -----------------------------------------------------------------------------------


def _sweep(args: argparse.Namespace) -> int:
    from .sweep.command import run  # Dask, pandas and pyarrow load only for this command

    return run(args)


def _workers(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if n < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {n}")
    return n


def _add_sweep(sub: argparse._SubParsersAction) -> None:
    cmd = sub.add_parser(
        "sweep",
        help="run a sweep of jobs (design parameters or a motion library) on Dask",
        description="Run every task of a sweep file (see docs/sweeps.md) on a local Dask "
        "cluster, or on a running one with --scheduler, and write one row per task and "
        "model to a Parquet dataset. Exit status 0 when every task ran (an empty feasible "
        "set is a result), 1 when a task failed (its row holds the error), 2 for bad input.",
    )
    cmd.add_argument("sweep", metavar="SWEEP", help="sweep file (.toml)")
    cmd.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="address of a running Dask "
        "scheduler, e.g. tcp://10.0.0.1:8786 (default: a local cluster)",
    )
    cmd.add_argument(
        "--workers",
        type=_workers,
        metavar="N",
        help="local worker processes (default: one per core; 0 runs in this process)",
    )
    cmd.add_argument(
        "--out",
        metavar="DIR",
        help="folder of the Parquet dataset (default: SWEEP_results beside the sweep file)",
    )
    cmd.add_argument(
        "--resume",
        action="store_true",
        help="keep the results in --out and run only the missing tasks",
    )
    cmd.add_argument("--plots", metavar="DIR", help="write PNG figures to DIR")
    cmd.add_argument("--json", action="store_true", help="print the table as JSON records")
    cmd.add_argument("--csv", metavar="FILE", help="also write the table as CSV")
    cmd.add_argument("--quiet", action="store_true", help="no progress on stderr")
    cmd.set_defaults(run=_sweep)


# -- the parser and main -----------------------------------------------------------------------


def _version() -> str:
    from . import __version__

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
    _add_paper(sub)
    _add_verify(sub)
    _add_scale(sub)
    _add_optimize(sub)
    _add_sweep(sub)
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
        raise _stdout_error(e) from e


def _parse(argv: Sequence[str] | None) -> argparse.Namespace:
    """Parse the command line; --help and --version print here (to a stdout that may fail)."""
    try:
        return _parser().parse_args(argv)
    except SystemExit as e:
        if e.code in (0, None):
            _flush_stdout()
        raise
    except OSError as e:
        raise _stdout_error(e) from e


def _with_file(message: str, args: argparse.Namespace | None) -> str:
    """Name the job file in a bad-input message that does not name it yet (errors found
    while solving come from the library, which does not know the file)."""
    job = getattr(args, "job", None)
    if job is None or message.startswith(f"{job}:"):
        return message
    return f"{job}: {message}"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (see the module docstring)."""
    args = None
    try:
        args = _parse(argv)
        code = args.run(args)
        _flush_stdout()
        return code
    except InputError as e:
        _fail(_with_file(str(e).replace("\n", " "), args))
        return EXIT_INPUT
    except OutputError as e:
        _silence_stdout()
        _fail(str(e).replace("\n", " "))
        return EXIT_OUTPUT
    except KeyboardInterrupt:
        _fail("interrupted")
        return 130
    except Exception as e:
        return _internal(e, args)


if __name__ == "__main__":
    sys.exit(main())
