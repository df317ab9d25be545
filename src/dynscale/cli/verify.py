"""``dynscale verify``: simulate a scaled trajectory and check its limits on a dense grid."""

from __future__ import annotations

import argparse
from typing import Any

from ..errors import InputError
from .common import (
    EXIT_LIMIT,
    EXIT_OK,
    PAPER_CASES,
    drawing,
    emit,
    emit_json,
    flag_names,
    lam_or_end,
    load_job,
    plots_folder,
    positions_broken,
    start_up,
)

__all__ = ["FLAGS", "add_parser", "run"]

#: The flags of verify, by the argument of :func:`dynscale.verify` (and of
#: :func:`~dynscale.corners.verify_corners`) that an error names.
FLAGS = {
    "lam": "--lam",
    "model": "--model",
    "samples": "--samples",
    "rtol": "--rtol",
    "ode_tolerance": "--ode-tolerance",
    "tracking_tolerance": "--tracking-tolerance",
    "mode": "--mode",
    "method": "--method",
    "interior": "--interior",
}
#: Those of the certified end (``--lam max|min``): its rtol is the job's, no flag's.
CERTIFIED_FLAGS = {"model": "--model"}


def problem(args: argparse.Namespace) -> tuple[str, Any, Any, Any, float, Any, tuple, str]:
    """(label, robot, trajectory, limits, rtol of certified scaling, parameter box or None,
    the springs' datasheet fits, where the trajectory leaves the job's position limits or
    "") of a verify run: a job file (read once) or a paper case."""
    if args.job is not None and args.case is not None:
        raise InputError("verify: expected a JOB file or --case, got both")
    if args.job is not None:
        job = load_job(args.job)
        return (
            job.name,
            job.robot,
            job.trajectory,
            job.limits,
            job.rtol,
            job.uncertainty,
            job.datasheet,
            job.leaves_positions(),
        )
    if args.case is None:
        raise InputError("verify: expected a JOB file or --case I|II|III, got neither")
    from ..paper import paper_case

    case = paper_case(args.case)
    return f"case_{case.name}", case.robot, case.trajectory, case.limits, 1e-6, None, (), ""


def certified_end(
    args: argparse.Namespace, robot, trajectory, limits, rtol: float, box=None
) -> float:
    """The exact upper (max) or lower (min) end of the certified feasible set (the robust
    one over the job's parameter box ``box``)."""
    from ..certify import scale_certified

    with flag_names(CERTIFIED_FLAGS):
        result = scale_certified(
            robot, trajectory, limits, model=args.model, rtol=rtol, uncertainty=box
        )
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


def _options(args: argparse.Namespace) -> dict[str, Any]:
    """The keyword arguments of :func:`dynscale.verify` the options give."""
    return {
        "model": args.model,
        "samples": args.samples,
        "rtol": args.rtol,
        "ode_tolerance": args.ode_tolerance,
        "tracking_tolerance": args.tracking_tolerance,
        "mode": args.mode,
        "method": args.method,
    }


def corners(args: argparse.Namespace, label: str, robot, trajectory, limits, box) -> int:
    """``--corners``: verify every vertex model of the job's box and random interior points."""
    from ..corners import verify_corners

    if box is None:
        raise InputError("--corners: expected a job file with an [uncertainty] table, got none")
    options = {**_options(args), "progress": False if args.quiet else None}
    with flag_names(FLAGS):
        result = verify_corners(
            robot, trajectory, limits, args.lam, box, interior=args.interior, **options
        )
    if args.json:
        emit_json({"problem": label, **result.to_dict()})
    else:
        emit(f"{label}: {result}")
    return EXIT_OK if result.ok else EXIT_LIMIT


def run(args: argparse.Namespace) -> int:
    """Simulate, check, print the verdict; exit 1 when a limit is broken or tracking fails."""
    with start_up():
        from ..verification import verify

        label, robot, trajectory, limits, rtol, box, datasheet, outside = problem(args)
    plots_folder(args.plots)
    if outside:  # at every λ: the simulation would check the other limits only
        return positions_broken(args, label, outside)
    if isinstance(args.lam, str):
        args.lam = certified_end(args, robot, trajectory, limits, rtol, box)
    if args.corners:
        if args.plots:
            raise InputError("--corners: expected no --plots (figures are of one model), got both")
        return corners(args, label, robot, trajectory, limits, box)
    progress = False if args.quiet else None
    with flag_names(FLAGS):
        result = verify(robot, trajectory, limits, args.lam, **_options(args), progress=progress)
    from ..io.drives import drive_json

    out = {"problem": label, **result.to_dict(), "drive": drive_json(robot, datasheet)}
    if args.plots:
        # Written before the verdict is printed: a folder that cannot be written is an
        # output error (exit 3), never "OK" followed by a failure status.
        with drawing():
            from ..plots import verification_figures

            files = verification_figures(
                result,
                args.plots,
                stem=f"verify_{label}_{args.model}",
                joint_names=robot.joint_names,
            )
        out["plots"] = [str(f) for f in files]
    if args.json:
        emit_json(out)
    else:
        emit(f"{label}: {result}")
        if args.plots:
            emit("wrote " + ", ".join(out["plots"]))
    return EXIT_OK if result.ok else EXIT_LIMIT


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add ``verify`` to the subcommands."""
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
        help="scaling factor λ > 0, or max/min: the exact end of the certified feasible set "
        "(the robust one for a job with an [uncertainty] table)",
    )
    verify.add_argument("--model", default="elastic", choices=["elastic", "rigid"])
    verify.add_argument(
        "--mode",
        default="auto",
        choices=["auto", "open", "closed"],
        help="simulate open loop, closed loop (motor-side PD around the feed-forward), or "
        "auto: closed under gravity or when open loop diverges (default)",
    )
    # dynscale.simulation.METHODS, not imported here: the CLI starts without scipy.integrate
    verify.add_argument(
        "--method",
        default="auto",
        choices=["auto", "LSODA", "DOP853", "Radau"],
        help="integrator: auto is LSODA (stiff, Pinocchio's Jacobian) unless the plant "
        "amplifies errors over the motion (open loop under gravity), then DOP853 (default)",
    )
    verify.add_argument(
        "--quiet", action="store_true", help="no progress on stderr (else after 2 s)"
    )
    verify.add_argument(
        "--samples", type=int, default=20001, help="grid points on [0, T] (default 20001)"
    )
    verify.add_argument(
        "--rtol", type=float, default=1e-6, help="relative tolerance on the limits (default 1e-6)"
    )
    verify.add_argument(
        "--ode-tolerance",
        type=float,
        default=1e-12,
        help="rtol and atol of the integrator (default 1e-12; --rtol is the limits')",
    )
    verify.add_argument(
        "--tracking-tolerance",
        type=float,
        default=1e-6,
        help="largest link tracking error accepted, rad (default 1e-6)",
    )
    verify.add_argument(
        "--corners",
        action="store_true",
        help="verify every vertex model of the job's [uncertainty] box and random interior "
        "points, and report the worst ratio per limit",
    )
    verify.add_argument(
        "--interior",
        type=int,
        default=4,
        help="random interior points of the box with --corners (default 4)",
    )
    verify.add_argument("--json", action="store_true", help="print JSON only")
    verify.add_argument("--plots", metavar="DIR", help="write PNG figures to DIR")
    verify.set_defaults(run=run)
