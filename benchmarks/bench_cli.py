"""Benchmark rows of the command line's start-up, each run in fresh processes.

``python benchmarks/bench_cli.py`` prints the rows; :func:`bench_cli` returns them as
``run.Row`` objects for ``benchmarks/run.py`` (``rows += bench_cli(repeats)``). Rows:

* a job-file error (``dynscale scale`` of a file with a mistyped ``robot.model``): wall
  time, against the same command after the numerical imports;
* ``dynscale --help``: wall time and peak RSS of ``python -m dynscale.cli --help``, against
  a process that imports what ``import dynscale`` loaded before the package became lazy
  (the previous start-up of every command);
* ``dynscale scale examples/case1.toml``, warm (numba's cache filled by a first run): wall
  and CPU time, against the same command after the eager imports (issue 12 recorded 1.0 s
  before this work), and what that time is made of: the same command in a process that
  first imports numpy, numba (with coverage and yaml, which numba imports when they are
  installed), Pinocchio and scipy.linalg (which numba's target initialisation imports),
  initialises numba's CPU target and imports dynscale's modules, each step timed (with the
  collector paused, as in the command's start-up). The libraries' steps and the interpreter
  are the floor of any process that loads a numba kernel from the cache with them;
* the same warm command in a user's install, when ``DYNSCALE_BENCH_USER_PYTHON`` names the
  interpreter of an environment with dynscale's dependencies only (``python -m venv V &&
  V/bin/pip install .``): the test extras bring coverage and yaml, which numba imports at
  ``import numba`` when they are installed (no numba setting turns that off), and
  requests' charset_normalizer, which the scipy.linalg import pulls in through numpy.f2py.

Each figure is the median over the repeats; the peak RSS is the child's own high-water mark
(``VmHWM``, written by the child at exit: ``ru_maxrss`` of a child carries the parent's peak
across fork and exec).
"""

from __future__ import annotations

import os
import resource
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
#: The interpreter of a user's install (dynscale's dependencies only), when set.
USER_PYTHON = os.environ.get("DYNSCALE_BENCH_USER_PYTHON") or None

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
    elapsed, _, mb = run_measured(argv, status)
    return elapsed, mb


def run_measured(
    argv: list[str], status: int = 0, python: str = sys.executable
) -> tuple[float, float, float]:
    """(wall time s, CPU time s, peak RSS MB) of one fresh process running ``python
    argv...``, which must exit with ``status`` (the CPU time is the child's user + system
    time, from the rusage of waited-for children before and after)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run(
        [python, "-c", _WRAP, *argv],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
        env=_env(),
    )
    elapsed = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != status:
        raise RuntimeError(f"{' '.join(argv)} exited with status {proc.returncode}")
    kib = int(proc.stderr.rsplit("VmHWM ", 1)[1].split()[0])
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return elapsed, cpu, kib / 1024.0


def _env() -> dict[str, str]:
    """This checkout's dynscale first on the path; Python allowed to write byte-code.

    An installed dynscale has its byte-code (pip compiles it), an editable one writes it
    on its first import: a warm command reads it. Where the environment forbids writing it
    (PYTHONDONTWRITEBYTECODE), every run of a checkout compiled dynscale's ~50 modules from
    source again (measured: about a sixth of the warm command's CPU).
    """
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    src = str(ROOT / "src")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (src, env.get("PYTHONPATH")) if p)
    return env


# The warm scale command, its start-up split into steps; prints the wall seconds of each,
# then their CPU seconds. The collector is paused over the imports, as the command line's
# start-up does.
_STEPS = """
import contextlib, gc, io, sys, time
marks = [(time.perf_counter(), time.process_time())]
gc.disable()
import numpy
marks.append((time.perf_counter(), time.process_time()))
for name in ("coverage", "yaml"):  # numba imports them when they are installed
    try:
        __import__(name)
    except ImportError:
        pass
marks.append((time.perf_counter(), time.process_time()))
import numba
marks.append((time.perf_counter(), time.process_time()))
import pinocchio
marks.append((time.perf_counter(), time.process_time()))
import scipy.linalg
marks.append((time.perf_counter(), time.process_time()))
from numba.core.registry import cpu_target
cpu_target.target_context.refresh()
cpu_target.typing_context.refresh()
marks.append((time.perf_counter(), time.process_time()))
import dynscale.certify, dynscale.cli.scale, dynscale.jobs.job, dynscale.report
gc.enable()
marks.append((time.perf_counter(), time.process_time()))
from dynscale.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    main(["scale", sys.argv[1]])
marks.append((time.perf_counter(), time.process_time()))
print(" ".join(f"{b[k] - a[k]:.6f}" for k in (0, 1) for a, b in zip(marks, marks[1:])))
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


def steps(repeats: int, python: str = sys.executable) -> dict[str, tuple[float, float]]:
    """Median (wall, CPU) seconds of each step of :data:`STEPS` over ``repeats`` fresh
    processes."""
    runs = []
    for _ in range(repeats):
        out = subprocess.run(
            [python, "-c", _STEPS, CASE1],
            capture_output=True,
            text=True,
            cwd=ROOT,
            env=_env(),
            check=True,
        )
        runs.append([float(x) for x in out.stdout.split()])
    medians = [sorted(col)[len(col) // 2] for col in zip(*runs, strict=True)]
    n = len(STEPS)
    return {name: (medians[k], medians[n + k]) for k, name in enumerate(STEPS)}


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
    out = {
        **errors,
        "help": median_run(["dynscale.cli", "--help"], repeats),
        "eager": median_run(["-c", EAGER_IMPORT], repeats),
        "bare": median_measured(["-c", "pass"], repeats),
        "scale": median_measured(["dynscale.cli", "scale", CASE1], warm),
        "scale_eager": median_run(
            ["-c", f"{EAGER_IMPORT}\nfrom dynscale.cli import main\nmain(['scale', {CASE1!r}])"],
            warm,
        ),
        "steps": steps(warm),
    }
    if USER_PYTHON is not None:
        out["user"] = median_measured(["dynscale.cli", "scale", CASE1], warm, python=USER_PYTHON)
        out["user_bare"] = median_measured(["-c", "pass"], warm, python=USER_PYTHON)
        out["user_steps"] = steps(warm, python=USER_PYTHON)
    return out


#: The steps of :data:`STEPS` that are the libraries' (the floor with the interpreter).
LIBRARY_STEPS = STEPS[:6]


def made_of(parts: dict[str, tuple[float, float]], bare: tuple[float, float]) -> str:
    """The steps, and the floor: the interpreter and the libraries' steps."""
    from run import fmt_time

    floor = [sum(x) for x in zip(bare, *(parts[k] for k in LIBRARY_STEPS), strict=True)]
    listed = ", ".join(
        f"{name} {fmt_time(t)} ({fmt_time(cpu)} CPU)" for name, (t, cpu) in parts.items()
    )
    return (
        f"{listed}; floor (interpreter and libraries, up to the numba target) "
        f"{fmt_time(floor[0])} ({fmt_time(floor[1])} CPU)"
    )


PANDA = str(ROOT / "examples" / "panda.toml")
PLOTS_RATIO = 2.0  # --plots --report at most this many times the run without (issue 20)
MEMORY_SAMPLES = 100_000
MEMORY_RATIO = 1.2  # the command's peak RSS against scale()'s (issue 20)
CPU_RATIO = 2.0  # the certified command's CPU against the bare Pinocchio script's (issue 20)

# The bare script of issue 20 (its arguments are the last ones: the wrapper passes the code
# first): numpy and Pinocchio, the Panda loaded as dynscale loads it
# (fingers locked), one pin.rnea per sample at the sample count given as argument.
_BARE = """
import sys
import example_robot_data as erd
import numpy as np
import pinocchio as pin
full = erd.load("panda").model
ids = [full.getJointId(n) for n in ("panda_finger_joint1", "panda_finger_joint2")]
model = pin.buildReducedModel(full, ids, pin.neutral(full))
data = model.createData()
q, v, a = np.random.default_rng(0).uniform(-1.0, 1.0, (3, int(sys.argv[-1]), model.nv))
for k in range(q.shape[0]):
    pin.rnea(model, data, q[k], v[k], a[k])
"""

# scale() of the job's first model alone, in a fresh process: what the command must hold.
_SCALE_ALONE = """
import sys
import dynscale
from dynscale.jobs import load_job
job = load_job(sys.argv[-2])
dynscale.scale(job.robot, job.trajectory, job.limits, samples=int(sys.argv[-1]),
               model=job.models[0])
"""


def median_measured(
    argv: list[str], repeats: int, warmup: int = 1, python: str = sys.executable
) -> tuple[float, ...]:
    """Median wall time, CPU time and peak RSS of ``repeats`` fresh processes."""
    for _ in range(warmup):
        run_measured(argv, python=python)
    runs = [run_measured(argv, python=python) for _ in range(repeats)]
    return tuple(sorted(col)[len(col) // 2] for col in zip(*runs, strict=True))


def rnea_samples(path: str) -> int:
    """The samples at which a certified run of the job evaluates its dynamics: every pass's
    grid and its dense check grid, for each model (the peaks refined between the dense
    points, a few dozen, left out)."""
    from dynscale.certify import DENSITY
    from dynscale.jobs import load_job

    result = load_job(path).run()
    return sum(
        n + DENSITY * (n - 1) + 1 for model in result for n, _ in result[model].certificate.history
    )


def measure_panda(repeats: int = 3) -> dict[str, Any]:
    """The Panda job through the command line: with and without figures and report, its
    peak memory at 100,000 samples against scale() alone, and its CPU against the bare
    Pinocchio script."""
    with tempfile.TemporaryDirectory() as folder:
        figures = [
            "dynscale.cli", "scale", PANDA,
            "--plots", str(Path(folder, "plots")), "--report", str(Path(folder, "report.md")),
        ]  # fmt: skip
        out = {
            "plain": median_measured(["dynscale.cli", "scale", PANDA], repeats),
            "figures": median_measured(figures, repeats),
        }
    many = str(MEMORY_SAMPLES)
    out["memory_cli"] = median_measured(
        ["dynscale.cli", "scale", PANDA, "--samples", many], repeats
    )
    out["memory_scale"] = median_measured(["-c", _SCALE_ALONE, PANDA, many], repeats)
    out["rnea_samples"] = rnea_samples(PANDA)
    out["bare"] = median_measured(["-c", _BARE, str(out["rnea_samples"])], repeats)
    return out


def panda_rows(repeats: int = 3) -> list:
    """The rows of the Panda job through the command line, for ``benchmarks/run.py``."""
    sys.path.insert(0, str(Path(__file__).parent))
    from run import Row, fmt_time

    m = measure_panda(repeats)
    (t_plain, c_plain, _), (t_fig, c_fig, _) = m["plain"], m["figures"]
    mb_cli, mb_alone = m["memory_cli"][2], m["memory_scale"][2]
    c_cli, (_, c_bare, _) = c_plain, m["bare"]
    return [
        Row(
            "cli: scale examples/panda.toml --plots --report",
            fmt_time(t_fig),
            f"{fmt_time(t_plain)} (without)",
            f"{t_fig / t_plain:.1f}×",
            f"≤ {PLOTS_RATIO:g}× without",
            t_fig <= PLOTS_RATIO * t_plain,
            f"fresh processes, warm, median of {repeats}; CPU {c_fig:.2f} s against "
            f"{c_plain:.2f} s ({c_fig / c_plain:.1f}×): 6 figures of 9 axes (every joint on "
            "one axes, fixed layout, unhinted glyphs; 11 of 71 before) and the report",
        ),
        Row(
            f"cli: scale examples/panda.toml --samples {MEMORY_SAMPLES:,}, memory",
            f"{mb_cli:.0f} MB peak RSS",
            f"{mb_alone:.0f} MB (scale() alone)",
            f"{mb_cli / mb_alone:.2f}×",
            f"≤ {MEMORY_RATIO:g}× scale()",
            mb_cli <= MEMORY_RATIO * mb_alone,
            "fresh processes, peak RSS (VmHWM) of each, median of "
            f"{repeats}; the command scales both models (elastic, then rigid, keeping each "
            "one's summary() only: no figures asked) and prints the table; the baseline loads "
            "the same job and runs one scale() of its elastic model",
        ),
        Row(
            "cli: certified scale examples/panda.toml, CPU",
            f"{c_cli:.2f} s CPU",
            f"{c_bare:.2f} s CPU (bare Pinocchio script)",
            f"{c_cli / c_bare:.1f}×",
            f"≤ {CPU_RATIO:g}× the script",
            c_cli <= CPU_RATIO * c_bare,
            f"fresh processes, user + system time, median of {repeats}; the script imports "
            f"numpy, Pinocchio and example-robot-data, loads the Panda and runs pin.rnea at "
            f"the {m['rnea_samples']:,} samples where the certified run evaluates the "
            "dynamics (each pass's grid and its 16× denser check, both models)",
        ),
    ]


def bench_cli(repeats: int = 7) -> list:
    """The rows for ``benchmarks/run.py``."""
    sys.path.insert(0, str(Path(__file__).parent))
    from run import Row, fmt_time

    m = measure(repeats)
    (t_help, mb_help), (t_eager, mb_eager) = m["help"], m["eager"]
    t_bare, c_bare, mb_bare = m["bare"]
    (t_scale, c_scale, _), t_scale_eager = m["scale"], m["scale_eager"][0]
    t_error, t_error_eager = m["job_error"][0], m["job_error_eager"][0]
    rows = [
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
            f"{fmt_time(t_scale)} ({fmt_time(c_scale)} CPU)",
            f"{fmt_time(t_scale_eager)} (eager imports)",
            f"{t_scale_eager / t_scale:.2f}× faster",
            f"≤ {fmt_time(SCALE_SECONDS)}",
            t_scale <= SCALE_SECONDS,
            "fresh processes after a first run that fills numba's cache; certified scaling "
            "of both models and the text table; baseline: the same command after importing "
            f"what the eager `import dynscale` loaded ({fmt_time(SCALE_RECORDED)} recorded "
            f"in issue 12 before this work); made of (medians, interpreter "
            f"{fmt_time(t_bare)}, {fmt_time(c_bare)} CPU): "
            f"{made_of(m['steps'], (t_bare, c_bare))}",
        ),
    ]
    if "user" in m:
        (t_user, c_user, _), (t_ubare, c_ubare, _) = m["user"], m["user_bare"]
        rows.append(
            Row(
                "cli: dynscale scale examples/case1.toml (warm, a user's install)",
                f"{fmt_time(t_user)} ({fmt_time(c_user)} CPU)",
                f"{fmt_time(t_scale)} ({fmt_time(c_scale)} CPU, this environment)",
                f"{t_scale / t_user:.2f}× faster",
                f"≤ {fmt_time(SCALE_SECONDS)}",
                t_user <= SCALE_SECONDS,
                "the same command, this checkout's code, run by the interpreter of "
                "DYNSCALE_BENCH_USER_PYTHON (dynscale's dependencies only: no coverage, "
                "yaml or charset_normalizer); made of (medians, interpreter "
                f"{fmt_time(t_ubare)}, {fmt_time(c_ubare)} CPU): "
                f"{made_of(m['user_steps'], (t_ubare, c_ubare))}",
            )
        )
    return rows


def main() -> int:
    m = measure()
    for key, value in m.items():
        if not key.endswith("steps"):
            print(f"{key:11s} {value[0]:.3f} s {value[-1]:.0f} MB")
    for key in ("steps", "user_steps"):
        print(f"warm scale ({'a user' if key == 'user_steps' else 'this'} install), made of:")
        for name, (t, cpu) in m.get(key, {}).items():
            print(f"  {name:40s} {t:.3f} s, {cpu:.3f} s CPU")
    ok = m["help"][0] <= HELP_SECONDS and m["help"][1] <= HELP_MB
    return 0 if ok and m["scale"][0] <= SCALE_SECONDS else 1


if __name__ == "__main__":
    sys.exit(main())
