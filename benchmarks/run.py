"""dynscale benchmarks: ``make bench`` (or ``python benchmarks/run.py``).

Every row is timed with ``time.perf_counter``: the median of N runs after warm-up, dynscale
and its baseline measured in the same run, on the same data. Rows:

* ``jets``: τ, τ̇, τ̈, g, ġ, g̈ and the λ-coefficients A_h for the 7-joint Panda at 1000
  samples, against a per-sample loop of ``pin.rnea`` plus ``pin.computeRNEADerivatives``
  (which gives only τ and τ̇);
* ``feasible``: :func:`dynscale.feasible.solve_rows` on the Panda's 1000 × 7 motor-torque
  quartics with both bounds, against a per-row ``numpy.roots`` loop with the same interval
  logic (timed on a subset of the rows and scaled per row; both results are compared);
* ``feasible: degree-8/12 rows``: the same rows with a cubic spring and with a datasheet
  quintic (nonlinear compliance), against the degree-4 rows (``benchmarks/bench_roots.py``);
* ``optimize``: :func:`dynscale.optimize_timing`, rigid and elastic, on four paths against
  TOPP-RA's rigid optimum in the same process, its time against path length, and Case II
  and Case I (``benchmarks/bench_optimize.py``);
* ``compile``: the first ``dynscale scale examples/case1.toml`` with an empty and with a
  warm numba cache, each in a fresh process (``benchmarks/bench_compile.py``);
* ``sweep``: ``dynscale sweep`` throughput on a local cluster of 2 workers against a serial
  loop, its per-task overhead, and client memory at 10,000 and 100,000 tiny tasks
  (``benchmarks/bench_sweep.py``);
* ``growth``: :func:`dynscale.scale` end to end from 100 to 1,000,000 samples, model loaded
  once, against the linear extrapolation of the best time per sample at a smaller size; and
  the peak RSS of a fresh process scaling 100,000 samples;
* ``cli``: a job-file error, ``dynscale --help`` (time and RSS) and a warm ``dynscale scale
  examples/case1.toml``, in fresh processes (``benchmarks/bench_cli.py``);
* ``cli_panda``: ``dynscale scale examples/panda.toml`` with ``--plots --report`` against
  the run without, its peak RSS at 100,000 samples against ``scale()`` alone, and its CPU
  time against a bare script of numpy, Pinocchio and ``pin.rnea`` (``benchmarks/bench_cli.py``);
* ``verify``: :func:`dynscale.verify` of a 10 s Panda motion against the certified scale
  that produced it (``benchmarks/bench_verify.py``);
* ``io``: points per second read from a CSV, a ROS YAML message and a ROS 2 bag, at 2,272
  and 100,000 points, against a baseline reading of the same file (``benchmarks/bench_io.py``);
* ``drives``: :func:`dynscale.scale` of the Panda with Coulomb friction against the same
  robot without it (``benchmarks/bench_drives.py``);
* ``visco``: :func:`dynscale.scale` of the Panda with joint dampers against the same robot
  with elastic joints (``benchmarks/bench_visco.py``);
* ``robust``: robust ``scale`` and ``scale_certified`` of the Panda over a box of 32 vertex
  models against the nominal ones, and robust ``optimize`` of the uncertain Panda against
  the nominal one, in the same run (``benchmarks/bench_robust.py``);
* ``planner``: the ten planner cases of issue 18 (printed on stderr, not timed): Λ per model
  and the blend sensitivity (``benchmarks/planner_cases.py``).

Options: ``--quick`` (fewer repeats, growth up to 10,000 samples), ``--markdown PATH`` (also
write the table and the machine to PATH), ``--only GROUP`` (run only that group of rows:
jets, feasible, growth, memory, cli, cli_panda, verify, io, compile, robust, drives, visco,
optimize, sweep or planner; repeatable).
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

PANDA_FINGERS = ("panda_finger_joint1", "panda_finger_joint2")
STIFFNESS = 5000.0  # N·m/rad, every joint
ROTOR_INERTIA = 0.1  # kg·m², every joint
Q0 = np.array([0.0, -0.5, 0.2, -2.0, 0.1, 1.5, 0.7])
QF = np.array([1.2, 0.4, -0.6, -1.0, -0.8, 2.2, -0.3])
DURATION = 1.5  # s
MEMORY_SAMPLES = 100_000
MEMORY_LIMIT_MB = 350.0  # issue 12
PER_SAMPLE_TARGET_US = 4.0  # issue 12: scale() at 100,000 Panda samples
MILLION = 1_000_000
MILLION_SECONDS = 5.0  # issue 20: scale() of a 10⁶-point path


# -- set-up ----------------------------------------------------------------------------------


def panda():
    """The Panda with locked fingers as an ElasticRobot, and its Pinocchio model."""
    import example_robot_data as erd
    import pinocchio as pin

    import dynscale

    full = erd.load("panda").model
    ids = [full.getJointId(name) for name in PANDA_FINGERS]
    model = pin.buildReducedModel(full, ids, pin.neutral(full))
    robot = dynscale.ElasticRobot.from_model(
        model, stiffness=STIFFNESS, rotor_inertia=ROTOR_INERTIA, gravity=True
    )
    return robot, model


def trajectory():
    import dynscale

    return dynscale.RestToRest(Q0, QF, DURATION)


def derivatives(samples: int) -> np.ndarray:
    """q and its first four derivatives at equally spaced samples, (5, S, 7)."""
    return np.asarray(trajectory().derivatives(np.linspace(0.0, DURATION, samples)), float)


def median_time(fn: Callable[[], object], repeats: int, warmup: int = 2) -> float:
    """Median wall time of ``fn`` over ``repeats`` runs after ``warmup`` runs, s."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


# -- the table -------------------------------------------------------------------------------


@dataclass(frozen=True)
class Row:
    name: str
    ours: str
    baseline: str
    ratio: str
    target: str
    met: bool
    note: str = ""


def fmt_time(seconds: float) -> str:
    if seconds >= 1.0:
        return f"{seconds:.2f} s"
    if seconds >= 1e-3:
        return f"{seconds * 1e3:.2f} ms"
    return f"{seconds * 1e6:.0f} µs"


def table(rows: list[Row]) -> str:
    head = ("benchmark", "dynscale", "baseline", "ratio", "target", "result")
    body = [
        (r.name, r.ours, r.baseline, r.ratio, r.target, "met" if r.met else "MISSED") for r in rows
    ]
    widths = [max(len(x[i]) for x in [head, *body]) for i in range(len(head))]
    lines = [
        "| " + " | ".join(h.ljust(w) for h, w in zip(head, widths, strict=True)) + " |",
        "|" + "|".join("-" * (w + 2) for w in widths) + "|",
    ]
    lines += [
        "| " + " | ".join(c.ljust(w) for c, w in zip(x, widths, strict=True)) + " |" for x in body
    ]
    notes = [f"- {r.name}: {r.note}" for r in rows if r.note]
    return "\n".join(lines + (["", *notes] if notes else []))


# -- machine ---------------------------------------------------------------------------------


def blas_summary() -> str:
    try:
        from threadpoolctl import threadpool_info
    except ImportError:
        pass
    else:
        libs = [
            f"{i.get('internal_api')} {i.get('version')} ({i.get('num_threads')} threads)"
            for i in threadpool_info()
            if i.get("user_api") == "blas"
        ]
        if libs:
            return ", ".join(libs) + " [threadpoolctl]"
    try:
        blas = np.show_config(mode="dicts")["Build Dependencies"]["blas"]
    except (KeyError, TypeError, ValueError):  # show_config's layout is not a stable API
        return "unknown"
    config = blas.get("openblas configuration", "")
    return f"{blas.get('name')} {blas.get('version')} {config}".strip() + " [numpy.show_config]"


def machine() -> list[str]:
    import pinocchio as pin

    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        cpu = platform.processor() or "unknown"
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    load = " ".join(f"{x:.2f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "?"
    return [
        f"CPU: {cpu}, {os.cpu_count()} logical cores ({usable} usable)",
        f"load average at start (1, 5, 15 min): {load}",
        f"Python {platform.python_version()}, numpy {np.__version__}, pinocchio {pin.__version__}",
        f"BLAS: {blas_summary()}",
        f"OS: {platform.platform()}",
    ]


# -- benchmarks ------------------------------------------------------------------------------


def bench_jets(robot, model, repeats: int) -> Row:
    import pinocchio as pin

    from dynscale.jets import dynamics_jets
    from dynscale.polynomials import lambda_polynomials

    samples = 1000
    d = derivatives(samples)
    q, v, a = (np.ascontiguousarray(d[k]) for k in range(3))
    data = model.createData()

    def ours():
        return lambda_polynomials(robot, d, dynamics_jets(robot, d), "elastic")

    def baseline():
        for s in range(samples):
            pin.rnea(model, data, q[s], v[s], a[s])
            pin.computeRNEADerivatives(model, data, q[s], v[s], a[s])

    # Both compute the same torque: τ + g from the jets is Pinocchio's RNEA.
    jets = dynamics_jets(robot, d)
    for s in range(0, samples, 97):
        tau = pin.rnea(model, data, q[s], v[s], a[s])
        mine = jets.inertial[0, s] + jets.gravity[0, s]
        assert np.allclose(mine, tau, rtol=1e-9, atol=1e-9 * np.abs(tau).max()), s
    t_ours = median_time(ours, repeats)
    t_base = median_time(baseline, max(3, repeats // 3))
    speedup = t_base / t_ours
    return Row(
        "jets: Panda, 1000 samples",
        fmt_time(t_ours),
        fmt_time(t_base),
        f"{speedup:.2f}× faster",
        "≥ 2× and ≤ 5 ms",
        speedup >= 2.0 and t_ours <= 5e-3,
        "dynamics_jets + lambda_polynomials (τ, τ̇, τ̈, g, ġ, g̈, A_h) against a per-sample "
        "loop of pin.rnea + pin.computeRNEADerivatives (τ, τ̇ only)",
    )


def roots_row(c: np.ndarray, lower: float, upper: float) -> list[tuple[float, float]]:
    """One row's feasible set {lam > 0 : lower <= p(lam) <= upper} by numpy.roots.

    The interval logic of :func:`dynscale.feasible.solve_rows`: candidates are the positive
    real roots of p - lower and p - upper; each gap between candidates is feasible or not as
    its midpoint is (beyond the last one, the point 2 x + 1), gaps of a few ulps are closed,
    and every candidate is itself feasible.
    """
    cand = []
    for b in (lower, upper):
        if np.isfinite(b):
            p = np.array(c, dtype=float)
            p[0] -= b
            r = np.roots(p[::-1])  # descending powers; leading zeros are stripped
            real = r.real[np.abs(r.imag) <= 1e-9 * np.maximum(1.0, np.abs(r))]
            cand.extend(real[real > 0.0].tolist())
    cand = sorted(set(cand))
    left = [0.0, *cand]
    right = [*cand, np.inf]
    ok = []
    for lo, hi in zip(left, right, strict=True):
        probe = 0.5 * (lo + hi) if np.isfinite(hi) else 2.0 * lo + 1.0
        value = np.polynomial.polynomial.polyval(probe, c)
        ok.append(bool(lower <= value <= upper) or hi - lo <= 8 * np.finfo(float).eps * hi)
    out, start = [], None
    for j, gap_ok in enumerate(ok):
        if gap_ok and start is None:
            start = left[j]
        elif not gap_ok and start is not None:
            out.append((start, left[j]))
            start = None
        elif not gap_ok and j > 0 and not ok[j - 1]:
            out.append((left[j], left[j]))  # an isolated feasible candidate
    if start is not None:
        out.append((start, np.inf))
    return out


def same_set(a: list[tuple[float, float]], b: list[tuple[float, float]]) -> bool:
    if len(a) != len(b):
        return False
    x, y = np.array(a, dtype=float).ravel(), np.array(b, dtype=float).ravel()
    both_inf = np.isinf(x) & np.isinf(y) & (x == y)
    with np.errstate(invalid="ignore"):
        close = np.abs(x - y) <= 1e-9 * np.maximum(1.0, np.abs(y))
    return bool(np.all(both_inf | close))


def bench_feasible(robot, model, repeats: int, subset: int) -> Row:
    from dynscale.feasible import solve_rows
    from dynscale.jets import dynamics_jets
    from dynscale.polynomials import lambda_polynomials

    samples = 1000
    d = derivatives(samples)
    poly = lambda_polynomials(robot, d, dynamics_jets(robot, d), "elastic")
    coeffs = poly.torque.reshape(-1, 5)  # (S * 7, 5) quartics, sample-major
    upper = np.tile(np.asarray(model.effortLimit, dtype=float), samples)
    lower = -upper
    n_rows = coeffs.shape[0]

    sets = solve_rows(coeffs, lower, upper)
    mismatch = [
        r
        for r in range(n_rows)
        if not same_set(list(sets.row(r)), roots_row(coeffs[r], lower[r], upper[r]))
    ]
    assert not mismatch, f"solve_rows and numpy.roots differ on rows {mismatch[:10]}"

    # Every joint equally: rows j, j + 7, ... spread over the samples.
    pick = (np.arange(subset) * (n_rows // subset) + np.arange(subset) % 7)[:subset]

    def baseline():
        for r in pick:
            roots_row(coeffs[r], lower[r], upper[r])

    t_ours = median_time(lambda: solve_rows(coeffs, lower, upper), repeats)
    t_base = median_time(baseline, max(3, repeats // 5), warmup=1) * n_rows / subset
    speedup = t_base / t_ours
    return Row(
        f"feasible: {n_rows} rows × 2 bounds",
        fmt_time(t_ours),
        fmt_time(t_base),
        f"{speedup:.0f}× faster",
        "≥ 200× and ≤ 2.5 ms",
        speedup >= 200.0 and t_ours <= 2.5e-3,
        f"solve_rows on the Panda's motor-torque quartics (1000 samples × 7 joints, ±effort "
        f"limits) against a per-row numpy.roots loop; baseline timed on {subset} of the "
        f"{n_rows} rows and scaled per row; all {n_rows} row sets agree within 1e-9",
    )


def median_wall_cpu(fn: Callable[[], object], repeats: int, warmup: int = 1) -> tuple[float, float]:
    """Median wall and CPU time (``time.process_time``: every thread of this process) of
    ``fn`` over ``repeats`` runs after ``warmup`` runs, s."""
    for _ in range(warmup):
        fn()
    walls, cpus = [], []
    for _ in range(repeats):
        wall, cpu = time.perf_counter(), time.process_time()
        fn()
        walls.append(time.perf_counter() - wall)
        cpus.append(time.process_time() - cpu)
    return float(np.median(walls)), float(np.median(cpus))


def speed_note(cpu: float, samples: int) -> str:
    """The CPU time of a timed row, the threads of the kernels and the machine's load."""
    from dynscale._numba import thread_count

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return (
        f"CPU {fmt_time(cpu)} ({cpu / samples * 1e6:.1f} µs/sample, all threads); kernels "
        f"on {thread_count()} threads; load average {load:.1f} on {os.cpu_count()} CPUs"
    )


def speed_row(name: str, t: float, cpu: float, samples: int) -> Row:
    """A row of issue 12's time per sample (issue 20: a 10⁶-point path in seconds)."""
    per = t / samples
    ours = f"{fmt_time(t)} ({per * 1e6:.1f} µs/sample)"
    million = samples == MILLION
    target = f"≤ {PER_SAMPLE_TARGET_US:g} µs/sample"
    if million:
        target = f"≤ {fmt_time(MILLION_SECONDS)}"
    met = t <= MILLION_SECONDS if million else per * 1e6 <= PER_SAMPLE_TARGET_US
    return Row(name, ours, "—", "—", target, met, speed_note(cpu, samples))


def bench_panda_job(samples: int) -> Row:
    """scale() of the shipped Panda job (examples/panda.toml: torque and motor-speed limits,
    two rows per sample and joint), elastic, at ``samples``, its model loaded once."""
    import dynscale
    from dynscale.jobs import load_job

    job = load_job(Path(__file__).resolve().parents[1] / "examples" / "panda.toml")
    t, cpu = median_wall_cpu(
        lambda: dynscale.scale(job.robot, job.trajectory, job.limits, samples=samples), 3
    )
    return speed_row(f"speed: scale() of examples/panda.toml, {samples:,} samples", t, cpu, samples)


def bench_growth(robot, model, sizes: list[int]) -> list[Row]:
    """End-to-end scale() at growing sizes.

    Linear cost means the time per sample does not grow: each size is compared with the
    linear extrapolation of the best time per sample at a smaller size (a fixed overhead
    makes small runs dearer per sample, which is not growth).
    """
    import dynscale

    traj = trajectory()
    limits = np.asarray(model.effortLimit, dtype=float)
    rows, best = [], None
    for samples in sorted(sizes):
        repeats = max(1, min(7, 300_000 // samples))
        t, cpu = median_wall_cpu(
            lambda s=samples: dynscale.scale(robot, traj, limits, samples=s), repeats
        )
        per = t / samples
        ours = f"{fmt_time(t)} ({per * 1e6:.1f} µs/sample)"
        if samples >= 100_000:  # issue 12: the time per sample; issue 20: 10⁶ in seconds
            rows.append(speed_row(f"speed: scale(), {samples:,} samples", t, cpu, samples))
            if samples == 100_000:
                rows.append(bench_panda_job(samples))
        if best is None:
            rows.append(
                Row(f"growth: scale(), {samples:,} samples", ours, "—", "—", "(first size)", True)
            )
        else:
            ratio = per / best[1]
            rows.append(
                Row(
                    f"growth: scale(), {samples:,} samples",
                    ours,
                    f"{fmt_time(best[1] * samples)} (linear from {best[0]:,})",
                    f"{ratio:.2f}× per sample",
                    "≤ 1.3× (flat)",
                    ratio <= 1.3,
                )
            )
        if best is None or per < best[1]:
            best = (samples, per)
    return rows


def peak_rss_kib() -> int:
    """Peak resident set size of this process, KiB.

    Linux's VmHWM belongs to the address space, which execve replaces; ``ru_maxrss`` (of
    RUSAGE_SELF and RUSAGE_CHILDREN alike) carries the parent's high-water mark across
    fork and exec, so it is only the fallback.
    """
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1])
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


def child_memory(samples: int) -> None:
    """In a fresh process: peak RSS after set-up, then after scale() at ``samples``."""
    import dynscale

    robot, model = panda()
    traj = trajectory()
    limits = np.asarray(model.effortLimit, dtype=float)
    dynscale.scale(robot, traj, limits, samples=50)  # imports and caches, not the peak
    base = peak_rss_kib()
    dynscale.scale(robot, traj, limits, samples=samples)
    print(base, peak_rss_kib())


def bench_memory(samples: int) -> Row:
    out = subprocess.run(
        [sys.executable, __file__, "--child-memory", str(samples)],
        check=True,
        capture_output=True,
        text=True,
    )
    base_kib, peak_kib = (int(x) for x in out.stdout.split())
    base, peak = base_kib / 1024, peak_kib / 1024
    return Row(
        f"memory: scale(), {samples:,} samples",
        f"{peak:.0f} MB peak RSS",
        f"{base:.0f} MB after set-up",
        f"+{peak - base:.0f} MB",
        f"< {MEMORY_LIMIT_MB:.0f} MB peak",
        peak < MEMORY_LIMIT_MB,
        "fresh process (imports, model, a 50-sample warm-up), then one scale(); "
        "peak RSS (VmHWM) of that process",
    )


#: The groups of rows, in the order they run (``--only`` picks some).
GROUPS = (
    "memory",
    "jets",
    "feasible",
    "growth",
    "cli",
    "cli_panda",
    "verify",
    "io",
    "compile",
    "robust",
    "drives",
    "visco",
    "optimize",
    "sweep",
    "planner",
)


def io_rows(quick: bool) -> list[Row]:
    try:
        import rosbags  # noqa: F401  (the ros extra)
        import yaml  # noqa: F401
    except ImportError:
        print("io rows skipped: the ros extra (rosbags, PyYAML) is not installed", file=sys.stderr)
        return []
    from bench_io import bench_io

    return bench_io(3 if quick else 7)


def optimize_rows() -> list[Row]:
    try:
        import casadi  # noqa: F401  (the optimize extra)
    except ImportError:
        print("optimize rows skipped: casadi is not installed", file=sys.stderr)
        return []
    from bench_optimize import bench_optimize_rows

    return bench_optimize_rows()


def sweep_rows(quick: bool) -> list[Row]:
    try:
        import distributed  # noqa: F401  (the sweep extra)
    except ImportError:
        print("sweep rows skipped: distributed is not installed", file=sys.stderr)
        return []
    from bench_sweep import bench_sweep

    return bench_sweep(quick)


#: Groups measured by a script of their own: (module, function, repeats quick, repeats full);
#: repeats None for a function taking none.
SCRIPT_GROUPS = {
    "cli": ("bench_cli", "bench_cli", 5, 11),
    "cli_panda": ("bench_cli", "panda_rows", 1, 3),  # --plots --report, memory, CPU vs pin
    "verify": ("bench_verify", "bench_verify", 1, 3),
    "compile": ("bench_compile", "bench_compile", None, None),
    "robust": ("bench_robust", "bench_robust", 3, 7),
    "drives": ("bench_drives", "bench_drives", 3, 5),
    "visco": ("bench_visco", "bench_visco", 3, 5),  # issue 22 item 3: the damper's cost
}


def script_rows(group: str, quick: bool) -> list[Row]:
    """The rows of a group of :data:`SCRIPT_GROUPS`, its script imported when it runs."""
    import importlib

    module, name, fast, full = SCRIPT_GROUPS[group]
    bench = getattr(importlib.import_module(module), name)
    return bench() if fast is None else bench(fast if quick else full)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats, smaller growth")
    parser.add_argument("--markdown", type=Path, help="also write the results to this file")
    parser.add_argument(
        "--only", action="append", choices=GROUPS, help="run only this group of rows (repeatable)"
    )
    parser.add_argument("--child-memory", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child_memory:
        child_memory(args.child_memory)
        return 0

    info = machine()
    robot, model = panda()
    repeats = 7 if args.quick else 31
    sizes = [100, 1000, 10_000] if args.quick else [100, 1000, 10_000, 100_000, MILLION]
    wanted = set(args.only or GROUPS)
    rows: list[Row] = []
    memory = None
    if "memory" in wanted:
        memory = bench_memory(10_000 if args.quick else MEMORY_SAMPLES)  # while this one is small
    if "jets" in wanted:
        rows.append(bench_jets(robot, model, repeats))
    if "feasible" in wanted:
        rows.append(bench_feasible(robot, model, repeats, subset=200 if args.quick else 1000))
        from bench_roots import bench_roots

        rows += bench_roots(5 if args.quick else 11)  # degree-8 and degree-12 rows
    if "growth" in wanted:
        rows += bench_growth(robot, model, sizes)
    if memory is not None:
        rows.append(memory)
    for group in ("cli", "cli_panda", "verify", "io", "compile", "robust", "drives", "visco"):
        if group in wanted:
            rows += io_rows(args.quick) if group == "io" else script_rows(group, args.quick)
    if "optimize" in wanted:
        rows += optimize_rows()
    if "sweep" in wanted:
        rows += sweep_rows(args.quick)
    if "planner" in wanted:
        from planner_cases import planner_cases  # issue 18's ten cases: Λ per model, blend

        planner_cases(show=lambda line: print(line, file=sys.stderr))

    text = "\n".join(["Machine:", *(f"- {x}" for x in info), "", table(rows)])
    print(text)
    if args.markdown:
        args.markdown.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
