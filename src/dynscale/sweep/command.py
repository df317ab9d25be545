"""``dynscale sweep``: the command line of sweeps (registered by :mod:`dynscale.cli`)."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

__all__ = ["run"]


def _json_value(x: object) -> object:
    if isinstance(x, float) and math.isnan(x):
        return None
    if isinstance(x, float) and math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if hasattr(x, "tolist"):
        return x.tolist()
    return x


def run(args: argparse.Namespace) -> int:
    """Run ``dynscale sweep``; the exit status (errors raise, see :mod:`dynscale.cli`)."""
    from .._files import atomic_path, output_error
    from ..cli.common import emit
    from ..errors import OutputError
    from . import execute, load_sweep, read_results

    sweep = load_sweep(args.sweep)
    path = Path(args.sweep)
    out = Path(args.out) if args.out else path.with_name(f"{path.stem}_results")
    try:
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
    if summary.lost:
        return 3  # the cluster's failure: --resume runs the lost tasks
    return 1 if (table["status"] == "error").any() else 0
