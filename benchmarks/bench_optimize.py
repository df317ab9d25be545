"""Benchmark row of :func:`dynscale.optimize_timing`: time to reach the Case I target.

``python benchmarks/bench_optimize.py`` prints the row; :func:`bench_optimize` returns it as
a ``run.Row`` for ``benchmarks/run.py`` (``rows.append(bench_optimize())``). The run refines
Case I (elastic) level by level until the certified T is ≤ 0.290 s (``target``: no level
after that one) and reports the wall-clock time to get there, from the call (uniform optimum
and tabulation included), and the time of every level.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

TARGET_T = 0.290  # s, Case I elastic (certified uniform optimum 0.3943 s)
TARGET_SECONDS = 60.0


def measure(levels: int = 3) -> dict:
    """Optimize Case I level by level; the time when the certified T first meets the target."""
    import dynscale

    case = dynscale.paper_case("I")
    lines: list[str] = []
    start = time.perf_counter()
    stamps: list[float] = []

    def progress(line: str) -> None:
        if line.startswith("level"):
            stamps.append(time.perf_counter() - start)
        lines.append(line)

    res = dynscale.optimize_timing(
        case.robot,
        case.trajectory,
        case.limits,
        levels=levels,
        target=TARGET_T,
        simulate=False,
        progress=progress,
    )
    reached = next(
        (
            stamps[k]
            for k, lv in enumerate(res.levels)
            if lv.certified_T <= TARGET_T and k < len(stamps)
        ),
        float("inf"),
    )
    return {
        "T": res.T,
        "certified": res.certified,
        "reached": reached,
        "levels": [(lv.intervals, lv.certified_T, lv.solve_time) for lv in res.levels],
        "total": time.perf_counter() - start,
    }


def bench_optimize():
    """The row for ``benchmarks/run.py``."""
    sys.path.insert(0, str(Path(__file__).parent))
    from run import Row, fmt_time

    m = measure()
    per_level = ", ".join(f"{n}: {fmt_time(t)} (T = {T:.4f} s)" for n, T, t in m["levels"])
    return Row(
        "optimize (Case I elastic)",
        fmt_time(m["reached"]),
        "uniform T = 0.3943 s",
        f"T = {m['T']:.4f} s",
        f"T ≤ {TARGET_T} s within {TARGET_SECONDS:.0f} s",
        m["certified"] and m["reached"] <= TARGET_SECONDS,
        f"time to reach the target; per level {per_level}",
    )


def main() -> int:
    m = measure()
    print(
        f"Case I elastic: T = {m['T']:.6f} s (certified {m['certified']}), target "
        f"T ≤ {TARGET_T} s reached after {m['reached']:.2f} s, total {m['total']:.2f} s"
    )
    for n, T, t in m["levels"]:
        print(f"  {n:4d} intervals: T = {T:.6f} s, {t:.2f} s")
    return 0 if m["certified"] and m["reached"] <= TARGET_SECONDS else 1


if __name__ == "__main__":
    sys.exit(main())
