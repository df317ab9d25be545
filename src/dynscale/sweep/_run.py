"""Running a sweep: in-process, on a local Dask cluster, or on any cluster by address."""

from __future__ import annotations

import itertools
import logging
import math
import os
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from .._progress import Throttle
from ._spec import Sweep, SweepError
from ._table import ResultWriter, done_tasks, failed_tasks, rows_table
from ._tasks import Task, iter_tasks
from ._work import batch_table, error_rows

__all__ = ["Progress", "RunSummary", "execute"]

#: Largest batch of tasks sent to a worker at once.
MAX_BATCH = 256
#: Batches per worker the client keeps in flight.
WINDOW_PER_WORKER = 4


@dataclass(frozen=True)
class RunSummary:
    """What one run of a sweep did.

    Attributes
    ----------
    total : int
        Tasks of the sweep.
    skipped : int
        Tasks already in the output folder (``resume``), not run again.
    done : int
        Tasks run now (including failed ones).
    failed : int
        Tasks run now whose rows have status "error".
    seconds : float
        Wall time of the run, s (after the cluster started).
    workers : int
        Dask workers (0: in-process).
    out : Path
    success : bool
        No task run now failed (property).
    message : str
        What the run did, in one sentence (property).
    """

    total: int
    skipped: int
    done: int
    failed: int
    seconds: float
    workers: int
    out: Path

    @property
    def success(self) -> bool:
        """Every task run now ran (an empty feasible set is a result, not a failure)."""
        return self.failed == 0

    @property
    def message(self) -> str:
        """``N tasks, D run now (F failed), S kept from before``."""
        return (
            f"{self.total} tasks, {self.done} run now ({self.failed} failed), "
            f"{self.skipped} kept from before"
        )


class Progress:
    """A progress line on stderr: done, failed, remaining and the rate.

    On a terminal the line is redrawn in place; otherwise a line is printed every
    ``every`` seconds and at the end.
    """

    def __init__(
        self, total: int, *, stream: TextIO | None = None, enabled: bool = True, every: float = 5.0
    ):
        self.total = total
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.gate = Throttle(every=0.2 if self.tty else every, clock=time.monotonic)
        self.start = self.gate.start
        self.done = 0
        self.failed = 0

    def update(self, done: int, failed: int, *, final: bool = False) -> None:
        self.done += done
        self.failed += failed
        now = time.monotonic()
        if not self.enabled or not self.gate.due(now, force=final):
            return
        rate = self.done / max(now - self.start, 1e-9)
        left = self.total - self.done
        eta = f", {left / rate:.0f} s left" if rate > 0 and left else ""
        line = (
            f"sweep: {self.done}/{self.total} done, {self.failed} failed, {left} remaining, "
            f"{rate:.1f} tasks/s{eta}"
        )
        end = "\n" if final or not self.tty else ""
        self.stream.write(("\r" if self.tty else "") + line + ("\x1b[K" if self.tty else "") + end)
        self.stream.flush()


def _batches(tasks: Iterator[Task], size: int) -> Iterator[list[Task]]:
    while batch := list(itertools.islice(tasks, size)):
        yield batch


def batch_size(tasks: int, workers: int) -> int:
    """Tasks per batch: about 16 batches per worker, at most :data:`MAX_BATCH`."""
    return max(1, min(MAX_BATCH, math.ceil(tasks / (16 * max(1, workers)))))


def _local_workers(workers: int | None) -> int:
    if workers is not None:
        return workers
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def execute(
    sweep: Sweep,
    out: str | Path,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    resume: bool = False,
    progress: bool = True,
    batch: int | None = None,
    flush_seconds: float = 2.0,
) -> RunSummary:
    """Run the sweep's missing tasks and write their rows to ``out``.

    Parameters
    ----------
    sweep : Sweep
    out : str or Path
        Folder of the Parquet dataset (created).
    scheduler : str, optional
        Address of a running Dask scheduler, e.g. ``tcp://10.0.0.1:8786``. Without it, a
        local cluster of ``workers`` processes is started (one per core by default).
    workers : int, optional
        Local worker processes; 0 runs in this process (no Dask).
    resume : bool
        Keep the rows already in ``out`` and run only the tasks without rows. Without it,
        ``out`` must hold no results.
    progress : bool
        A progress line on stderr.
    batch : int, optional
        Tasks per batch (default: :func:`batch_size`).
    flush_seconds : float
        Rows are written to a new part at least this often while results arrive, s.
    """
    out = Path(out)
    if workers is not None and workers < 0:
        raise SweepError(f"--workers: expected an integer >= 0, got {workers}", field="workers")
    if scheduler is not None and workers is not None:
        raise SweepError(
            "--workers: expected no --workers with --scheduler (the cluster has its own workers)",
            field="workers",
        )
    writer = ResultWriter(out, sweep, resume=resume, flush_seconds=flush_seconds)
    done = done_tasks(out) if resume else set()
    tasks = (t for t in iter_tasks(sweep) if t.id not in done)
    skipped = len(done)
    todo = max(0, sweep.size - skipped)
    bar = Progress(todo, enabled=progress)
    if scheduler is None and _local_workers(workers) == 0:
        start = time.monotonic()
        try:
            for chunk in _batches(tasks, batch or 1):
                rows = batch_table(sweep, chunk)
                writer.add(rows)
                bar.update(len(chunk), failed_tasks(rows))
        finally:
            writer.flush()
            bar.update(0, 0, final=True)
        return RunSummary(
            sweep.size, skipped, bar.done, bar.failed, time.monotonic() - start, 0, out
        )
    return _distributed(sweep, tasks, writer, bar, scheduler, workers, batch, skipped)


def _client(scheduler: str | None, workers: int | None) -> tuple[Any, Any]:
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as e:
            raise SweepError(
                f"--scheduler: expected a reachable Dask scheduler, got {scheduler!r} ({e})",
                field="scheduler",
            ) from e
        client.wait_for_workers(1, timeout=120)
        return client, None
    cluster = LocalCluster(
        n_workers=_local_workers(workers),
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        silence_logs=logging.ERROR,
    )
    return Client(cluster), cluster


def _distributed(
    sweep: Sweep,
    tasks: Iterator[Task],
    writer: ResultWriter,
    bar: Progress,
    scheduler: str | None,
    workers: int | None,
    batch: int | None,
    skipped: int,
) -> RunSummary:
    from distributed import as_completed

    client, cluster = _client(scheduler, workers)
    try:
        nworkers = max(1, len(client.scheduler_info(n_workers=-1)["workers"]))
        size = batch or batch_size(bar.total, nworkers)
        batches = _batches(tasks, size)
        pending: dict[Any, list[Task]] = {}
        queue = as_completed()
        start = time.monotonic()

        def submit() -> bool:
            chunk = next(batches, None)
            if chunk is None:
                return False
            fut = client.submit(batch_table, sweep, chunk, pure=False)
            pending[fut] = chunk
            queue.add(fut)
            return True

        for _ in range(WINDOW_PER_WORKER * nworkers):
            if not submit():
                break
        try:
            for fut in queue:
                chunk = pending.pop(fut)
                try:
                    rows = fut.result()
                except Exception as e:  # e.g. KilledWorker: the batch kept killing workers
                    message = f"{type(e).__name__}: {e}"
                    rows = rows_table(
                        sweep, [r for t in chunk for r in error_rows(t, sweep.models, message, 0.0)]
                    )
                fut.release()
                writer.add(rows)
                bar.update(len(chunk), failed_tasks(rows))
                submit()
        finally:
            writer.flush()
            bar.update(0, 0, final=True)
            for fut in pending:
                fut.cancel()
        return RunSummary(
            bar.total + skipped,
            skipped,
            bar.done,
            bar.failed,
            time.monotonic() - start,
            nworkers,
            writer.out,
        )
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
