"""What the sweep needs from the rest of dynscale, in one place.

Job files (:mod:`dynscale.jobfile`), the optimizer (:func:`dynscale.optimize_timing`) and
the robot loaders are reached only through this module, so that a move of any of them is one
edit here.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..jobfile import Job, JobFileError, job_from_dict
from ..scaling import ScalingResult

__all__ = ["Job", "JobFileError", "build_job", "install_model_cache", "optimized_time"]

_INSTALLED = False
#: Seconds per model the optimizer may refine (as ``dynscale optimize JOB``).
OPTIMIZE_SECONDS = 50.0


def install_model_cache() -> None:
    """Load each robot model once per process.

    Job files load their robot with ``example_robot_data.load`` or
    ``pinocchio.buildModelFromUrdf`` (about a second for the Panda), and a sweep builds one
    job per task. Both loaders are wrapped once per process with a cache keyed by their
    arguments (and, for a URDF, the file's size and modification time); the models they
    return are not modified by dynscale (locking joints and removing armature make copies).
    """
    global _INSTALLED
    if _INSTALLED:
        return
    _INSTALLED = True
    import pinocchio as pin

    build = pin.buildModelFromUrdf

    @functools.lru_cache(maxsize=32)
    def _urdf(path: str, _stamp: tuple[int, int]) -> Any:
        return build(path)

    def cached_urdf(*args: Any, **kwargs: Any) -> Any:
        if len(args) == 1 and not kwargs and isinstance(args[0], str):
            st = os.stat(args[0])
            return _urdf(args[0], (st.st_size, st.st_mtime_ns))
        return build(*args, **kwargs)

    pin.buildModelFromUrdf = cached_urdf
    try:
        import example_robot_data as erd
    except ImportError:
        return
    erd.load = functools.lru_cache(maxsize=32)(erd.load)


def build_job(table: Mapping[str, Any], base: Path, name: str) -> Job:
    """The job of one task: :func:`dynscale.jobfile.job_from_dict` with cached models."""
    install_model_cache()
    return job_from_dict(table, base=base, name=name)


def optimized_time(job: Job, model: str) -> tuple[float, bool, str]:
    """Non-uniform time-optimal T of the job's path for one model: (T, certified, message).

    The one call of the optimizer in the sweep (its options may change; adapt here), with
    the time limit ``dynscale optimize`` gives a job. T is ``inf`` when no timing was found.
    """
    from .. import optimize_timing

    res = optimize_timing(
        job.robot, job.trajectory, job.limits, model=model, time_limit=OPTIMIZE_SECONDS
    )
    t = float(res.T) if res.success else float("inf")
    return t, bool(res.certified), str(res.message)


def scaling_results(job: Job) -> dict[str, tuple[ScalingResult, float]]:
    """Each model's ScalingResult and its run time, s."""
    import time
    from dataclasses import replace

    out = {}
    for model in job.models:
        start = time.perf_counter()
        res = replace(job, models=(model,)).run()[model]
        out[model] = (res, time.perf_counter() - start)
    return out
