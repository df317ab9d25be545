"""Sweeps in one process: sweep files, task expansion, rows against dynscale scale, errors."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import dynscale
from dynscale.cli import main
from dynscale.sweep import iter_tasks, load_sweep, read_results, run_sweep, sweep_from_dict

ROOT = Path(__file__).resolve().parents[1]
URDF = ROOT / "src" / "dynscale" / "data" / "planar_2r.urdf"

JOB = """
[robot]
model = "planar_2r"
gravity = false
[elasticity]
stiffness = {stiffness}
rotor_inertia = {rotor_inertia}
[trajectory]
type = "rest_to_rest"
units = "deg"
q0 = [-90, 0]
qf = [30, 60]
duration = {duration}
[limits]
torque = {torque}
"""
BASE = {"stiffness": 100.0, "rotor_inertia": 0.05, "duration": 1.0, "torque": "[90, 30]"}
#: Columns that differ between runs of the same task (wall time).
TIMED = ["run_time"]


def write_job(folder: Path, name: str = "job.toml", **values) -> Path:
    path = folder / name
    path.write_text(JOB.format(**{**BASE, **values}), encoding="utf-8")
    return path


def write_sweep(folder: Path, text: str, name: str = "sweep.toml") -> Path:
    write_job(folder)
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


GRID = """
base = "job.toml"
samples = 51
[vary]
"elasticity.stiffness" = {start = 50, stop = 5000, num = 3, scale = "log"}
"elasticity.rotor_inertia" = [[0.05, 0.05], [0.2, 0.1]]
"trajectory.duration" = [0.6, 1.0]
"""


def same_table(a: pd.DataFrame, b: pd.DataFrame) -> None:
    """Row for row, every column but wall times (lists compared as lists)."""
    a, b = a.drop(columns=TIMED), b.drop(columns=TIMED)
    assert list(a.columns) == list(b.columns) and len(a) == len(b)
    for col in a.columns:
        x, y = a[col].tolist(), b[col].tolist()
        x = [list(v) if isinstance(v, np.ndarray) else v for v in x]
        y = [list(v) if isinstance(v, np.ndarray) else v for v in y]
        assert pd.Series(x, dtype=object).equals(pd.Series(y, dtype=object)), col


# -- sweep files and tasks -------------------------------------------------------------------


def test_grid_expansion_values_and_ids(tmp_path):
    sweep = load_sweep(write_sweep(tmp_path, GRID))
    tasks = list(iter_tasks(sweep))
    assert sweep.size == len(tasks) == 3 * 2 * 2
    ks = sorted({t.params["elasticity.stiffness"] for t in tasks})
    assert np.allclose(ks, [50.0, 500.0, 5000.0])
    assert {tuple(t.params["elasticity.rotor_inertia"]) for t in tasks} == {
        (0.05, 0.05),
        (0.2, 0.1),
    }
    assert len({t.id for t in tasks}) == len(tasks)  # ids tell the tasks apart
    assert [t.id for t in iter_tasks(load_sweep(sweep.path))] == [t.id for t in tasks]
    # the id covers the full parameters: other run settings, other ids
    text = GRID.replace("samples = 51", "samples = 52")
    other = load_sweep(write_sweep(tmp_path, text, "b.toml"))
    assert not {t.id for t in iter_tasks(other)} & {t.id for t in tasks}


def test_zip_and_random(tmp_path):
    zipped = load_sweep(
        write_sweep(
            tmp_path,
            'base = "job.toml"\ncombine = "zip"\n[vary]\n"elasticity.stiffness" = [50, 60, 70]\n'
            '"trajectory.duration" = {start = 0.5, stop = 1.5, num = 3}\n',
        )
    )
    pairs = [
        (t.params["elasticity.stiffness"], t.params["trajectory.duration"])
        for t in iter_tasks(zipped)
    ]
    assert pairs == [(50.0, 0.5), (60.0, 1.0), (70.0, 1.5)]
    text = (
        'base = "job.toml"\nrandom = {n = 200, seed = 3}\n[vary]\n'
        '"elasticity.stiffness" = {start = [10, 100], stop = [1000, 200], scale = "log"}\n'
        '"limits.torque" = {factor = {start = 0.5, stop = 1.0}}\n'
    )
    rnd = load_sweep(write_sweep(tmp_path, text, "r.toml"))
    tasks = list(iter_tasks(rnd))
    k = np.array([t.params["elasticity.stiffness"] for t in tasks])
    f = np.array([t.factors["limits.torque"] for t in tasks])
    u = np.array([t.params["limits.torque"] for t in tasks])
    assert k.shape == (200, 2) and np.all((k >= [10, 100]) & (k <= [1000, 200]))
    assert np.all((f >= 0.5) & (f <= 1.0)) and np.allclose(u, f[:, None] * [90.0, 30.0])
    # log-uniform: about half of the draws of joint 1 below the geometric middle, 100
    assert 70 < np.sum(k[:, 0] < 100.0) < 130
    again = [t.params for t in iter_tasks(load_sweep(rnd.path))]
    assert again == [t.params for t in tasks]  # the seed fixes the draws


@pytest.mark.parametrize(
    "text, field, words",
    [
        ('[vary]\n"elasticity.stiffness" = [1, 2]\n', "base", "base: missing"),
        (
            'base = "job.toml"\nsampels = 5\n[vary]\n"trajectory.duration" = [1]\n',
            "sampels",
            "did you mean 'samples'",
        ),
        (
            'base = "job.toml"\n[vary]\n"elasticity.stiffness" = [100, -5]\n',
            "vary.elasticity.stiffness[1]",
            "expected 2 positive values",
        ),
        (
            'base = "job.toml"\n[vary]\n"elasticity.stifness" = [100]\n',
            "vary.elasticity.stifness",
            "unknown field",
        ),
        (
            'base = "job.toml"\ncombine = "zip"\n[vary]\n"elasticity.stiffness" = [1, 2]\n'
            '"trajectory.duration" = [1]\n',
            "combine",
            "equal length",
        ),
        (
            'base = "job.toml"\n[vary]\n"limits.velocity" = {factor = [1, 2]}\n',
            "vary.limits.velocity",
            "base value",
        ),
        (
            'base = "job.toml"\n[vary]\n"trajectory.duration" = {start = 1, stop = 2, num = 0}\n',
            "vary.trajectory.duration.num",
            "integer >= 1",
        ),
        ('base = "job.toml"\ntrajectories = "none/*.csv"\n', "trajectories", "files matching"),
    ],
)
def test_bad_sweep_refused_naming_the_field(tmp_path, capsys, text, field, words):
    path = write_sweep(tmp_path, text)
    with pytest.raises(dynscale.InputError) as info:
        load_sweep(path)
    assert info.value.field.startswith(field) and words in str(info.value)
    assert str(path) in str(info.value)
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--workers", "0", "--out", str(out)]) == 2
    assert field.split("[")[0] in capsys.readouterr().err and not out.exists()


# -- rows against dynscale scale -------------------------------------------------------------


def scale_json(capsys, job: Path, samples: int | None) -> dict:
    argv = ["scale", str(job), "--json"] + (["--samples", str(samples)] if samples else [])
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def _num(x):
    return math.inf if x is None else x


@pytest.mark.parametrize("samples", [51, None])
def test_rows_equal_dynscale_scale(tmp_path, capsys, samples):
    text = GRID if samples else GRID.replace("samples = 51\n", "").replace("num = 3", "num = 2")
    sweep = load_sweep(write_sweep(tmp_path, text))
    table = run_sweep(sweep, workers=0)
    assert len(table) == 2 * sweep.size and set(table["status"]) == {"ok"}
    assert table["certified"].all() == (samples is None)
    for i, task in enumerate(iter_tasks(sweep)):
        if i % 3:  # several tasks, not all: each job is a CLI run
            continue
        p = task.params
        job = write_job(
            tmp_path,
            f"task{i}.toml",
            stiffness=p["elasticity.stiffness"],
            rotor_inertia=p["elasticity.rotor_inertia"],
            duration=p["trajectory.duration"],
        )
        cli = scale_json(capsys, job, samples)["cases"][f"task{i}"]
        for model in ("elastic", "rigid"):
            row = table[(table["task"] == task.id) & (table["model"] == model)].iloc[0]
            assert row["lambda_max"] == _num(cli[model]["lambda_max"])
            assert row["lambda_min"] == _num(cli[model]["lambda_min"])
            t = p["trajectory.duration"]
            assert row["fastest_time"] == pytest.approx(t / row["lambda_max"], rel=1e-15)


def test_factor_of_urdf_bounds_and_the_limiting_end(tmp_path):
    job = {
        "robot": {"urdf": str(URDF), "gravity": False},
        "elasticity": {"stiffness": 100.0, "rotor_inertia": 0.05},
        "trajectory": {
            "type": "rest_to_rest",
            "units": "deg",
            "q0": [-90, 0],
            "qf": [30, 60],
            "duration": 1.0,
        },
        "limits": {"torque": "urdf"},
    }
    sweep = sweep_from_dict(
        {
            "base": job,
            "samples": 51,
            "models": ["elastic"],
            "vary": {"limits.torque": {"factor": [0.5, 1.0]}},
        }
    )
    table = run_sweep(sweep, workers=0)
    assert table["limits.torque:factor"].tolist() == [0.5, 1.0]
    assert [list(v) for v in table["limits.torque"]] == [[45.0, 15.0], [90.0, 30.0]]
    robot = dynscale.planar_2r().with_gravity(False)
    traj = dynscale.RestToRest(np.radians([-90, 0]), np.radians([30, 60]), 1.0)
    for f, row in zip((0.5, 1.0), table.itertuples(), strict=True):
        ref = dynscale.scale(robot, traj, [90.0 * f, 30.0 * f], samples=51)
        assert row.lambda_max == ref.lambda_max
        (end,) = [e for e in ref.ends if e.end == "upper"]
        assert (row.max_kind, row.max_joint, row.max_time) == (
            end.kind,
            robot.joint_names[end.joint],
            end.time,
        )
    # a torque limit halved: λ_max of a motor-torque bound scales like sqrt for inertial terms
    assert table.lambda_max[0] < table.lambda_max[1]


def test_motion_library_and_failed_task_row(tmp_path, capsys):
    motions = tmp_path / "motions"
    motions.mkdir()
    t = np.linspace(0.0, 1.0, 401)
    ends = [([-90, 0], [30, 60]), ([0, 0], [45, -30]), ([10, 20], [-60, 80])]
    for i, (q0, qf) in enumerate(ends):
        q = dynscale.RestToRest(np.radians(q0), np.radians(qf), 1.0).derivatives(t)[0]
        np.savetxt(
            motions / f"m{i}.csv",
            np.column_stack([t, np.degrees(q)]),
            delimiter=",",
            header="t,joint1,joint2",
            comments="",
        )
    (motions / "m9_bad.csv").write_text("t,joint1,joint2\n0,0,0\n1,1,1\n")  # too few samples
    path = write_sweep(
        tmp_path,
        'base = "job.toml"\nsamples = 51\nmodels = ["rigid"]\ntrajectories = "motions/*.csv"\n',
    )
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--workers", "0", "--out", str(out), "--quiet"]) == 1
    table = read_results(out)
    assert table["trajectory.file"].tolist() == [f"motions/m{i}.csv" for i in (0, 1, 2)] + [
        "motions/m9_bad.csv"
    ]
    assert table["status"].tolist() == ["ok", "ok", "ok", "error"]
    assert "at least 12 samples" in table["message"][3] and np.isnan(table["lambda_max"][3])
    robot = dynscale.planar_2r().with_gravity(False)
    for i, (q0, qf) in enumerate(ends):
        fitted = dynscale.trajectory.fit_samples(
            t, dynscale.RestToRest(np.radians(q0), np.radians(qf), 1.0).derivatives(t)[0]
        )
        ref = dynscale.scale(robot, fitted, [90.0, 30.0], samples=51, model="rigid")
        assert table["lambda_max"][i] == pytest.approx(ref.lambda_max, rel=1e-9)
    assert "1 failed" in capsys.readouterr().out


def test_resume_in_process_and_refusals(tmp_path, capsys):
    path = write_sweep(tmp_path, GRID)
    out = tmp_path / "out"
    argv = ["sweep", str(path), "--workers", "0", "--out", str(out), "--quiet"]
    assert main(argv) == 0
    first = read_results(out)
    assert main(argv) == 2  # results there, no --resume: refused, nothing changed
    assert "--resume" in capsys.readouterr().err
    assert main([*argv, "--resume", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["rows"]
    again = read_results(out)
    assert len(rows) == len(again) == len(first)
    same_table(first, again)
    assert again["run_time"].tolist() == first["run_time"].tolist()  # nothing was run again
    other = write_sweep(tmp_path, GRID.replace("samples = 51", "samples = 61"), "other.toml")
    assert main(["sweep", str(other), "--workers", "0", "--out", str(out), "--resume"]) == 2
    assert "results of this sweep" in capsys.readouterr().err


def test_cli_subprocess_csv(tmp_path):
    path = write_sweep(tmp_path, GRID.replace("num = 3", "num = 1"))
    csv = tmp_path / "t.csv"
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "dynscale.cli",
            "sweep",
            str(path),
            "--workers",
            "0",
            "--csv",
            str(csv),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert res.returncode == 0, res.stderr
    assert "sweep: 4/4 done, 0 failed, 0 remaining" in res.stderr
    table = pd.read_csv(csv)
    parquet = read_results(tmp_path / "sweep_results")
    assert table["lambda_max"].tolist() == parquet["lambda_max"].tolist()
    assert json.loads(table["elasticity.rotor_inertia"][0]) == [0.05, 0.05]


@pytest.mark.slow
def test_optimize_column_equals_optimize_timing(tmp_path):
    sweep = load_sweep(
        write_sweep(
            tmp_path,
            'base = "job.toml"\noptimize = true\nmodels = ["rigid"]\n'
            '[vary]\n"trajectory.duration" = [1.0]\n',
        )
    )
    row = run_sweep(sweep, workers=0).iloc[0]
    case = dynscale.paper_case("I")
    ref = dynscale.optimize_timing(
        case.robot.with_gravity(False),
        case.trajectory,
        case.limits,
        model="rigid",
        time_limit=50.0,
    )
    assert row["status"] == "ok" and row["optimized_certified"] == ref.certified
    assert row["optimized_time"] == pytest.approx(ref.T, rel=1e-9)
    assert row["optimized_time"] < row["fastest_time"]  # non-uniform beats uniform
