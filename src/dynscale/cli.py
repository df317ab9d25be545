"""The ``dynscale`` command line.

Subcommands: ``paper`` (Section 5 of De Luca and Farina, 2002), ``verify`` (simulate a
scaled trajectory, check its limits on a dense grid), ``scale`` (the trajectory of a TOML
job file, see ``examples/README.md``) and ``optimize`` (non-uniform time-optimal timing along
the path of a job or paper case). Exit status 0 on success, 1 when a check fails, 2 for bad
input.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from . import report
from ._progress import reporter
from .errors import InputError
from .paper import CASES, paper_case
from .scaling import scale

__all__ = ["main"]


def _samples(text: str) -> int:
    """``--samples``: an int ≥ 2 (argparse type, so a bad value is a usage error)."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if n < 2:
        raise argparse.ArgumentTypeError(f"expected at least 2, got {n}")
    return n


def _paper(args: argparse.Namespace) -> int:
    names = CASES if args.case == "all" else (args.case,)
    out: dict = {"samples": args.samples, "cases": {}}
    for name in names:
        case = paper_case(name)
        results = {
            model: scale(
                case.robot, case.trajectory, case.limits, samples=args.samples, model=model
            )
            for model in ("elastic", "rigid")
        }
        out["cases"][name] = {m: r.to_dict() for m, r in results.items()}
        if not args.json:
            print(report.paper_case_text(case, results))
            print()
        if args.plots:
            from . import plotting

            files = plotting.paper_figures(case, results, Path(args.plots))
            if not args.json:
                print(f"case {name}: wrote " + ", ".join(str(f) for f in files))
                print()
    if args.json:
        json.dump(out, sys.stdout, indent=2)
        print()
    return 0


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="dynscale", description="Dynamic time scaling of robot trajectories."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    paper = sub.add_parser("paper", help="run Section 5 of De Luca and Farina (2002)")
    paper.add_argument("--case", default="all", choices=[*CASES, "all"])
    paper.add_argument(
        "--samples", type=_samples, default=51, help="samples on [0, T] (default 51)"
    )
    paper.add_argument("--json", action="store_true", help="print JSON only")
    paper.add_argument("--plots", metavar="DIR", help="write PNG figures to DIR")
    paper.set_defaults(run=_paper)
    _add_verify(sub)
    _add_scale(sub)
    _add_optimize(sub)
    from .sweep.command import add_parser as add_sweep  # the sweep package owns its command

    add_sweep(sub)
    return parser


def _scale(args: argparse.Namespace) -> int:
    from .jobfile import load_job

    job = load_job(args.job)
    result = job.run(samples=args.samples)
    report_path = Path(args.report) if args.report else None
    plots = Path(args.plots) if args.plots else None
    if plots is None and report_path is not None:
        plots = report_path.parent / f"{report_path.stem}_figures"
    files: list[Path] = []
    if plots is not None:
        from . import plotting

        files = plotting.job_figures(
            result.results, plots, name=job.name, title=job.description or None
        )
    if report_path is not None:
        report_path.parent.mkdir(parents=True, exist_ok=True)
        text = report.markdown_report(job, result, files, base=report_path.parent)
        report_path.write_text(text, encoding="utf-8")
    if args.json:
        out = result.to_dict()
        if files:
            out["plots"] = [str(f) for f in files]
        if report_path is not None:
            out["report"] = str(report_path)
        json.dump(out, sys.stdout, indent=2)
        print()
        return 0
    print(report.job_text(result))
    if files:
        print(f"\nwrote {len(files)} figures to {plots}")
    if report_path is not None:
        print(f"wrote {report_path}")
    return 0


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
    scale_cmd.set_defaults(run=_scale)


def _verify_problem(args: argparse.Namespace) -> tuple[str, object, object, object]:
    """(label, robot, trajectory, limits) of a verify run: a job file or a paper case."""
    if args.job is not None and args.case is not None:
        raise InputError("verify: expected a JOB file or --case, got both")
    if args.job is not None:
        from .jobfile import load_job

        job = load_job(args.job)
        return job.name, job.robot, job.trajectory, job.limits
    if args.case is None:
        raise InputError("verify: expected a JOB file or --case I|II|III, got neither")
    case = paper_case(args.case)
    return f"case_{case.name}", case.robot, case.trajectory, case.limits


def _verify(args: argparse.Namespace) -> int:
    from .verify import verify

    label, robot, trajectory, limits = _verify_problem(args)
    result = verify(
        robot,
        trajectory,
        limits,
        args.lam,
        model=args.model,
        samples=args.samples,
        rtol=args.rtol,
        tracking_tolerance=args.tracking_tolerance,
    )
    out = {"problem": label, **result.to_dict()}
    if not args.json:
        print(f"{label}: {result}")
    if args.plots:
        from .plotting import verification_figures

        files = verification_figures(result, args.plots, stem=f"verify_{label}_{args.model}")
        out["plots"] = [str(f) for f in files]
        if not args.json:
            print("wrote " + ", ".join(out["plots"]))
    if args.json:
        json.dump(out, sys.stdout, indent=2)
        print()
    return 0 if result.ok else 1


def _add_verify(sub: argparse._SubParsersAction) -> None:
    verify = sub.add_parser(
        "verify",
        help="simulate a scaled trajectory and check its limits on a dense grid",
        description="Exit status 0 when the motion tracks and stays within every limit, 1 "
        "when a limit is broken or the links do not track, 2 for bad input.",
    )
    verify.add_argument("job", nargs="?", metavar="JOB", help="job file (.toml)")
    verify.add_argument("--case", choices=CASES, help="a paper case instead of a job file")
    verify.add_argument("--lam", type=float, required=True, help="scaling factor λ > 0")
    verify.add_argument("--model", default="elastic", choices=["elastic", "rigid"])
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


def _optimize_problem(
    args: argparse.Namespace,
) -> tuple[str, object, object, tuple, tuple[str, ...]]:
    """(label, robot, path, limits, models) of an optimize run: a job file or a paper case."""
    if args.job is not None and args.case is not None:
        raise InputError("optimize: expected a JOB file or --case, got both")
    if args.job is None:
        from .polynomials import MODELS

        case = paper_case(args.case or "I")
        return f"case_{case.name}", case.robot, case.trajectory, (case.limits,), MODELS
    from .jobfile import load_job

    job = load_job(args.job)
    return job.name, job.robot, job.trajectory, tuple(job.limits), tuple(job.models)


def _optimize(args: argparse.Namespace) -> int:
    from .compare import _toppra_json, elastic_ratio, toppra_timing
    from .optimize import optimize_timing
    from .plotting import optimize_figures

    label, robot, path, lims, models = _optimize_problem(args)
    if args.model != "both":
        models = (args.model,)
    if args.time_limit is None and args.job is not None:
        args.time_limit = 50.0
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
    out["toppra"] = _toppra_json(topp)
    if args.csv:
        for model, res in results.items():
            if res.motion is not None:
                res.to_csv(Path(args.csv) / f"{label}_{model}.csv")
    report_path = Path(args.report) if args.report else None
    plots = args.plots
    if plots is None and report_path is not None:
        plots = report_path.parent / f"{report_path.stem}_figures"
    figures: list[Path] = []
    if plots:
        figures = optimize_figures(results, plots, stem=label, toppra=topp)
        out["plots"] = [str(f) for f in figures]
    if report_path is not None:
        report_path.parent.mkdir(parents=True, exist_ok=True)
        text = report.optimize_markdown(label, results, out, figures, base=report_path.parent)
        report_path.write_text(text, encoding="utf-8")
        out["report"] = str(report_path)
    if args.json:
        json.dump(out, sys.stdout, indent=2)
        print()
    else:
        print(report.optimize_text(label, results, out))
        if report_path is not None:
            print(f"wrote {report_path}")
    return 0 if all(r.success for r in results.values()) else 1


def _add_optimize(sub: argparse._SubParsersAction) -> None:
    from .optimize import RESTS

    cmd = sub.add_parser(
        "optimize",
        help="non-uniform time-optimal timing along the path of a job or paper case",
        description="Rest-to-rest timing of least total time along the path (the trajectory "
        "read as a path), for the elastic and the rigid model, certified on a dense grid and "
        "checked by forward simulation. Exit status 0 when every timing is certified, 1 "
        "when none is feasible or the check fails, 2 for bad input.",
    )
    cmd.add_argument("job", metavar="JOB", nargs="?", default=None, help="job file (.toml)")
    cmd.add_argument(
        "--case",
        choices=["I", "II", "III"],
        default=None,
        help="a paper case instead of a job file (default I)",
    )
    cmd.add_argument("--model", choices=["elastic", "rigid", "both"], default="both")
    cmd.add_argument("--degree", type=int, choices=[5, 7], default=5)
    cmd.add_argument("--intervals", type=int, default=8, help="knot intervals of level 1")
    cmd.add_argument("--levels", type=int, default=4, help="refinement levels (default 4)")
    cmd.add_argument("--rest", choices=list(RESTS), default="auto")
    cmd.add_argument(
        "--time-limit",
        type=float,
        default=None,
        help="seconds per model before refinement stops (default: 50 for a JOB, none for --case)",
    )
    cmd.add_argument("--json", action="store_true", help="print JSON only")
    cmd.add_argument("--csv", metavar="DIR", help="write time-stamped samples to DIR")
    cmd.add_argument("--plots", metavar="DIR", help="write PNG figures to DIR")
    cmd.add_argument(
        "--report",
        metavar="FILE.md",
        help="write a Markdown report with the figures (to --plots DIR, or "
        "FILE_figures/ beside the report)",
    )
    cmd.add_argument("--quiet", action="store_true", help="no progress on stderr")
    cmd.set_defaults(run=_optimize)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except (ValueError, TypeError) as e:
        print(f"dynscale: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
