"""Sweeps in one process: sweep files, task expansion, rows against dynscale scale, errors."""

import errno
import fcntl
import itertools
import json
import math
import os
import pickle
import re
import shutil
import subprocess
import sys
import tomllib
import tracemalloc
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import dynscale
from clirun import run_cli
from dynscale.cli import main
from dynscale.jobs import iter_tasks, load_sweep, sweep_from_dict
from dynscale.sweep import execute, read_results, run_sweep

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
#: The job as a table (an inline base).
BASE_TABLE = tomllib.loads(JOB.format(**BASE))
CLI = [sys.executable, "-m", "dynscale.cli"]
#: The files of a results folder besides its parts, as docs/sweeps.md names them.
META, LOCK = "_sweep.json", "_sweep.lock"
TEXT = {"capture_output": True, "text": True, "timeout": 300, "check": False}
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
        ('base = "job.toml"\ntrajectories = ""\n', "trajectories", "a glob pattern"),
        (
            'base = "job.toml"\nmodels = 5\n[vary]\n"trajectory.duration" = [1]\n',
            "base",
            "models: expected 'elastic', 'rigid', 'both' or a list of them",
        ),
        (
            'base = "job.toml"\ntarget_time = 1' + "0" * 400 + '\n[vary]\n"samples" = [21]\n',
            "target_time",
            "below 1.8e308",
        ),
        (
            'base = "job.toml"\n[vary]\n"trajectory.duration" = [1.5, 1' + "0" * 400 + "]\n",
            "vary.trajectory.duration",
            "numbers below 1.8e308",
        ),
        (  # an unquoted dotted key: TOML makes it a table "elasticity"
            'base = "job.toml"\n[vary]\nelasticity.stiffness = [50, 100]\n',
            "vary.elasticity",
            'dotted field names in quotes ("elasticity.stiffness" = ...)',
        ),
        (  # a ragged per-joint range
            'base = "job.toml"\n[vary]\n'
            '"elasticity.stiffness" = {start = [1, [2, 3]], stop = [3, 4], num = 3}\n',
            "vary.elasticity.stiffness.start",
            "expected a finite number or an array of numbers, got [1, [2, 3]]",
        ),
        (  # factors of a ragged base value
            'base = {robot = {model = "planar_2r"}, trajectory = {type = "rest_to_rest", '
            "q0 = [0, 0], qf = [1, 1], duration = 1.0}, limits = {torque = [90, [30]]}}\n"
            '[vary]\n"limits.torque" = {factor = [1, 2]}\n',
            "vary.limits.torque",
            "per-joint numbers as the base value of limits.torque, got [90, [30]]",
        ),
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
    assert "--out: expected an empty or new folder" in capsys.readouterr().err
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
    ref = _case1_rigid_optimum()
    assert row["status"] == "ok" and row["optimized_certified"] == ref.certified
    assert row["optimized_time"] == pytest.approx(ref.T, rel=1e-9)
    assert row["optimized_time"] < row["fastest_time"]  # non-uniform beats uniform


def _case1_rigid_optimum(**kwargs):
    """The optimizer's own rigid timing of the sweeps' base job (Case I without gravity),
    with the time limit a sweep gives it."""
    case = dynscale.paper_case("I")
    return dynscale.optimize_timing(
        case.robot.with_gravity(False),
        case.trajectory,
        case.limits,
        model="rigid",
        time_limit=50.0,
        **kwargs,
    )


def _sweep_with(tmp_path: Path, table: str, sweep: str) -> pd.Series:
    """The first row of a sweep over the base job with ``table`` appended to it."""
    path = write_sweep(tmp_path, 'base = "job.toml"\noptimize = true\nmodels = ["rigid"]\n' + sweep)
    job = tmp_path / "job.toml"
    job.write_text(job.read_text() + table)
    return run_sweep(load_sweep(path), workers=0).iloc[0]


@pytest.mark.slow
def test_optimize_column_is_robust_over_the_jobs_box(tmp_path):
    # as dynscale optimize JOB: the timing of every vertex model of the box, not the nominal
    row = _sweep_with(
        tmp_path, "[uncertainty]\nrotor_inertia = [0.8, 1.5]\n", '[vary]\n"samples" = [51]\n'
    )
    ref = _case1_rigid_optimum(uncertainty=dynscale.Uncertainty(rotor_inertia=[0.8, 1.5]))
    assert row["status"] == "ok" and row["optimized_certified"] == ref.certified
    assert row["optimized_time"] == pytest.approx(ref.T, rel=1e-9)


def test_optimize_column_honours_the_position_limits(tmp_path):
    # case I starts at q1 = -90°, outside |q| ≤ 1 rad: no timing of its path is feasible
    row = _sweep_with(tmp_path, "position = 1.0\n", '[vary]\n"samples" = [51]\n')
    assert row["status"] == "empty" and row["lambda_max"] == 0.0
    assert f"q = {np.radians(-90.0):.6g}" in row["message"]
    assert row["optimized_time"] == np.inf and not row["optimized_certified"]


# -- identity, resume, the folder ------------------------------------------------------------


def sweep_cli(path: Path, out: Path, *extra: str) -> tuple[int, str, str]:
    return run_cli(["sweep", str(path), "--workers", "0", "--out", str(out), "--quiet", *extra])


def one_line(err: str, *words: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err and all(w in lines[0] for w in words), lines[0]
    return lines[0]


def folder_state(out: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(out.iterdir()) if p.name != LOCK}


REPEATS = [
    # a random sample of a list axis repeats its values
    'base = "job.toml"\nsamples = 31\nrandom = {n = 8, seed = 2}\n'
    '[vary]\n"trajectory.duration" = [0.8, 1.2]\n',
    # a grid with a repeated value
    'base = "job.toml"\nsamples = 31\n[vary]\n"trajectory.duration" = [0.8, 0.8, 1.2, 0.8]\n',
]


@pytest.mark.parametrize("text", REPEATS)
def test_equal_values_are_tasks_of_their_own(tmp_path, text):
    sweep = load_sweep(write_sweep(tmp_path, text))
    tasks = list(iter_tasks(sweep))
    values = [t.params["trajectory.duration"] for t in tasks]
    assert len(set(values)) < len(values) == sweep.size  # equal values, several tasks
    assert len({t.id for t in tasks}) == sweep.size
    out = tmp_path / "out"
    execute(sweep, out, workers=0, batch=1, flush_seconds=0.0, progress=False)
    parts = sorted(out.glob("part-*.parquet"))
    assert len(parts) == sweep.size  # one part per task
    twins = [i for i, v in enumerate(values) if v == values[0]]
    dropped = [p for p in parts if pq.read_table(p)["index"][0].as_py() in twins[1:]]
    for part in dropped:
        part.unlink()  # as if the run had been interrupted before those tasks
    summary = execute(sweep, out, workers=0, resume=True, progress=False)
    assert (summary.done, summary.skipped) == (len(dropped), sweep.size - len(dropped))
    table = read_results(out)
    assert table["index"].tolist() == sorted(2 * list(range(sweep.size)))
    assert table["trajectory.duration"].tolist()[::2] == values


def _other_sweeps_part(tmp_path: Path, text: str) -> Path:
    folder = tmp_path / "other"
    folder.mkdir()
    path = write_sweep(folder, text)
    execute(load_sweep(path), folder / "out", workers=0, progress=False)
    return next((folder / "out").glob("part-*.parquet"))


def _first_part(out: Path) -> Path:
    return sorted(out.glob("part-*.parquet"))[0]


# (what to do to a finished run's folder or sweep file, the file the refusal names, words)
RESUME_REFUSALS = {
    "changed value": (
        lambda p, out, tmp: p.write_text(p.read_text().replace("[0.6, 1.0]", "[0.6, 1.1]")),
        META,
        "results of this sweep",
    ),
    "another axis": (
        lambda p, out, tmp: p.write_text(p.read_text() + '"limits.torque" = [[90, 30]]\n'),
        META,
        "this sweep file changed",
    ),
    "no metadata": (lambda p, out, tmp: (out / META).unlink(), META, "no such file"),
    "corrupt metadata": (lambda p, out, tmp: (out / META).write_text("{"), META, "JSON"),
    "metadata without digest": (
        lambda p, out, tmp: (out / META).write_text("[1, 2]"),
        META,
        "digest",
    ),
    "foreign part": (
        lambda p, out, tmp: shutil.copy(
            _other_sweeps_part(tmp, REPEATS[1]), out / "part-x.parquet"
        ),
        "part-x.parquet",
        "other columns",
    ),
    "part of a sweep with the same columns": (
        lambda p, out, tmp: shutil.copy(
            _other_sweeps_part(tmp, GRID.replace("num = 3", "num = 1")), out / "part-x.parquet"
        ),
        "part-x.parquet",
        "rows of this sweep",
    ),
    "rows of another version": (
        lambda p, out, tmp: pq.write_table(
            pq.read_table(_first_part(out)).set_column(
                1, "task", pa.array(["0123456789abcdef"] * 16)
            ),
            out / "part-y.parquet",
        ),
        "part-y.parquet",
        "rows of this sweep",
    ),
    "index out of range": (
        lambda p, out, tmp: pq.write_table(
            pq.read_table(_first_part(out)).set_column(0, "index", pa.array([99] * 16)),
            out / "part-y.parquet",
        ),
        "part-y.parquet",
        "index 99",
    ),
    "truncated part": (
        lambda p, out, tmp: (out / "part-t.parquet").write_bytes(
            _first_part(out).read_bytes()[:300]
        ),
        "part-t.parquet",
        "Parquet",
    ),
    "empty part": (
        lambda p, out, tmp: (out / "part-e.parquet").write_bytes(b""),
        "part-e",
        "Parquet",
    ),
    "garbage part": (
        lambda p, out, tmp: (out / "part-g.parquet").write_bytes(b"PAR1 not parquet at all"),
        "part-g.parquet",
        "Parquet",
    ),
}


@pytest.mark.parametrize("case", sorted(RESUME_REFUSALS))
def test_resume_refuses_what_does_not_belong(tmp_path, case):
    edit, named, words = RESUME_REFUSALS[case]
    path = write_sweep(tmp_path, GRID.replace("num = 3", "num = 2"))
    out = tmp_path / "out"
    assert sweep_cli(path, out)[0] == 0
    edit(path, out, tmp_path)
    before = folder_state(out)
    code, _, err = sweep_cli(path, out, "--resume")
    assert code == 2, err
    one_line(err, named, words)
    assert folder_state(out) == before  # bad input changes nothing


def test_folder_in_use_is_refused_with_the_holders_pid(tmp_path):
    path = write_sweep(tmp_path, GRID.replace("num = 3", "num = 1"))
    out = tmp_path / "out"
    out.mkdir()
    with (out / LOCK).open("w") as held:  # as another client holds it
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        held.write(f"{os.getpid()}\n")
        held.flush()
        code, _, err = sweep_cli(path, out)
        assert code == 2
        one_line(err, str(out), f"in use by pid {os.getpid()}")
        assert sorted(p.name for p in out.iterdir()) == [LOCK]  # nothing written
    # a lock file left by a client that died is taken over
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], **TEXT)
    (out / LOCK).write_text(dead.stdout)
    assert sweep_cli(path, out)[0] == 0
    assert read_results(out)["task"].nunique() == 4


def test_integer_values_stay_integers(tmp_path, capsys):
    path = write_sweep(tmp_path, 'base = "job.toml"\n[vary]\n"samples" = [21, 41]\n')
    table = run_sweep(path, workers=0)
    assert table["samples"].tolist() == [21, 21, 41, 41]
    assert table["samples"].dtype == np.int64
    for n, row in zip([21, 21, 41, 41], table.itertuples(), strict=True):
        cli = scale_json(capsys, tmp_path / "job.toml", n)["cases"]["job"]
        assert row.lambda_max == _num(cli[row.model]["lambda_max"])
    mixed = load_sweep(write_sweep(tmp_path, GRID.replace("[0.6, 1.0]", "[1, 1.5]"), "m.toml"))
    assert [a.kind for a in mixed.axes][-1] == "float"  # integers among floats are floats


def _motions(folder: Path, n: int = 2) -> list[Path]:
    folder.mkdir()
    t = np.linspace(0.0, 1.0, 401)
    ends = [([-90, 0], [30, 60]), ([0, 0], [45, -30]), ([10, 20], [-60, 80])][:n]
    files = []
    for i, (q0, qf) in enumerate(ends):
        q = dynscale.RestToRest(np.radians(q0), np.radians(qf), 1.0).derivatives(t)[0]
        files.append(folder / f"m{i}.csv")
        np.savetxt(
            files[-1],
            np.column_stack([t, np.degrees(q)]),
            delimiter=",",
            header="t,joint1,joint2",
            comments="",
        )
    return files


def test_library_keeps_a_path_base_and_equals_scale(tmp_path, capsys):
    files = _motions(tmp_path / "motions")
    job = write_job(tmp_path)
    text = job.read_text().split("[trajectory]")[0] + (
        '[trajectory]\ntype = "path"\nunits = "deg"\nfile = "motions/m0.csv"\n'
        "duration = 0.8\ntolerance = 1e-3\n[limits]\ntorque = [90, 30]\n"
    )
    job.write_text(text)
    path = tmp_path / "lib.toml"
    path.write_text('base = "job.toml"\nsamples = 51\ntrajectories = "motions/*.csv"\n')
    table = run_sweep(path, workers=0)
    assert set(table["status"]) == {"ok"}
    for i, f in enumerate(files):
        one = tmp_path / f"path{i}.toml"
        one.write_text(text.replace("motions/m0.csv", f"motions/{f.name}"))
        cli = scale_json(capsys, one, 51)["cases"][f"path{i}"]
        for model in ("elastic", "rigid"):
            row = table[(table["index"] == i) & (table["model"] == model)].iloc[0]
            assert row["lambda_max"] == cli[model]["lambda_max"]
            assert row["fastest_time"] == pytest.approx(0.8 / row["lambda_max"], rel=1e-15)


def test_library_bad_first_file_is_its_error_row_and_absolute_patterns(tmp_path):
    _motions(tmp_path / "motions")
    (tmp_path / "motions" / "a_bad.csv").write_text("t,joint1,joint2\n0,0,0\n1,1,1\n")
    pattern = str(tmp_path / "motions" / "*.csv")  # an absolute pattern
    path = write_sweep(tmp_path, f'base = "job.toml"\nsamples = 31\ntrajectories = "{pattern}"\n')
    code, _, err = sweep_cli(path, tmp_path / "out")
    assert code == 1, err
    table = read_results(tmp_path / "out")
    files = table["trajectory.file"].tolist()[::2]
    assert [Path(f).name for f in files] == ["a_bad.csv", "m0.csv", "m1.csv"]
    assert all(Path(f).is_absolute() or f.startswith("motions") for f in files)
    assert table["status"].tolist() == ["error"] * 2 + ["ok"] * 4
    assert "samples" in table["message"][0]
    # every file bad: refused, naming trajectories
    for f in (tmp_path / "motions").glob("m*.csv"):
        f.write_text("t,joint1,joint2\n0,0,0\n1,1,1\n")
    code, _, err = sweep_cli(path, tmp_path / "out2")
    assert code == 2
    one_line(err, "trajectories", "usable trajectory file")


LAZY = 'base = "job.toml"\n[vary]\n"trajectory.duration" = {start = 0.5, stop = 1.5, num = %d}\n'


def test_sizes_stay_lazy_and_absurd_counts_are_refused(tmp_path):
    tracemalloc.start()
    sweep = load_sweep(write_sweep(tmp_path, LAZY % 10**8))
    first = [t.params["trajectory.duration"] for t in itertools.islice(iter_tasks(sweep), 3)]
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert sweep.size == 10**8 and peak < 20e6  # 1e8 floats would be 800 MB and more
    assert first == [0.5, 1 / (10**8 - 1) + 0.5, 2 * (1 / (10**8 - 1)) + 0.5]
    assert len(pickle.dumps(sweep.for_workers())) < 5000
    huge = 'base = "job.toml"\n[vary]\n' + "".join(
        f'"{f}" = {{start = 1, stop = 2, num = 10000}}\n'
        for f in ("trajectory.duration", "elasticity.stiffness", "elasticity.rotor_inertia")
    )
    code, _, err = sweep_cli(write_sweep(tmp_path, huge, "huge.toml"), tmp_path / "out")
    assert code == 2
    one_line(err, "huge.toml", "vary", "1,000,000,000,000", "10,000 × 10,000 × 10,000")
    rand = 'base = "job.toml"\nrandom = {n = 10000000000}\n[vary]\n"samples" = [21]\n'
    code, _, err = sweep_cli(write_sweep(tmp_path, rand, "r.toml"), tmp_path / "out")
    assert code == 2
    one_line(err, "r.toml", "random.n", "10000000000")
    code, _, err = sweep_cli(write_sweep(tmp_path, LAZY % 10**10, "n.toml"), tmp_path / "out")
    assert code == 2
    one_line(err, "n.toml", "num", "10000000000")
    assert not (tmp_path / "out").exists()


@given(
    lo=st.floats(1e-3, 1e3),
    hi=st.floats(1e-3, 1e3),
    num=st.integers(1, 2000),
    log=st.booleans(),
)
@settings(max_examples=15, deadline=None)  # each example builds up to 65 jobs
def test_lazy_ranges_equal_numpy(lo, hi, num, log):
    table = {"start": lo, "stop": hi, "num": num, "scale": "log" if log else "lin"}
    axis = sweep_from_dict({"base": BASE_TABLE, "vary": {"trajectory.duration": table}}).axes[0]
    ref = np.geomspace(lo, hi, num) if log else np.linspace(lo, hi, num)
    assert list(axis.values) == ref.tolist()
    assert axis.values[-1] == ref[-1] and axis.values[num // 2] == ref[num // 2]


def test_digest_covers_every_value(tmp_path):
    def digest(vary):
        return sweep_from_dict({"base": BASE_TABLE, "vary": vary}).digest

    a = digest({"trajectory.duration": [1.0, 2.0]})
    assert a == digest({"trajectory.duration": [1.0, 2.0]})
    others = [
        {"trajectory.duration": [1.0, 2.5]},
        {"trajectory.duration": [2.0, 1.0]},
        {"trajectory.duration": [1.0, 2.0, 3.0]},
        {"trajectory.duration": {"start": 1.0, "stop": 2.5, "num": 2}},
        {"trajectory.duration": [1.0, 2.0], "elasticity.rotor_inertia": [0.05]},
        {"trajectory.duration": {"factor": [1.0, 2.0]}},
    ]
    digests = [digest(v) for v in others]
    assert a not in digests and len(set(digests)) == len(digests)


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"workers": "0"}, "workers: expected an integer >= 0, got '0'"),
        ({"workers": True}, "workers: expected an integer >= 0, got True"),
        ({"workers": -1}, "workers: expected an integer >= 0, got -1"),
        ({"scheduler": ""}, "scheduler: expected the address"),
        ({"scheduler": "foo://x"}, "unknown address scheme 'foo'"),
        ({"scheduler": "tcp://:8786"}, "no host"),
        ({"scheduler": 8786}, "scheduler: expected the address"),
    ],
)
def test_run_arguments_are_checked(tmp_path, kwargs, words):
    path = write_sweep(tmp_path, GRID)
    with pytest.raises(dynscale.InputError, match=re.escape(words)):
        run_sweep(path, out=tmp_path / "out", **kwargs)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("address", ["", "foo://x", "tcp://"])
def test_bad_scheduler_address_is_exit_2(tmp_path, address):
    path = write_sweep(tmp_path, GRID)
    code, _, err = run_cli(
        ["sweep", str(path), "--scheduler", address, "--out", str(tmp_path / "o")]
    )
    assert code == 2
    one_line(err, "--scheduler")
    assert not (tmp_path / "o").exists()


def test_csv_on_a_full_disk_leaves_nothing(tmp_path, monkeypatch):
    path = write_sweep(tmp_path, GRID.replace("num = 3", "num = 1"))
    csv = tmp_path / "t.csv"

    def full(self, target, **kw):
        Path(target).write_text("index,task\n0,")  # half-written, then the disk is full
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(pd.DataFrame, "to_csv", full)
    code, _, err = sweep_cli(path, tmp_path / "out", "--csv", str(csv))
    assert code == 3
    one_line(err, str(csv), "No space left on device")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["job.toml", "out", "sweep.toml"]


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full")
def test_stdout_full_or_closed_is_exit_3(tmp_path):
    path = write_sweep(tmp_path, GRID.replace("num = 3", "num = 1"))
    with open("/dev/full", "w") as full:
        res = subprocess.run(
            [*CLI, "sweep", str(path), "--workers", "0", "--quiet"],
            stdout=full,
            stderr=subprocess.PIPE,
            text=True,
            timeout=300,
            check=False,
        )
    assert res.returncode == 3
    one_line(res.stderr, "standard output", "No space left")
    # --json | head -1, the reader gone before the table is printed (deterministic: a
    # table that fits in the pipe's buffer could be written before head exits)
    proc = subprocess.Popen(
        [*CLI, "sweep", str(path), "--workers", "0", "--quiet", "--json", "--resume"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()
    err = proc.stderr.read()
    assert proc.wait(timeout=300) == 3
    one_line(err, "standard output", "broken pipe")


@given(tasks=st.integers(1, 200_000), workers=st.integers(1, 64))
@settings(max_examples=200, deadline=None)
def test_guided_batches_shrink_to_the_end_and_cover_every_task(tasks, workers):
    """Batch sizes from the tasks left: never growing, at most MAX_BATCH, each at least the
    share of the tasks left that keeps the last ones small, and together every task once."""
    from dynscale.sweep._run import GUIDE, MAX_BATCH, MIN_BATCH_SHARE, batch_size

    left, sizes = tasks, []
    while left:
        size = min(left, batch_size(left, tasks, workers))
        sizes.append(size)
        left -= size
    assert sum(sizes) == tasks
    assert all(1 <= s <= MAX_BATCH for s in sizes)
    assert all(a >= b for a, b in itertools.pairwise(sizes))
    least = math.ceil(tasks / workers * MIN_BATCH_SHARE)
    # the guided share, unless capped (MAX_BATCH) or floored (the least batch)
    done = 0
    for s in sizes[:-1]:
        share = math.ceil((tasks - done) / (GUIDE * workers))
        assert s == min(MAX_BATCH, max(share, least, 1))
        done += s
    # batches: the guided ones shrink by 1 - 1/(GUIDE workers) each, then the floor
    bound = tasks / MAX_BATCH + GUIDE * workers * (1 + math.log(1 + tasks)) + GUIDE * 64 + 1
    assert len(sizes) <= bound


@pytest.mark.parametrize("where", ["after the rename", "in the write"])
def test_an_interrupted_flush_writes_its_rows_once(tmp_path, monkeypatch, where):
    # Ctrl-C between a part's rename and the emptying of the buffer wrote its rows twice:
    # the run's last flush (in its finally) wrote them again (a cluster test saw a task
    # twice in the kept parts). Interrupted before the rename, they are written by it.
    from dynscale.sweep._table import ResultWriter
    from dynscale.sweep._work import batch_table

    sweep = load_sweep(write_sweep(tmp_path, GRID))
    rows = batch_table(sweep, list(iter_tasks(sweep))[:3])
    writer = ResultWriter(tmp_path / "out", sweep, flush_seconds=0.0)
    renamed = where == "after the rename"
    target = "dynscale._files.os.replace" if renamed else "pyarrow.parquet.write_table"
    real = os.replace if renamed else pq.write_table

    def interrupted(*args, **kwargs):
        if renamed:
            real(*args, **kwargs)
        raise KeyboardInterrupt

    monkeypatch.setattr(target, interrupted)
    with pytest.raises(KeyboardInterrupt):
        writer.add(rows)
    monkeypatch.undo()
    writer.flush()  # the run's finally
    kept = read_results(tmp_path / "out")
    assert sorted(kept["index"].tolist()) == sorted(rows.column("index").to_pylist())


def test_in_process_tasks_share_tables_and_an_interrupt_keeps_the_rows_before(
    tmp_path, monkeypatch
):
    # In one process a table per task cost 15 % of the tasks' own time; the rows of the
    # tasks run within TABLE_SECONDS now make one table. An interrupt still writes the rows
    # of every task that ran before it (resume then runs only the others).
    import dynscale.sweep._run as run
    from dynscale.sweep._table import ResultWriter

    sweep = load_sweep(write_sweep(tmp_path, GRID))
    added = []
    real_add = ResultWriter.add
    monkeypatch.setattr(ResultWriter, "add", lambda self, t: (added.append(t), real_add(self, t)))
    monkeypatch.setattr(run, "TABLE_SECONDS", 60.0)
    summary = execute(sweep, tmp_path / "all", workers=0, progress=False)
    assert summary.done == sweep.size and [t.num_rows for t in added] == [2 * sweep.size]

    calls = []
    real_batch = run.run_batch

    def interrupted(sweep, tasks):
        calls.append(tasks)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real_batch(sweep, tasks)

    monkeypatch.setattr(run, "run_batch", interrupted)
    with pytest.raises(KeyboardInterrupt):
        execute(sweep, tmp_path / "cut", workers=0, progress=False)
    kept = read_results(tmp_path / "cut")
    assert sorted(set(kept["index"])) == [t.index for c in calls[:2] for t in c]
    monkeypatch.undo()
    summary = execute(sweep, tmp_path / "cut", workers=0, resume=True, progress=False)
    assert (summary.done, summary.skipped) == (sweep.size - 2, 2)
    same = read_results(tmp_path / "cut").drop(columns=TIMED)
    pd.testing.assert_frame_equal(same, read_results(tmp_path / "all").drop(columns=TIMED))


def test_results_beside_other_files_are_read_from_their_parts_only(tmp_path, capsys):
    # --out . (the sweep's own folder) or a CSV written into --out: the job and sweep
    # files, the CSV, are not parts of the results
    path = write_sweep(
        tmp_path, 'base = "job.toml"\nsamples = 51\n[vary]\n"elasticity.stiffness" = [100, 400]\n'
    )
    argv = ["sweep", str(path), "--workers", "0", "--out", str(tmp_path), "--quiet", "--json"]
    assert main([*argv, "--csv", str(tmp_path / "table.csv")]) == 0
    rows = json.loads(capsys.readouterr().out)["rows"]
    assert main([*argv, "--resume"]) == 0  # the CSV is in the folder now
    assert json.loads(capsys.readouterr().out)["rows"] == rows
    assert [(r["elasticity.stiffness"], r["model"]) for r in rows] == [
        (k, m) for k in (100.0, 400.0) for m in ("elastic", "rigid")
    ]
    for k in (100, 400):
        job = write_job(tmp_path, f"k{k}.toml", stiffness=float(k))
        cli = scale_json(capsys, job, 51)["cases"][f"k{k}"]
        for row in (r for r in rows if r["elasticity.stiffness"] == k):
            assert row["lambda_max"] == cli[row["model"]]["lambda_max"]


@pytest.mark.parametrize("bad", [b"garbage", b""])
def test_an_unreadable_part_is_named_not_a_crash(tmp_path, capsys, bad):
    out = tmp_path / "out"
    sweep = load_sweep(write_sweep(tmp_path, GRID.replace("num = 3", "num = 1")))
    execute(sweep, out, workers=0, progress=False)
    (out / "part-zz.parquet").write_bytes(bad)
    with pytest.raises(dynscale.InputError, match=r"part-zz\.parquet: expected a Parquet part"):
        read_results(out)
    (out / "part-zz.parquet").unlink()
    (out / "part-dir.parquet").mkdir()  # not a file: not a part
    assert len(read_results(out)) == 2 * sweep.size


def test_random_factor_range_of_a_per_joint_field_with_another_axis(tmp_path, capsys):
    # The other axis was checked with the factor range's low end (0.9) as the value of
    # trajectory.qf, not 0.9 × [30, 60]: a valid sweep was refused, naming the other axis.
    path = write_sweep(
        tmp_path,
        'base = "job.toml"\nsamples = 51\nrandom = {n = 3, seed = 2}\n[vary]\n'
        '"trajectory.duration" = {start = 0.8, stop = 1.2}\n'
        '"trajectory.qf" = {factor = {start = 0.9, stop = 1.1}}\n',
    )
    sweep = load_sweep(path)
    table = run_sweep(sweep, workers=0)
    assert set(table["status"]) == {"ok"} and len(table) == 2 * sweep.size
    for task in iter_tasks(sweep):
        f, qf = task.factors["trajectory.qf"], task.params["trajectory.qf"]
        assert 0.9 <= f <= 1.1 and qf == [30.0 * f, 60.0 * f]
        job = tmp_path / f"task{task.index}.toml"
        text = JOB.format(**{**BASE, "duration": task.params["trajectory.duration"]})
        job.write_text(text.replace("qf = [30, 60]", f"qf = {qf}"), encoding="utf-8")
        cli = scale_json(capsys, job, 51)["cases"][f"task{task.index}"]
        for model in ("elastic", "rigid"):
            row = table[(table["task"] == task.id) & (table["model"] == model)].iloc[0]
            assert row["lambda_max"] == _num(cli[model]["lambda_max"])


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"batch": -1}, "batch: expected an integer >= 1, got -1"),
        ({"batch": 2.5}, "batch: expected an integer >= 1, got 2.5"),
        ({"batch": True}, "batch: expected an integer >= 1, got True"),
        ({"flush_seconds": math.nan}, "flush_seconds: expected seconds >= 0, got nan"),
        ({"flush_seconds": -1.0}, "flush_seconds: expected seconds >= 0, got -1.0"),
    ],
)
def test_batch_and_flush_seconds_are_checked_before_anything_is_written(tmp_path, kwargs, words):
    sweep = load_sweep(write_sweep(tmp_path, GRID))
    with pytest.raises(dynscale.InputError, match=re.escape(words)):
        execute(sweep, tmp_path / "out", workers=0, progress=False, **kwargs)
    assert not (tmp_path / "out").exists()


def test_a_refused_client_leaves_the_holders_new_folder_alone(tmp_path, monkeypatch):
    # Two clients started together: the second saw no folder, then the first made it and
    # took the lock. Refused, the second removed "its" new folder with the first's lock in
    # it, and a third client could then lock a new file beside the first one's writes.
    import dynscale.sweep._folder as folder

    sweep = load_sweep(write_sweep(tmp_path, GRID.replace("num = 3", "num = 1")))
    out = tmp_path / "out"
    holder = []

    def first_client_gets_there(path):  # between the second's look and its lock
        out.mkdir()
        held = (out / LOCK).open("w")
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        held.write(f"{os.getpid()}\n")
        held.flush()
        holder.append(held)

    monkeypatch.setattr(folder, "make_parent", first_client_gets_there)
    with pytest.raises(dynscale.InputError, match=f"in use by pid {os.getpid()}"):
        execute(sweep, out, workers=0, progress=False)
    (held,) = holder
    assert os.stat(out / LOCK).st_ino == os.fstat(held.fileno()).st_ino
    assert (out / LOCK).read_text() == f"{os.getpid()}\n"
    held.close()
