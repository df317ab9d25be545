"""Sweeps on a real Dask cluster: a scheduler and worker processes started with ``dask``.

The cluster listens on free ports of 127.0.0.1 only; its workers import this checkout's
dynscale (PYTHONPATH). Tests: the table equals the in-process run row for row; tasks with
equal values each run once; a worker killed mid-run (once, or five times on a scheduler
that gives up on a task at the first death) costs no task, runs none twice and makes no
error row; tasks the cluster keeps failing are left for ``--resume``; a client interrupted
by SIGINT keeps its finished tasks and ``--resume`` completes the table without running
them again; a second client on the folder, a changed sweep file and a foreign part are
refused; a port that is not Dask, and a scheduler without workers, are refused in time.
"""

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from collections import Counter
from pathlib import Path

import pytest

from dynscale.jobs import iter_tasks, load_sweep
from dynscale.sweep import read_results, run_sweep
from test_sweep import GRID, LOCK, META, REPEATS, one_line, same_table, write_sweep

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
    def __init__(self, folder: Path, env: dict | None = None):
        self.folder = folder
        self.env = env or ENV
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
            [str(DASK), *args], env=self.env, stdout=log, stderr=log, cwd=self.folder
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


def python_client(sweep, out: Path, address: str, *, setup: str = "", **kw) -> subprocess.Popen:
    """A client process calling ``execute`` (after ``setup``); it prints the lost and done
    counts and the summary, and exits 130 on SIGINT."""
    args = ", ".join(f"{k}={v!r}" for k, v in {"scheduler": address, **kw}.items())
    code = (
        f"import sys\n{setup}from dynscale.jobs import load_sweep\n"
        "from dynscale.sweep import execute\n"
        f"try:\n    s = execute(load_sweep({str(sweep.path)!r}), {str(out)!r}, "
        f"progress=False, {args})\n"
        "except KeyboardInterrupt:\n    sys.exit(130)\n"
        "print(s.lost, s.done, s.message)\n"
    )
    return popen([sys.executable, "-c", code])


def popen(argv: list[str]) -> subprocess.Popen:
    """A process of this checkout, its output captured as text."""
    return subprocess.Popen(
        argv, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def test_killed_worker_costs_no_task(cluster, tmp_path):
    sweep = load_sweep(write_sweep(tmp_path, LONG))
    victim = cluster.add_worker("victim")
    addr = cluster.address_of("victim")
    out = tmp_path / "out"
    client = popen(client_cmd(sweep.path, out, cluster.address))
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
    client = python_client(sweep, out, cluster.address, batch=1, flush_seconds=0.0)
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


# -- identity, the folder, the scheduler ----------------------------------------------------


@pytest.mark.parametrize("text", REPEATS)
def test_equal_values_run_once_each_on_the_cluster(cluster, tmp_path, text):
    sweep = load_sweep(write_sweep(tmp_path, text))
    table = run_sweep(sweep, out=tmp_path / "out", scheduler=cluster.address)
    once_each(table, sweep)
    assert table["index"].tolist() == sorted(2 * list(range(sweep.size)))
    same_table(table, run_sweep(sweep, workers=0))


def run_client(path: Path, out: Path, address: str, *extra: str) -> subprocess.CompletedProcess:
    """``dynscale sweep`` on a cluster, run to its end."""
    return cli(*client_cmd(path, out, address, *extra)[3:])


def cli(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """``dynscale ARGS`` run to its end."""
    return subprocess.run(
        [sys.executable, "-m", "dynscale.cli", *args],
        env=ENV,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def test_resume_on_the_cluster_refuses_a_changed_sweep_and_a_foreign_part(cluster, tmp_path):
    path = write_sweep(tmp_path, GRID)
    out = tmp_path / "out"
    assert run_client(path, out, cluster.address).returncode == 0
    path.write_text(GRID.replace("[0.6, 1.0]", "[0.6, 0.9]"))
    res = run_client(path, out, cluster.address, "--resume")
    assert res.returncode == 2
    one_line(res.stderr, META, "results of this sweep")
    path.write_text(GRID)
    other = tmp_path / "other"
    other.mkdir()
    theirs = write_sweep(other, GRID.replace("samples = 51", "samples = 41"))
    assert run_client(theirs, other / "out", cluster.address).returncode == 0
    shutil.copy(next((other / "out").glob("part-*.parquet")), out / "part-foreign.parquet")
    res = run_client(path, out, cluster.address, "--resume")
    assert res.returncode == 2
    one_line(res.stderr, "part-foreign.parquet", "rows of this sweep")


def test_second_client_on_a_folder_is_refused(cluster, tmp_path):
    sweep = load_sweep(write_sweep(tmp_path, LONGER))
    out = tmp_path / "out"
    first = python_client(sweep, out, cluster.address, batch=1, flush_seconds=0.0)
    wait_for(lambda: any(out.glob("part-*.parquet")), 120, "a first part")
    assert (out / LOCK).read_text() == f"{first.pid}\n"
    second = run_client(sweep.path, out, cluster.address, "--resume")
    _, stderr = first.communicate(timeout=300)
    assert first.returncode == 0, stderr
    assert second.returncode == 2
    one_line(second.stderr, str(out), f"in use by pid {first.pid}")
    once_each(read_results(out), sweep)


class NotDask:
    """A TCP listener on 127.0.0.1 that accepts connections and never says a word."""

    def __init__(self):
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.address = f"tcp://127.0.0.1:{self.sock.getsockname()[1]}"
        self.conns: list[socket.socket] = []
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self):
        while True:
            try:
                self.conns.append(self.sock.accept()[0])
            except OSError:
                return

    def close(self):
        self.sock.close()
        for c in self.conns:
            c.close()


@pytest.mark.parametrize("timeout", [["--timeout", "2"], pytest.param([], marks=pytest.mark.slow)])
def test_a_port_that_is_not_dask_is_exit_3(tmp_path, timeout):
    path = write_sweep(tmp_path, GRID)
    server = NotDask()
    try:
        res = cli(
            "sweep",
            str(path),
            "--scheduler",
            server.address,
            "--out",
            str(tmp_path / "o"),
            *timeout,
            timeout=120,
        )
    finally:
        server.close()
    assert res.returncode == 3, res.stderr
    seconds = timeout[1] if timeout else "20"
    one_line(res.stderr, "--scheduler", server.address, f"within {seconds} s")
    assert not (tmp_path / "o").exists()  # no _sweep.json, no folder


@pytest.fixture(scope="module")
def lonely(tmp_path_factory):
    """A scheduler without workers."""
    c = Cluster(tmp_path_factory.mktemp("lonely"))
    try:
        yield c
    finally:
        c.close()


def test_a_scheduler_without_workers_is_exit_2(lonely, tmp_path):
    path = write_sweep(tmp_path, GRID)
    out = tmp_path / "o"
    res = run_client(path, out, lonely.address, "--timeout", "2")
    assert res.returncode == 2, res.stderr
    one_line(res.stderr, "--scheduler", "no workers", "within 2 s")
    assert not out.exists()


# -- infrastructure failures ------------------------------------------------------------------

#: 400 tasks of the 2R arm at 2001 samples: long enough to start and kill five workers
#: under it.
SLOW = LONGER.replace("samples = 51", "samples = 2001")


@pytest.fixture(scope="module")
def fragile(tmp_path_factory):
    """A cluster whose scheduler gives up on a task at the first death of its worker
    (``allowed-failures`` 0): every kill is a KilledWorker for the client."""
    env = {**ENV, "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "0"}
    c = Cluster(tmp_path_factory.mktemp("fragile"), env=env)
    try:
        c.add_worker("steady")
        yield c
    finally:
        c.close()


def _victim(cluster: Cluster) -> tuple[subprocess.Popen, str]:
    name = f"victim-{time.monotonic_ns()}"
    return cluster.add_worker(name), name


def kill_under(cluster: Cluster, start, kills: int) -> tuple[subprocess.Popen, int]:
    """Start a worker, then the client (``start()``), and SIGKILL a worker while it runs
    tasks, ``kills`` times (a new worker after each kill); the client and the kills done."""
    victim, name = _victim(cluster)
    client = start()
    done = 0
    for k in range(kills):
        if k:
            victim, name = _victim(cluster)
        addr = cluster.address_of(name)
        try:
            wait_for(
                lambda a=addr: (
                    client.poll() is not None or cluster.client.processing(workers=[a]).get(a)
                ),
                120,
                "tasks on the victim",
                poll=0.005,
            )
        finally:
            victim.kill()
            victim.wait(timeout=30)
        if client.poll() is not None:
            break
        done += 1
    return client, done


def run_killing(cluster: Cluster, tmp_path: Path, kills: int, text: str) -> None:
    sweep = load_sweep(write_sweep(tmp_path, text))
    out = tmp_path / "out"
    start = lambda: popen(client_cmd(sweep.path, out, cluster.address))  # noqa: E731
    client, done = kill_under(cluster, start, kills)
    stdout, stderr = client.communicate(timeout=600)
    assert done == kills, "the sweep ended before the last kill"
    assert client.returncode == 0, stderr
    assert "Traceback" not in stderr and "0 failed" in stdout
    assert not [line for line in stderr.splitlines() if line[:1].isspace()]  # no dumps
    table = read_results(out)
    once_each(table, sweep)
    assert set(table["status"]) == {"ok"}  # no KilledWorker rows


def test_killed_worker_is_retried_not_an_error_row(fragile, tmp_path):
    run_killing(fragile, tmp_path, 1, LONGER)


@pytest.mark.slow
def test_worker_killed_five_times(fragile, tmp_path):
    run_killing(fragile, tmp_path, 5, SLOW)


def test_tasks_the_cluster_keeps_failing_are_left_for_resume(fragile, tmp_path):
    sweep = load_sweep(write_sweep(tmp_path, LONGER))
    out = tmp_path / "out"
    # one attempt per batch: a batch on a killed worker is lost at once
    setup = "import dynscale.sweep._run as run\nrun.ATTEMPTS = 1\n"
    client, kills = kill_under(
        fragile, lambda: python_client(sweep, out, fragile.address, setup=setup), 1
    )
    assert kills == 1
    stdout, stderr = client.communicate(timeout=600)
    assert client.returncode == 0, stderr
    lost, done = (int(x) for x in stdout.split()[:2])
    assert lost > 0 and lost + done == sweep.size and "resume the run" in stdout
    kept = read_results(out)
    assert kept["task"].nunique() == done and set(kept["status"]) == {"ok"}
    res = run_client(sweep.path, out, fragile.address, "--resume")
    assert res.returncode == 0, res.stderr
    assert f"{lost} run now (0 failed), {done} kept from before" in res.stdout
    once_each(read_results(out), sweep)


def test_dask_warnings_are_one_line(tmp_path):
    """The local cluster's scheduler warns, in three lines, when the dashboard's port is
    taken; the sweep shows one."""
    path = write_sweep(tmp_path, GRID.replace("num = 3", "num = 1"))
    blocker = socket.socket()
    try:
        blocker.bind(("127.0.0.1", 8787))
        blocker.listen()
    except OSError:
        pass  # taken already: the warning comes all the same
    try:
        res = cli("sweep", str(path), "--workers", "1", "--quiet", "--out", str(tmp_path / "o"))
    finally:
        blocker.close()
    assert res.returncode == 0, res.stderr
    assert res.stderr.splitlines() == ["UserWarning: Port 8787 is already in use."]


def test_connections_keep_few_batches_alive(cluster, tmp_path, monkeypatch):
    """Each Dask connection a sweep opens keeps at most MESSAGE_LOG recent messages: with
    Dask's 1000, every batch sent stayed alive in the client (and in the local cluster's
    scheduler, which runs in the client), so its memory grew with the task count."""
    from distributed import batched

    from dynscale.sweep._run import MESSAGE_LOG

    kept: list[int | None] = []
    init = batched.BatchedSend.__init__

    def spy(self, *args, **kwargs):
        init(self, *args, **kwargs)
        kept.append(self.recent_message_log.maxlen)

    monkeypatch.setattr(batched.BatchedSend, "__init__", spy)
    sweep = load_sweep(write_sweep(tmp_path, GRID))
    there = run_sweep(sweep, scheduler=cluster.address)  # the client's stream
    local = run_sweep(sweep, workers=1)  # and the local scheduler's streams to its worker
    same_table(there, local)
    assert len(kept) >= 2 and max(kept) <= MESSAGE_LOG < 1000, kept
