"""Jobs: a job file and a sweep file as dynscale objects, and running a job.

This layer sits between :mod:`dynscale.io` (which only reads and writes: the tables of a
job file, trajectory files, exported motions) and the presentation layers (the sweep's Dask
runner, figures, reports, the command line).

- :mod:`~dynscale.jobs.job`: :func:`load_job` reads a TOML job file into a :class:`Job`,
  :func:`run_job` solves it into a :class:`JobResult`;
- :mod:`~dynscale.jobs.sweepfile`: :func:`load_sweep` reads a sweep file (a base job and
  what varies) into a :class:`Sweep`;
- :mod:`~dynscale.jobs.tasks`: :func:`iter_tasks` expands a sweep into its tasks
  (:class:`Task`), one job each.

None of them needs the ``sweep`` extra (Dask, pandas, pyarrow): :mod:`dynscale.sweep` runs
the tasks.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_namespace

# Public name -> the module that defines it, loaded on first use (PEP 562).
_EXPORTS: dict[str, str] = {
    "Axis": "sweepfile",
    "BlendSensitivity": "job",
    "Job": "job",
    "JobResult": "job",
    "Sweep": "sweepfile",
    "SweepError": "sweepfile",
    "Task": "tasks",
    "iter_tasks": "tasks",
    "job_from_dict": "job",
    "load_job": "job",
    "load_sweep": "sweepfile",
    "run_job": "job",
    "sweep_from_dict": "sweepfile",
}

__all__ = [
    "Axis",
    "BlendSensitivity",
    "Job",
    "JobResult",
    "Sweep",
    "SweepError",
    "Task",
    "iter_tasks",
    "job_from_dict",
    "load_job",
    "load_sweep",
    "run_job",
    "sweep_from_dict",
]

__getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS, __all__)

if TYPE_CHECKING:  # the names for type checkers and IDEs
    from .job import BlendSensitivity, Job, JobResult, job_from_dict, load_job, run_job
    from .sweepfile import Axis, Sweep, SweepError, load_sweep, sweep_from_dict
    from .tasks import Task, iter_tasks
