"""What the sweep needs from the rest of dynscale, in one place.

Jobs (:mod:`dynscale.jobs`), the optimizer (:func:`dynscale.optimize_timing`) and
the robot loaders are reached only through this module, so that a move of any of them is one
edit here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

from ..jobs.job import Job, job_from_dict
from ..scaling import ScalingResult

__all__ = ["build_job", "optimized_time", "scaling_results"]

#: Seconds per model the optimizer may refine (as ``dynscale optimize JOB``).
OPTIMIZE_SECONDS = 50.0


def build_job(table: Mapping[str, Any], base: Path, name: str) -> Job:
    """The job of one task (:func:`dynscale.jobs.job_from_dict`; robot models are loaded once
    per process, see :mod:`dynscale.robots`)."""
    return job_from_dict(table, base=base, name=name)


def optimized_time(job: Job, model: str) -> tuple[float, bool, str]:
    """Non-uniform time-optimal T of the job's path for one model: (T, certified, message).

    The one call of the optimizer in the sweep (its options may change; adapt here), with
    the time limit ``dynscale optimize`` gives a job. T is ``inf`` when no timing was found.
    As ``dynscale optimize`` does, robust over the job's [uncertainty] box, and infeasible
    when the path leaves its position limits (any timing visits the same positions).
    """
    from .. import optimize_timing

    outside = job.leaves_positions()
    if outside:
        return float("inf"), False, outside
    res = optimize_timing(
        job.robot,
        job.trajectory,
        job.limits,
        model=model,
        time_limit=OPTIMIZE_SECONDS,
        uncertainty=job.uncertainty,
    )
    t = float(res.T) if res.success else float("inf")
    return t, bool(res.certified), str(res.message)


def scaling_results(job: Job) -> dict[str, tuple[ScalingResult, float]]:
    """Each model's ScalingResult and its run time, s."""
    import time

    out = {}
    for model in job.models:
        start = time.perf_counter()
        # cheap: a Job checks its limits (and uncertainty box) once per robot
        res = replace(job, models=(model,)).run()[model]
        out[model] = (res, time.perf_counter() - start)
    return out
