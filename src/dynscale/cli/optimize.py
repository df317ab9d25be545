"""``dynscale optimize``: non-uniform time-optimal timing along the path of a job or case."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import InputError
from .common import (
    EXIT_LIMIT,
    EXIT_OK,
    EXPORT_FLAGS,
    PAPER_CASES,
    add_export,
    drawing,
    emit,
    emit_json,
    export_options,
    flag_names,
    load_job,
    positions_broken,
    report_paths,
    start_up,
    write_text,
)

if TYPE_CHECKING:
    from ..timing import ToppraResult

__all__ = ["FLAGS", "add_parser", "run"]

#: The flags of optimize, by the field of :class:`~dynscale.timing.TimingOptions` that an
#: error names.
FLAGS = {
    "degree": "--degree",
    "initial_intervals": "--intervals",
    "levels": "--levels",
    "level_rtol": "--level-rtol",
    "rest": "--rest",
    "coulomb": "--coulomb",
    "time_limit": "--time-limit",
}

#: Default --time-limit of a job file, s per model: a level that would end past it is not
#: started, so a large job answers in about a minute (as before the optimizer's rewrite).
JOB_TIME_LIMIT = 50.0


def problem(
    args: argparse.Namespace,
) -> tuple[str, Any, Any, tuple, tuple[str, ...], tuple, Any, str]:
    """(label, robot, path, limits, models, the springs' datasheet fits, box, where the path
    leaves the job's position limits or "") of an optimize run: a job file or a paper case;
    ``box`` the job's [uncertainty] (None without one)."""
    if args.job is not None and args.case is not None:
        raise InputError("optimize: expected a JOB file or --case, got both")
    if args.job is None:
        from ..paper import paper_case
        from ..polynomials import MODELS

        case = paper_case(args.case or "I")
        case_limits = (case.limits,)
        return f"case_{case.name}", case.robot, case.trajectory, case_limits, MODELS, (), None, ""
    job = load_job(args.job)
    limits, models = tuple(job.limits), tuple(job.models)
    box, outside = job.uncertainty, job.leaves_positions()
    return job.name, job.robot, job.trajectory, limits, models, job.datasheet, box, outside


def torque_ratio_series(results: dict, topp: ToppraResult | None) -> dict:
    """Per model, the normalized torques the timing figures draw (computed here, not there)."""
    from ..timing import toppra_torque_ratios, torque_ratios

    out = {}
    for model, res in results.items():
        series = torque_ratios(res)
        if series and topp and topp.get("success") and model == "rigid":
            extra = toppra_torque_ratios(res, topp)
            if extra is not None:
                series["toppra"] = extra
        out[model] = series
    return out


def _export(args: argparse.Namespace, target: Any, label: str, results: dict) -> dict:
    """``--export FILE`` (and the deprecated ``--csv DIR``: one ``LABEL_MODEL.csv`` each)."""
    from ..io.export import ExportOptions, export_timings

    targets = [target] if target is not None else []
    if args.csv:
        folder = Path(args.csv)
        targets += [
            ExportOptions(folder / f"{label}_{m}.csv", model=m, rate=args.rate) for m in results
        ]
    with flag_names(EXPORT_FLAGS):
        written = export_timings(targets, results)
    if args.csv:
        print("dynscale: warning: --csv DIR is deprecated, use --export FILE.csv", file=sys.stderr)
    return written


def run(args: argparse.Namespace) -> int:
    """Optimize each model, compare with TOPP-RA; exit 1 unless every timing is certified."""
    with start_up():
        from .. import report
        from .._progress import reporter
        from ..timing import (
            TimingOptions,
            elastic_ratio,
            optimize_timing,
            toppra_json,
            toppra_timing,
        )

        report_path, plots = report_paths(args)
        label, robot, path, lims, models, datasheet, box, outside = problem(args)
        target = export_options(args, model=None)  # a bad target is refused before optimizing
    if outside:  # any timing of the path visits the same positions
        return positions_broken(args, label, outside)
    if args.model != "both":
        models = (args.model,)
    if target is not None:  # a target that cannot be written is refused before optimizing
        from ..io.export import check_timing_targets

        check_timing_targets([target], models)
    if args.time_limit is None and args.job is not None:
        args.time_limit = JOB_TIME_LIMIT
    say = reporter(not args.quiet)
    # Options left out keep the library's defaults (TimingOptions).
    given = {"levels": args.levels, "level_rtol": args.level_rtol, "coulomb": args.coulomb}
    options = {k: v for k, v in given.items() if v is not None}
    options |= dict(
        degree=args.degree,
        initial_intervals=args.intervals,
        rest=args.rest,
        time_limit=args.time_limit,
        progress=say,
    )
    results, nominal = {}, {}
    with flag_names(FLAGS):  # the options are checked before any solve
        TimingOptions(**{k: v for k, v in options.items() if k != "progress"})
    for model in models:
        results[model] = optimize_timing(robot, path, lims, model=model, uncertainty=box, **options)
        if box is not None:  # the robot alone, beside the robust timing
            say(f"nominal ({model}): the robot without the box")
            nominal[model] = optimize_timing(robot, path, lims, model=model, **options)
    from ..io.drives import drive_json

    out: dict = {"problem": label, "drive": drive_json(robot, datasheet)}
    for model, res in results.items():
        d = res.to_dict()
        if model in nominal:
            d["nominal"] = nominal[model].to_dict()
        if res.motion is not None and model == "rigid":
            d["elastic_max_ratio"] = elastic_ratio(robot, res.motion, lims)
        out[model] = d
    out["uniform"] = {m: {"T": r.to_dict()["uniform_T"]} for m, r in results.items()}
    topp = toppra_timing(robot, path, lims)
    out["toppra"] = toppra_json(topp)
    if target is not None or args.csv:
        out["export"] = _export(args, target, label, results)
    figures: list[Path] = []
    ratios = torque_ratio_series(results, topp) if plots else {}
    if plots:
        with drawing():
            from ..plots import optimize_figures

            figures = optimize_figures(
                results,
                plots,
                stem=label,
                toppra=topp,
                ratios=ratios,
                joint_names=robot.joint_names,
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


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add ``optimize`` to the subcommands."""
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
    cmd.add_argument(
        "--intervals", type=int, default=12, help="knot intervals of level 1 (default 12)"
    )
    cmd.add_argument(
        "--levels",
        type=int,
        default=None,
        help=(
            "refinement levels at most (default 6 uniform, 10 adaptive ones; they stop "
            "earlier at --level-rtol)"
        ),
    )
    cmd.add_argument(
        "--level-rtol",
        type=float,
        default=None,
        help="stop refining when the gap a level leaves to the converged optimum is below this "
        "fraction of T (default TimingOptions.level_rtol, 3e-3)",
    )
    # The choices are dynscale.timing.RESTS, checked by optimize_timing (not imported here:
    # casadi and scipy would load for every command).
    cmd.add_argument(
        "--rest",
        default="auto",
        help="how the rest at the ends is imposed: auto or timing (default auto)",
    )
    # dynscale.timing.COULOMB, checked by optimize_timing (as --rest).
    cmd.add_argument(
        "--coulomb",
        default=None,
        help="the elastic model's motor-side Coulomb rows: signed or conservative (default "
        "TimingOptions.coulomb; see docs/theory.md)",
    )
    cmd.add_argument(
        "--time-limit",
        type=float,
        default=None,
        help="seconds per model after which no new level is started (default: "
        f"{JOB_TIME_LIMIT:g} for a JOB, none for --case)",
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
    add_export(cmd, scaling=False)
    cmd.set_defaults(run=run)
