"""``dynscale scale --json`` and the text table name things: ends, times, certificate, joints."""

import json
from pathlib import Path

import numpy as np
import pytest

from dynscale.cli import main
from dynscale.io import load_job
from dynscale.polynomials import polyval

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _json(capsys, *argv):
    assert main(list(argv)) == 0
    return json.loads(capsys.readouterr().out)


def test_scale_json_ends_times_certificate(capsys):
    path = EXAMPLES / "case2.toml"
    data = _json(capsys, "scale", str(path), "--json")
    job = load_job(path)
    result = job.run()
    for model, res in result.results.items():
        got = data["cases"]["case2"][model]
        assert got["joint_names"] == list(job.robot.joint_names)
        assert got["fastest_time"] == pytest.approx(res.duration / res.lambda_max)
        assert got["slowest_time"] == pytest.approx(res.duration / res.lambda_min)
        cert = got["certificate"]
        assert cert["certified"] is True and cert["rtol"] == pytest.approx(1e-6)
        assert cert["samples"] == res.certificate.samples > 51
        assert {e["end"] for e in got["ends"]} == {"lower", "upper"}
        for e in got["ends"]:
            assert e["joint_name"] == job.robot.joint_names[e["joint"]]
            assert e["lam"] in (got["lambda_min"], got["lambda_max"])
            # physics, not bookkeeping: at the end λ the joint's torque is on its bound there
            k = int(np.flatnonzero(np.isclose(res.times, e["time"], rtol=0, atol=1e-12))[0])
            u = polyval(res.polynomials.torque, e["lam"])[k, e["joint"]]
            bound = job.limits[0].upper[e["joint"]]
            assert abs(u) == pytest.approx(bound, rel=1e-6)
            assert e["kind"] == "torque" and e["bound"] == ("upper" if u > 0 else "lower")


def test_scale_json_uncertified_samples(capsys):
    data = _json(capsys, "scale", str(EXAMPLES / "case1.toml"), "--samples", "21", "--json")
    cert = data["cases"]["case1"]["elastic"]["certificate"]
    assert cert == {
        "certified": False,
        "rtol": 0.0,
        "samples": 21,
        "check_samples": 0,
        "max_violation": 0.0,
    }
    assert data["cases"]["case1"]["elastic"]["slowest_time"] is None  # λ_min = 0: any slower


def test_text_table_names_joints(capsys):
    assert main(["scale", str(EXAMPLES / "ur5.toml"), "--samples", "21"]) == 0
    out = capsys.readouterr().out
    names = load_job(EXAMPLES / "ur5.toml").robot.joint_names
    for i, name in enumerate(names):
        assert f"Λ(joint {i + 1}) {name} " in out
    top = next(line for line in out.splitlines() if line.startswith("λ_max set by"))
    assert "of joint 2 (shoulder_lift_joint) at t =" in top
