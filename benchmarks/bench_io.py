"""Benchmark rows of the trajectory readers: points per second from CSV, ROS YAML and bags.

``python benchmarks/bench_io.py`` prints the rows; :func:`bench_io` returns them as
``run.Row`` objects for ``benchmarks/run.py``. Each reader reads a 7-joint Panda motion
written in the temporary folder (a CSV as ``--export`` writes positions, a JointTrajectory
as ``ros2 topic echo`` prints it, a ROS 2 sqlite3 bag holding one message), warm (the file
read once first, its libraries imported): the median time of ``read_samples`` over the
repeats, as points per second, against the target of issue 18 (100,000 points/s) and the
times it recorded (a 2,272-point YAML in 36 s, a 426-point bag in 14 s).
"""

from __future__ import annotations

import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

TARGET = 100_000.0  # points per second
NAMES = [f"panda_joint{i}" for i in range(1, 8)]
#: Points of each file, and the points per second issue 18 recorded (None: not recorded).
SIZES = {"csv": (20_000, None), "yaml": (2_272, 2_272 / 36.0), "bag": (20_000, 426 / 14.0)}


def _motion(points: int) -> tuple[np.ndarray, np.ndarray]:
    ns = np.arange(points, dtype=np.int64) * 2_000_000  # 500 Hz, exact in nanoseconds
    t = ns * 1e-9
    return ns, np.sin(np.outer(t, np.arange(1, 8)) * 0.3)


def write_csv(path: Path, points: int) -> None:
    ns, q = _motion(points)
    rows = np.column_stack([ns * 1e-9, q])
    np.savetxt(path, rows, delimiter=",", header="t," + ",".join(NAMES), comments="", fmt="%.17g")


def write_yaml(path: Path, points: int) -> None:
    import yaml

    ns, q = _motion(points)
    msg = {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
        "joint_names": NAMES,
        "points": [
            {
                "positions": row.tolist(),
                "velocities": [],
                "accelerations": [],
                "effort": [],
                "time_from_start": {"sec": int(t // 10**9), "nanosec": int(t % 10**9)},
            }
            for t, row in zip(ns.tolist(), q, strict=True)
        ],
    }
    path.write_text(yaml.safe_dump(msg, sort_keys=False) + "---\n")


def write_bag(path: Path, points: int) -> None:
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    types, kind = store.types, "trajectory_msgs/msg/JointTrajectory"
    dur, point = types["builtin_interfaces/msg/Duration"], types[f"{kind}Point"]
    ns, q = _motion(points)
    empty = np.zeros(0)
    pts = [
        point(
            positions=row,
            velocities=empty,
            accelerations=empty,
            effort=empty,
            time_from_start=dur(sec=int(t // 10**9), nanosec=int(t % 10**9)),
        )
        for t, row in zip(ns.tolist(), q, strict=True)
    ]
    stamp = types["builtin_interfaces/msg/Time"](sec=0, nanosec=0)
    header = types["std_msgs/msg/Header"](stamp=stamp, frame_id="")
    msg = types[kind](header=header, joint_names=NAMES, points=pts)
    with Writer(path, version=9, storage_plugin=StoragePlugin.SQLITE3) as writer:
        conn = writer.add_connection("/joint_trajectory", kind, typestore=store)
        writer.write(conn, 10, store.serialize_cdr(msg, kind))


WRITERS: dict[str, Callable[[Path, int], None]] = {
    "csv": write_csv,
    "yaml": write_yaml,
    "bag": write_bag,
}
FILES = {"csv": "s.csv", "yaml": "traj.yaml", "bag": "bag"}


def measure(repeats: int = 5) -> dict[str, tuple[int, float]]:
    """Per format, (points, median seconds of a warm read)."""
    from dynscale.io import read_samples

    out = {}
    with tempfile.TemporaryDirectory() as folder:
        for kind, (points, _) in SIZES.items():
            path = Path(folder, FILES[kind])
            WRITERS[kind](path, points)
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
