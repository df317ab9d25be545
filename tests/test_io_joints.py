"""Extra joints in trajectory files: the model's locked joints and ``ignore_joints`` are
dropped with a note; any other unknown name is still refused."""

from pathlib import Path

import numpy as np
import pytest

import dynscale
from dynscale.io import JobFileError
from dynscale.jobs import job_from_dict

yaml = pytest.importorskip("yaml")

PANDA = [f"panda_joint{i}" for i in range(1, 8)]
FINGERS = ["panda_finger_joint1", "panda_finger_joint2"]


def _moveit_yaml(path: Path, names: list[str], q: np.ndarray, ns: np.ndarray) -> None:
    """A moveit_msgs/RobotTrajectory as ``ros2 topic echo`` prints it."""
    points = [
        {
            "positions": row.tolist(),
            "velocities": [],
            "accelerations": [],
            "effort": [],
            "time_from_start": {"sec": int(t // 10**9), "nanosec": int(t % 10**9)},
        }
        for t, row in zip(ns.tolist(), q, strict=True)
    ]
    msg = {
        "joint_trajectory": {
            "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": "panda_link0"},
            "joint_names": names,
            "points": points,
        },
        "multi_dof_joint_trajectory": {"points": []},
    }
    path.write_text(yaml.safe_dump(msg, sort_keys=False) + "---\n")


def _sets(job) -> dict:
    return {m: (r.feasible.lo.tolist(), r.feasible.hi.tolist()) for m, r in job.run().items()}


def _panda_job(file: str, **extra) -> dict:
    return {
        "robot": {"model": "panda", **extra},
        "elasticity": {"stiffness": 3000.0, "rotor_inertia": 0.05},
        "trajectory": {"type": "samples", "file": file},
        "limits": {"torque": [87, 87, 87, 87, 12, 12, 12]},
        "models": ["rigid"],
        "samples": 21,
    }


def test_moveit_message_with_gripper_fingers(tmp_path):
    pytest.importorskip("example_robot_data")
    ns = np.arange(201) * 5_000_000  # 200 Hz
    arm = dynscale.RestToRest(np.zeros(7), np.full(7, 0.4), 1.0).derivatives(ns * 1e-9)[0]
    fingers = np.full((ns.size, 2), 0.035)  # the gripper open, as MoveIt reports it
    # the fingers first and in between: the file's order is not the model's
    names = [FINGERS[0], *PANDA[:3], FINGERS[1], *PANDA[3:]]
    q = np.hstack([fingers[:, :1], arm[:, :3], fingers[:, 1:], arm[:, 3:]])
    _moveit_yaml(tmp_path / "with.yaml", names, q, ns)
    _moveit_yaml(tmp_path / "arm.yaml", PANDA, arm, ns)
    job = job_from_dict(_panda_job("with.yaml"), base=tmp_path)
    assert job.trajectory_source.endswith(
        "; dropped joints the model does not move: panda_finger_joint1 (locked), "
        "panda_finger_joint2 (locked)"
    )
    # the fingers change nothing: the same sets as the arm's joints alone
    assert _sets(job) == _sets(job_from_dict(_panda_job("arm.yaml"), base=tmp_path))
    # fingers the model moves (none locked) are model joints, so the file lacks nothing...
    with pytest.raises(JobFileError, match="expected a column for every joint"):
        job_from_dict(_panda_job("arm.yaml", locked_joints=[]), base=tmp_path)


def _planar_job(file: str, **extra) -> dict:
    return {
        "robot": {"model": "planar_2r", "gravity": False},
        "elasticity": {"stiffness": 100.0, "rotor_inertia": 0.05},
        "trajectory": {"type": "samples", "file": file, **extra},
        "limits": {"torque": [90, 30]},
        "samples": 21,
    }


@pytest.fixture
def gripper_csv(tmp_path) -> Path:
    t = np.linspace(0.0, 1.0, 201)
    q = dynscale.RestToRest([0.0, 0.0], [0.5, 0.8], 1.0).derivatives(t)[0]
    rows = [f"{a!r},{b!r},0.01,{c!r}" for a, (b, c) in zip(t.tolist(), q.tolist(), strict=True)]
    (tmp_path / "s.csv").write_text("t,joint1,gripper,joint2\n" + "\n".join(rows) + "\n")
    (tmp_path / "plain.csv").write_text(
        "t,joint1,joint2\n"
        + "\n".join(f"{a!r},{b!r},{c!r}" for a, (b, c) in zip(t.tolist(), q.tolist(), strict=True))
        + "\n"
    )
    return tmp_path


def test_ignore_joints_drops_the_named_columns(gripper_csv):
    with pytest.raises(JobFileError, match=r"got unknown joint 'gripper' in s\.csv"):
        job_from_dict(_planar_job("s.csv"), base=gripper_csv)
    job = job_from_dict(_planar_job("s.csv", ignore_joints=["gripper"]), base=gripper_csv)
    assert job.trajectory_source.endswith(
        "; dropped joints the model does not move: gripper (ignore_joints)"
    )
    assert _sets(job) == _sets(job_from_dict(_planar_job("plain.csv"), base=gripper_csv))
    # a name that is not in the file drops nothing and says nothing
    plain = job_from_dict(_planar_job("plain.csv", ignore_joints=["gripper"]), base=gripper_csv)
    assert "dropped" not in plain.trajectory_source


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (
            ["joint2"],
            "trajectory.ignore_joints: expected joints the model does not move, "
            "got 'joint2', a joint of the model",
        ),
        ("gripper", "trajectory.ignore_joints: expected an array of joint names, got"),
    ],
)
def test_ignore_joints_refuses_what_it_cannot_mean(gripper_csv, value, message):
    with pytest.raises(JobFileError) as info:
        job_from_dict(_planar_job("s.csv", ignore_joints=value), base=gripper_csv)
    assert str(info.value).startswith(message)
