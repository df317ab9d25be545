"""Benchmark rows of numba's compilation of dynscale's kernels: the first command, cold and warm.

``python benchmarks/bench_compile.py`` prints the rows; :func:`bench_compile` returns them as
``run.Row`` objects for ``benchmarks/run.py``. Each measurement is the wall time of a fresh
``dynscale scale examples/case1.toml`` (the certified scaling of both models: every kernel of
the scale command), with ``NUMBA_CACHE_DIR`` pointing to a new temporary folder and stderr a
pseudo-terminal, so that the one-line notice dynscale prints while compiling is seen:

* cold: the first command with the empty cache (compile every kernel, write the cache); the
  notice must be the only line on stderr, once;
* warm: the same command in a second process (load from the cache), which must say nothing.

The child records numba's ``numba:compile`` events of dynscale's kernels, so the cold row
also says what each kernel's compile took (those of the kernels a kernel calls included).
The recorded baseline is the issue's 7.6 s for the first command on an empty cache (issue
12, silent), whose target is ≤ 3 s or a one-line notice while compiling.
"""

from __future__ import annotations

import json
import os
import pty
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASE1 = str(ROOT / "examples" / "case1.toml")
RECORDED_COLD = 7.6  # s, issue 12: the first command with an empty numba cache
TARGET_COLD = 3.0  # s

# Runs `dynscale scale CASE1` and writes {kernel: seconds} of dynscale's compiles to argv[1].
_CHILD = """
import json, sys, time
from numba.core import event

class Compiles(event.Listener):
    def __init__(self):
        self.depth, self.start, self.seconds = 0, 0.0, {}
    def on_start(self, ev):
        func = ev.data["dispatcher"].py_func
        if func.__module__.startswith("dynscale.") and self.depth == 0:
            self.start = time.perf_counter()
            self.name = func.__module__ + "." + func.__qualname__
        if func.__module__.startswith("dynscale."):
            self.depth += 1
    def on_end(self, ev):
        if ev.data["dispatcher"].py_func.__module__.startswith("dynscale."):
            self.depth -= 1
            if self.depth == 0:
                took = time.perf_counter() - self.start
                self.seconds[self.name] = self.seconds.get(self.name, 0.0) + took

compiles = Compiles()
event.register("numba:compile", compiles)
out, sys.argv = sys.argv[1], ["dynscale", "scale", sys.argv[2]]
from dynscale.cli import main
code = main()
with open(out, "w") as f:
    json.dump(compiles.seconds, f)
sys.exit(code)
"""


def _first_command(cache: str) -> tuple[float, str, dict[str, float]]:
    """(wall seconds, what the child wrote on its terminal stderr, compile seconds by kernel)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    src = str(ROOT / "src")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (src, env.get("PYTHONPATH")) if p)
    record = Path(cache) / "compiles.json"
    master, slave = pty.openpty()
    try:
        start = time.perf_counter()
        subprocess.run(
            [sys.executable, "-c", _CHILD, str(record), CASE1],
            env=env,
            cwd=ROOT,
            stdout=subprocess.DEVNULL,
            stderr=slave,
            check=True,
        )
        elapsed = time.perf_counter() - start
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
    seconds = json.loads(record.read_text())
    record.unlink()
    return elapsed, err.decode(errors="replace").strip(), seconds


def measure() -> dict:
    with tempfile.TemporaryDirectory() as cache:
        cold, notice, compiles = _first_command(cache)
        warm, again, recompiles = _first_command(cache)
    return {
        "cold": cold,
        "warm": warm,
        "notice": notice,
        "warm_notice": again,
        "compiles": compiles,
        "warm_compiles": recompiles,
    }


def _kernels(compiles: dict[str, float]) -> str:
    parts = sorted(compiles.items(), key=lambda kv: -kv[1])
    return ", ".join(f"{name.removeprefix('dynscale.')} {s:.1f} s" for name, s in parts)


def bench_compile():
    """The rows for ``benchmarks/run.py``."""
    sys.path.insert(0, str(Path(__file__).parent))
    from dynscale._numba import COMPILE_NOTICE
    from run import Row, fmt_time

    m = measure()
    noticed = m["notice"] == COMPILE_NOTICE and m["warm_notice"] == ""
    return [
        Row(
            "compile: first dynscale scale examples/case1.toml, empty numba cache",
            fmt_time(m["cold"]),
            f"{RECORDED_COLD} s (issue 12, recorded, silent)",
            f"{RECORDED_COLD / m['cold']:.1f}×",
            f"≤ {TARGET_COLD:.0f} s, or a one-line notice",
            m["cold"] <= TARGET_COLD or noticed,
            "fresh process, NUMBA_CACHE_DIR a new folder; compiles: "
            + _kernels(m["compiles"])
            + "; notice on the terminal: "
            + ("yes, once" if noticed else repr(m["notice"])),
        ),
        Row(
            "compile: the same command, warm cache",
            fmt_time(m["warm"]),
            fmt_time(m["cold"]) + " cold",
            f"{m['cold'] / m['warm']:.0f}×",
            "nothing compiled, silent",
            not m["warm_compiles"] and m["warm_notice"] == "",
            "fresh process loading the kernels from the cache the cold run wrote (its time "
            "against the target: the cli row of the warm command)",
        ),
    ]


def main() -> int:
    m = measure()
    print(f"cold (empty cache): {m['cold']:.2f} s, notice: {m['notice']!r}")
    print(f"  compiles: {_kernels(m['compiles'])}")
    print(f"warm (cache written): {m['warm']:.3f} s, notice: {m['warm_notice']!r}")
    print(f"  compiles: {_kernels(m['warm_compiles']) or 'none'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
