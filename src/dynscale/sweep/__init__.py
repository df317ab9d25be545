"""Sweeps: many scaling jobs at once (design parameters or a motion library), on Dask.

A sweep file (TOML, read by :func:`dynscale.jobs.load_sweep`) holds a base job and what
varies; every task is one job (:func:`dynscale.jobs.iter_tasks`). This package runs them:
the results are a table with one row per task and model, written as a Parquet dataset.
Without a scheduler address the tasks run on a local cluster of worker processes (one per
core); ``workers=0`` runs them in this process.

Dask, distributed, pyarrow and pandas are the ``sweep`` extra (``pip install
'dynscale[sweep]'``); they are imported only here.

Examples
--------
>>> from dynscale.jobs import sweep_from_dict
>>> from dynscale.sweep import run_sweep
>>> sweep = sweep_from_dict({
...     "base": {
...         "robot": {"model": "planar_2r", "gravity": False},
...         "elasticity": {"stiffness": 100.0, "rotor_inertia": 0.05},
...         "trajectory": {"type": "rest_to_rest", "units": "deg",
...                        "q0": [-90, 0], "qf": [30, 60], "duration": 1.0},
...         "limits": {"torque": [90, 30]},
...     },
...     "samples": 51,
...     "vary": {"elasticity.stiffness": [100.0, 1000.0]},
... })
>>> table = run_sweep(sweep, workers=0)
>>> print(table[["elasticity.stiffness", "model", "lambda_max"]].round(3).to_string(index=False))
 elasticity.stiffness   model  lambda_max
                100.0 elastic       2.537
                100.0   rigid       2.330
               1000.0 elastic       2.346
               1000.0   rigid       2.330
"""

from __future__ import annotations

import contextlib
import tempfile
from pathlib import Path
from typing import Any

from ..jobs.sweepfile import Sweep, load_sweep
from ._cluster import local_cluster
from ._jobs import build_job
from ._run import TIMEOUT, RunSummary, execute
from ._table import read_table
from ._work import run_batch

__all__ = [
    "RunSummary",
    "build_job",
    "execute",
    "local_cluster",
    "read_results",
    "run_batch",
    "run_sweep",
]


def read_results(out: str | Path) -> Any:
    """The table of a sweep's output folder as a pandas DataFrame (task order, then model)."""
    return read_table(out)


def run_sweep(
    sweep: Sweep | str | Path,
    *,
    out: str | Path | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    resume: bool = False,
    progress: bool = False,
    timeout: float = TIMEOUT,
) -> Any:
    """Run a sweep and return its table as a pandas DataFrame.

    Parameters
    ----------
    sweep : Sweep, or str or Path of a sweep file
    out : str or Path, optional
        Folder of the Parquet dataset; without it the table is written to a temporary
        folder and only returned.
    scheduler, workers, resume, progress, timeout
        As for :func:`execute`.

    Returns
    -------
    pandas.DataFrame
        One row per task and model; see ``docs/sweeps.md`` for the columns.
    """
    if not isinstance(sweep, Sweep):
        sweep = load_sweep(sweep)
    with contextlib.ExitStack() as stack:
        if out is None:
            out = stack.enter_context(tempfile.TemporaryDirectory(prefix="dynscale-sweep-"))
            resume = False
        execute(
            sweep,
            out,
            scheduler=scheduler,
            workers=workers,
            resume=resume,
            progress=progress,
            timeout=timeout,
        )
        return read_table(out)
