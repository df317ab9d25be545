"""Benchmark rows of the trajectory readers: points per second from CSV, ROS YAML and bags.

``python benchmarks/bench_io.py`` prints the rows; :func:`bench_io` returns them as
``run.Row`` objects for ``benchmarks/run.py``. Each reader reads the Panda motion of
``examples/panda.toml`` as dynscale's export writes it in a temporary folder (a CSV with
every quantity, a JointTrajectory as ``ros2 topic echo`` prints it, a ROS 2 sqlite3 bag
holding that one message), warm (the file read once first, its libraries imported): the
median time of ``read_samples`` over the repeats, as points per second, against the target
of issue 18 (100,000 points/s) and the times it recorded (a 2,272-point YAML in 36 s, a
426-point bag in 14 s).
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

TARGET = 100_000.0  # points per second
ROOT = Path(__file__).resolve().parents[1]
#: Points of each file, and the points per second issue 18 recorded (None: not recorded).
SIZES = {"csv": (20_000, None), "yaml": (2_272, 2_272 / 36.0), "bag": (20_000, 426 / 14.0)}


def _motion(points: int):
    """The Panda's rest-to-rest motion of examples/panda.toml at ``points`` samples."""
    import dynscale
    from dynscale.jobs import load_job
    from dynscale.motion import motion_from_derivatives

    job = load_job(ROOT / "examples" / "panda.toml")
    traj = job.trajectory
    t = np.linspace(0.0, traj.duration, points)
    assert isinstance(traj, dynscale.Trajectory)
    return motion_from_derivatives(job.robot, t, traj.derivatives(t))


#: The file each reader reads, as dynscale's own export writes it.
FILES = {"csv": "motion.csv", "yaml": "motion.yaml", "bag": "motion.db3"}


def measure(repeats: int = 5) -> dict[str, tuple[int, float]]:
    """Per format, (points, median seconds of a warm read)."""
    from dynscale.io import read_samples, write_motion

    out = {}
    with tempfile.TemporaryDirectory() as folder:
        for kind, (points, _) in SIZES.items():
            path = write_motion(_motion(points), Path(folder, FILES[kind]))
            assert read_samples(path).positions.shape == (points, 7)  # warm: imports, caches
            times = []
            for _ in range(repeats):
                start = time.perf_counter()
                read_samples(path)
                times.append(time.perf_counter() - start)
            out[kind] = (points, sorted(times)[len(times) // 2])
    return out


def bench_io(repeats: int = 5) -> list:
    """The rows for ``benchmarks/run.py``."""
    sys.path.insert(0, str(Path(__file__).parent))
    from run import Row, fmt_time

    rows = []
    for kind, (points, seconds) in measure(repeats).items():
        rate, recorded = points / seconds, SIZES[kind][1]
        rows.append(
            Row(
                f"io: read {kind}, {points:,} points",
                f"{rate:,.0f} points/s ({fmt_time(seconds)})",
                "—" if recorded is None else f"{recorded:,.0f} points/s (issue 18)",
                "—" if recorded is None else f"{rate / recorded:.0f}×",
                f"≥ {TARGET:,.0f} points/s",
                rate >= TARGET,
                f"read_samples of a 7-joint motion, warm, median of {repeats}",
            )
        )
    return rows


def main() -> int:
    for kind, (points, seconds) in measure().items():
        print(f"{kind:5s} {points:6d} points {seconds:.4f} s {points / seconds:10,.0f} points/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
