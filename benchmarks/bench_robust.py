"""Benchmark rows of robust scaling: a parameter box of 32 vertex models against one model.

``python benchmarks/bench_robust.py`` prints the rows; :func:`bench_robust` returns them as
``run.Row`` objects for ``benchmarks/run.py``. The robot is the Panda of
``examples/panda.toml`` with viscous friction added on both sides (Fq = Fθ = 0.5 N·m·s/rad,
so that every kind of the box changes the limits: 2^5 = 32 vertex models); the box is
K ±20 %, J ±10 %, Fθ and Fq ±20 % and a 0-3 kg payload. In the same run, interleaved:
``scale`` at 1000 samples and ``scale_certified`` (a job file's default), each robust (the
nominal result beside it included) against the nominal one alone. Before timing, the robust
Λ is checked against the intersection of the 32 vertex models' Λ, each scaled on its own.
Target (issue 21): robust ``scale`` at most 8× the nominal one.

The ``optimize`` row: :func:`dynscale.optimize_timing` of ``examples/panda_uncertain.toml``
(K ±20 %, J ±10 %, a 0-3 kg payload: 8 vertex models) with its box against the same job
without it, both at :data:`OPTIMIZE_LEVELS` levels (the same work per level; a time limit
would cut the slower one short) and the elastic model, one run each in the same process
after a warm-up of the nominal one. Target: robust ``optimize`` at most 4× the nominal one.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TARGET = 8.0
SAMPLES = 1000
OPTIMIZE_TARGET = 4.0
OPTIMIZE_LEVELS = 2


def problem():
    """(robot, trajectory, limits, box) of the bench."""
    import dynscale
    from dynscale.jobs import load_job

    job = load_job(ROOT / "examples" / "panda.toml")
    robot = job.robot.with_parameters(link_friction=0.5, motor_friction=0.5)
    box = dynscale.Uncertainty(
        stiffness=[0.8, 1.2],
        rotor_inertia=[0.9, 1.1],
        motor_friction=[0.8, 1.2],
        link_friction=[0.8, 1.2],
        payload_mass=[0.0, 3.0],
        payload_com=[0.0, 0.0, 0.207],
        payload_frame="panda_link7",
    )
    return robot, job.trajectory, job.limits, box


def check(robot, traj, limits, box) -> tuple[float, float, int, int]:
    """Robust λ_max, nominal λ_max, rows solved and all vertex rows; refuses a robust Λ that
    is not the intersection of the vertex models' Λ."""
    import dynscale
    from dynscale.uncertainty import vertex_models

    robust = dynscale.scale(robot, traj, limits, samples=SAMPLES, uncertainty=box)
    vertices = vertex_models(box, robot, "elastic")
    assert len(vertices) == 32 == robust.vertices
    want = dynscale.IntervalSet.positive()
    for v in vertices:
        want = want & dynscale.scale(v.robot, traj, limits, samples=SAMPLES).feasible
    got = np.r_[robust.feasible.lo, robust.feasible.hi]
    assert np.allclose(got, np.r_[want.lo, want.hi], rtol=1e-12, atol=0), (robust.feasible, want)
    assert robust.nominal is not None
    return (
        robust.lambda_max,
        robust.nominal.lambda_max,
        robust.rows.coeffs.shape[0],
        (32 * robust.nominal.rows.coeffs.shape[0]),
    )


def measure(repeats: int) -> dict[str, tuple[float, float, float, float]]:
    """Median seconds (robust, nominal) of each row, interleaved run by run: wall clock,
    then CPU time of the process (time.process_time, less moved by other processes)."""
    import dynscale

    robot, traj, limits, box = problem()
    calls = {
        "scale": (
            lambda: dynscale.scale(robot, traj, limits, samples=SAMPLES, uncertainty=box),
            lambda: dynscale.scale(robot, traj, limits, samples=SAMPLES),
        ),
        "scale_certified": (
            lambda: dynscale.scale_certified(robot, traj, limits, uncertainty=box),
            lambda: dynscale.scale_certified(robot, traj, limits),
        ),
    }
    out = {}
    for name, (robust, nominal) in calls.items():
        robust(), nominal()  # warm
        times: tuple[list[float], ...] = ([], [], [], [])
        for _ in range(repeats):
            for k, fn in enumerate((robust, nominal)):
                start, cpu = time.perf_counter(), time.process_time()
                fn()
                times[k].append(time.perf_counter() - start)
                times[k + 2].append(time.process_time() - cpu)
        wall_r, wall_n, cpu_r, cpu_n = (float(np.median(x)) for x in times)
        out[name] = (wall_r, wall_n, cpu_r, cpu_n)
    return out


def optimize_row():
    """The robust optimize row (None without casadi)."""
    try:
        import casadi  # noqa: F401  (the optimize extra)
    except ImportError:
        print("robust optimize row skipped: casadi is not installed", file=sys.stderr)
        return None
    from dynscale.jobs import load_job
    from dynscale.timing import optimize_timing
    from run import Row, fmt_time

    job = load_job(ROOT / "examples" / "panda_uncertain.toml")
    kw = dict(levels=OPTIMIZE_LEVELS, initial_intervals=8, simulate=False)
    optimize_timing(job.robot, job.trajectory, job.limits, **kw)  # warm
    seconds, cpu, results = [], [], []
    for box in (job.uncertainty, None):
        start, used = time.perf_counter(), time.process_time()
        results.append(
            optimize_timing(
                job.robot, job.trajectory, job.limits, uncertainty=box, levels=OPTIMIZE_LEVELS
            )
        )
        seconds.append(time.perf_counter() - start)
        cpu.append(time.process_time() - used)
    (robust, nominal), ratio = results, seconds[0] / seconds[1]
    assert robust.certified and nominal.certified and robust.T >= nominal.T
    return Row(
        f"robust optimize: uncertain Panda, {robust.vertices} vertex models",
        fmt_time(seconds[0]),
        f"{fmt_time(seconds[1])} (nominal)",
        f"{ratio:.1f}×",
        f"≤ {OPTIMIZE_TARGET:g}× nominal",
        ratio <= OPTIMIZE_TARGET,
        f"T {robust.T:.6g} s robust, {nominal.T:.6g} s nominal (elastic, {OPTIMIZE_LEVELS} "
        f"levels, simulated at every vertex); one run each; CPU {fmt_time(cpu[0])} against "
        f"{fmt_time(cpu[1])}, {cpu[0] / cpu[1]:.1f}×",
    )


def bench_robust(repeats: int = 5) -> list:
    """The rows for ``benchmarks/run.py``."""
    sys.path.insert(0, str(Path(__file__).parent))
    from run import Row, fmt_time

    robot, traj, limits, box = problem()
    robust_max, nominal_max, solved, rows = check(robot, traj, limits, box)
    out = []
    for name, (robust, nominal, cpu_robust, cpu_nominal) in measure(repeats).items():
        ratio = robust / nominal
        where = f"{SAMPLES} samples" if name == "scale" else "certified"
        out.append(
            Row(
                f"robust {name}: Panda, 32 vertex models, {where}",
                fmt_time(robust),
                f"{fmt_time(nominal)} (nominal)",
                f"{ratio:.1f}×",
                f"≤ {TARGET:g}× nominal" if name == "scale" else "—",
                ratio <= TARGET if name == "scale" else True,
                f"λ_max {robust_max:.6g} robust, {nominal_max:.6g} nominal; {solved:,} of "
                f"{rows:,} vertex rows solved at {SAMPLES} samples (the rest implied); median "
                f"of {repeats}, interleaved; CPU {fmt_time(cpu_robust)} against "
                f"{fmt_time(cpu_nominal)}, {cpu_robust / cpu_nominal:.1f}×",
            )
        )
    row = optimize_row()
    return out if row is None else [*out, row]


def main() -> int:
    sys.path.insert(0, str(Path(__file__).parent))
    from run import table

    print(table(bench_robust()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
