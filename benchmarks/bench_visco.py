"""Benchmark rows of visco-elastic joints: the cost of the damper in ``scale``.

``python benchmarks/bench_visco.py`` prints the rows; :func:`bench_visco` returns them as
``run.Row`` objects for ``benchmarks/run.py``. The Panda motion of ``examples/panda.toml``
(motor torque and motor velocity limits) is scaled at 201 and 1,000 samples with a damper of
time constant D / K = 5 ms beside every spring, against the same robot without dampers, in
the same run: the median of the repeats after a warm-up. The damped sets are enclosed on
λ-cells by interval arithmetic (:mod:`dynscale.damping`), which is what costs.
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET = 10.0  # at most this many times the elastic scaling (issue 22's bound)
TIME_CONSTANT = 0.005  # D / K, s


def measure(repeats: int = 5, sizes: tuple[int, ...] = (201, 1000)) -> dict:
    """{samples: (seconds with dampers, seconds without, λ_max damped, λ_max elastic)}."""
    import dynscale
    from dynscale.jobs import load_job

    sys.path.insert(0, str(Path(__file__).parent))
    from run import median_time  # warm-up runs first: compiled kernels loaded

    job = load_job(ROOT / "examples" / "panda.toml")
    plain = job.robot
    damped = dataclasses.replace(plain, damping=TIME_CONSTANT * plain.stiffness)
    out = {}
    for samples in sizes:

        def run(robot, n=samples):
            return dynscale.scale(robot, job.trajectory, job.limits, samples=n)

        timed = [median_time(lambda r=robot: run(r), repeats) for robot in (damped, plain)]
        out[samples] = (*timed, run(damped).lambda_max, run(plain).lambda_max)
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
                fmt_time(damped),
                f"{fmt_time(plain)} (elastic joints)",
                f"{damped / plain:.1f}×",
                f"≤ {TARGET:g}× elastic",
                damped <= TARGET * plain,
                f"D/K = {TIME_CONSTANT * 1e3:g} ms on 7 joints, λ_max {lam_d:.6g} (elastic "
                f"{lam_e:.6g}), median of {repeats}",
            )
        )
    return rows


if __name__ == "__main__":
    for row in bench_visco():
        print(row)
