"""``dynscale sweep``: run a sweep of jobs on Dask (arguments here, so ``--help`` stays light)."""

from __future__ import annotations

import argparse

from .common import count_at_least, positive, start_up

__all__ = ["add_parser", "run"]


def run(args: argparse.Namespace) -> int:
    """Run the sweep (Dask, pandas and pyarrow load only for this command)."""
    with start_up():
        from ..sweep.command import run as run_sweep
    return run_sweep(args)


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add ``sweep`` to the subcommands."""
    cmd = sub.add_parser(
        "sweep",
        help="run a sweep of jobs (design parameters or a motion library) on Dask",
        description="Run every task of a sweep file (see docs/sweeps.md) on a local Dask "
        "cluster, or on a running one with --scheduler, and write one row per task and "
        "model to a Parquet dataset. Exit status 0 when every task ran (an empty feasible "
        "set is a result), 1 when a task failed (its row holds the error), 2 for bad input "
        "(or an --out folder in use, a scheduler without workers), 3 when the results cannot "
        "be written, the scheduler cannot be reached or the cluster lost tasks (--resume "
        "runs them).",
    )
    cmd.add_argument("sweep", metavar="SWEEP", help="sweep file (.toml)")
    cmd.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="address of a running Dask "
        "scheduler, e.g. tcp://10.0.0.1:8786 (default: a local cluster)",
    )
    cmd.add_argument(
        "--timeout",
        type=lambda text: positive(text, "seconds > 0"),
        default=20.0,
        metavar="SECONDS",
        help="seconds to wait for the --scheduler to answer (exit 3), then for its first "
        "worker (exit 2, no workers) (default 20)",
    )
    cmd.add_argument(
        "--workers",
        type=count_at_least(0),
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
    cmd.set_defaults(run=run)
