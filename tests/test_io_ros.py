"""ROS trajectories without ROS: JointTrajectory YAML and bags give the sets of the CSV."""

from pathlib import Path

import numpy as np
import pytest

import dynscale
from dynscale.io import JobFileError, read_samples
from dynscale.jobs import job_from_dict

rosbags = pytest.importorskip("rosbags")
yaml = pytest.importorskip("yaml")

from rosbags.rosbag1 import Writer as Writer1  # noqa: E402
from rosbags.rosbag2 import StoragePlugin, Writer  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

TOPIC = "/dynscale/joint_trajectory"
MSGTYPE = "trajectory_msgs/msg/JointTrajectory"
NAMES = ["joint2", "joint1"]  # the file's order is not the model's
REF = dynscale.RestToRest([0.3, -0.2], [1.1, 0.6], 1.0)
NS = np.arange(201) * 5_000_000  # 200 Hz, exact in nanoseconds
T = NS * 1e-9
Q = REF.derivatives(T)[0][:, ::-1]  # columns as NAMES


def _job(file: str, **extra) -> dict:
    return {
        "robot": {"model": "planar_2r", "gravity": True},
        "elasticity": {"stiffness": [100.0, 60.0], "rotor_inertia": 0.05},
        "trajectory": {"type": "samples", "file": file, **extra},
        "limits": {"torque": [90, 30]},
        "samples": 41,
    }


def _sets(data: dict, base: Path) -> dict:
    result = job_from_dict(data, base=base).run()
    return {m: (r.feasible.lo.tolist(), r.feasible.hi.tolist()) for m, r in result.items()}


def _csv(path: Path) -> None:
    rows = [
        f"{t!r}," + ",".join(f"{x!r}" for x in q)
        for t, q in zip(T.tolist(), Q.tolist(), strict=True)
    ]
    path.write_text("t," + ",".join(NAMES) + "\n" + "\n".join(rows) + "\n")


def _points(start: int = 0) -> list[dict]:
    """The points, their time_from_start ``start`` s later."""
    return [
        {
            "positions": q.tolist(),
            "velocities": [],
            "accelerations": [],
            "effort": [],
            "time_from_start": {"sec": start + int(ns // 10**9), "nanosec": int(ns % 10**9)},
        }
        for ns, q in zip(NS, Q, strict=True)
    ]


def _yaml(path: Path, robot_trajectory: bool = False, docs: int = 1, start: int = 0) -> None:
    msg = {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
        "joint_names": NAMES,
        "points": _points(start),
    }
    if robot_trajectory:
        msg = {"joint_trajectory": msg, "multi_dof_joint_trajectory": {"points": []}}
    # ros2 topic echo prints each message followed by a line "---"
    text = "".join(yaml.safe_dump(msg, sort_keys=False) + "---\n" for _ in range(docs))
    path.write_text(text)


def _message(store, shift: float = 0.0):
    types = store.types
    dur, point = (
        types["builtin_interfaces/msg/Duration"],
        types["trajectory_msgs/msg/JointTrajectoryPoint"],
    )
    empty = np.zeros(0)
    points = [
        point(
            positions=q + shift,
            velocities=empty,
            accelerations=empty,
            effort=empty,
            time_from_start=dur(sec=int(ns // 10**9), nanosec=int(ns % 10**9)),
        )
        for ns, q in zip(NS, Q, strict=True)
    ]
    stamp = types["builtin_interfaces/msg/Time"](sec=0, nanosec=0)
    ros1 = "seq" in types["std_msgs/msg/Header"].__dataclass_fields__
    header = types["std_msgs/msg/Header"](**({"seq": 0} if ros1 else {}), stamp=stamp, frame_id="")
    return types[MSGTYPE](header=header, joint_names=NAMES, points=points)


def _bag2(path: Path, plugin=StoragePlugin.SQLITE3, messages: int = 1) -> None:
    store = get_typestore(Stores.ROS2_HUMBLE)
    with Writer(path, version=9, storage_plugin=plugin) as writer:
        conn = writer.add_connection(TOPIC, MSGTYPE, typestore=store)
        other = writer.add_connection("/chatter", "std_msgs/msg/String", typestore=store)
        text = store.types["std_msgs/msg/String"](data="hello")
        writer.write(other, 1, store.serialize_cdr(text, "std_msgs/msg/String"))
        for i in range(messages):  # message i is shifted by i rad: the index matters
            data = store.serialize_cdr(_message(store, float(i)), MSGTYPE)
            writer.write(conn, 10 + i, data)


def _bag1(path: Path) -> None:
    store = get_typestore(Stores.ROS1_NOETIC)
    with Writer1(path) as writer:
        conn = writer.add_connection(TOPIC, MSGTYPE, typestore=store)
        writer.write(conn, 10, store.serialize_ros1(_message(store), MSGTYPE))


@pytest.fixture
def csv_sets(tmp_path):
    _csv(tmp_path / "s.csv")
    return _sets(_job("s.csv"), tmp_path)


def test_yaml_gives_the_sets_of_the_csv(tmp_path, csv_sets):
    _yaml(tmp_path / "traj.yaml")
    samples = read_samples(tmp_path / "traj.yaml")
    assert samples.joint_names == tuple(NAMES)
    np.testing.assert_array_equal(samples.times, T)
    assert _sets(_job("traj.yaml"), tmp_path) == csv_sets


def test_moveit_robot_trajectory_yaml(tmp_path, csv_sets):
    _yaml(tmp_path / "moveit.yaml", robot_trajectory=True, docs=3)
    assert _sets(_job("moveit.yaml", message=2), tmp_path) == csv_sets
    with pytest.raises(JobFileError, match=r"^trajectory\.message: expected an index below 3"):
        job_from_dict(_job("moveit.yaml", message=3), base=tmp_path)


@pytest.mark.parametrize("storage", ["db3", "mcap"])
def test_ros2_bag_gives_the_sets_of_the_csv(tmp_path, csv_sets, storage):
    plugin = StoragePlugin.SQLITE3 if storage == "db3" else StoragePlugin.MCAP
    _bag2(tmp_path / "bag", plugin)
    assert _sets(_job("bag"), tmp_path) == csv_sets  # the bag folder
    inner = next((tmp_path / "bag").glob(f"*.{storage}"))
    assert _sets(_job(f"bag/{inner.name}", topic=TOPIC), tmp_path) == csv_sets


def test_ros1_bag_gives_the_sets_of_the_csv(tmp_path, csv_sets):
    _bag1(tmp_path / "traj.bag")
    assert _sets(_job("traj.bag"), tmp_path) == csv_sets


def test_bag_message_and_topic_selection(tmp_path):
    _bag2(tmp_path / "bag", messages=3)
    second = read_samples(tmp_path / "bag", "trajectory.file", message=1)
    np.testing.assert_allclose(second.positions, Q + 1.0)
    with pytest.raises(JobFileError, match=r"^trajectory\.message: expected an index below 3"):
        read_samples(tmp_path / "bag", "trajectory.file", message=5)
    with pytest.raises(JobFileError) as info:
        read_samples(tmp_path / "bag", "trajectory.file", topic="/chatter")
    assert str(info.value) == (
        "trajectory.topic: expected a JointTrajectory or RobotTrajectory topic of the bag "
        f"({TOPIC}), got '/chatter'"
    )


def test_ros_errors_name_the_field(tmp_path):
    (tmp_path / "bad.yaml").write_text("joint_names: [joint1]\n")
    with pytest.raises(JobFileError, match=r"^trajectory\.file: expected a JointTrajectory"):
        job_from_dict(_job("bad.yaml"), base=tmp_path)
    _yaml(tmp_path / "t.yaml")
    with pytest.raises(JobFileError, match=r"^trajectory\.topic: expected no topic for a YAML"):
        job_from_dict(_job("t.yaml", topic="/x"), base=tmp_path)
    text = (tmp_path / "t.yaml").read_text().replace("joint2", "wrist", 1)
    (tmp_path / "u.yaml").write_text(text)
    with pytest.raises(JobFileError, match=r"got unknown joint 'wrist' in u\.yaml"):
        job_from_dict(_job("u.yaml"), base=tmp_path)
    with pytest.raises(JobFileError, match=r"^trajectory\.message: expected an index >= 0"):
        job_from_dict(_job("t.yaml", message=-1), base=tmp_path)


# -- malformed messages: one line naming the file and the field (issue 17) -------------------

POINT = "- positions: [0.0, 1.0]\n  time_from_start: {sec: 0, nanosec: 0}\n"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            "joint_names: [1, 2]\npoints:\n" + POINT,
            "expected joint names as strings, got a number (1) at joint_names[0] of m.yaml",
        ),
        (
            "joint_names: joint1\npoints:\n" + POINT,  # not split into characters
            "expected joint_names as a list of strings, got a string ('joint1') in m.yaml",
        ),
        (
            "joint_names: [joint1, joint2]\npoints: 5\n",
            "expected points as a list of points, got a number (5) in m.yaml",
        ),
        (
            "joint_names: [joint1, joint2]\npoints: [1, 2]\n",
            "expected a point with positions and time_from_start, got a number (1) at points[0] "
            "of m.yaml",
        ),
        ("", "expected a JointTrajectory or RobotTrajectory message, got an empty file m.yaml"),
        ("---\n---\n", "expected a JointTrajectory or RobotTrajectory message, got an empty file"),
        (
            "joint_names: [joint1, joint2]\npoints:\n- positions: null\n"
            "  time_from_start: {sec: 0, nanosec: 0}\n",
            "expected positions as 2 numbers (one per joint name), got null at "
            "points[0].positions of m.yaml",
        ),
        (
            "joint_names: [joint1, joint2]\npoints:\n- positions: [0, true]\n"
            "  time_from_start: {sec: 0, nanosec: 0}\n",
            "expected positions as 2 numbers (one per joint name), got an array holding a "
            "boolean (true) at points[0].positions of m.yaml",
        ),
        (
            "joint_names: [joint1, joint2]\npoints:\n- positions: [0, 1]\n  time_from_start: 5\n",
            "expected time_from_start with sec and nanosec, got a number (5) at "
            "points[0].time_from_start of m.yaml",
        ),
        (
            "joint_names: [joint1, joint2]\npoints:\n- positions: [0, 1]\n"
            "  time_from_start: {sec: '1', nanosec: 0}\n",
            "expected time_from_start in numbers, got a string ('1') at "
            "points[0].time_from_start of m.yaml",
        ),
        (
            "joint_names: [joint1, joint2]\npoints:\n- positions: [0, 1]\n"
            "  time_from_start: {sec: 99999999999999999999, nanosec: 0}\n",
            "expected time_from_start below 2^63 ns (292 years), got 99999999999999999999 s",
        ),
        (
            "joint_names: [joint1, joint2]\npoints:\n"
            + POINT.replace("sec: 0,", "sec: 2,")
            + POINT,
            "expected times that never decrease, got t = 2 s then 0 s at samples 1 and 2 of m.yaml",
        ),
    ],
)
def test_malformed_yaml_messages_name_the_file_and_field(tmp_path, text, message):
    (tmp_path / "m.yaml").write_text(text)
    got = _file_error(_job("m.yaml"), tmp_path)
    assert got == f"trajectory.file: {message}" or got.startswith(f"trajectory.file: {message}")


def _file_error(data: dict, base: Path) -> str:
    with pytest.raises(JobFileError) as info:
        job_from_dict(data, base=base)
    assert info.value.field == "trajectory.file"
    return str(info.value)


def test_yaml_aliases_are_refused_before_they_expand(tmp_path):
    """A "billion laughs" file: each level repeats the one below 9 times. Refused at the first
    alias; this one has 6 levels (531441 leaves), so that even a regression stays small."""
    levels = ["l0: &l0 [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]"]
    for k in range(1, 7):
        levels.append(f"l{k}: &l{k} [" + ", ".join([f"*l{k - 1}"] * 9) + "]")
    text = "\n".join(levels) + "\njoint_names: [joint1, joint2]\npoints: *l6\n"
    (tmp_path / "laughs.yaml").write_text(text)
    assert _file_error(_job("laughs.yaml"), tmp_path) == (
        "trajectory.file: expected YAML without aliases (a message needs none; nested ones "
        "expand without bound), got the alias *l0 on line 2 of laughs.yaml"
    )


def test_unix_time_stamps_in_ros_are_read_from_the_first_exactly(tmp_path, csv_sets):
    """time_from_start of 1.7e9 s (an absolute stamp written as one): integer nanoseconds
    since the first point are exact, so the sets are those of the same points from 0."""
    _yaml(tmp_path / "unix.yaml", start=1_700_000_000)
    samples = read_samples(tmp_path / "unix.yaml")
    assert samples.offset == 1.7e9
    np.testing.assert_array_equal(samples.times, T)
    assert _sets(_job("unix.yaml"), tmp_path) == csv_sets


def test_topic_without_messages_says_so(tmp_path):
    store = get_typestore(Stores.ROS2_HUMBLE)
    with Writer(tmp_path / "bag", version=9, storage_plugin=StoragePlugin.SQLITE3) as writer:
        writer.add_connection(TOPIC, MSGTYPE, typestore=store)  # and no message on it
    with pytest.raises(JobFileError) as info:
        read_samples(tmp_path / "bag", "trajectory.file")
    assert str(info.value) == (
        f"trajectory.file: expected a trajectory message on {TOPIC}, got none in bag"
    )
