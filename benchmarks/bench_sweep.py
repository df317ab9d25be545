"""Benchmark rows of ``dynscale sweep``: throughput on a local cluster, and client memory.

``python benchmarks/bench_sweep.py [--quick]`` prints the rows; :func:`bench_sweep` returns
them as ``run.Row`` for ``benchmarks/run.py``.

* throughput: a 400-task Panda sweep (``examples/panda.toml``, 20 stiffness × 20 rotor
  inertia factors, 201 samples, both models) on a local cluster of 2 worker processes,
  started and warmed up before the clock starts (a cluster is started once for many
  sweeps), against a serial in-process loop over the same tasks (each job built and run,
  the model loaded once). The per-task overhead of the sweep machinery is its worker time
  not spent on the tasks: (2 × sweep time − serial time) / tasks.
* memory: the peak RSS of a fresh client process (its local cluster's scheduler included,
  the workers are other processes) running 10,000 and 100,000 tiny tasks (the 2R arm,
  51 samples), both in the same run; flat means their ratio is close to 1 (the client
  keeps a bounded window of batches in flight, sends each batch with the sweep stripped of
  its axes' values, and writes rows as they come).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TASKS = 400
WORKERS = 2
TARGET_SPEEDUP = 1.7
TARGET_OVERHEAD = 5e-3  # s per task
MEMORY_LIMIT_MB = 400.0
MEMORY_RATIO = 1.05  # "flat": 10× the tasks, peak memory at most this many times more
TINY = {
    "robot": {"model": "planar_2r", "gravity": False},
    "elasticity": {"stiffness": 100.0, "rotor_inertia": 0.05},
    "trajectory": {
        "type": "rest_to_rest",
        "units": "deg",
        "q0": [-90, 0],
        "qf": [30, 60],
        "duration": 1.0,
    },
    "limits": {"torque": [90, 30]},
}


def panda_sweep(tasks: int):
    from dynscale.jobs import sweep_from_dict

    side = round(tasks**0.5)
    base = tomllib.loads((ROOT / "examples" / "panda.toml").read_text())
    return sweep_from_dict(
        {
            "base": base,
            "samples": 201,
            "vary": {
                "elasticity.stiffness": {
                    "factor": {"start": 0.05, "stop": 2.0, "num": side, "scale": "log"}
                },
                "elasticity.rotor_inertia": {
                    "factor": {"start": 0.25, "stop": 4.0, "num": side, "scale": "log"}
                },
            },
        },
        base=ROOT / "examples",
        name="bench_panda",
    )


def tiny_sweep(tasks: int):
    from dynscale.jobs import sweep_from_dict

    return sweep_from_dict(
        {
            "base": TINY,
            "samples": 51,
            "random": {"n": tasks, "seed": 1},
            "vary": {
                "elasticity.stiffness": {"start": 50.0, "stop": 5000.0, "scale": "log"},
                "trajectory.duration": {"start": 0.5, "stop": 2.0},
            },
        },
        name="bench_tiny",
    )


def serial_loop(sweep) -> tuple[float, float]:
    """Wall and CPU time of a plain loop over the sweep's tasks: build each job and run it."""
    from dynscale.jobs import iter_tasks
    from dynscale.sweep import build_job

    tasks = list(iter_tasks(sweep))
    build_job(sweep.task_table(tasks[0].params), sweep.base_dir, "warm-up").run()
    start, cpu = time.perf_counter(), time.process_time()
    for t in tasks:
        build_job(sweep.task_table(t.params), sweep.base_dir, "task").run()
    return time.perf_counter() - start, time.process_time() - cpu


def _cpu() -> float:
    """This process's CPU time, s (run on each worker)."""
    return time.process_time()


def throughput(tasks: int) -> dict:
    from distributed import Client

    from dynscale.sweep import execute, local_cluster, read_results

    sweep = panda_sweep(tasks)
    serial, serial_cpu = serial_loop(sweep)
    with tempfile.TemporaryDirectory() as folder, local_cluster(WORKERS) as cluster:
        with Client(cluster) as client:
            # A first sweep through the same path: numba's cache, the model and what
            # pyarrow imports on its first table (pandas, 0.25 s of CPU a process), on
            # every worker (16 batches of one: each worker takes two at once) and here.
            warm = execute(
                panda_sweep(16),
                Path(folder, "warm"),
                batch=1,
                progress=False,
                scheduler=cluster.scheduler_address,
            )
            assert warm.success, warm.message
            before = client.run(_cpu)
            start, cpu = time.perf_counter(), time.process_time()
            execute(sweep, Path(folder, "out"), scheduler=cluster.scheduler_address, progress=False)
            wall = time.perf_counter() - start
            client_cpu = time.process_time() - cpu  # the client, its scheduler and nannies
            after = client.run(_cpu)
        table = read_results(Path(folder, "out"))
        start = time.perf_counter()
        execute(sweep, Path(folder, "inproc"), workers=0, progress=False)
        inproc = time.perf_counter() - start
    assert len(table) == 2 * sweep.size and set(table["status"]) == {"ok"}
    return {
        "tasks": sweep.size,
        "serial": serial,
        "serial_cpu": serial_cpu,
        "sweep": wall,
        "workers_cpu": sum(after[w] - before[w] for w in before),
        "client_cpu": client_cpu,
        "inproc": inproc,
        "compute": float(table["run_time"].sum()),
    }


def peak_rss_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def child_memory(tasks: int) -> None:
    """In a fresh process: peak RSS after imports, then after a sweep of ``tasks`` tasks."""
    import distributed  # noqa: F401  (imports are not the sweep's memory)
    import pandas  # noqa: F401
    import pyarrow  # noqa: F401

    from dynscale.sweep import execute

    sweep = tiny_sweep(tasks)
    base = peak_rss_mb()
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as folder:
        summary = execute(sweep, folder, workers=WORKERS, progress=False)
    assert summary.done == tasks and summary.failed == 0
    print(base, peak_rss_mb(), time.perf_counter() - start)


def memory(tasks: int) -> tuple[float, float, float]:
    out = subprocess.run(
        [sys.executable, __file__, "--child-memory", str(tasks)],
        check=True,
        capture_output=True,
        text=True,
    )
    base, peak, seconds = (float(x) for x in out.stdout.split())
    return base, peak, seconds


def bench_sweep(quick: bool = False) -> list:
    """The rows for ``benchmarks/run.py``."""
    sys.path.insert(0, str(Path(__file__).parent))
    from run import Row, fmt_time

    m = throughput(100 if quick else TASKS)
    n = m["tasks"]
    speedup = m["serial"] / m["sweep"]
    overhead = (WORKERS * m["sweep"] - m["serial"]) / n
    inproc = (m["inproc"] - m["serial"]) / n
    rows = [
        Row(
            f"sweep: {n} Panda tasks, {WORKERS} workers",
            fmt_time(m["sweep"]),
            f"{fmt_time(m['serial'])} serial loop",
            f"{speedup:.2f}× faster",
            f"≥ {TARGET_SPEEDUP}×",
            speedup >= TARGET_SPEEDUP,
            f"local cluster (dynscale.sweep.local_cluster, started and warmed up before "
            f"timing) against a serial in-process loop over the same tasks; tasks' own "
            f"compute on the workers {m['compute']:.2f} s (wall); CPU: workers "
            f"{m['workers_cpu']:.2f} s ({m['workers_cpu'] / m['serial_cpu']:.2f}× the "
            f"serial loop's {m['serial_cpu']:.2f} s), client with its scheduler and "
            f"nannies {m['client_cpu']:.2f} s",
        ),
        Row(
            "sweep: overhead per task",
            fmt_time(max(overhead, 0.0)),
            f"{fmt_time(m['serial'] / n)} per task",
            f"{overhead / (m['serial'] / n):.2f}×",
            f"≤ {fmt_time(TARGET_OVERHEAD)}",
            overhead <= TARGET_OVERHEAD,
            f"({WORKERS} × sweep time − serial time) / tasks; in one process (workers = 0) "
            f"the machinery costs {fmt_time(max(inproc, 0.0))} per task",
        ),
    ]
    small, large = (1_000, 10_000) if quick else (10_000, 100_000)
    b1, p1, s1 = memory(small)
    b2, p2, s2 = memory(large)
    ratio = p2 / p1
    rows.append(
        Row(
            f"sweep: client memory, {large:,} vs {small:,} tiny tasks",
            f"{p2:.0f} MB peak RSS",
            f"{p1:.0f} MB at {small:,} tasks",
            f"{ratio:.3f}× (+{p2 - p1:.0f} MB)",
            f"≤ {MEMORY_RATIO}×, ≤ {MEMORY_LIMIT_MB:.0f} MB",
            p2 <= MEMORY_LIMIT_MB and ratio <= MEMORY_RATIO,
            f"both measured in this run, each in a fresh client process with its local "
            f"cluster ({WORKERS} workers; scheduler in the client); after imports "
            f"{b1:.0f} / {b2:.0f} MB; runs took {s1:.0f} s and {s2:.0f} s (2R arm, 51 samples)",
        )
    )
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--child-memory", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child_memory:
        child_memory(args.child_memory)
        return 0
    sys.path.insert(0, str(Path(__file__).parent))
    from run import table

    rows = bench_sweep(args.quick)
    print(table(rows))
    return 0 if all(r.met for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
