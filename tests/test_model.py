"""The robot model: built-in arm, constructor checks, frozen data."""

from __future__ import annotations

import numpy as np
import pytest

import dynscale as ds


def test_planar_2r_matches_the_paper():
    robot = ds.planar_2r(gravity=True)
    tree = robot.tree
    assert robot.dof == 2 and robot.joint_names == ("joint1", "joint2")
    # link 1 carries motor 2 (0.1 kg at the elbow): 1.1 kg with its centre of mass shifted
    assert tree.mass.tolist() == pytest.approx([1.1, 1.0])
    assert tree.com[0, 0] == pytest.approx((1.0 * 0.25 + 0.1 * 0.5) / 1.1)
    assert tree.inertia[1, 2, 2] == pytest.approx(0.0215)
    assert robot.stiffness.tolist() == [100.0, 100.0]
    assert robot.rotor_inertia.tolist() == [0.05, 0.05]
    assert robot.gravity.tolist() == [0.0, -9.81, 0.0]


def test_arrays_are_frozen():
    robot = ds.planar_2r()
    with pytest.raises(ValueError, match="read-only"):
        robot.stiffness[0] = -5.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (
            {"stiffness": [-100.0, 100.0]},
            r"stiffness: expected 2 positive values, got \[-100, 100\]",
        ),
        ({"rotor_inertia": 0.0}, "rotor_inertia: expected 2 positive values"),
        ({"link_friction": -1.0}, "link_friction: expected 2 non-negative values"),
        ({"gravity": [0.0, 9.81]}, r"gravity: expected shape \(3\), got \(2,\)"),
    ],
)
def test_direct_constructor_checks(kwargs, match):
    model = ds.planar_2r().model
    args = {
        "stiffness": 100.0,
        "rotor_inertia": 0.05,
        "link_friction": 0.0,
        "motor_friction": 0.0,
        "gravity": np.zeros(3),
    } | kwargs
    with pytest.raises(ValueError, match=match):
        ds.ElasticRobot(model, **args)


def test_callable_bound_must_say_which_axis_is_which():
    case = ds.paper_case("I")
    limit = ds.MotorTorque(lambda s: 90.0 - 80.0 * s)  # (S,): per sample or per joint?
    with pytest.raises(ValueError, match=r"torque.upper: expected a function of s returning"):
        ds.scale(case.robot, case.trajectory, [limit], samples=[0.3, 0.6])
