"""Payloads: with_payload and the [payload] table, against Pinocchio and a closed form."""

import numpy as np
import pinocchio as pin
import pytest

import dynscale
from dynscale.io import JobFileError
from dynscale.jobs import job_from_dict
from dynscale.robots import last_link, with_payload

G = 9.81


def _job(**payload) -> dict:
    return {
        "robot": {"model": "planar_2r", "gravity": True},
        "elasticity": {"stiffness": 100.0, "rotor_inertia": 0.05},
        "trajectory": {"type": "rest_to_rest", "q0": [-1.5, 0.0], "qf": [0.5, 1.0], "duration": 1},
        "limits": {"torque": [90, 30]},
        "payload": payload,
        "samples": 31,
    }


def test_point_mass_at_the_tip_adds_the_closed_form_gravity_torque():
    robot = dynscale.planar_2r(gravity=True)
    loaded = with_payload(robot, 0.7, com=[0.5, 0.0, 0.0])  # at the tip of link 2 (0.5 m)
    assert last_link(robot.model) == "link2"
    rng = np.random.default_rng(3)
    for q in rng.uniform(-np.pi, np.pi, (5, 2)):
        extra = pin.computeGeneralizedGravity(loaded.model, loaded.model.createData(), q)
        extra = extra - pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q)
        tip = 0.5 * np.cos(q[0]) + 0.5 * np.cos(q[0] + q[1])  # x of the tip; gravity along -y
        want = 0.7 * G * np.array([tip, 0.5 * np.cos(q[0] + q[1])])
        np.testing.assert_allclose(extra, want, atol=1e-12)


def test_payload_equals_pinocchio_with_the_inertia_added_by_hand():
    robot = dynscale.planar_2r(gravity=True)
    com, inertia = np.array([0.1, 0.05, -0.02]), [0.01, 0.002, 0.0, 0.02, 0.001, 0.015]
    loaded = with_payload(robot, 1.3, com=com, inertia=inertia, frame="tip")
    hand = robot.model.copy()
    tip = hand.frames[hand.getFrameId("tip")]
    ixx, ixy, ixz, iyy, iyz, izz = inertia
    matrix = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    hand.inertias[2] = hand.inertias[2] + tip.placement.act(pin.Inertia(1.3, com, matrix))
    rng = np.random.default_rng(0)
    for q, v, a in rng.normal(size=(4, 3, 2)):
        np.testing.assert_allclose(
            pin.rnea(loaded.model, loaded.model.createData(), q, v, a),
            pin.rnea(hand, hand.createData(), q, v, a),
            atol=1e-12,
        )
    # and dynscale's own dynamics see it: the sets equal those of the hand-built robot
    traj = dynscale.RestToRest([-1.5, 0.0], [0.5, 1.0], 1.0)
    ref = dynscale.ElasticRobot.from_model(hand, stiffness=100.0, rotor_inertia=0.05)
    for model in ("elastic", "rigid"):
        a = dynscale.scale(loaded, traj, [90, 30], samples=31, model=model)
        b = dynscale.scale(ref, traj, [90, 30], samples=31, model=model)
        assert a.to_dict() == b.to_dict()
    heavier = dynscale.scale(with_payload(robot, 5.0), traj, [90, 30], samples=31)
    assert heavier.lambda_max < dynscale.scale(robot, traj, [90, 30], samples=31).lambda_max
    assert robot.model.inertias[2].mass == pytest.approx(1.0)  # the original is unchanged


def test_payload_table_builds_the_same_robot():
    job = job_from_dict(_job(mass=0.7, com=[0.5, 0, 0], inertia=[0.001, 0.001, 0.002]))
    ref = with_payload(
        dynscale.planar_2r(gravity=True), 0.7, com=[0.5, 0, 0], inertia=[0.001, 0.001, 0.002]
    )
    for i in range(3):
        np.testing.assert_array_equal(
            job.robot.model.inertias[i].toDynamicParameters(),
            ref.model.inertias[i].toDynamicParameters(),
        )
    assert "payload 0.7 kg on link2" in job.robot_source


@pytest.mark.parametrize(
    "payload,message",
    [
        ({}, "payload.mass: missing required field (kg)"),
        ({"mass": -1.0}, "payload.mass: expected a positive number, got -1.0"),
        (
            {"mass": 1.0, "frame": "hand"},
            "payload.frame: expected a link of the model (base, link1, link2, tip, motor2), "
            "got 'hand'",
        ),
        ({"mass": 1.0, "frame": "base"}, "payload.frame: expected a link that moves, got 'base'"),
        (
            {"mass": 1.0, "inertia": [1.0, 1.0, 3.0]},
            "payload.inertia: expected principal moments ≥ 0 that meet the triangle inequality",
        ),
        (
            {"mass": 1.0, "inertia": [-1.0, 1.0, 1.0]},
            "payload.inertia: expected principal moments ≥ 0",
        ),
        ({"mass": 1.0, "colour": "red"}, "payload.colour: unknown field"),
    ],
)
def test_payload_errors_name_the_field(payload, message):
    with pytest.raises(JobFileError) as info:
        job_from_dict(_job(**payload))
    assert str(info.value).startswith(message)
