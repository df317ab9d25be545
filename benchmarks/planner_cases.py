"""The ten planner cases of issue 18: Λ per model and the blend sensitivity, for each.

``python benchmarks/planner_cases.py`` generates, in a temporary folder, the planner output
the tests generate (tests/test_io_path_planners.py, tests/test_round_trip.py) for the planar
2R arm with K = (100, 60) N·m/rad, J = 0.05 kg·m² and |u| ≤ (90, 30) N·m, reads each as
a job (``type = "path"`` or ``"samples"``) and prints, per case, Λ of the elastic and the
rigid model (or the refusal), and for a blended path the sensitivity line (λ_max at the
blend and at a tenth of it). :func:`planner_cases` returns them as (case, result) pairs;
``make bench`` prints them too.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from planners import WAYPOINTS, chain, s_curve, toppra

ELASTIC = {"stiffness": [100.0, 60.0], "rotor_inertia": 0.05}
LIMITS = {"torque": [90.0, 30.0]}
MODELS = ("elastic", "rigid")


def _job(trajectory: dict, models=MODELS) -> dict:
    return {
        "robot": {"model": "planar_2r", "gravity": True},
        "elasticity": ELASTIC,
        "trajectory": trajectory,
        "limits": LIMITS,
        "models": list(models),
    }


def moveit_10hz() -> tuple:
    """44 points at 10 Hz, a trapezoidal velocity profile along a quintic path."""
    t = np.arange(44) / 10.0
    total, ramp = t[-1], 0.25 * t[-1]
    vmax = 1.0 / (total - ramp)
    up, down = 0.5 * vmax / ramp * t**2, 1.0 - 0.5 * vmax / ramp * (total - t) ** 2
    u = np.where(t < ramp, up, np.where(t > total - ramp, down, vmax * (t - 0.5 * ramp)))
    coef = np.random.default_rng(11).uniform(-0.5, 0.5, (6, 2))
    return t, np.polynomial.polynomial.polyval(u, coef).T


def ruckig_pass_through(rate: float = 500.0) -> tuple:
    """Each joint its own jerk-limited profile, with other phase lengths (as a per-joint
    synchronised planner makes): the geometry's third derivative jumps while moving."""
    t, s1 = s_curve(2.0, rate)
    _, s2 = s_curve(2.0, rate, phases=(1, 2, 1, 1, 1, 2, 1))
    return t, np.column_stack([0.3 + 0.9 * s1, -0.2 + 0.8 * s2])


def noisy(count: int = 20_000) -> tuple:
    t = np.linspace(0.0, 2.0, count)
    u = 0.5 - 0.5 * np.cos(np.pi * t / 2.0)
    clean = np.column_stack([0.3 + 0.8 * u + 0.1 * np.sin(3 * u), -0.2 + 0.8 * u**2])
    return t, clean + 1e-5 * np.random.default_rng(5).standard_normal(clean.shape)


def _export(folder: Path, command: str, file: str) -> str:
    """A dynscale export (scale at λ_max, or optimize) of a rest-to-rest job, to re-read."""
    import tomli_w

    rest = {"type": "rest_to_rest", "q0": [-1.2, 0.3], "qf": [0.6, 1.1], "duration": 1.0}
    job = folder / f"{command}.toml"
    job.write_text(tomli_w.dumps({"name": "x", **_job(rest, ["elastic"])}))
    argv = [sys.executable, "-m", "dynscale.cli", command, str(job), "--export"]
    extra = ["--levels", "1"] if command == "optimize" else []
    subprocess.run([*argv, str(folder / file), *extra], check=True, capture_output=True)
    return file


def cases(folder: Path) -> list[tuple[str, dict]]:
    """(name, job table) of the ten cases, their files written to ``folder``."""

    def npz(name: str, data: tuple) -> str:
        np.savez(folder / name, t=data[0], q=data[1])
        return name

    t, s = s_curve(1.5, 500.0)
    line = (t, np.array([0.3, -0.2]) + np.outer(s, [0.8, 0.9]))
    a, b, c = np.array([0.3, -0.2]), np.array([0.9, 0.1]), np.array([1.1, 0.7])
    tp, sc = npz("tp.npz", toppra(WAYPOINTS)), npz("sc.npz", line)
    mv, rk = npz("mv.npz", moveit_10hz()), npz("rk.npz", ruckig_pass_through())
    sg, rv = (
        npz("sg.npz", chain([a, b, c], 1.0, 500.0)),
        npz("rv.npz", chain([a, b, a], 1.0, 500.0)),
    )
    return [
        ("TOPP-RA, 5 waypoints", {"type": "path", "file": tp}),
        ("TOPP-RA, 5 waypoints, blend 1e-3", {"type": "path", "file": tp, "blend": 1e-3}),
        ("jerk-limited S-curve, path", {"type": "path", "file": sc}),
        ("jerk-limited S-curve, samples", {"type": "samples", "file": sc}),
        ("stop-and-go chain", {"type": "path", "file": sg}),
        ("reversing path", {"type": "path", "file": rv}),
        ("10 Hz MoveIt-style", {"type": "path", "file": mv, "tolerance": 2e-3}),
        ("Ruckig-like pass-through, blend 1e-3", {"type": "path", "file": rk, "blend": 1e-3}),
        ("noisy samples (1e-5 rad, 20,000)", {"type": "path", "file": npz("nz.npz", noisy())}),
        (
            "optimize export, YAML",
            {"type": "samples", "file": _export(folder, "optimize", "o.yaml")},
        ),
    ]


def run_case(table: dict, folder: Path) -> dict:
    """Λ per model (or the refusal) and the blend sensitivity line of one case; a job that
    the elastic model refuses is run for the rigid one alone."""
    from dynscale.errors import InputError
    from dynscale.jobs import job_from_dict

    out: dict = {}
    for models in (MODELS, ("rigid",)):
        try:
            result = job_from_dict(_job(table, models), base=folder).run()
        except InputError as e:
            for m in models:
                out.setdefault(m, f"refused: {str(e)[:200]} ...")
            continue
        for m in models:
            out[m] = f"Λ = {result[m].feasible}"
        if result.blend is not None:
            out["blend"] = "; ".join(result.blend.lines())
        if len(result.segments) > 1:
            out["segments"] = len(result.segments)
        break
    return out


def planner_cases(show: Callable[[str], None] = print) -> list[tuple[str, dict]]:
    rows = []
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        for label, table in cases(folder):
            got = run_case(table, folder)
            rows.append((label, got))
            show(f"{label}:")
            for key, value in got.items():
                show(f"    {key}: {value}")
    return rows


def main() -> int:
    planner_cases()
    return 0


if __name__ == "__main__":
    sys.exit(main())
