"""The work of one task, run on a worker: build its job, scale it, make its rows."""

from __future__ import annotations

import math
import time
from typing import Any

from ..jobs.sweepfile import Sweep
from ..jobs.tasks import Task
from ..scaling import LimitingEnd, ScalingResult
from ._jobs import build_job, optimized_time, scaling_results
from ._table import rows_table

__all__ = ["batch_table", "error_rows", "run_batch", "run_task"]


def _end(res: ScalingResult, lam: float, which: str) -> LimitingEnd | None:
    for end in res.ends:
        if end.end == which and math.isclose(end.lam, lam, rel_tol=1e-12, abs_tol=0.0):
            return end
    return None


def _end_columns(prefix: str, end: LimitingEnd | None, names: tuple[str, ...]) -> dict:
    if end is None:
        return {f"{prefix}_kind": None, f"{prefix}_joint": None, f"{prefix}_time": None}
    return {
        f"{prefix}_kind": end.kind,
        f"{prefix}_joint": names[end.joint],
        f"{prefix}_time": float(end.time),
    }


def _head(task: Task, model: str) -> dict[str, Any]:
    row: dict[str, Any] = {"index": task.index, "task": task.id, "model": model}
    row.update(task.params)
    row.update({f"{k}:factor": v for k, v in task.factors.items()})
    return row


def error_rows(task: Task, models: tuple[str, ...], message: str, seconds: float) -> list[dict]:
    share = seconds / max(1, len(models))
    return [
        {**_head(task, m), "status": "error", "message": message, "run_time": share} for m in models
    ]


def run_task(sweep: Sweep, task: Task) -> list[dict[str, Any]]:
    """The rows of one task, one per model; a failure is a row of status "error"."""
    start = time.perf_counter()
    try:
        job = build_job(sweep.task_table(task.params), sweep.base_dir, f"task {task.index}")
        build = time.perf_counter() - start
        results = scaling_results(job)
    except Exception as e:  # any failure of a task is its row, and the sweep goes on
        return error_rows(
            task, sweep.models, f"{type(e).__name__}: {e}", time.perf_counter() - start
        )
    names = job.robot.joint_names
    rows = []
    for model, (res, seconds) in results.items():
        row = _head(task, model)
        row.update(
            status="ok" if res.success else "empty",
            message=res.message,
            lambda_max=float(res.lambda_max),
            lambda_min=float(res.lambda_min),
            fastest_time=float(res.fastest_time),
            slowest_time=float(res.slowest_time),
            certified=bool(res.certified),
        )
        row.update(_end_columns("max", _end(res, res.lambda_max, "upper"), names))
        row.update(_end_columns("min", _end(res, res.lambda_min, "lower"), names))
        if sweep.optimize:
            t0 = time.perf_counter()
            try:
                t_opt, cert, _ = optimized_time(job, model)
                row.update(optimized_time=t_opt, optimized_certified=cert)
            except Exception as e:  # the scaling stands; the row says the optimizer failed
                row.update(status="error", message=f"optimize: {type(e).__name__}: {e}")
            seconds += time.perf_counter() - t0
        row["run_time"] = seconds + build / len(results)
        rows.append(row)
    return rows


def run_batch(sweep: Sweep, tasks: list[Task]) -> list[dict[str, Any]]:
    """The rows of a batch of tasks (the unit of work sent to a Dask worker)."""
    rows: list[dict[str, Any]] = []
    for task in tasks:
        rows.extend(run_task(sweep, task))
    return rows


def batch_table(sweep: Sweep, tasks: list[Task]) -> Any:
    """The rows of a batch as a pyarrow Table of the sweep's schema (compact to send back)."""
    return rows_table(sweep, run_batch(sweep, tasks))
