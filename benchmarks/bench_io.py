"""Benchmark rows of the trajectory readers: points per second from CSV, ROS YAML and bags.

``python benchmarks/bench_io.py`` prints the rows; :func:`bench_io` returns them as
``run.Row`` objects for ``benchmarks/run.py``. Each reader reads the Panda motion of
``examples/panda.toml`` as dynscale's export writes it in a temporary folder (a CSV with
every quantity, a JointTrajectory and its jerk message as ``ros2 topic echo`` prints them, a
ROS 2 sqlite3 bag holding them), at 2,272 and 100,000 points, warm (the file read once
first, its libraries imported): the median time of ``read_samples`` over the repeats, as
points per second, against the target of issue 18 (100,000 points/s) and a baseline
measured in the same run on the same file (2,272 points): for YAML PyYAML's own reading
(``yaml.load_all`` with libyaml's CSafeLoader, which dynscale used before: its resolver and
constructor are Python), for CSV the standard library's ``csv`` module with ``float`` of
every cell, for a bag rosbags' deserialization of the messages alone (a floor: no checks,
no arrays).
"""

from __future__ import annotations

import csv
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

TARGET = 100_000.0  # points per second
ROOT = Path(__file__).resolve().parents[1]
SIZES = (2_272, 100_000)  # points: issue 18's YAML, and the target's size
BASELINE_POINTS = 2_272  # the baselines read the smaller file (PyYAML: 0.2 ms a point)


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


def _pyyaml(path: Path) -> object:
    import yaml

    return list(yaml.load_all(path.read_text(encoding="utf-8"), Loader=yaml.CSafeLoader))


def _stdlib_csv(path: Path) -> object:
    with path.open(newline="", encoding="utf-8") as f:
        rows = csv.reader(f)
        next(rows)
        return [[float(c) for c in row] for row in rows]


def _rosbags(path: Path) -> object:
    from rosbags.highlevel import AnyReader

    with AnyReader([path]) as reader:
        conns = [c for c in reader.connections if c.msgtype.startswith("trajectory_msgs")]
        return [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(conns)]


BASELINES: dict[str, tuple[str, Callable[[Path], object]]] = {
    "yaml": ("PyYAML CSafeLoader", _pyyaml),
    "csv": ("stdlib csv + float", _stdlib_csv),
    "bag": ("rosbags deserialize only", _rosbags),
}


def _median(fn: Callable[[], object], repeats: int) -> float:
    fn()  # warm: imports, caches
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return sorted(times)[len(times) // 2]


def measure(repeats: int = 5) -> dict[tuple[str, int], tuple[float, float | None]]:
    """Per (format, points): (median seconds of read_samples, of the baseline or None)."""
    from dynscale.io import read_samples, write_motion

    out: dict[tuple[str, int], tuple[float, float | None]] = {}
    with tempfile.TemporaryDirectory() as folder:
        for points in SIZES:
            motion = _motion(points)
            for kind, file in FILES.items():
                path = write_motion(motion, Path(folder, f"{points}_{file}"))
                assert read_samples(path).positions.shape == (points, 7)
                big = points > BASELINE_POINTS
                ours = _median(lambda p=path: read_samples(p), 1 if big else repeats)
                base = None
                if not big:
                    base = _median(lambda p=path, k=kind: BASELINES[k][1](p), repeats)
                out[kind, points] = (ours, base)
    return out


def bench_io(repeats: int = 5) -> list:
    """The rows for ``benchmarks/run.py``."""
    sys.path.insert(0, str(Path(__file__).parent))
    from run import Row, fmt_time

    rows = []
    for (kind, points), (seconds, base) in measure(repeats).items():
        rate = points / seconds
        rows.append(
            Row(
                f"io: read {kind}, {points:,} points",
                f"{rate:,.0f} points/s ({fmt_time(seconds)})",
                "—" if base is None else f"{points / base:,.0f} points/s ({BASELINES[kind][0]})",
                "—" if base is None else f"{base / seconds:.1f}×",
                f"≥ {TARGET:,.0f} points/s",
                rate >= TARGET,
                f"read_samples of a 7-joint motion with q̇ ... q⁽⁴⁾, warm, median of "
                f"{1 if base is None else repeats}",
            )
        )
    return rows


def main() -> int:
    for (kind, points), (seconds, base) in measure().items():
        extra = "" if base is None else f"   baseline {points / base:10,.0f} points/s"
        rate = points / seconds
        print(f"{kind:5s} {points:7d} points {seconds:.4f} s {rate:10,.0f} points/s{extra}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
