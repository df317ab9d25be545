"""``dynscale scale``: the feasible uniform time scalings of a TOML job file."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import InputError
from .common import (
    EXIT_OK,
    EXPORT_FLAGS,
    about_job,
    add_export,
    drawing,
    emit,
    emit_json,
    export_options,
    flag_names,
    load_job,
    report_paths,
    samples_count,
    scaling_json,
    start_up,
    write_text,
)

__all__ = ["add_parser", "run", "trajectory_json"]


def trajectory_json(job) -> dict:
    """The trajectory of a job: what was read, its duration, and a path fit's deviation."""
    path = getattr(job.trajectory, "path", None)  # a path timed rest to rest (type = "path")
    deviation = getattr(path, "deviation", None)
    return {
        "description": job.trajectory_source,
        "duration": float(job.trajectory.duration),
        "path_deviation": None if deviation is None else float(deviation),
    }


def run(args: argparse.Namespace) -> int:
    """Solve the job; write figures, report and export; print text or JSON."""
    with start_up():
        from .. import report

        report_path, plots = report_paths(args)
        job = load_job(args.job)
        options = export_options(args)
        if options is None and (args.lam != "max" or args.model or args.rate is not None):
            raise InputError("--lam, --model, --rate: expected with --export FILE, got no --export")
        if options is not None:
            from ..io.export import check_export

            with flag_names(EXPORT_FLAGS):
                check_export(options, job)
    # Without figures, report or export, only the sets and ends are printed: each model's
    # rows go before the next model is scaled (one model's memory at a time).
    whole = plots is not None or report_path is not None or options is not None
    with about_job(args.job):
        result = job.run(samples=args.samples, keep_rows=whole)
    if options is not None:  # a refused export (no λ_max, too large) writes no figure either
        from ..io.export import export_plan

        with flag_names(EXPORT_FLAGS):
            export_plan(options, job, result.results)
    files: list[Path] = []
    if plots is not None:
        with drawing():
            from ..plots import job_figures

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
    exported = None
    if options is not None:
        from ..io.export import export_scaled

        with flag_names(EXPORT_FLAGS):
            exported = export_scaled(options, job, result.results)
    from ..io.drives import drive_json

    if args.json:
        out = {
            "samples": result.samples,
            "certified": result.certified,
            "cases": {job.name: scaling_json(result.results, job.robot)},
            "trajectory": trajectory_json(job),
            "drive": drive_json(job.robot, job.datasheet),
        }
        if result.blend is not None:
            out["path_blend"] = result.blend.to_dict()
        if result.segments:
            out["segments"] = list(result.segments)
        if files:
            out["plots"] = [str(f) for f in files]
        if report_path is not None:
            out["report"] = str(report_path)
        if exported is not None:
            out["export"] = exported
        emit_json(out)
        return EXIT_OK
    emit(str(result))
    if files:
        emit(f"\nwrote {len(files)} figures to {plots}")
    if exported is not None:
        emit(f"wrote {exported['path']} ({exported['model']} model, λ = {exported['lam']:.6g})")
    if report_path is not None:
        emit(f"wrote {report_path}")
    return EXIT_OK


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add ``scale`` to the subcommands."""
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
        type=samples_count,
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
    add_export(scale_cmd, scaling=True)
    scale_cmd.set_defaults(run=run)
