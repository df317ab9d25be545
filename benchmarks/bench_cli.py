"""Benchmark rows of the command line's start-up, each run in fresh processes.

``python benchmarks/bench_cli.py`` prints the rows; :func:`bench_cli` returns them as
``run.Row`` objects for ``benchmarks/run.py`` (``rows += bench_cli(repeats)``). Rows:

* a job-file error (``dynscale scale`` of a file with a mistyped ``robot.model``): wall
  time, against the same command after the numerical imports;
* ``dynscale --help``: wall time and peak RSS of ``python -m dynscale.cli --help``, against
  a process that imports what ``import dynscale`` loaded before the package became lazy
  (the previous start-up of every command);
* ``dynscale scale examples/case1.toml``, warm (numba's cache filled by a first run): wall
  time, against the same command after the eager imports (issue 12 recorded 1.0 s before
  this work), and what that time is made of: the same command in a process that first
  imports numpy, numba (with coverage and yaml, which numba imports when they are
  installed), Pinocchio and scipy.linalg (which numba's target initialisation imports),
  initialises numba's CPU target and imports dynscale's modules, each step timed (with the
  collector paused, as in the command's start-up).

Each figure is the median over the repeats; the peak RSS is the child's own high-water mark
(``VmHWM``, written by the child at exit: ``ru_maxrss`` of a child carries the parent's peak
across fork and exec).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
CASE1 = str(ROOT / "examples" / "case1.toml")
HELP_SECONDS, HELP_MB = 0.25, 60.0
SCALE_SECONDS = 0.6
JOB_ERROR_SECONDS = 0.5
SCALE_RECORDED = 1.0  # s, `dynscale scale examples/case1.toml` warm before the lazy imports

#: What ``import dynscale`` imported before it became lazy (the eager ``__init__``).
EAGER_IMPORT = (
    "import dynscale.certify, dynscale.jets, dynscale.limits, dynscale.model, "
    "dynscale.paper, dynscale.polynomials, dynscale.scaling, dynscale.simulation, "
    "dynscale.timing, dynscale.trajectory, dynscale.verification"
)


# Runs a module or code as __main__ and writes its peak RSS (KiB) to stderr at exit.
_WRAP = """
import atexit, runpy, sys
def _hwm():
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            sys.stderr.write("\\nVmHWM " + line.split()[1] + "\\n")
atexit.register(_hwm)
what, sys.argv = sys.argv[1], sys.argv[1:]
if what == "-c":
    exec(sys.argv[1])
else:
    runpy.run_module(what, run_name="__main__", alter_sys=True)
"""


def run_once(argv: list[str], status: int = 0) -> tuple[float, float]:
    """(wall time s, peak RSS MB) of one fresh process running ``python argv...``, which
    must exit with ``status``."""
    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-c", _WRAP, *argv],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
        env=_env(),
    )
    elapsed = time.perf_counter() - start
    if proc.returncode != status:
        raise RuntimeError(f"{' '.join(argv)} exited with status {proc.returncode}")
    kib = int(proc.stderr.rsplit("VmHWM ", 1)[1].split()[0])
    return elapsed, kib / 1024.0


def _env() -> dict[str, str]:
    env = dict(os.environ)
    src = str(ROOT / "src")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (src, env.get("PYTHONPATH")) if p)
    return env


# The warm scale command, its start-up split into steps; prints the seconds of each. The
# collector is paused over the imports, as the command line's start-up does.
_STEPS = """
import contextlib, gc, io, sys, time
marks = [time.perf_counter()]
gc.disable()
import numpy
marks.append(time.perf_counter())
for name in ("coverage", "yaml"):  # numba imports them when they are installed
    try:
        __import__(name)
    except ImportError:
        pass
marks.append(time.perf_counter())
import numba
marks.append(time.perf_counter())
import pinocchio
marks.append(time.perf_counter())
import scipy.linalg
marks.append(time.perf_counter())
from numba.core.registry import cpu_target
cpu_target.target_context.refresh()
cpu_target.typing_context.refresh()
marks.append(time.perf_counter())
import dynscale.certify, dynscale.cli.scale, dynscale.jobs.job, dynscale.report
gc.enable()
marks.append(time.perf_counter())
from dynscale.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    main(["scale", sys.argv[1]])
marks.append(time.perf_counter())
print(" ".join(f"{b - a:.6f}" for a, b in zip(marks, marks[1:])))
"""
STEPS = (
    "numpy",
    "coverage + yaml",
    "numba",
    "Pinocchio",
    "scipy.linalg",
    "numba target",
    "dynscale imports",
    "run (3 kernels loaded, compute, output)",
)


def steps(repeats: int) -> dict[str, float]:
    """Median seconds of each step of :data:`STEPS` over ``repeats`` fresh processes."""
    runs = []
    for _ in range(repeats):
        out = subprocess.run(
            [sys.executable, "-c", _STEPS, CASE1],
            capture_output=True,
            text=True,
            cwd=ROOT,
            env=_env(),
            check=True,
        )
        runs.append([float(x) for x in out.stdout.split()])
    columns = zip(*runs, strict=True)
    return {name: sorted(col)[len(col) // 2] for name, col in zip(STEPS, columns, strict=True)}


def median_run(
    argv: list[str], repeats: int, warmup: int = 1, status: int = 0
) -> tuple[float, float]:
    """Median wall time and median peak RSS of ``repeats`` fresh processes."""
    for _ in range(warmup):
        run_once(argv, status)
    runs = sorted(run_once(argv, status) for _ in range(repeats))
    times = sorted(t for t, _ in runs)
    rss = sorted(m for _, m in runs)
    return times[len(times) // 2], rss[len(rss) // 2]


def bad_job(folder: Path) -> str:
    """case1.toml with a mistyped robot name: a job-file error (exit 2)."""
    path = folder / "bad.toml"
    text = Path(CASE1).read_text(encoding="utf-8")
    path.write_text(text.replace('model = "planar_2r"', 'model = "planar2r"'), encoding="utf-8")
    return str(path)


def measure(repeats: int = 7) -> dict[str, Any]:
    warm = max(5, repeats // 2)  # processes of the warm scale command
    with tempfile.TemporaryDirectory() as folder:
        bad = bad_job(Path(folder))
        errors = {
            "job_error": median_run(["dynscale.cli", "scale", bad], repeats, status=2),
            # before: the job read after numpy, numba and Pinocchio had loaded
            "job_error_eager": median_run(
                ["-c", f"{EAGER_IMPORT}\nfrom dynscale.cli import main\nmain(['scale', {bad!r}])"],
                repeats,
            ),
        }
    return {
        **errors,
        "help": median_run(["dynscale.cli", "--help"], repeats),
        "eager": median_run(["-c", EAGER_IMPORT], repeats),
        "bare": median_run(["-c", "pass"], repeats),
        "scale": median_run(["dynscale.cli", "scale", CASE1], warm),
        "scale_eager": median_run(
            ["-c", f"{EAGER_IMPORT}\nfrom dynscale.cli import main\nmain(['scale', {CASE1!r}])"],
            warm,
        ),
        "steps": steps(warm),
    }


def bench_cli(repeats: int = 7) -> list:
    """The rows for ``benchmarks/run.py``."""
    sys.path.insert(0, str(Path(__file__).parent))
    from run import Row, fmt_time

    m = measure(repeats)
    (t_help, mb_help), (t_eager, mb_eager) = m["help"], m["eager"]
    t_bare, mb_bare = m["bare"]
    t_scale, t_scale_eager = m["scale"][0], m["scale_eager"][0]
    made_of = ", ".join(f"{name} {fmt_time(t)}" for name, t in m["steps"].items())
    t_error, t_error_eager = m["job_error"][0], m["job_error_eager"][0]
    return [
        Row(
            "cli: a job-file error (dynscale scale bad.toml)",
            fmt_time(t_error),
            f"{fmt_time(t_error_eager)} (after the numerical imports)",
            f"{t_error_eager / t_error:.1f}× faster",
            f"≤ {fmt_time(JOB_ERROR_SECONDS)}",
            t_error <= JOB_ERROR_SECONDS,
            "fresh processes, median; a mistyped robot.model in case1.toml, reported (exit 2) "
            "from the job file's structure before numpy, numba or Pinocchio load; baseline: "
            "the same command after importing them (3-5 s recorded in issue 18, cold)",
        ),
        Row(
            "cli: dynscale --help",
            f"{fmt_time(t_help)}, {mb_help:.0f} MB",
            f"{fmt_time(t_eager)}, {mb_eager:.0f} MB",
            f"{t_eager / t_help:.1f}× faster, {mb_eager / mb_help:.1f}× less memory",
            f"≤ {fmt_time(HELP_SECONDS)} and ≤ {HELP_MB:.0f} MB",
            t_help <= HELP_SECONDS and mb_help <= HELP_MB,
            f"fresh processes, median of {repeats}; baseline: importing what the eager "
            f"`import dynscale` loaded (every command's start-up before); bare interpreter "
            f"{fmt_time(t_bare)}, {mb_bare:.0f} MB",
        ),
        Row(
            "cli: dynscale scale examples/case1.toml (warm)",
            fmt_time(t_scale),
            f"{fmt_time(t_scale_eager)} (eager imports)",
            f"{t_scale_eager / t_scale:.2f}× faster",
            f"≤ {fmt_time(SCALE_SECONDS)}",
            t_scale <= SCALE_SECONDS,
            "fresh processes after a first run that fills numba's cache; certified scaling "
            "of both models and the text table; baseline: the same command after importing "
            f"what the eager `import dynscale` loaded ({fmt_time(SCALE_RECORDED)} recorded "
            f"in issue 12 before this work); made of (medians, interpreter "
            f"{fmt_time(m['bare'][0])}): {made_of}",
        ),
    ]


def main() -> int:
    m = measure()
    for key, value in m.items():
        if key != "steps":
            print(f"{key:11s} {value[0]:.3f} s {value[1]:.0f} MB")
    print("warm scale, made of:")
    for name, t in m["steps"].items():
        print(f"  {name:40s} {t:.3f} s")
    ok = m["help"][0] <= HELP_SECONDS and m["help"][1] <= HELP_MB
    return 0 if ok and m["scale"][0] <= SCALE_SECONDS else 1


if __name__ == "__main__":
    sys.exit(main())
