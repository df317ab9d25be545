"""Benchmark rows of :func:`dynscale.timing.optimize_timing` against TOPP-RA (issue 20).

``python benchmarks/bench_optimize.py`` prints the rows; :func:`bench_optimize_rows` returns
them as ``run.Row`` for ``benchmarks/run.py``. Each path runs in a fresh subprocess (its peak
RSS is measured), with the library's default options:

* four paths, each against TOPP-RA's rigid optimum measured in the same process
  (:func:`dynscale.timing.toppra_rigid`: TOPP-RA 0.6, ConstAccel parametrizer, interpolation
  discretization, N = 2000 intervals, the rotor inertia in the rigid rows as armature; the
  best of 3 warm runs): the Panda line (``examples/panda.toml``), the Panda through 4
  waypoints (``examples/panda_path.toml``), the UR5 through 5 (``examples/ur5_tour.toml``)
  and the Panda through 12 (``examples/panda_tour.toml``, 6.4 rad). Target: dynscale's
  rigid and elastic runs each take at most 10 times TOPP-RA's time, both certified, and the
  rigid T is at most 0.5 % above TOPP-RA's;
* growth: the rigid optimum of Panda paths through 3, 6, 12 and 24 waypoints (the tour's
  waypoints, repeated), time per path segment against the linear extrapolation of the best
  time per segment at a smaller size (≤ 1.3×);
* Case II and Case I elastic, as before: Case II's time and T, and the time until a level's
  certified T of Case I is ≤ 0.2886 s, against the times recorded in issue 12.

``--only NAME`` runs the rows whose name contains NAME (``python bench_optimize.py --only
ur5``). ``--converged`` (a long run, not part of ``make bench``) prints, for each of the four
paths and both models, the default result beside the converged optimum: the same path with
:data:`CONVERGED` options (levels down to ``level_rtol`` 1e-4), its T,
the gap of the default T above it in %, both times, and the optimum extrapolated from its
last two levels (each level about halves the gap, so T∞ ≈ T_L − (T_(L−1) − T_L)).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
EXAMPLES = HERE.parent / "examples"

#: The paths set against TOPP-RA: row name -> job file.
PATHS = {
    "panda line": "panda.toml",
    "panda 4 waypoints": "panda_path.toml",
    "ur5 5 waypoints": "ur5_tour.toml",
    "panda 12 waypoints": "panda_tour.toml",
}
#: Waypoint counts of the growth rows (rigid model).
GROWTH = (3, 6, 12, 24)
RATIO_MAX = 10.0  # dynscale's time / TOPP-RA's, at most
RIGID_GAP = 0.005  # dynscale's rigid T above TOPP-RA's, at most
GROWTH_MAX = 1.3  # time per segment against the linear extrapolation, at most

#: The previous implementation's times recorded in issue 12 on this machine.
CASES = {
    # name: (seconds, T at most, recorded seconds, baseline text)
    "case II elastic": (5.0, 0.976, 30.0, "~30 s, T = 0.97873 s (recorded)"),
    "case I elastic": (1.5, 0.2886, 5.6, "5.6 s to T ≤ 0.2886 s (recorded)"),
}
MEMORY_MB = 500.0
#: Options of the converged optimum of ``--converged``, by model: levels down to a gain of
#: 1e-4 (the elastic levels are uniform: 7 of them reach 768 intervals; rigid, adaptive).
CONVERGED = {
    "rigid": {"levels": 14, "level_rtol": 1e-4, "simulate": False},
    "elastic": {"levels": 7, "level_rtol": 1e-4, "simulate": False},
}


def _peak_mb() -> float:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _timed(robot, path, lims, model: str, **kwargs) -> dict:
    from dynscale.timing import optimize_timing

    start, cpu = time.perf_counter(), time.process_time()
    res = optimize_timing(robot, path, lims, model=model, **kwargs)
    return {
        "T": res.T,
        "certified": bool(res.certified),
        "simulated": res.simulation is not None,
        "seconds": time.perf_counter() - start,
        "cpu": time.process_time() - cpu,
        "levels": [(lv.intervals, lv.T, lv.solve_time, lv.certified_T) for lv in res.levels],
    }


def _toppra(robot, path, lims) -> dict:
    from dynscale.timing import toppra_rigid

    topp, times, cpu = None, [], []
    for _ in range(4):  # the first run warms the caches
        start, cpu0 = time.perf_counter(), time.process_time()
        topp = toppra_rigid(robot, path, lims, gridpoints=2001)
        times.append(time.perf_counter() - start)
        cpu.append(time.process_time() - cpu0)
    assert topp is not None and topp.success, "TOPP-RA found no timing"
    return {"T": topp.T, "seconds": min(times[1:]), "cpu": min(cpu[1:])}


def tour_path(waypoints: int):
    """A Panda path through ``waypoints`` of the 12-waypoint tour's points, repeated."""
    import tomllib

    from dynscale import SplineTrajectory

    table = tomllib.loads((EXAMPLES / "panda_tour.toml").read_text())["trajectory"]
    loop = np.array(table["waypoints"], dtype=float)[:-1]  # the tour ends where it starts
    points = loop[np.arange(waypoints) % loop.shape[0]]
    return SplineTrajectory(0.5 * np.arange(waypoints), points, degree=5, rest=True)


def _one(name: str) -> dict:
    """Run one row's measurements in this process."""
    import dynscale
    from dynscale.jobs import load_job

    if name in PATHS:
        job = load_job(EXAMPLES / PATHS[name])
        robot, path, lims = job.robot, job.trajectory, tuple(job.limits)
        out = {"toppra": _toppra(robot, path, lims)}
        for model in ("rigid", "elastic"):
            out[model] = _timed(robot, path, lims, model)
    elif name.startswith("growth"):
        job = load_job(EXAMPLES / "panda_tour.toml")
        path = tour_path(int(name.split()[1]))
        out = {"rigid": _timed(job.robot, path, tuple(job.limits), "rigid", simulate=False)}
    else:
        case = dynscale.paper_case(name.split()[1])
        target = CASES[name][1]
        stamps: list[float] = []
        start = time.perf_counter()

        def progress(line: str) -> None:
            if line.startswith("level"):
                stamps.append(time.perf_counter() - start)

        kwargs: dict = {"progress": progress}
        if name == "case I elastic":
            kwargs.update(target=target, simulate=False, levels=4)
        m = _timed(case.robot, case.trajectory, case.limits, "elastic", **kwargs)
        if name == "case I elastic":  # until the first level certified at the target
            m["seconds"] = next(
                (t for t, lv in zip(stamps, m["levels"], strict=False) if lv[3] <= target),
                float("inf"),
            )
        out = {"elastic": m}
    out["rss_mb"] = _peak_mb()
    return out


def _converged(name: str) -> dict:
    """The default and the converged run of one path, both models, in this process."""
    from dynscale.jobs import load_job

    job = load_job(EXAMPLES / PATHS[name])
    robot, path, lims = job.robot, job.trajectory, tuple(job.limits)
    out: dict = {"toppra": _toppra(robot, path, lims)}
    for model in ("rigid", "elastic"):
        out[model] = {
            "default": _timed(robot, path, lims, model),
            "converged": _timed(robot, path, lims, model, **CONVERGED[model]),
        }
    return out


def converged_lines(name: str, m: dict) -> list[str]:
    """The default result beside the converged optimum of one path, a line per model."""
    lines = []
    for model in ("rigid", "elastic"):
        d, c = m[model]["default"], m[model]["converged"]
        nlp = [T for _, T, _, _ in c["levels"]]
        extra = 2 * nlp[-1] - nlp[-2] if len(nlp) > 1 else nlp[-1]
        lines.append(
            f"{name}, {model}: default T = {d['T']:.5f} s in {d['seconds']:.1f} s "
            f"(CPU {d['cpu']:.1f} s); converged T = {c['T']:.5f} s in {c['seconds']:.1f} s "
            f"(CPU {c['cpu']:.1f} s, {c['levels'][-1][0]} intervals, certified "
            f"{c['certified']}); default {100 * (d['T'] / c['T'] - 1):+.3f} % above it; "
            f"extrapolated T∞ = {extra:.5f} s; TOPP-RA rigid {m['toppra']['T']:.5f} s "
            f"(converged {100 * (c['T'] / m['toppra']['T'] - 1):+.3f} %)"
        )
    return lines


def measure(name: str, how: str = "--one") -> dict:
    """Run one row in a fresh interpreter (for its own peak memory)."""
    out = subprocess.run(
        [sys.executable, str(Path(__file__).resolve()), how, name],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def _levels(m: dict) -> str:
    return ", ".join(f"{n}: {T:.5f} s in {t:.1f} s" for n, T, t, _ in m["levels"])


def path_row(name: str, m: dict, fmt_time) -> tuple:
    """(name, ours, baseline, ratio, target, met, note) of a path against TOPP-RA."""
    topp, rigid, elastic = m["toppra"], m["rigid"], m["elastic"]
    ratios = [rigid["seconds"] / topp["seconds"], elastic["seconds"] / topp["seconds"]]
    gap = rigid["T"] / topp["T"] - 1.0
    met = (
        max(ratios) <= RATIO_MAX
        and gap <= RIGID_GAP
        and all(x["certified"] and x["simulated"] for x in (rigid, elastic))
        and m["rss_mb"] <= MEMORY_MB
    )
    ours = (
        f"rigid {rigid['T']:.4f} s in {fmt_time(rigid['seconds'])}, "
        f"elastic {elastic['T']:.4f} s in {fmt_time(elastic['seconds'])}"
    )
    elastic_gap = elastic["T"] / topp["T"] - 1.0
    note = (
        f"rigid T {100 * gap:+.2f} % from TOPP-RA's, elastic T {100 * elastic_gap:+.2f} %; "
        f"CPU rigid {rigid['cpu']:.1f} s, elastic {elastic['cpu']:.1f} s, "
        f"TOPP-RA {topp['cpu']:.2f} s; peak {m['rss_mb']:.0f} MB; "
        f"levels (NLP T, time) rigid: {_levels(rigid)}; elastic: {_levels(elastic)}"
    )
    return (
        f"optimize vs TOPP-RA ({name})",
        ours,
        f"TOPP-RA rigid {topp['T']:.4f} s in {fmt_time(topp['seconds'])}",
        f"{ratios[0]:.1f}× / {ratios[1]:.1f}×",
        f"≤ {RATIO_MAX:g}× its time, rigid T ≤ +{100 * RIGID_GAP:g} %",
        met,
        note,
    )


def growth_rows(ms: dict[int, dict], fmt_time) -> list[tuple]:
    """Rows of the rigid optimum's time per path segment at growing waypoint counts."""
    rows, best = [], None
    for n in sorted(ms):
        m = ms[n]["rigid"]
        per = m["seconds"] / (n - 1)
        ours = f"{fmt_time(m['seconds'])} ({fmt_time(per)}/segment), T = {m['T']:.4f} s"
        note = f"levels: {_levels(m)}"
        if best is None:
            rows.append((f"growth: optimize, {n} waypoints", ours, "—", "—", "(first)", True, note))
        else:
            ratio = per / best[1]
            rows.append(
                (
                    f"growth: optimize, {n} waypoints",
                    ours,
                    f"{fmt_time(best[1] * (n - 1))} (linear from {best[0]})",
                    f"{ratio:.2f}× per segment",
                    f"≤ {GROWTH_MAX:g}× (linear)",
                    ratio <= GROWTH_MAX and m["certified"],
                    note,
                )
            )
        if best is None or per < best[1]:
            best = (n, per)
    return rows


def case_row(name: str, m: dict, fmt_time) -> tuple:
    seconds, t_max, recorded, baseline = CASES[name]
    e = m["elastic"]
    met = e["certified"] and e["seconds"] <= seconds and e["T"] <= t_max
    ratio = f"{recorded / e['seconds']:.1f}× faster" if np.isfinite(e["seconds"]) else "—"
    note = f"T = {e['T']:.6f} s, peak {m['rss_mb']:.0f} MB; levels: {_levels(e)}"
    target = f"≤ {seconds:g} s, T ≤ {t_max} s"
    return (f"optimize ({name})", fmt_time(e["seconds"]), baseline, ratio, target, met, note)


def row_names() -> list[str]:
    return [*PATHS, *(f"growth {n}" for n in GROWTH), *CASES]


def bench_rows(only: str = "") -> list[tuple]:
    """Every row (or those whose name contains ``only``) as tuples of ``run.Row``'s fields."""
    sys.path.insert(0, str(HERE))
    from run import fmt_time

    names = [n for n in row_names() if only in n]
    ms = {name: measure(name) for name in names}
    rows = [path_row(n, ms[n], fmt_time) for n in PATHS if n in ms]
    growth = {int(n.split()[1]): m for n, m in ms.items() if n.startswith("growth")}
    rows += growth_rows(growth, fmt_time) if growth else []
    rows += [case_row(n, ms[n], fmt_time) for n in CASES if n in ms]
    return rows


def bench_optimize_rows(only: str = "") -> list:
    """The rows for ``benchmarks/run.py``."""
    from run import Row

    return [Row(*row) for row in bench_rows(only)]


def _arguments() -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        description="optimize against TOPP-RA on the benchmark paths, growth and Cases I/II"
    )
    parser.add_argument("--only", default="", help="only the rows whose name holds this text")
    parser.add_argument(
        "--converged", action="store_true", help="long runs: the converged optimum of each path"
    )
    # One row in this fresh interpreter (what ``measure`` runs), printed as JSON.
    parser.add_argument("--one", metavar="ROW", help=argparse.SUPPRESS)
    parser.add_argument("--one-converged", metavar="ROW", help=argparse.SUPPRESS)
    return parser.parse_args()


def main() -> int:
    args = _arguments()
    if args.one is not None:
        print(json.dumps(_one(args.one)))
        return 0
    if args.one_converged is not None:
        print(json.dumps(_converged(args.one_converged)))
        return 0
    if args.converged:
        for name in (n for n in PATHS if args.only in n):
            print("\n".join(converged_lines(name, measure(name, "--one-converged"))), flush=True)
        return 0
    ok = True
    for name, ours, base, ratio, target, met, note in bench_rows(args.only):
        ok &= met
        print(f"{name}: {ours}; {base}; {ratio}; {target}: {'met' if met else 'MISSED'}; {note}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
