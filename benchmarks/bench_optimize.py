"""Benchmark rows of :func:`dynscale.timing.optimize_timing` (issue 12's targets).

``python benchmarks/bench_optimize.py`` prints the rows; :func:`bench_optimize_rows` returns
them as ``run.Row`` for ``benchmarks/run.py``. Each run is a fresh subprocess (its peak RSS
is measured), with the default options, as ``dynscale optimize`` runs them:

* Panda (``examples/panda.toml``), elastic and rigid: wall time of ``optimize_timing`` (the
  uniform optimum, the table, the levels, the continuous certificate and the simulation) and
  its T against the converged optimum (a long run at 384 intervals, recorded below);
* Case II elastic: wall time and T;
* Case I elastic: the time until a level's certified T is ≤ 0.2886 s (``target``).

The baselines are the previous implementation's times recorded in issue 12 on this machine
(it was replaced, not kept behind an option): Panda ~60-77 s for both models, stopped by its
50 s limit, 1.0 GB; Case II ~30 s, T = 0.97873 s; Case I 5.6 s to T ≤ 0.2886 s.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
PANDA = HERE.parent / "examples" / "panda.toml"

#: Converged optima of the Panda job: the best certified T of a long run (384 intervals,
#: levels = 6, level_rtol = 0), s. The default run is compared with these. (The NLP's T at
#: 192 intervals: 0.232562 and 0.230768 s; each doubling gains a third to a half of the
#: last, so the limits are about 0.23233 and 0.23033 s.)
PANDA_CONVERGED = {"elastic": 0.232398, "rigid": 0.230543}

#: The previous implementation's time per model, s, recorded in issue 12. The Panda's ~60-77 s
#: were for both models together: half of 60 s each is an estimate, and its ratio says so.
RECORDED = {
    "panda elastic": 30.0,
    "panda rigid": 30.0,
    "case II elastic": 30.0,
    "case I elastic": 5.6,
}

TARGETS = {
    # name: (seconds, T at most, baseline text)
    "panda elastic": (10.0, None, "~60-77 s both models, time limit hit, 1.0 GB (recorded)"),
    "panda rigid": (10.0, None, "(in the ~60-77 s above, recorded)"),
    "case II elastic": (5.0, 0.976, "~30 s, T = 0.97873 s (recorded)"),
    "case I elastic": (1.5, 0.2886, "5.6 s to T ≤ 0.2886 s (recorded)"),
}
MEMORY_MB = 500.0


def _one(name: str) -> dict:
    """Run one case in this process; the measurements as a dict."""
    import resource

    import dynscale
    from dynscale.timing import optimize_timing

    if name.startswith("panda"):
        from dynscale.jobs import load_job

        job = load_job(PANDA)
        robot, path, lims = job.robot, job.trajectory, tuple(job.limits)
    else:
        case = dynscale.paper_case(name.split()[1])
        robot, path, lims = case.robot, case.trajectory, case.limits
    model = name.split()[-1]
    kwargs: dict = {}
    stamps: list[float] = []
    start = time.perf_counter()

    def progress(line: str) -> None:
        if line.startswith("level"):
            stamps.append(time.perf_counter() - start)

    if name == "case I elastic":
        kwargs = dict(target=TARGETS[name][1], simulate=False, levels=4)
    res = optimize_timing(robot, path, lims, model=model, progress=progress, **kwargs)
    total = time.perf_counter() - start
    if name == "case I elastic":
        total = next(
            (
                t
                for t, lv in zip(stamps, res.levels, strict=False)
                if lv.certified_T <= TARGETS[name][1]
            ),
            float("inf"),
        )
    return {
        "T": res.T,
        "certified": bool(res.certified),
        "seconds": total,
        "levels": [(lv.intervals, lv.T, lv.solve_time) for lv in res.levels],
        "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
    }


def measure(name: str) -> dict:
    """Run one case in a fresh interpreter (for its own peak memory)."""
    out = subprocess.run(
        [sys.executable, str(Path(__file__).resolve()), "--one", name],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def _row_values(name: str, m: dict) -> tuple[str, bool]:
    seconds, t_max, _ = TARGETS[name]
    met = m["certified"] and m["seconds"] <= seconds and m["rss_mb"] <= MEMORY_MB
    note = f"T = {m['T']:.6f} s, peak {m['rss_mb']:.0f} MB"
    if t_max is not None:
        met = met and m["T"] <= t_max
    model = name.split()[-1]
    if name.startswith("panda"):
        best = PANDA_CONVERGED[model]
        if best is not None:
            gap = m["T"] / best - 1.0
            note += f", {100 * gap:.2f} % above the converged {best:.6f} s"
            met = met and gap <= 0.005
        else:
            met = False
    levels = ", ".join(f"{n}: {T:.5f} s in {t:.1f} s" for n, T, t in m["levels"])
    return f"{note}; each level's NLP T and time: {levels}", met


def bench_optimize_rows() -> list:
    """The rows for ``benchmarks/run.py``."""
    sys.path.insert(0, str(HERE))
    from run import Row, fmt_time

    rows = []
    for name, (seconds, t_max, baseline) in TARGETS.items():
        m = measure(name)
        note, met = _row_values(name, m)
        target = f"≤ {seconds:g} s" + (f", T ≤ {t_max} s" if t_max else ", within 0.5 %")
        ratio = "—"
        if np.isfinite(m["seconds"]):
            est = " (est.)" if name.startswith("panda") else ""
            ratio = f"{RECORDED[name] / m['seconds']:.1f}× faster{est}"
        rows.append(
            Row(f"optimize ({name})", fmt_time(m["seconds"]), baseline, ratio, target, met, note)
        )
    return rows


def bench_optimize():
    """The Case I row alone (what ``run.py`` appended before the four rows)."""
    return bench_optimize_rows()[-1]


def main() -> int:
    if len(sys.argv) == 3 and sys.argv[1] == "--one":
        print(json.dumps(_one(sys.argv[2])))
        return 0
    ok = True
    for name in TARGETS:
        m = measure(name)
        note, met = _row_values(name, m)
        ok &= met
        print(f"{name}: {m['seconds']:.2f} s, {'met' if met else 'MISSED'}; {note}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
