"""The local Dask cluster of a sweep: one single-threaded worker process per core.

A sweep's tasks are short (a few ms) and CPU-bound, and the workers fill every core, so
whatever else a worker process does comes out of the tasks' time. Dask's defaults, made
for long tasks on a cluster watched from its dashboard, cost a 400-task Panda sweep on 2
workers about 25 % more worker CPU than the same tasks in one process (measured in the
same run, as CPU time); :data:`LOCAL_CONFIG` brings that to about 5 %.
"""

from __future__ import annotations

import logging
from typing import Any

from .._cpus import cpus

__all__ = ["LOCAL_CONFIG", "cpus", "local_cluster", "numba_threads"]

#: Dask settings of the local cluster (set while it starts: its scheduler, nannies and
#: worker processes read them then).
LOCAL_CONFIG: dict[str, Any] = {
    # Dask's nanny starts each worker with MALLOC_TRIM_THRESHOLD_=65536: glibc then hands
    # freed memory back to the system at every 64 kB and the next task faults it in again
    # (measured: 340 page faults and 1-2 ms of system time per Panda task, against 3 and
    # none in one process). None: glibc's own adaptive threshold; a MALLOC_TRIM_THRESHOLD_
    # of the caller's environment still reaches the workers.
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
    # The statistical profiler samples each task thread every 10 ms, for a dashboard that
    # the local cluster does not start.
    "distributed.worker.profile.enabled": False,
    # Event-loop health checks every 20 ms and a system monitor every 0.5 s, in every
    # worker, nanny and the scheduler: an idle cluster of 2 workers took 12 % of a core,
    # 4 % with these.
    "distributed.admin.tick.interval": "200ms",
    "distributed.admin.system-monitor.interval": "2s",
}


def numba_threads(workers: int) -> int:
    """Threads each worker's kernels may use (``NUMBA_NUM_THREADS``, read by
    ``dynscale._numba.thread_count``): the CPUs shared among the workers, at least 1, so
    that workers filling the cores do not oversubscribe them."""
    return max(1, cpus() // max(1, workers))


def local_cluster(workers: int) -> Any:
    """A started ``distributed.LocalCluster`` of ``workers`` single-threaded worker
    processes, with :data:`LOCAL_CONFIG`, no dashboard, and Dask's logs above errors
    silenced."""
    import dask
    from distributed import LocalCluster

    threads = {"distributed.nanny.pre-spawn-environ.NUMBA_NUM_THREADS": numba_threads(workers)}
    with dask.config.set({**LOCAL_CONFIG, **threads}):
        return LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )
