"""Round trip (issue 18, acceptance): an export of dynscale, built by the CLI and re-read as
``type = "samples"``, scales to λ_max = 1 within 1e-6 (optimize: its own timing).

One matrix over formats × sources × models; the fast suite runs a cover of it, the rest is
marked slow."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import tomli_w

ROBOT = {"model": "planar_2r", "gravity": True}
ELASTIC = {"stiffness": [100.0, 60.0], "rotor_inertia": 0.05}
LIMITS = {"torque": [90.0, 30.0]}

TRAJECTORIES = {
    "rest_to_rest": {"type": "rest_to_rest", "q0": [-1.2, 0.3], "qf": [0.6, 1.1], "duration": 1.0},
    "spline": {
        "type": "spline",
        "times": [0.0, 0.4, 1.0],
        "waypoints": [[-1.0, 0.2], [-0.3, 0.9], [0.5, 0.4]],
    },
    "path": {"type": "path", "file": "path.npz", "duration": 2.0},
}


def _cli(*argv: str) -> dict:
    proc = subprocess.run(
        [sys.executable, "-m", "dynscale.cli", *argv, "--json"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def _job(folder: Path, name: str, trajectory: dict, models: list[str]) -> Path:
    job = {
        "name": "rt",
        "models": models,
        "robot": ROBOT,
        "elasticity": ELASTIC,
        "trajectory": trajectory,
        "limits": LIMITS,
    }
    path = folder / f"{name}.toml"
    path.write_text(tomli_w.dumps(job))
    return path


def _path_file(folder: Path) -> None:
    """A smooth curve in joint space, 200 samples (the path job's input)."""
    s = np.linspace(0.0, 1.0, 200)
    q = np.column_stack([0.3 + 0.9 * s - 0.2 * np.sin(3 * s), -0.2 + 0.8 * s**2])
    np.savez(folder / "path.npz", t=2 * s, q=q, joint_names=np.array(["joint1", "joint2"]))


def _exported(name: str, suffix: str) -> str:
    """The file (or bag folder) the export of ``name`` + ``suffix`` writes."""
    return {".mcap": name, ".db3": f"{name}_db3"}.get(suffix, name + suffix)


def _reread(folder: Path, file: str, model: str) -> float:
    back = _job(folder, "back", {"type": "samples", "file": file}, [model])
    return _cli("scale", str(back))["cases"]["rt"][model]["lambda_max"]


def _scale_round_trip(tmp_path: Path, kind: str, model: str, suffix: str) -> float:
    _path_file(tmp_path)
    job = _job(tmp_path, "job", TRAJECTORIES[kind], ["elastic", "rigid"])
    out = _cli("scale", str(job), "--model", model, "--export", str(tmp_path / f"motion{suffix}"))
    assert out["export"]["lam"] == out["cases"]["rt"][model]["lambda_max"]
    return _reread(tmp_path, _exported("motion", suffix), model)


#: (source, model, format): every export of the command line, in every format. The fast
#: suite runs each format and each source at least once, for both models; the rest is slow.
SOURCES = (*TRAJECTORIES, "optimize")
FORMATS = (".csv", ".npz", ".yaml", ".mcap", ".db3")
MATRIX = [(k, m, f) for k in SOURCES for m in ("elastic", "rigid") for f in FORMATS]
FAST = [
    ("rest_to_rest", "elastic", ".csv"),
    ("rest_to_rest", "rigid", ".yaml"),
    ("spline", "elastic", ".npz"),
    ("spline", "elastic", ".db3"),
    ("path", "elastic", ".yaml"),
    ("path", "rigid", ".mcap"),
    ("optimize", "elastic", ".csv"),
    ("optimize", "elastic", ".mcap"),
    ("optimize", "rigid", ".npz"),
]
SLOW = [case for case in MATRIX if case not in FAST]


def _round_trip(tmp_path: Path, kind: str, model: str, suffix: str) -> float:
    if kind == "optimize":
        return _optimize_round_trip(tmp_path, model, suffix)
    return _scale_round_trip(tmp_path, kind, model, suffix)


@pytest.mark.parametrize(("kind", "model", "suffix"), FAST)
def test_export_reads_back_at_lambda_max_1(tmp_path, kind, model, suffix):
    """The motion exported at λ_max (optimize: its own timing), read back, has λ_max = 1:
    the file is the motion, also between its samples (q⁽³⁾ and q⁽⁴⁾ of a ROS export in its
    jerk message; steps halved where the motion changes faster than they resolve)."""
    assert _round_trip(tmp_path, kind, model, suffix) == pytest.approx(1.0, abs=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize(("kind", "model", "suffix"), SLOW)
def test_export_reads_back_at_lambda_max_1_every_format(tmp_path, kind, model, suffix):
    assert _round_trip(tmp_path, kind, model, suffix) == pytest.approx(1.0, abs=1e-6)


def _optimize_round_trip(tmp_path: Path, model: str, suffix: str) -> float:
    """At the default 1 kHz: the optimized timing's q⁽⁴⁾ rises within the first millisecond
    and q⁽⁵⁾ steps at its knots, which the export samples (0.99983 before)."""
    job = _job(tmp_path, "job", TRAJECTORIES["rest_to_rest"], [model])
    argv = ["optimize", str(job), "--model", model, "--levels", "1"]
    out = _cli(*argv, "--export", str(tmp_path / f"fast{suffix}"))
    assert out[model]["certified"] is True
    return _reread(tmp_path, _exported("fast", suffix), model)
