"""Benchmark rows of numba's compilation of the dynamics kernel: cold and warm.

``python benchmarks/bench_compile.py`` prints the rows; :func:`bench_compile` returns them as
``run.Row`` objects for ``benchmarks/run.py``. Each measurement is a fresh Python process
with ``NUMBA_CACHE_DIR`` pointing to a new temporary folder:

* cold: the first :func:`dynscale.dynamics_jets` call with the empty cache (compile and
  write the cache), its stderr a terminal (a pseudo-terminal) so that the one-line notice
  dynscale prints while compiling is seen and checked;
* warm: the same call in a second process (load from the cache).

The time is that of the first call alone, imports excluded; the recorded baseline is the
issue's 7.6 s for the first command on an empty cache (issue 12), whose target is ≤ 3 s or a
one-line notice while compiling.
"""

from __future__ import annotations

import os
import pty
import subprocess
import sys
import tempfile
from pathlib import Path

RECORDED_COLD = 7.6  # s, issue 12: the first command with an empty numba cache
TARGET_COLD = 3.0  # s

_CHILD = """
import time
import numpy as np
import dynscale
robot = dynscale.planar_2r(gravity=True)
d = dynscale.RestToRest([0.0, 0.0], [1.0, 1.0], 1.0).derivatives(np.linspace(0.0, 1.0, 51))
start = time.perf_counter()
dynscale.dynamics_jets(robot, d)
print(time.perf_counter() - start)
"""


def _first_call(cache: str) -> tuple[float, str]:
    """(seconds of the first jets call, what the child wrote on its terminal stderr)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    master, slave = pty.openpty()
    try:
        out = subprocess.run(
            [sys.executable, "-c", _CHILD],
            env=env,
            stdout=subprocess.PIPE,
            stderr=slave,
            text=True,
            check=True,
        )
        os.close(slave)
        slave = -1
        err = b""
        while True:
            try:
                chunk = os.read(master, 4096)
            except OSError:  # the terminal closed: all read
                break
            if not chunk:
                break
            err += chunk
    finally:
        if slave >= 0:
            os.close(slave)
        os.close(master)
    return float(out.stdout.strip().splitlines()[-1]), err.decode(errors="replace").strip()


def measure() -> dict:
    with tempfile.TemporaryDirectory() as cache:
        cold, notice = _first_call(cache)
        warm, again = _first_call(cache)
    return {"cold": cold, "warm": warm, "notice": notice, "warm_notice": again}


def bench_compile():
    """The rows for ``benchmarks/run.py``."""
    sys.path.insert(0, str(Path(__file__).parent))
    from dynscale.jets import COMPILE_NOTICE
    from run import Row, fmt_time

    m = measure()
    noticed = m["notice"] == COMPILE_NOTICE and m["warm_notice"] == ""
    return [
        Row(
            "compile: first jets call, empty numba cache",
            fmt_time(m["cold"]),
            f"{RECORDED_COLD} s (issue 12, recorded)",
            f"{RECORDED_COLD / m['cold']:.1f}×",
            f"≤ {TARGET_COLD:.0f} s, or a one-line notice",
            m["cold"] <= TARGET_COLD or noticed,
            "fresh process, NUMBA_CACHE_DIR a new folder; notice on the terminal: "
            + ("yes, once" if noticed else repr(m["notice"])),
        ),
        Row(
            "compile: first jets call, warm cache",
            fmt_time(m["warm"]),
            fmt_time(m["cold"]) + " cold",
            f"{m['cold'] / m['warm']:.0f}×",
            "≤ 0.5 s",
            m["warm"] <= 0.5,
            "fresh process loading the kernel from the cache the cold run wrote",
        ),
    ]


def main() -> int:
    m = measure()
    print(f"cold (empty cache): {m['cold']:.2f} s, notice: {m['notice']!r}")
    print(f"warm (cache written): {m['warm']:.3f} s, notice: {m['warm_notice']!r}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
