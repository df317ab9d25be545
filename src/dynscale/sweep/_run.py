"""Running a sweep: in-process, on a local Dask cluster, or on any cluster by address."""

from __future__ import annotations

import asyncio
import concurrent.futures
import contextlib
import itertools
import logging
import math
import sys
import time
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from .._checks import is_int, is_real
from .._progress import Throttle
from ..errors import OutputError
from ..jobs.sweepfile import Sweep, SweepError
from ..jobs.tasks import Task, iter_tasks
from ._cluster import cpus, local_cluster
from ._folder import kept_tasks, locked
from ._table import ResultWriter, failed_tasks, rows_table
from ._work import batch_table, run_batch

__all__ = ["ATTEMPTS", "TIMEOUT", "Progress", "RunSummary", "check_scheduler", "execute"]

#: Largest batch of tasks sent to a worker at once.
MAX_BATCH = 256
#: Each batch holds the tasks not yet sent divided by this many times the workers, so the
#: first batches are large and the last small (guided self-scheduling): every batch costs
#: Dask about 8 ms of CPU between the client, its scheduler and a worker (measured under
#: load, no-op tasks), and the small last ones keep the workers ending together. Not 1:
#: Dask hands a one-thread worker two tasks at once (worker-saturation 1.1), so one worker
#: would hold the first two halves of the work (simulated: 1.5× the ideal run time; 2:
#: within 2 %, where fixed batches of 13 were within 3 %).
GUIDE = 2
#: Smallest batch, as a fraction of the tasks per worker (the tail stops shrinking there).
MIN_BATCH_SHARE = 1 / 64
#: Batches per worker the client keeps in flight.
WINDOW_PER_WORKER = 4
#: Times a batch is sent before its tasks are given up as lost to the cluster (a worker
#: that died under it, a lost connection: Dask itself reruns a task on another worker up
#: to ``distributed.scheduler.allowed-failures`` times before it reports KilledWorker). A
#: failed batch is split in two for the next attempt, so a task that kills its workers
#: costs only itself.
ATTEMPTS = 4
#: Seconds to wait for a scheduler to answer, and then for its first worker.
TIMEOUT = 20.0

log = logging.getLogger("dynscale.sweep")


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
    lost : int
        Tasks the cluster failed to run :data:`ATTEMPTS` times (workers that died under
        them, lost connections): they have no rows, so ``resume`` runs them.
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
    lost: int = 0

    @property
    def success(self) -> bool:
        """Every task ran, none failed (an empty feasible set is a result, not a failure)."""
        return self.failed == 0 and self.lost == 0

    @property
    def message(self) -> str:
        """``N tasks, D run now (F failed), S kept from before`` (and the lost ones)."""
        text = (
            f"{self.total} tasks, {self.done} run now ({self.failed} failed), "
            f"{self.skipped} kept from before"
        )
        if self.lost:
            text += (
                f", {self.lost} lost to the cluster (workers died or connections were "
                "lost; resume the run to run them)"
            )
        return text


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


def _batches(tasks: Iterator[Task], size: Callable[[int], int], total: int) -> Iterator[list[Task]]:
    """The ``total`` tasks in batches of ``size(left)`` each (left: not yet taken)."""
    left = total
    while batch := list(itertools.islice(tasks, size(left))):
        left -= len(batch)
        yield batch


def batch_size(left: int, tasks: int, workers: int) -> int:
    """Tasks of the next batch with ``left`` of ``tasks`` not yet sent to ``workers``.

    ``left / (GUIDE × workers)``, at least ``tasks / workers × MIN_BATCH_SHARE`` and 1, at
    most :data:`MAX_BATCH`: for 400 tasks on 2 workers, 15 batches of 100, 75, 57, ... 4
    tasks, where a fixed size of 13 made 31.

    >>> [batch_size(left, 400, 2) for left in (400, 300, 8)]
    [100, 75, 4]
    """
    workers = max(1, workers)
    guided = math.ceil(left / (GUIDE * workers))
    least = math.ceil(tasks / workers * MIN_BATCH_SHARE)
    return max(1, min(MAX_BATCH, max(guided, least)))


def _local_workers(workers: int | None) -> int:
    return cpus() if workers is None else workers


def check_scheduler(address: object) -> str:
    """A Dask scheduler's address, checked for its form (not reached).

    Raises
    ------
    SweepError
        For an empty address, an unknown protocol (``foo://x``) or one without a host.
    """
    from distributed.comm import parse_address
    from distributed.comm.registry import get_backend

    expected = "the address of a Dask scheduler, e.g. tcp://10.0.0.1:8786"
    if not isinstance(address, str) or not address.strip():
        raise SweepError(f"scheduler: expected {expected}, got {address!r}", field="scheduler")
    try:
        scheme, location = parse_address(address)
        get_backend(scheme)
    except (ValueError, TypeError) as e:
        raise SweepError(
            f"scheduler: expected {expected}, got {address!r} ({e})", field="scheduler"
        ) from e
    if not location or location.startswith(":"):
        raise SweepError(
            f"scheduler: expected {expected}, got {address!r} (no host)", field="scheduler"
        )
    return address


def _check_run(
    scheduler: object, workers: object, timeout: object, batch: object, flush_seconds: object
) -> None:
    if workers is not None and not (is_int(workers) and workers >= 0):
        raise SweepError(f"workers: expected an integer >= 0, got {workers!r}", field="workers")
    if batch is not None and not (is_int(batch) and batch >= 1):
        raise SweepError(f"batch: expected an integer >= 1, got {batch!r}", field="batch")
    if not (is_real(flush_seconds) and 0 <= flush_seconds < math.inf):
        raise SweepError(
            f"flush_seconds: expected seconds >= 0, got {flush_seconds!r}", field="flush_seconds"
        )
    if scheduler is not None and workers is not None:
        raise SweepError(
            "workers: expected none with a scheduler (the cluster has its own workers)",
            field="workers",
        )
    if scheduler is not None:
        check_scheduler(scheduler)
    number = is_real(timeout)
    if not (number and math.isfinite(timeout) and timeout > 0):  # type: ignore[arg-type, operator]
        raise SweepError(f"timeout: expected seconds > 0, got {timeout!r}", field="timeout")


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
    timeout: float = TIMEOUT,
) -> RunSummary:
    """Run the sweep's missing tasks and write their rows to ``out``.

    Parameters
    ----------
    sweep : Sweep
    out : str or Path
        Folder of the Parquet dataset (created). It is locked while the sweep runs: a
        second run on the same folder is refused, with the pid of the first.
    scheduler : str, optional
        Address of a running Dask scheduler, e.g. ``tcp://10.0.0.1:8786``. Without it, a
        local cluster of ``workers`` processes is started (one per core by default).
    workers : int, optional
        Local worker processes; 0 runs in this process (no Dask).
    resume : bool
        Keep the rows already in ``out`` and run only the tasks without rows. Without it,
        ``out`` must hold no results; with it, they must be this sweep's.
    progress : bool
        A progress line on stderr.
    batch : int, optional
        Tasks per batch, >= 1 (default: sized from the tasks left, :func:`batch_size`).
    flush_seconds : float
        Rows are written to a new part at least this often while results arrive, s (>= 0).
    timeout : float
        Seconds to wait for the scheduler to answer, and then for its first worker.

    Raises
    ------
    SweepError
        Bad arguments, a folder that holds what it should not or is in use, a scheduler
        without workers (nothing is written then).
    OutputError
        An unreachable scheduler (nothing is written then), a result that cannot be
        written.
    """
    out = Path(out)
    _check_run(scheduler, workers, timeout, batch, flush_seconds)
    with locked(out):
        done = kept_tasks(out, sweep, resume=resume)
        tasks = (t for t in iter_tasks(sweep) if t.id not in done)
        bar = Progress(sweep.size - len(done), enabled=progress)
        if scheduler is None and _local_workers(workers) == 0:
            return _in_process(sweep, out, tasks, bar, batch, len(done), flush_seconds)
        with _dask_quiet(), _short_message_logs():
            client, cluster = _client(scheduler, workers, timeout)
            try:
                writer = ResultWriter(out, sweep, flush_seconds=flush_seconds)
                return _distributed(sweep, tasks, writer, bar, client, batch, len(done))
            finally:
                client.close()
                if cluster is not None:
                    cluster.close()


#: In one process, the rows of the tasks run within this many seconds (or
#: ``flush_seconds``, if less) make one table: a table per task cost a 400-task Panda sweep
#: 15 % over the plain loop of its tasks.
TABLE_SECONDS = 0.2


def _in_process(
    sweep: Sweep,
    out: Path,
    tasks: Iterator[Task],
    bar: Progress,
    batch: int | None,
    skipped: int,
    flush_seconds: float,
) -> RunSummary:
    writer = ResultWriter(out, sweep, flush_seconds=flush_seconds)
    start = time.monotonic()
    rows: list[dict[str, Any]] = []
    count, made = 0, start
    every = min(flush_seconds, TABLE_SECONDS)

    def add() -> None:
        nonlocal rows, count, made
        if rows:
            table, tasks_in = rows_table(sweep, rows), count
            rows, count, made = [], 0, time.monotonic()
            writer.add(table)
            bar.update(tasks_in, failed_tasks(table))

    try:
        for chunk in _batches(tasks, lambda _: batch or 1, bar.total):
            rows.extend(run_batch(sweep, chunk))
            count += len(chunk)
            if time.monotonic() - made >= every:
                add()
    finally:
        add()  # what ran before an interrupt is written too
        writer.flush()
        bar.update(0, 0, final=True)
    return RunSummary(sweep.size, skipped, bar.done, bar.failed, time.monotonic() - start, 0, out)


@contextlib.contextmanager
def _dask_quiet() -> Iterator[None]:
    """Dask's warnings (often many lines: version tables, graph sizes) as one line each in
    the ``dynscale.sweep`` log, not dumped on stderr."""

    def show(message: Any, category: Any, *args: Any, **kwargs: Any) -> None:
        first = str(message).strip().splitlines()[:1]
        log.warning("%s: %s", category.__name__, first[0] if first else "")

    with warnings.catch_warnings():
        warnings.showwarning = show
        yield


#: Messages each Dask connection keeps for debugging (Dask's default is 1000). A message
#: holds a whole batch of tasks, so the client's stream to the scheduler, and the local
#: scheduler's streams to its workers, kept up to 1000 batches alive: client memory grew
#: with the task count (+66 MB from 10^4 to 10^5 tasks).
MESSAGE_LOG = 8


@contextlib.contextmanager
def _short_message_logs() -> Iterator[None]:
    """Dask's connections, opened inside, keep only :data:`MESSAGE_LOG` recent messages."""
    import dask

    with dask.config.set({"distributed.admin.low-level-log-length": MESSAGE_LOG}):
        yield


def _client(scheduler: str | None, workers: int | None, timeout: float) -> tuple[Any, Any]:
    from distributed import Client

    if scheduler is None:
        cluster = local_cluster(_local_workers(workers))
        return Client(cluster, set_as_default=False), cluster
    try:
        _probe(scheduler, timeout)
        client = Client(scheduler, timeout=f"{timeout}s", set_as_default=False)
    except (OSError, TimeoutError) as e:
        reason = str(e).splitlines()[0] if str(e) else "no Dask handshake in time"
        raise OutputError(
            f"scheduler: cannot reach a Dask scheduler at {scheduler} within "
            f"{timeout:g} s ({reason})",
            field="scheduler",
        ) from e
    try:
        client.wait_for_workers(1, timeout=timeout)
    except TimeoutError:
        client.close()
        raise SweepError(
            f"scheduler: expected a scheduler with workers, got no workers at {scheduler} "
            f"within {timeout:g} s (start some: dask worker {scheduler})",
            field="scheduler",
        ) from None
    return client, None


def _probe(address: str, timeout: float) -> None:
    """Connect to ``address`` and read Dask's handshake within ``timeout`` s.

    ``distributed.Client`` waits for the handshake without a time limit, so a port that
    accepts connections but never speaks Dask would hang it. Raises OSError or
    TimeoutError. Other protocols than tcp (tls needs the cluster's security) are left to
    the client.
    """
    from distributed.comm import connect, parse_address

    if parse_address(address)[0] != "tcp":
        return

    async def handshake() -> None:
        comm = await asyncio.wait_for(connect(address, timeout=timeout), timeout)
        await comm.close()

    # in a thread of its own: the caller may be running an event loop (a notebook)
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        pool.submit(asyncio.run, handshake()).result()


def _halves(chunk: list[Task]) -> list[list[Task]]:
    mid = (len(chunk) + 1) // 2
    return [c for c in (chunk[:mid], chunk[mid:]) if c]


def _distributed(
    sweep: Sweep,
    tasks: Iterator[Task],
    writer: ResultWriter,
    bar: Progress,
    client: Any,
    batch: int | None,
    skipped: int,
) -> RunSummary:
    from distributed import as_completed

    nworkers = max(1, len(client.scheduler_info(n_workers=-1)["workers"]))
    total = bar.total
    size = (lambda _: batch) if batch else (lambda left: batch_size(left, total, nworkers))
    batches = _batches(tasks, size, total)
    light = sweep.for_workers()  # a few kB with each batch, however long the axes are
    pending: dict[Any, tuple[list[Task], int]] = {}
    queue = as_completed(loop=client.loop)  # (the client is not the default one)
    start = time.monotonic()

    def send(chunk: list[Task], attempt: int) -> None:
        try:
            fut = client.submit(batch_table, light, chunk, pure=False)
        except Exception as e:  # the client lost its scheduler for good: the tasks are lost
            log.info("batch of %d tasks not sent: %s", len(chunk), e)
            return
        pending[fut] = (chunk, attempt)
        queue.add(fut)

    def send_next() -> bool:
        chunk = next(batches, None)
        if chunk is not None:
            send(chunk, 1)
        return chunk is not None

    for _ in range(WINDOW_PER_WORKER * nworkers):
        if not send_next():
            break
    try:
        for fut in queue:
            chunk, attempt = pending.pop(fut)
            try:
                rows = fut.result()
            except (Exception, asyncio.CancelledError) as e:
                # The cluster's failure, not the tasks' (a task's own error is its row).
                fut.release()
                log.info("batch of %d tasks, attempt %d: %s", len(chunk), attempt, e)
                if attempt < ATTEMPTS:
                    for half in _halves(chunk):
                        send(half, attempt + 1)
                    continue
            else:
                fut.release()
                writer.add(rows)
                bar.update(len(chunk), failed_tasks(rows))
            send_next()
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
        lost=bar.total - bar.done,  # the tasks given up, or never sent
    )
