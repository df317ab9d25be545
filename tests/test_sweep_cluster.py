"""Sweeps on a real Dask cluster: a scheduler and worker processes started with ``dask``.

The cluster listens on free ports of 127.0.0.1 only; its workers import this checkout's
dynscale (PYTHONPATH). Tests: the table equals the in-process run row for row; a worker
killed mid-run costs no task and runs none twice; a client interrupted by SIGINT keeps its
finished tasks and ``--resume`` completes the table without running them again.
"""

import json
import os
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest

from dynscale.sweep import iter_tasks, load_sweep, read_results, run_sweep
from test_sweep import GRID, same_table, write_sweep

distributed = pytest.importorskip("distributed")

ROOT = Path(__file__).resolve().parents[1]
DASK = Path(sys.executable).with_name("dask")
ENV = {
    **os.environ,
    "PYTHONPATH": os.pathsep.join(
        [str(ROOT / "src"), *filter(None, [os.environ.get("PYTHONPATH")])]
    ),
}
#: 15 × 2 × 2 = 60 tasks of the 2R arm at 51 samples.
LONG = GRID.replace("num = 3", "num = 15")
#: 100 × 2 × 2 = 400 tasks: long enough that the client is still running when interrupted
#: (60 tasks could all finish before the signal arrives, at ~5 ms a task).
LONGER = GRID.replace("num = 3", "num = 100")


def wait_for(predicate, timeout: float, what: str, poll: float = 0.02):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(poll)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


class Cluster:
    def __init__(self, folder: Path):
        self.folder = folder
        self.procs: list[subprocess.Popen] = []
        file = folder / "scheduler.json"
        self.scheduler = self._start(
            "scheduler",
            [
                "scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                "0",
                "--no-dashboard",
                "--scheduler-file",
                str(file),
            ],
        )
        wait_for(lambda: file.is_file() and file.stat().st_size > 0, 60, "the scheduler")
        self.address = json.loads(file.read_text())["address"]
        self.client = distributed.Client(self.address, timeout="30s")

    def _start(self, name: str, args: list[str]) -> subprocess.Popen:
        log = (self.folder / f"{name}.log").open("w")
        proc = subprocess.Popen(
            [str(DASK), *args], env=ENV, stdout=log, stderr=log, cwd=self.folder
        )
        self.procs.append(proc)
        return proc

    def add_worker(self, name: str) -> subprocess.Popen:
        """A worker process (no nanny: killing it kills the worker)."""
        before = set(self.workers())
        proc = self._start(
            name,
            [
                "worker",
                self.address,
                "--nthreads",
                "1",
                "--no-nanny",
                "--host",
                "127.0.0.1",
                "--no-dashboard",
                "--name",
                name,
                "--local-directory",
                str(self.folder / name),
            ],
        )
        wait_for(lambda: set(self.workers()) - before, 120, f"worker {name}", poll=0.2)
        return proc

    def workers(self) -> dict[str, str]:
        """Address to name of the workers the scheduler knows."""
        info = self.client.scheduler_info(n_workers=-1)["workers"]
        return {addr: w.get("name") for addr, w in info.items()}

    def address_of(self, name: str) -> str:
        return next(a for a, n in self.workers().items() if str(n) == name)

    def close(self) -> None:
        self.client.close()
        for proc in reversed(self.procs):
            if proc.poll() is None:
                proc.terminate()
        for proc in self.procs:
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    c = Cluster(tmp_path_factory.mktemp("dask"))
    try:
        for name in ("w1", "w2"):
            c.add_worker(name)
        yield c
    finally:
        c.close()


def once_each(table, sweep) -> None:
    """Every task of the sweep has exactly one row per model."""
    counts = Counter(zip(table["task"], table["model"], strict=True))
    assert set(counts.values()) == {1}
    assert {t for t, _ in counts} == {t.id for t in iter_tasks(sweep)}
    assert len(counts) == sweep.size * len(sweep.models)


def test_cluster_table_equals_in_process(cluster, tmp_path):
    sweep = load_sweep(write_sweep(tmp_path, GRID))
    here = run_sweep(sweep, workers=0)
    there = run_sweep(sweep, scheduler=cluster.address)
    same_table(here, there)
    assert set(here["status"]) == {"ok"}


def client_cmd(path: Path, out: Path, address: str, *extra: str) -> list[str]:
    return [
        sys.executable,
        "-m",
        "dynscale.cli",
        "sweep",
        str(path),
        "--scheduler",
        address,
        "--out",
        str(out),
        "--quiet",
        *extra,
    ]


def test_killed_worker_costs_no_task(cluster, tmp_path):
    sweep = load_sweep(write_sweep(tmp_path, LONG))
    victim = cluster.add_worker("victim")
    addr = cluster.address_of("victim")
    out = tmp_path / "out"
    client = subprocess.Popen(
        client_cmd(sweep.path, out, cluster.address),
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    busy = wait_for(
        lambda: cluster.client.processing(workers=[addr]).get(addr),
        120,
        "tasks on the victim",
        poll=0.005,
    )
    victim.kill()  # SIGKILL, mid-run: it holds tasks
    _, stderr = client.communicate(timeout=300)
    assert client.returncode == 0, stderr
    assert busy and victim.wait(timeout=10) == -signal.SIGKILL
    table = read_results(out)
    once_each(table, sweep)
    same_table(table, run_sweep(sweep, workers=0))


def test_interrupted_client_resumes_without_redoing(cluster, tmp_path):
    sweep = load_sweep(write_sweep(tmp_path, LONGER))
    out = tmp_path / "out"
    code = (
        "import sys\nfrom dynscale.sweep import execute, load_sweep\n"
        f"try:\n    execute(load_sweep({str(sweep.path)!r}), {str(out)!r}, "
        f"scheduler={cluster.address!r}, batch=1, flush_seconds=0.0, progress=False)\n"
        "except KeyboardInterrupt:\n    sys.exit(130)\n"
    )
    client = subprocess.Popen(
        [sys.executable, "-c", code], env=ENV, stderr=subprocess.PIPE, text=True
    )
    wait_for(lambda: len(list(out.glob("part-*.parquet"))) >= 3, 120, "three parts")
    client.send_signal(signal.SIGINT)
    _, stderr = client.communicate(timeout=60)
    assert client.returncode == 130, stderr
    kept = read_results(out)
    assert 0 < kept["task"].nunique() < sweep.size  # interrupted mid-run, parts kept
    assert set(Counter(zip(kept["task"], kept["model"], strict=True)).values()) == {1}
    res = subprocess.run(
        client_cmd(sweep.path, out, cluster.address, "--resume"),
        env=ENV,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert res.returncode == 0, res.stderr
    left = sweep.size - kept["task"].nunique()
    assert f"{left} run now (0 failed), {kept['task'].nunique()} kept from before" in res.stdout
    table = read_results(out)
    once_each(table, sweep)
    before = kept.set_index(["task", "model"])["run_time"]
    after = table.set_index(["task", "model"])["run_time"].loc[before.index]
    assert after.tolist() == before.tolist()  # the finished tasks were not run again
    same_table(table, run_sweep(sweep, workers=0))
