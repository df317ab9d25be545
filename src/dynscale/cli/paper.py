"""``dynscale paper``: Section 5 of De Luca and Farina (2002)."""

from __future__ import annotations

import argparse
from pathlib import Path

from .common import (
    EXIT_OK,
    PAPER_CASES,
    drawing,
    emit,
    emit_json,
    plots_folder,
    samples_count,
    scaling_json,
    start_up,
)

__all__ = ["add_parser", "run"]


def run(args: argparse.Namespace) -> int:
    """Scale the paper cases for both models; print text or JSON, optionally write figures."""
    with start_up():
        from .. import report
        from ..paper import paper_case
        from ..scaling import scale

    plots_folder(args.plots)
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
        out["cases"][name] = scaling_json(results, case.robot)
        texts.append(report.paper_case_text(case, results))
        if args.plots:
            with drawing():
                from ..plots import paper_figures

                files = paper_figures(case, results, Path(args.plots))
            texts.append(f"case {name}: wrote " + ", ".join(str(f) for f in files))
    if args.json:
        emit_json(out)
    else:
        for text in texts:
            emit(text)
            emit()
    return EXIT_OK


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add ``paper`` to the subcommands."""
    paper = sub.add_parser("paper", help="run Section 5 of De Luca and Farina (2002)")
    paper.add_argument("--case", default="all", choices=[*PAPER_CASES, "all"])
    paper.add_argument(
        "--samples", type=samples_count, default=51, help="samples on [0, T] (default 51)"
    )
    paper.add_argument("--json", action="store_true", help="print JSON only")
    paper.add_argument("--plots", metavar="DIR", help="write PNG figures to DIR")
    paper.set_defaults(run=run)
