"""Benchmark rows of visco-elastic joints: the cost of the damper in ``scale``.

``python benchmarks/bench_visco.py`` prints the rows; :func:`bench_visco` returns them as
``run.Row`` objects for ``benchmarks/run.py``. The Panda motion of ``examples/panda.toml``
(motor torque and motor velocity limits) is scaled at 201 and 1,000 samples with a damper of
time constant D / K = 5 ms beside every spring, against the same robot without dampers, in
the same run, interleaved: the median wall and CPU times of the repeats after a warm-up. The
damped sets are enclosed on λ-cells by interval arithmetic (:mod:`dynscale.damping`), which is
what costs.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TARGET = 10.0  # at most this many times the elastic scaling (issue 22's bound)
TIME_CONSTANT = 0.005  # D / K, s


def measure(repeats: int = 5, sizes: tuple[int, ...] = (201, 1000)) -> dict:
    """{samples: ((wall, CPU) with dampers, (wall, CPU) without, λ_max damped, λ_max
    elastic)}: medians over ``repeats`` runs of each, interleaved run by run after a warm-up
    (compiled kernels loaded), so that a load on the machine weighs on both alike."""
    import dynscale
    from dynscale.jobs import load_job

    job = load_job(ROOT / "examples" / "panda.toml")
    plain = job.robot
    damped = dataclasses.replace(plain, damping=TIME_CONSTANT * plain.stiffness)
    out = {}
    for samples in sizes:

        def run(robot, n=samples):
            return dynscale.scale(robot, job.trajectory, job.limits, samples=n)

        lams = [run(robot).lambda_max for robot in (damped, plain)]
        times: list[list[tuple[float, float]]] = [[], []]
        for _ in range(repeats):
            for k, robot in enumerate((damped, plain)):
                wall, cpu = time.perf_counter(), time.process_time()
                run(robot)
                times[k].append((time.perf_counter() - wall, time.process_time() - cpu))
        medians = [tuple(float(np.median(c)) for c in zip(*t, strict=True)) for t in times]
        out[samples] = (*medians, *lams)
    return out


def bench_visco(repeats: int = 5) -> list:
    """The rows for ``benchmarks/run.py``."""
    sys.path.insert(0, str(Path(__file__).parent))
    from run import Row, fmt_time

    rows = []
    for samples, (damped, plain, lam_d, lam_e) in measure(repeats).items():
        rows.append(
            Row(
                f"visco: scale Panda, {samples:,} samples",
                fmt_time(damped[0]),
                f"{fmt_time(plain[0])} (elastic joints)",
                f"{damped[0] / plain[0]:.1f}×",
                f"≤ {TARGET:g}× elastic",
                damped[0] <= TARGET * plain[0],
                f"D/K = {TIME_CONSTANT * 1e3:g} ms on 7 joints, λ_max {lam_d:.6g} (elastic "
                f"{lam_e:.6g}); CPU {fmt_time(damped[1])} against {fmt_time(plain[1])}, "
                f"{damped[1] / plain[1]:.1f}×; medians of {repeats}, interleaved",
            )
        )
    return rows


if __name__ == "__main__":
    for row in bench_visco():
        print(row)
