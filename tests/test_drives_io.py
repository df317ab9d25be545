"""The drive model in result files (issue 22, item 4): the JSON of scale and verify, the text
header, the exported .npz, each read back into a robot that computes the same Λ."""

from __future__ import annotations

import json

import numpy as np
import pytest

import dynscale as ds
from clirun import run_cli
from dynscale.compliance import datasheet_deflection, deflection
from dynscale.io.drives import drive_from_json, drive_json
from dynscale.jobs import load_job

JOB = """
name = "sheet"
models = ["elastic"]
samples = 41
[robot]
model = "planar_2r"
[elasticity]
rotor_inertia = 0.05
motor_friction = [0.0, 0.04]
[elasticity.datasheet]
K1 = [90.0, 120.0]
K2 = [130.0, 160.0]
K3 = [150.0, 200.0]
T1 = [4.0, 2.0]
T2 = [12.0, 6.0]
[trajectory]
type = "rest_to_rest"
q0 = [0.0, 0.0]
qf = [1.0, 1.5]
duration = 1.0
[limits]
torque = [20.0, 10.0]
"""


@pytest.fixture(scope="module")
def job_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("drives") / "sheet.toml"
    path.write_text(JOB, encoding="utf-8")
    return path


def test_scale_json_records_the_datasheet_fit_and_reads_back(job_file):
    """The record holds the datasheet as given, the fit's coefficients and its error (checked
    here on a grid 10x finer than the fit's, kinks included: the fit's own error); the
    compliance read back builds a robot with the same Λ, bit for bit."""
    code, out, _ = run_cli(["scale", str(job_file), "--json"])
    assert code == 0
    record = json.loads(out)["drive"]
    job = load_job(job_file)
    assert record["springs"] == "nonlinear" and record["motor_coulomb"] == [0.0, 0.0]
    sheet = record["datasheet"]
    assert [s["K2"] for s in sheet] == [130.0, 160.0] and [s["T2"] for s in sheet] == [12, 6]
    for j, s in enumerate(sheet):
        tau = np.union1d(np.linspace(0.0, s["span"], 4001), [s["T1"], s["T2"]])
        c = np.array(record["compliance"][j])[None, :]
        want = datasheet_deflection(tau, s["K1"], s["K2"], s["K3"], s["T1"], s["T2"])
        error = np.max(np.abs(deflection(c, tau[:, None])[:, 0] - want))
        assert error == pytest.approx(s["max_error"], rel=1e-4)
        assert s["relative_error"] == pytest.approx(s["max_error"] / want[-1], rel=1e-12)
    again = ds.ElasticRobot.from_model(
        job.robot.model,
        rotor_inertia=0.05,
        motor_friction=[0.0, 0.04],
        **drive_from_json(json.loads(json.dumps(record)), 2),
    )
    assert np.array_equal(again.compliance, job.robot.compliance)
    a = ds.scale(again, job.trajectory, job.limits, samples=41).feasible
    b = job.run()["elastic"].feasible
    assert np.array_equal(a.hi, b.hi) and np.array_equal(a.lo, b.lo)


def test_text_header_names_the_springs_and_the_friction(job_file, tmp_path):
    code, out, _ = run_cli(["scale", str(job_file)])
    assert code == 0
    assert "springs: δ = c1 τ + c3 τ³ + c5 τ⁵" in out and "fitted to the datasheet" in out
    coulomb = tmp_path / "coulomb.toml"
    head, tail = JOB.split("[elasticity.datasheet]")
    springs = "stiffness = 100.0\nlink_coulomb = [1.0, 0.5]\n"
    coulomb.write_text(head + springs + "[trajectory]" + tail.split("[trajectory]")[1])
    code, out, _ = run_cli(["scale", str(coulomb)])
    assert code == 0, out
    assert "Coulomb friction: Fc,q = [1, 0.5] N·m, Fc,θ = [0, 0] N·m" in out


def test_npz_export_carries_the_drive_and_reads_back_as_samples(job_file, tmp_path):
    target = tmp_path / "motion.npz"
    code, _, err = run_cli(["scale", str(job_file), "--export", str(target), "--json"])
    assert code == 0, err
    job = load_job(job_file)
    data = np.load(target)
    assert np.array_equal(data["compliance"], job.robot.compliance)
    assert data["link_coulomb"].tolist() == [0.0, 0.0]
    samples = ds.io.read_samples(target)  # the extra arrays do not disturb the reader
    assert np.array_equal(samples.positions, data["q"])


@pytest.mark.slow  # the simulation of the nonlinear spring: 10 s measured
def test_verify_json_records_the_drive(job_file):
    argv = ["verify", str(job_file), "--lam", "0.5", "--samples", "401", "--ode-tolerance", "1e-8"]
    code, out, err = run_cli([*argv, "--json"])
    assert code in (0, 1), err
    assert json.loads(out)["drive"]["compliance"] == load_job(job_file).robot.compliance.tolist()


def test_a_record_that_is_not_one_is_refused_naming_the_field():
    record = drive_json(ds.planar_2r())
    with pytest.raises(ds.InputError, match=r"drive.motor_coulomb: expected 2 non-negative"):
        drive_from_json({**record, "motor_coulomb": [1.0, -1.0]}, 2)
    with pytest.raises(ds.InputError, match=r"drive: expected the fields .*got no compliance"):
        drive_from_json({"link_coulomb": 0.0}, 2)
    with pytest.raises(ds.InputError, match=r"drive.compliance: expected \[c1, c3, c5\]"):
        drive_from_json({**record, "compliance": [0.01, -1.0, 0.0]}, 2)
