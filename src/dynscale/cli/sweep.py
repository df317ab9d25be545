"""``dynscale sweep``: run a sweep of jobs on Dask (arguments here, so ``--help`` stays light)."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from .common import count_at_least, drawing, emit, flag_names, positive, start_up

__all__ = ["add_parser", "run"]

#: The flags of the arguments of :func:`dynscale.sweep.execute` that an error can name.
FLAGS = {name: f"--{name}" for name in ("scheduler", "workers", "out", "timeout")}


def _json_value(x: object) -> object:
    if isinstance(x, float) and math.isnan(x):
        return None
    if isinstance(x, float) and math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if hasattr(x, "tolist"):
        return x.tolist()
    return x


def run(args: argparse.Namespace) -> int:
    """Run ``dynscale sweep``; the exit status (errors raise, see :mod:`dynscale.cli`).

    Dask, pandas and pyarrow load only for this command.
    """
    with start_up():
        from .. import sweep  # noqa: F401  (loads Dask, pandas and pyarrow)
    return _run(args)


def _run(args: argparse.Namespace) -> int:
    import numpy as np

    from .._files import atomic_path, output_error
    from ..errors import OutputError
    from ..jobs import load_sweep
    from ..sweep import execute, read_results

    sweep = load_sweep(args.sweep)
    path = Path(args.sweep)
    out = Path(args.out) if args.out else path.with_name(f"{path.stem}_results")
    try:
        with flag_names(FLAGS):
            summary = execute(
                sweep,
                out,
                scheduler=args.scheduler,
                workers=args.workers,
                resume=args.resume,
                progress=not args.quiet,
                timeout=args.timeout,
            )
    except OutputError:
        raise
    except OSError as e:  # the output folder cannot be written
        raise output_error(out, e) from e
    except KeyboardInterrupt:
        print(
            f"dynscale: interrupted; finished tasks are kept in {out}, run again with "
            "--resume for the rest",
            file=sys.stderr,
        )
        return 130
    table = read_results(out)
    files: list[Path] = []
    if args.csv:
        text = table.map(lambda x: json.dumps(x.tolist()) if isinstance(x, np.ndarray) else x)
        with atomic_path(args.csv) as tmp:
            text.to_csv(tmp, index=False)
    if args.plots:
        from ..plots.sweep import sweep_figures

        try:
            with drawing():
                files = sweep_figures(table, sweep, Path(args.plots))
        except OutputError:
            raise
        except OSError as e:
            raise output_error(args.plots, e) from e
    if args.json:
        records = [{k: _json_value(v) for k, v in r.items()} for r in table.to_dict("records")]
        emit(json.dumps({"sweep": sweep.name, "out": str(out), "rows": records}, indent=1))
    else:
        emit(f"{sweep.name}: {summary.message}; {len(table)} rows in {out}")
        for f in files:
            emit(f"wrote {f}")
    if summary.lost:  # the cluster's failure
        print("dynscale: run again with --resume for the lost tasks", file=sys.stderr)
        return 3
    return 1 if (table["status"] == "error").any() else 0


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
