"""The throughput work of issue 20: kernels in chunks on threads, results kept as summaries.

* the row sets and jets do not depend on the number of threads (``NUMBA_NUM_THREADS`` 1
  against 2, in fresh processes, on enough samples that both kernels run in several chunks);
* a result's :meth:`~dynscale.scaling.ScalingResult.summary` prints, and serialises, as the
  result does, and refuses what needs the rows it dropped;
* ``dynscale scale`` without figures, report or export prints what it printed with the rows.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import dynscale as ds
from clirun import run_cli
from dynscale.errors import InputError
from dynscale.jobs import load_job

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"

# 40,000 samples of the planar 2R arm: 80,000 torque rows (2 chunks of the row kernel) and
# 20 chunks of the jets kernel. Prints a digest of every row set, coefficient and jet.
_DIGEST = """
import hashlib, numpy as np, dynscale as ds
from dynscale.jets import dynamics_jets
case = ds.paper_case("I")
res = ds.scale(case.robot, case.trajectory, case.limits, samples=40_000)
h = hashlib.sha256()
for name in ("lo", "hi", "valid", "lo_side", "hi_side"):
    h.update(np.ascontiguousarray(getattr(res.rows.sets, name)).tobytes())
h.update(np.ascontiguousarray(res.rows.coeffs).tobytes())
derivs = case.trajectory.derivatives(np.linspace(0.0, case.trajectory.duration, 40_000))
jets = dynamics_jets(case.robot, np.asarray(derivs, dtype=float))
h.update(jets.inertial.tobytes() + jets.gravity.tobytes())
print(h.hexdigest(), repr(res.lambda_max))
"""


def _digest(threads: int) -> str:
    env = {**os.environ, "NUMBA_NUM_THREADS": str(threads)}
    out = subprocess.run(
        [sys.executable, "-c", _DIGEST], capture_output=True, text=True, env=env, check=True
    )
    return out.stdout.strip()


def test_results_do_not_depend_on_the_thread_count():
    one, two = _digest(1), _digest(2)
    assert one == two
    # and they are the ones of the whole range solved at once, in this process
    case = ds.paper_case("I")
    res = ds.scale(case.robot, case.trajectory, case.limits, samples=40_000)
    assert one.split()[1] == repr(res.lambda_max)


def test_run_chunks_covers_the_range_once(monkeypatch):
    from dynscale import _numba

    monkeypatch.setenv("NUMBA_NUM_THREADS", "2")
    monkeypatch.setattr(_numba.numba.config, "NUMBA_NUM_THREADS", 2)
    assert _numba.thread_count() == 2
    seen: list[tuple[int, int]] = []

    def kernel(out, first, last):
        seen.append((first, last))
        out[first:last] += 1

    out = np.zeros(10)
    _numba.run_chunks(kernel, (out,), 10, 4)
    assert sorted(seen) == [(0, 4), (4, 8), (8, 10)] and out.tolist() == [1.0] * 10
    seen.clear()
    _numba.run_chunks(kernel, (out,), 3, 4)  # one chunk: in the calling thread
    assert seen == [(0, 3)]


def test_thread_count_leaves_busy_cpus_alone(monkeypatch, tmp_path):
    """The CPUs that other tasks run on now are left alone: Linux's count of running tasks
    less this thread, not the load average (which counts this process's own threads of
    the calls before: on an idle 2-CPU machine a run on 2 threads made it 2, and the rule
    before chose 1 thread from then on)."""
    from dynscale import _numba

    monkeypatch.delenv("NUMBA_NUM_THREADS", raising=False)
    monkeypatch.setattr(_numba.numba.config, "NUMBA_NUM_THREADS", 8)
    monkeypatch.setattr(_numba.os, "sched_getaffinity", lambda pid: {0, 1, 2, 3}, raising=False)
    loadavg = tmp_path / "loadavg"
    monkeypatch.setattr(_numba, "LOADAVG", str(loadavg))
    # the load average says busy (this process's own threads before): not read
    monkeypatch.setattr(_numba.os, "getloadavg", lambda: (4.0, 4.0, 4.0))
    for running, threads in ((1, 4), (2, 3), (4, 1), (9, 1)):
        loadavg.write_text(f"4.00 4.00 4.00 {running}/321 4567\n")
        assert _numba.thread_count() == threads, running
    # without the count (not Linux): the 1-minute load average less this thread, rounded
    loadavg.unlink()
    for load, threads in ((0.2, 4), (1.0, 4), (1.4, 4), (2.5, 3), (3.9, 1), (12.0, 1)):
        monkeypatch.setattr(_numba.os, "getloadavg", lambda load=load: (load, load, load))
        assert _numba.thread_count() == threads, load
    monkeypatch.setattr(_numba.numba.config, "NUMBA_NUM_THREADS", 3)  # never above numba's
    monkeypatch.setattr(_numba.os, "getloadavg", lambda: (0.0, 0.0, 0.0))
    assert _numba.thread_count() == 3


@pytest.mark.skipif(not hasattr(os, "sched_setaffinity"), reason="no CPU affinity here")
def test_one_cpu_count_for_kernel_threads_and_sweep_workers(monkeypatch):
    from dynscale import _cpus, _numba
    from dynscale.sweep import _cluster

    assert _cluster.cpus is _cpus.cpus  # one home, not a twin
    monkeypatch.delenv("NUMBA_NUM_THREADS", raising=False)
    monkeypatch.setattr(_numba.os, "getloadavg", lambda: (0.0, 0.0, 0.0))
    allowed = os.sched_getaffinity(0)
    try:
        os.sched_setaffinity(0, {min(allowed)})  # this thread pinned to one CPU
        assert (_cpus.cpus(), _numba.thread_count(), _cluster.numba_threads(1)) == (1, 1, 1)
    finally:
        os.sched_setaffinity(0, allowed)
    assert _cpus.cpus() == len(allowed) == _cluster.numba_threads(1)


def test_run_chunks_raises_a_failing_chunk(monkeypatch):
    from dynscale import _numba

    monkeypatch.setenv("NUMBA_NUM_THREADS", "2")
    monkeypatch.setattr(_numba.numba.config, "NUMBA_NUM_THREADS", 2)

    def kernel(first, last):
        if first == 4:
            raise ValueError("chunk 4")

    with pytest.raises(ValueError, match="chunk 4"):
        _numba.run_chunks(kernel, (), 10, 4)


def test_summary_reports_as_the_result_and_refuses_the_rows():
    case = ds.paper_case("I")
    res = ds.scale(case.robot, case.trajectory, case.limits, samples=201)
    small = res.summary()
    assert str(small) == str(res) and small.to_dict() == res.to_dict()
    assert small.ends == res.ends and small.trimmed and not res.trimmed
    assert small.rows.coeffs.shape == (0, res.rows.coeffs.shape[1])
    assert small.polynomials.torque.shape == (0, 2, 5)
    # its own (empty) arrays, not views of the result's
    assert small.rows.sets.lo.base is None and small.polynomials.torque.base is None
    for call in (
        lambda: small.sample_sets(0),
        lambda: small.scaled_torque(1.0),
        lambda: small.scaled_quantity(1.0, "deflection"),
    ):
        with pytest.raises(InputError, match="summary"):
            call()
    assert res.sample_sets(0)[3] is not None  # the result itself still answers


@pytest.mark.parametrize("name,samples", [("case1", None), ("panda_uncertain", 51)])
def test_job_summaries_print_as_the_job(name, samples):
    job = load_job(EXAMPLES / f"{name}.toml")
    whole, small = job.run(samples=samples), job.run(samples=samples, keep_rows=False)
    assert str(small) == str(whole)
    assert json.dumps(small.to_dict()) == json.dumps(whole.to_dict())
    assert all(r.trimmed for r in small.results.values())
    if name == "panda_uncertain":  # the nominal result inside a robust one is trimmed too
        nominal = small["elastic"].nominal
        assert nominal is not None and nominal.trimmed


def test_cli_scale_prints_what_the_whole_results_print():
    job = load_job(EXAMPLES / "case1.toml")
    code, out, err = run_cli(["scale", str(EXAMPLES / "case1.toml"), "--samples", "101"])
    assert code == 0 and err == ""
    assert out.strip() == str(job.run(samples=101)).strip()
