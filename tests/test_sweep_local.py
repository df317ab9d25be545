"""The local cluster of a sweep (``dynscale.sweep.local_cluster``), on real worker processes.

What its workers get: no MALLOC_TRIM_THRESHOLD_ of Dask's (64 kB: glibc hands freed memory
back at every task and faults it in again), no statistical profiler, NUMBA_NUM_THREADS =
the CPUs shared among the workers; a caller's own MALLOC_TRIM_THRESHOLD_ still reaches them.
The slow test counts the page faults of Panda tasks on a worker, against Dask's default
cluster in the same run.
"""

import os
import sys
from pathlib import Path

import pytest

from dynscale.jobs import iter_tasks, load_sweep
from dynscale.sweep import local_cluster, run_batch

distributed = pytest.importorskip("distributed")

ROOT = Path(__file__).resolve().parents[1]


def _worker_state() -> dict:
    import dask

    return {
        "trim": os.environ.get("MALLOC_TRIM_THRESHOLD_"),
        "numba": os.environ.get("NUMBA_NUM_THREADS"),
        "omp": os.environ.get("OMP_NUM_THREADS"),
        "profile": dask.config.get("distributed.worker.profile.enabled"),
        "tick": dask.config.get("distributed.admin.tick.interval"),
    }


def _cpus() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()


def _states(workers: int) -> list[dict]:
    with local_cluster(workers) as cluster, distributed.Client(cluster) as client:
        states = list(client.run(_worker_state).values())
    assert len(states) == workers
    return states


def test_workers_environment(monkeypatch):
    monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)
    monkeypatch.delenv("NUMBA_NUM_THREADS", raising=False)
    (state,) = _states(1)
    assert state == {
        "trim": None,
        "numba": str(_cpus()),
        "omp": "1",  # Dask's own: one BLAS/OpenMP thread per single-threaded worker
        "profile": False,
        "tick": "200ms",
    }


@pytest.mark.slow
def test_cpus_shared_and_callers_environment_kept(monkeypatch):
    monkeypatch.delenv("NUMBA_NUM_THREADS", raising=False)
    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "1048576")
    states = _states(2)
    assert [(s["trim"], s["numba"]) for s in states] == [("1048576", str(max(1, _cpus() // 2)))] * 2
    monkeypatch.setenv("NUMBA_NUM_THREADS", "1")
    assert [s["numba"] for s in _states(1)] == ["1"]


def _faults(sweep, tasks) -> int:
    import resource  # POSIX only, like the test

    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    run_batch(sweep, tasks)
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before


PANDA = f"""
base = {str(ROOT / "examples" / "panda.toml")!r}
samples = 1001
[vary]
"elasticity.stiffness" = {{factor = {{start = 0.05, stop = 2.0, num = 60, scale = "log"}}}}
"""


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's malloc")
def test_panda_tasks_do_not_fault_their_memory_in_again(tmp_path):
    """Page faults per Panda task on a worker: local_cluster against Dask's defaults (the
    memory a task frees is faulted in again by the next one there: measured 340 a task,
    and 3 with local_cluster; 36 and 1.4 after a later round's changes to the tasks). Once
    each input check ran once per call, tasks of 201 samples freed too little for the
    effect to show (2.5 against 1.7), so these have 1,001: 1,650 against 660."""
    path = tmp_path / "panda_sweep.toml"
    path.write_text(PANDA, encoding="utf-8")
    sweep = load_sweep(path)
    light = sweep.for_workers()
    warm, tasks = list(iter_tasks(sweep))[:10], list(iter_tasks(sweep))[10:]
    per_task = {}
    plain = {"n_workers": 1, "threads_per_worker": 1, "dashboard_address": None}
    for name, start in (
        ("local", lambda: local_cluster(1)),
        ("dask", lambda: distributed.LocalCluster(**plain, silence_logs=40)),
    ):
        with start() as cluster, distributed.Client(cluster) as client:
            client.submit(run_batch, light, warm, pure=False).result()
            faults = client.submit(_faults, light, tasks, pure=False).result()
        per_task[name] = faults / len(tasks)
    assert per_task["dask"] > 500, per_task  # the cause is still there without the fix
    assert per_task["local"] < 0.5 * per_task["dask"], per_task
