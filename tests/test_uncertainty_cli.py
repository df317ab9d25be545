"""Robust scaling from job files and the command line: the [uncertainty] table, scale's text
and JSON with the nominal beside, ``verify --corners``, and bad input (exit status 2), the
command line run as a subprocess."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import dynscale as ds
from dynscale.jobs import load_job

JOB = """
name = "arm_box"
models = ["elastic"]
[robot]
model = "planar_2r"
gravity = true
[elasticity]
stiffness = [100, 80]
rotor_inertia = [0.05, 0.04]
link_friction = [0.3, 0.2]
motor_friction = [0.2, 0.4]
[trajectory]
type = "rest_to_rest"
units = "deg"
q0 = [-90, 0]
qf = [30, 60]
duration = 1.0
[limits]
torque = [90, 40]
motor_velocity = [6, 8]
"""
BOX = """
[uncertainty]
stiffness = [[0.8, 1.2], [0.7, 1.1]]
rotor_inertia = [0.9, 1.1]
payload_mass = [0.0, 1.5]
payload_com = [0.25, 0.0, 0.0]
"""


def _run(*argv: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "dynscale.cli", *argv],
        capture_output=True,
        text=True,
        timeout=600,
    )


@pytest.fixture(scope="module")
def job_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("box") / "arm_box.toml"
    path.write_text(JOB + BOX)
    return path


def test_job_file_box_is_the_python_box(job_file):
    job = load_job(job_file)
    box = ds.Uncertainty(
        stiffness=[[0.8, 1.2], [0.7, 1.1]],
        rotor_inertia=[0.9, 1.1],
        payload_mass=[0, 1.5],
        payload_com=[0.25, 0, 0],
    )
    got = job.run()["elastic"]
    want = ds.scale_certified(job.robot, job.trajectory, job.limits, uncertainty=box)
    assert got.certified and got.vertices == 8
    np.testing.assert_array_equal(got.feasible.hi, want.feasible.hi)
    assert ("uncertainty", str(box)) in job.summary()


def test_scale_prints_robust_and_nominal(job_file):
    proc = _run("scale", str(job_file), "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)["cases"]["arm_box"]["elastic"]
    assert out["uncertainty"]["vertex_models"] == 8
    assert out["uncertainty"]["payload_mass"] == [0.0, 1.5]
    assert out["lambda_max"] < out["nominal"]["lambda_max"]
    upper = [e for e in out["ends"] if e["end"] == "upper"][-1]
    assert "payload 1.5 kg" in upper["vertex"] or "K = " in upper["vertex"], upper
    text = _run("scale", str(job_file))
    assert text.returncode == 0, text.stderr
    assert "nominal λ_max" in text.stdout and "uncertainty: K ∈ (" in text.stdout


def test_verify_corners_holds_at_the_robust_max_and_not_beyond(job_file):
    proc = _run("verify", str(job_file), "--lam", "max", "--corners", "--samples", "401")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "OK (8 vertex models, 4 interior points" in proc.stdout
    job = load_job(job_file)
    robust = job.run()["elastic"]
    lam = 1.02 * robust.lambda_max  # faster than robust, still within the nominal Λ
    assert lam < robust.nominal.lambda_max
    nominal = ds.verify(job.robot, job.trajectory, job.limits, lam, samples=401)
    assert nominal.ok  # the nominal model alone does not see it
    proc = _run("verify", str(job_file), "--lam", repr(lam), "--corners", "--samples", "401")
    assert proc.returncode == 1, proc.stdout + proc.stderr
    data = json.loads(
        _run("verify", str(job_file), "--lam", repr(lam), "--corners", "--json").stdout
    )
    assert not data["ok"] and data["max_ratio"] > 1.0
    worst = max(data["worst"].values(), key=lambda w: w["ratio"])
    assert worst["model"].startswith("vertex")


def test_verify_corners_reports_each_model_it_checks(capsys):
    # --corners ran every model with progress=False: 55 s on the uncertain Panda, silent
    from dynscale.corners import verify_corners

    traj = ds.RestToRest(np.radians([-90, 0]), np.radians([30, 60]), 1.0)
    box = ds.Uncertainty(stiffness=[0.8, 1.2])
    args = (ds.planar_2r(), traj, [90.0, 30.0], 2.0, box)
    lines: list[str] = []
    check = verify_corners(*args, interior=1, samples=201, progress=lines.append)
    mine = [line for line in lines if line.startswith("verify ")]
    assert check.ok and len(mine) == 3
    assert mine[0].startswith("verify vertex 1 (") and mine[0].endswith("model 1 of 3")
    assert mine[2].startswith("verify interior 1 (") and mine[2].endswith("model 3 of 3")
    verify_corners(*args, interior=1, samples=201, progress=True)
    assert capsys.readouterr().err.count("verify ") == 3
    verify_corners(*args, interior=1, samples=201, progress=False)
    assert capsys.readouterr().err == ""


@pytest.mark.slow
def test_scale_plots_of_a_robust_job(job_file, tmp_path):
    """A certified robust result refines its own samples: the figures drew the nominal
    polynomials at them (exit 4, a bug); now the envelope over the box and the nominal."""
    proc = _run("scale", str(job_file), "--plots", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    names = {p.name for p in tmp_path.glob("*.png")}
    assert {"arm_box_elastic_lambda_max.png", "arm_box_elastic_intervals.png"} <= names


@pytest.mark.slow
def test_optimize_job_with_a_box_is_robust_with_the_nominal_beside(job_file):
    from dynscale.timing import optimize_timing

    args = ("--model", "elastic", "--levels", "1", "--intervals", "8", "--json", "--quiet")
    proc = _run("optimize", str(job_file), *args)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)["elastic"]
    assert out["uncertainty"]["vertex_models"] == 8 and out["certified"]
    assert out["nominal"]["certified"] and out["nominal"]["T"] < out["T"]
    job = load_job(job_file)
    want = optimize_timing(
        job.robot,
        job.trajectory,
        job.limits,
        uncertainty=job.uncertainty,
        levels=1,
        initial_intervals=8,
        time_limit=50.0,
    )
    assert out["T"] == pytest.approx(want.T, rel=1e-12)


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ("stiffness = [1.2, 0.8]", "uncertainty.stiffness: expected ranges with lo <= hi"),
        ("stiffness = [[1, 1], [1, 1], [1, 1]]", "uncertainty.stiffness: expected 1 or 2 ranges"),
        ("rotor_inertia = 'high'", "uncertainty.rotor_inertia: expected numbers"),
        (
            "payload_mass = [0, 1]\npayload_com = [[0, 0, 0], [0.2, 0, 0]]",
            "uncertainty.payload_com: expected one centre of mass",
        ),
        ("payload_mass = [0, 1]\npayload_frame = 'hand'", "uncertainty.payload_frame: expected"),
        ("mass = [0, 1]", "uncertainty.mass: unknown field"),
    ],
)
def test_bad_tables_exit_2_naming_the_field(tmp_path, table, message):
    path = tmp_path / "bad.toml"
    path.write_text(JOB + "[uncertainty]\n" + table + "\n")
    proc = _run("scale", str(path))
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr, proc.stderr
    assert proc.stderr.count("\n") == 1


def test_corners_needs_a_box(tmp_path):
    path = tmp_path / "plain.toml"
    path.write_text(JOB)
    proc = _run("verify", str(path), "--lam", "0.5", "--corners")
    assert proc.returncode == 2
    assert "--corners: expected a job file with an [uncertainty] table" in proc.stderr


def test_corners_bad_interior_names_the_flag(job_file):
    proc = _run("verify", str(job_file), "--lam", "0.5", "--corners", "--interior", "-1")
    assert proc.returncode == 2
    assert proc.stderr == "dynscale: error: --interior: expected an int >= 0, got -1\n"


EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.slow
@pytest.mark.parametrize(
    ("example", "nominal", "robust"),
    [("panda_uncertain.toml", 0.905135, 0.609552), ("ur5_uncertain.toml", 1.103765, 0.963986)],
)
def test_uncertain_examples_hold_at_every_corner(example, nominal, robust):
    """The numbers of examples/README.md (printed there rounded inward), and verify --corners
    at the robust λ_max."""
    proc = _run("scale", str(EXAMPLES / example), "--json")
    assert proc.returncode == 0, proc.stderr
    (case,) = json.loads(proc.stdout)["cases"].values()
    assert case["elastic"]["lambda_max"] == pytest.approx(robust, rel=2e-6)
    assert case["elastic"]["nominal"]["lambda_max"] == pytest.approx(nominal, rel=2e-6)
    proc = _run("verify", str(EXAMPLES / example), "--lam", "max", "--corners", "--samples", "2001")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "OK (8 vertex models, 4 interior points" in proc.stdout
