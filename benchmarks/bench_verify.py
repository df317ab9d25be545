"""Benchmark row of ``verify``: a 10 s Panda motion against the ``scale`` that produced it.

``python benchmarks/bench_verify.py`` prints the row; :func:`bench_verify` returns it as a
``run.Row`` for ``benchmarks/run.py``. The job is ``examples/panda_tour.toml`` (the Panda
through 12 waypoints) timed over 10 s instead of 5.5 s, elastic model. In one process, warm
(numba's kernels loaded): the certified :func:`dynscale.scale_certified` of the job, then
:func:`dynscale.verify` of the 10 s motion (λ = 1, inside the certified Λ) with its default
options: 20,001 grid points, the integrator of ``method="auto"`` (LSODA here) at 1e-12, closed
loop (the arm is under gravity). Wall and CPU time of each, the median of the repeats; the
target of issue 20 is verify ≤ 3× scale.
"""

from __future__ import annotations

import sys
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DURATION = 10.0  # s, the motion verified
TARGET = 3.0  # verify at most this many times the certified scale (issue 20)


def tour_job(duration: float = DURATION):
    """``examples/panda_tour.toml`` with its waypoint times stretched to ``duration``."""
    from dynscale.jobs import job_from_dict

    data = tomllib.loads((ROOT / "examples" / "panda_tour.toml").read_text(encoding="utf-8"))
    times = data["trajectory"]["times"]
    data["trajectory"]["times"] = [t * duration / times[-1] for t in times]
    data["models"] = ["elastic"]
    return job_from_dict(data, base=ROOT / "examples", name="panda_tour_10s")


def _timed(call) -> tuple[float, float, object]:
    """(wall s, CPU s, value) of one call."""
    wall, cpu = time.perf_counter(), time.process_time()
    value = call()
    return time.perf_counter() - wall, time.process_time() - cpu, value


def measure(repeats: int = 3) -> dict:
    """Median wall and CPU times of the certified scale and of verify, and what they found."""
    import dynscale

    job = tour_job()

    def scale():
        return dynscale.scale_certified(job.robot, job.trajectory, job.limits, model="elastic")

    def check():
        return dynscale.verify(job.robot, job.trajectory, job.limits, 1.0, progress=False)

    scale()  # warm-up: the kernels loaded from numba's cache (verify's too, on a short grid)
    dynscale.verify(job.robot, job.trajectory, job.limits, 1.0, samples=201, progress=False)
    runs = {"scale": [], "verify": []}
    for _ in range(repeats):  # interleaved: a change of the machine's load hits both
        runs["scale"].append(_timed(scale))
        runs["verify"].append(_timed(check))
    out: dict = {}
    for key, timed in runs.items():
        walls = sorted(w for w, _, _ in timed)
        cpus = sorted(c for _, c, _ in timed)
        out[key] = (walls[len(walls) // 2], cpus[len(cpus) // 2])
    result, verified = runs["scale"][-1][2], runs["verify"][-1][2]
    out["lam_max"] = float(result.lambda_max)
    out["contains_1"] = 1.0 in result.feasible
    out["ok"] = bool(verified.ok)
    out["nfev"] = int(verified.simulation.nfev)
    out["method"] = verified.simulation.method
    out["samples"] = int(result.times.size)
    return out


def bench_verify(repeats: int = 3) -> list:
    """The row for ``benchmarks/run.py``."""
    sys.path.insert(0, str(Path(__file__).parent))
    from run import Row, fmt_time

    m = measure(repeats)
    (t_verify, c_verify), (t_scale, c_scale) = m["verify"], m["scale"]
    ratio = t_verify / t_scale
    return [
        Row(
            f"verify: Panda, {DURATION:g} s motion (12 waypoints)",
            fmt_time(t_verify),
            f"{fmt_time(t_scale)} (certified scale)",
            f"{ratio:.1f}×",
            f"≤ {TARGET:g}× scale",
            ratio <= TARGET and m["ok"] and m["contains_1"],
            f"elastic model, warm, median of {repeats}; CPU {c_verify:.2f} s against "
            f"{c_scale:.2f} s ({c_verify / c_scale:.1f}×); scale: {m['samples']} samples, "
            f"λ_max = {m['lam_max']:.6g}; verify at λ = 1: 20,001 points, {m['method']} at 1e-12, "
            f"closed loop, {m['nfev']:,} evaluations of the dynamics, OK: {m['ok']}",
        )
    ]


if __name__ == "__main__":
    for row in bench_verify():
        print(row)
