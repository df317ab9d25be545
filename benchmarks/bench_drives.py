"""Benchmark rows of the drive models: the cost of Coulomb friction in ``scale``.

``python benchmarks/bench_drives.py`` prints the rows; :func:`bench_drives` returns them as
``run.Row`` objects for ``benchmarks/run.py``. The Panda motion of ``examples/panda.toml``
(motor torque and motor velocity limits) is scaled at 1,000 and 10,000 samples with
Fc,θ = 0.5 N·m and Fc,q = 0.3 N·m on every joint, against the same robot without Coulomb
friction, in the same run: the median of the repeats after a warm-up. The rows whose θ̇
changes sign with λ are split there (:mod:`dynscale.coulomb`), which is what costs.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TARGET = 10.0  # at most this many times the friction-free scaling (issue 22's bound)


def _median(call, repeats: int) -> float:
    call()  # warm-up: compiled kernels loaded
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        call()
        times.append(time.perf_counter() - start)
    return sorted(times)[len(times) // 2]


def measure(repeats: int = 5, sizes: tuple[int, ...] = (1000, 10_000)) -> dict:
    """{samples: (seconds with friction, seconds without)}."""
    import dynscale
    from dynscale.jobs import load_job

    job = load_job(ROOT / "examples" / "panda.toml")
    plain = job.robot
    dry = dataclasses.replace(
        plain, motor_coulomb=np.full(plain.dof, 0.5), link_coulomb=np.full(plain.dof, 0.3)
    )
    out = {}
    for samples in sizes:
        timed = [
            _median(
                lambda r=robot, n=samples: dynscale.scale(r, job.trajectory, job.limits, samples=n),
                repeats,
            )
            for robot in (dry, plain)
        ]
        out[samples] = (timed[0], timed[1])
    return out


def bench_drives(repeats: int = 5) -> list:
    """The rows for ``benchmarks/run.py``."""
    sys.path.insert(0, str(Path(__file__).parent))
    from run import Row, fmt_time

    rows = []
    for samples, (dry, plain) in measure(repeats).items():
        rows.append(
            Row(
                f"coulomb: scale Panda, {samples:,} samples",
                fmt_time(dry),
                f"{fmt_time(plain)} (no Coulomb friction)",
                f"{dry / plain:.1f}×",
                f"≤ {TARGET:g}× without",
                dry <= TARGET * plain,
                f"Fc,θ = 0.5, Fc,q = 0.3 N·m on 7 joints, median of {repeats}",
            )
        )
    return rows


if __name__ == "__main__":
    for row in bench_drives():
        print(row)
