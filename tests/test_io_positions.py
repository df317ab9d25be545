"""Joint position limits: a path that leaves them has no feasible scaling, whatever λ."""

import re

import numpy as np
import pytest
from scipy.optimize import brentq

import dynscale
from dynscale.io import JobFileError
from dynscale.jobs import job_from_dict


def _job(position, qf=(0.5, 1.0), **extra) -> dict:
    return {
        "robot": {"model": "planar_2r", "gravity": True},
        "elasticity": {"stiffness": 100.0, "rotor_inertia": 0.05},
        "trajectory": {"type": "rest_to_rest", "q0": [-1.5, 0.0], "qf": list(qf), "duration": 1},
        "limits": {"torque": [90, 30], "position": position},
        "samples": 31,
        **extra,
    }


def test_inside_the_limits_changes_nothing():
    inside = job_from_dict(_job({"lower": [-2, -1], "upper": [1, 1.2]})).run()
    free = job_from_dict({**_job(3.0), "limits": {"torque": [90, 30]}}).run()
    for model in ("elastic", "rigid"):
        assert inside[model].to_dict() == free[model].to_dict()


def test_leaving_the_limits_empties_every_set_naming_joint_time_value():
    # joint 2 goes from 0 to 1 rad rest to rest: it passes 0.9 where the degree-9 law s = 0.9
    x = brentq(lambda x: dynscale.trajectory.rest_to_rest_profile(np.array([x]))[0, 0] - 0.9, 0, 1)
    result = job_from_dict(_job({"lower": [-2, -1], "upper": [1, 0.9]})).run()
    for model in ("elastic", "rigid"):
        r = result[model]
        assert not r.success and r.feasible.is_empty and r.lambda_max == 0.0
        assert all(p.is_empty for p in r.per_joint)
        at = re.match(r"Joint 2 leaves its position limits at t = ([0-9.]+) s", r.message)
        assert at and float(at.group(1)) == pytest.approx(x, abs=1e-4)  # grid of 20001 times
        peak = re.search(r"reaches q = 1 at t = ([0-9.]+) s, above 0\.9 ", r.message)
        assert peak and float(peak.group(1)) > 0.999  # at rest at the end
        assert "do not depend on λ" in r.message
    # the lower bound: joint 1 starts at -1.5
    msg = job_from_dict(_job({"lower": [-1.4, -1], "upper": [1, 2]})).run()["rigid"].message
    assert msg.startswith("Joint 1 leaves its position limits at t = 0 s")
    assert "reaches q = -1.5 at t = 0 s, below -1.4" in msg
    # the text table's line ends its sentence once (it read "is feasible..")
    text = str(job_from_dict(_job({"lower": [-1.4, -1], "upper": [1, 2]})).run())
    assert "so no scaling is feasible." in text and ".." not in text


def test_position_urdf_and_symmetric_bounds():
    job = job_from_dict(_job("urdf", qf=(0.5, 7.0)))
    np.testing.assert_allclose(job.positions.upper, job.robot.model.upperPositionLimit)
    r = job.run()["elastic"]
    assert not r.success and "joint 2 leaves" in r.message.lower() and "6.2832" in r.message
    assert job_from_dict(_job(2.0)).positions.lower.tolist() == [-2.0, -2.0]
    assert "position" in dict(job.summary())["limits"]


def test_certified_run():
    data = _job({"lower": [-2, -1], "upper": [1, 0.5]})
    data.pop("samples")
    r = job_from_dict(data).run()
    assert not r["elastic"].success and "above 0.5" in r["elastic"].message


@pytest.mark.parametrize(
    "position,message",
    [
        ("effort", "limits.position: expected numbers, {lower, upper} or 'urdf', got a string"),
        ({"lower": [0, 0], "upper": [0, 1]}, "limits.position.lower: expected values below"),
        ({"upper": [1, 1]}, "limits.position.lower: missing required field"),
        (-1.0, "limits.position: expected 2 positive values"),
    ],
)
def test_position_errors_name_the_field(position, message):
    with pytest.raises(JobFileError) as info:
        job_from_dict(_job(position))
    assert str(info.value).startswith(message)
