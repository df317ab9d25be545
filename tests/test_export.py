"""The motion as it will run (dynscale.motion) and its export (dynscale.io.export, --export).

Oracles: the λ-polynomials of the scaling result, the same trajectory explicitly retimed,
Pinocchio's inverse dynamics, finite differences with the motor equation J θ̈ + Fθ θ̇ +
K (θ − q) = u, the files read back by the csv module, numpy, PyYAML and rosbags' reader,
and the round trip: a motion exported at λ_max and scaled again has λ_max = 1.
"""

import csv
import errno
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from dynscale import InputError, RestToRest, SplineTrajectory, planar_2r, scale
from dynscale.cli import main
from dynscale.errors import OutputError
from dynscale.io import export, read_samples
from dynscale.io.export import (
    JERK_TOPIC,
    MOTOR_TOPIC,
    TOPIC,
    csv_header,
    joint_trajectory,
    write_motion,
)
from dynscale.io.ros import JERK_FRAME
from dynscale.jobs import job_from_dict, load_job
from dynscale.motion import (
    MOTION_ARRAYS,
    READ_BACK_TOLERANCE,
    Motion,
    motion_from_derivatives,
    motion_times,
    scaled_motion,
)
from dynscale.polynomials import polyval

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
Q0, QF = np.radians([-90, 0]), np.radians([30, 60])


def _arm() -> object:
    """The paper's 2R arm with gravity and friction on both sides: every term is nonzero."""
    return planar_2r(gravity=True, link_friction=0.02, motor_friction=0.03)


def _close(a: np.ndarray, b: np.ndarray, tol: float = 1e-10) -> bool:
    """Equal within ``tol`` of the largest magnitude of ``b`` (per joint)."""
    size = np.abs(b).max(axis=0)
    return bool(np.all(np.abs(a - b) <= tol * size + 1e-300))


@pytest.fixture(scope="module")
def panda():
    return load_job(EXAMPLES / "panda.toml")


# -- the motion ----------------------------------------------------------------------------


def test_motion_times_step_by_one_over_rate_and_end_at_the_end():
    t = motion_times(0.35 / 0.9, 1000.0)
    assert t[0] == 0.0 and t[-1] == 0.35 / 0.9
    assert np.allclose(np.diff(t)[:-1], 1e-3, rtol=0, atol=1e-15)
    assert 0 < t[-1] - t[-2] <= 1e-3
    assert motion_times(0.5, 100.0).size == 51  # an end on the grid is not repeated
    assert motion_times(1e-4, 1000.0).tolist() == [0.0, 1e-4]


@pytest.mark.parametrize("model", ["elastic", "rigid"])
@pytest.mark.parametrize("lam", [0.6, 1.0, 2.3])
def test_motion_equals_the_lambda_polynomials_at_the_samples(model, lam):
    robot = _arm()
    res = scale(robot, RestToRest(Q0, QF, 1.0), [90.0, 30.0], samples=21, model=model)
    # at rate 20 λ the scaled samples τ = k / (20 λ) are the result's samples t = k / 20
    m = res.motion(lam, rate=20.0 * lam)
    assert m.time.size == 21 and np.allclose(m.time * lam, res.times, atol=1e-12)
    poly = res.polynomials
    assert _close(m.u, polyval(poly.torque, lam))
    assert _close(m.dtheta, polyval(poly.motor_velocity, lam))
    assert _close(m.theta - m.q, polyval(poly.deflection, lam))
    assert _close(m.spring_torque, polyval(poly.transmission_torque, lam))
    assert _close(m.dq, polyval(poly.link_velocity, lam))
    assert _close(m.ddq, polyval(poly.link_acceleration, lam))
    assert (m.lam, m.model, m.joint_names) == (lam, model, robot.joint_names)
    if model == "rigid":
        assert np.array_equal(m.theta, m.q) and np.array_equal(m.dtheta, m.dq)


@pytest.mark.parametrize("lam", [0.45, 1.7])
def test_scaled_motion_is_the_trajectory_retimed_by_hand(lam):
    robot = _arm()
    times = np.array([0.0, 0.4, 1.0, 1.5])
    points = np.radians([[-90, 0], [-30, 40], [10, 70], [30, 60]])
    original = SplineTrajectory(times, points)
    by_hand = SplineTrajectory(times / lam, points)  # rest ends: the spline of q(λτ)
    for model in ("elastic", "rigid"):
        m = scaled_motion(robot, original, lam, model=model, rate=400.0)
        ref = scaled_motion(robot, by_hand, 1.0, model=model, rate=400.0)
        assert np.allclose(m.time, ref.time, rtol=0, atol=1e-12)
        for key in MOTION_ARRAYS:
            a, b = getattr(m, key), getattr(ref, key)
            assert np.allclose(a, b, rtol=1e-8, atol=1e-8 * np.abs(b).max()), (model, key)


def _oracle_model(robot) -> tuple[pin.Model, pin.Data]:
    model = pin.Model(robot.model)
    model.gravity.linear = np.array(robot.gravity)
    return model, model.createData()


def _rnea(robot, m: Motion) -> np.ndarray:
    model, data = _oracle_model(robot)
    return np.array(
        [pin.rnea(model, data, q, v, a).copy() for q, v, a in zip(m.q, m.dq, m.ddq, strict=True)]
    )


@pytest.mark.parametrize("which", ["2r", "panda"])
def test_elastic_motion_meets_pinocchio_and_the_motor_equation(which, request):
    if which == "2r":
        robot, traj, lam = _arm(), RestToRest(Q0, QF, 1.0), 1.3
    else:
        job = request.getfixturevalue("panda")
        robot, traj, lam = job.robot, job.trajectory, 0.9
    m = scaled_motion(robot, traj, lam, rate=20000.0)
    link_torque = _rnea(robot, m) + robot.link_friction * m.dq
    assert np.allclose(m.spring_torque, link_torque, rtol=1e-9, atol=1e-9)
    assert np.allclose(m.theta, m.q + link_torque / robot.stiffness, rtol=0, atol=1e-12)
    # θ̇ and θ̈ by central differences on the uniform part of the grid, then the motor side
    h = 1.0 / m.rate
    th = m.theta[: m.time.size - 1]
    dtheta_fd = (th[2:] - th[:-2]) / (2 * h)
    ddtheta_fd = (th[2:] - 2 * th[1:-1] + th[:-2]) / h**2
    inner = slice(1, th.shape[0] - 1)
    scale_v = np.abs(m.dtheta).max()
    assert np.abs(m.dtheta[inner] - dtheta_fd).max() < 1e-6 * scale_v
    u_fd = (
        robot.rotor_inertia * ddtheta_fd
        + robot.motor_friction * m.dtheta[inner]
        + m.spring_torque[inner]
    )
    assert np.abs(m.u[inner] - u_fd).max() < 1e-5 * np.abs(m.u).max()


def test_rigid_motion_is_pinocchio_plus_the_rotor():
    robot = _arm()
    m = scaled_motion(robot, RestToRest(Q0, QF, 1.0), 0.8, model="rigid", rate=500.0)
    link_torque = _rnea(robot, m) + robot.link_friction * m.dq
    u = link_torque + robot.rotor_inertia * m.ddq + robot.motor_friction * m.dq
    assert np.allclose(m.u, u, rtol=1e-10, atol=1e-10)
    assert np.allclose(m.spring_torque, link_torque, rtol=1e-10, atol=1e-10)
    assert np.array_equal(m.theta, m.q)


def test_motion_from_derivatives_serves_any_timing():
    robot = _arm()
    traj = RestToRest(Q0, QF, 0.8)
    t = motion_times(0.8, 250.0)
    m = motion_from_derivatives(robot, t, traj.derivatives(t), model="elastic")
    ref = scaled_motion(robot, RestToRest(Q0, QF, 1.0), 1.25, rate=250.0)
    assert np.allclose(m.u, ref.u, rtol=1e-9, atol=1e-9)
    assert m.lam == 1.0 and m.duration == 0.8


def test_bad_motion_arguments():
    robot, traj = _arm(), RestToRest(Q0, QF, 1.0)
    with pytest.raises(InputError, match="lam: expected a positive number, got -1"):
        scaled_motion(robot, traj, -1.0)
    with pytest.raises(InputError, match="rate: expected a positive number, got 0"):
        scaled_motion(robot, traj, 1.0, rate=0.0)
    with pytest.raises(InputError, match="model: expected one of"):
        scaled_motion(robot, traj, 1.0, model="soft")
    t = np.linspace(0, 1, 5)
    with pytest.raises(InputError, match=r"derivs: expected shape \(5, 5, 2\)"):
        motion_from_derivatives(robot, t, traj.derivatives(t)[:3])
    bad = traj.derivatives(t)
    bad[4, 2, 1] = np.nan
    with pytest.raises(InputError, match=r"derivative 4 of joint 2 at t = 0\.5 s"):
        motion_from_derivatives(robot, t, bad)


# -- the writers ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def motion() -> Motion:
    res = scale(_arm(), RestToRest(Q0, QF, 1.0), [9.0, 3.0], samples=51)
    return res.motion(res.lambda_max, rate=200.0)


def test_csv_reads_back(motion, tmp_path):
    path = write_motion(motion, tmp_path / "out" / "motion.csv")  # the folder is created
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    names = ["joint1", "joint2"]
    assert rows[0] == csv_header(names)
    assert rows[0][:3] == ["t", *names] and rows[0][-1] == "spring_torque:joint2"
    data = np.array(rows[1:], dtype=float)
    assert np.array_equal(data[:, 0], motion.time)  # written as repr: read back exactly
    for k, key in enumerate(MOTION_ARRAYS):
        assert np.array_equal(data[:, 1 + 2 * k : 3 + 2 * k], getattr(motion, key)), key


def test_npz_reads_back(motion, tmp_path):
    path = write_motion(motion, tmp_path / "motion.npz")
    with np.load(path, allow_pickle=False) as data:
        assert sorted(data.files) == sorted(["t", "joint_names", *MOTION_ARRAYS])
        assert data["joint_names"].tolist() == ["joint1", "joint2"]
        assert np.array_equal(data["t"], motion.time)
        for key in MOTION_ARRAYS:
            assert np.array_equal(data[key], getattr(motion, key)), key


def _check_points(points, motion: Motion) -> None:
    assert len(points) == motion.time.size
    ns = np.round(motion.time * 1e9).astype(np.int64)
    for k, p in enumerate(points):
        assert np.array_equal(p["positions"], motion.q[k])
        assert np.array_equal(p["velocities"], motion.dq[k])
        assert np.array_equal(p["accelerations"], motion.ddq[k])
        assert np.array_equal(p["effort"], motion.u[k])
        stamp = p["time_from_start"]
        assert stamp["sec"] * 10**9 + stamp["nanosec"] == ns[k] and stamp["nanosec"] < 10**9


def test_yaml_is_a_joint_trajectory_as_ros2_topic_echo_prints_it(motion, tmp_path):
    path = write_motion(motion, tmp_path / "motion.yaml")
    text = path.read_text()
    assert text.startswith("header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: ''\n")
    assert "joint_names:\n- joint1\n- joint2\npoints:\n- positions:\n  - " in text
    msg, jerk = yaml.safe_load_all(text)
    assert list(msg) == ["header", "joint_names", "points"]
    assert msg["joint_names"] == ["joint1", "joint2"]
    _check_points(msg["points"], motion)
    assert msg == joint_trajectory(motion)
    # the second message: q⁽³⁾ as positions, q⁽⁴⁾ as velocities, at the same times
    assert jerk == joint_trajectory(motion, jerk=True)
    assert jerk["header"]["frame_id"] == JERK_FRAME and jerk["joint_names"] == msg["joint_names"]
    for k, point in enumerate(jerk["points"]):
        assert point["positions"] == motion.d3q[k].tolist()
        assert point["velocities"] == motion.d4q[k].tolist()
        assert point["accelerations"] == point["effort"] == []
        assert point["time_from_start"] == msg["points"][k]["time_from_start"]
    back = read_samples(path)  # one message, with its jerk message
    for given, want in zip(
        back.rates, (motion.dq, motion.ddq, motion.d3q, motion.d4q), strict=True
    ):
        np.testing.assert_array_equal(given, want)


@pytest.mark.parametrize("suffix", [".mcap", ".db3"])
def test_ros2_bag_reads_back_with_rosbags(motion, tmp_path, suffix):
    from rosbags.highlevel import AnyReader

    folder = write_motion(motion, tmp_path / f"motion{suffix}")
    name = "motion" if suffix == ".mcap" else "motion_db3"
    assert folder == tmp_path / name and (folder / f"{name}{suffix}").is_file()
    with AnyReader([folder]) as reader:
        conns = [c for c in reader.connections if c.topic == TOPIC]
        (motor,) = [c for c in reader.connections if c.topic == MOTOR_TOPIC]
        (jerk_conn,) = [c for c in reader.connections if c.topic == JERK_TOPIC]
        assert len(reader.connections) == 3 and len(conns) == 1
        (jerk,) = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages([jerk_conn])]
        assert conns[0].msgtype == "trajectory_msgs/msg/JointTrajectory"
        messages = list(reader.messages(connections=conns))
        assert len(messages) == 1
        msg = reader.deserialize(messages[0][2], conns[0].msgtype)
        # the motor side: one JointState per sample, θ, θ̇ and u, recorded at its time
        assert motor.msgtype == "sensor_msgs/msg/JointState"
        states = [
            (t, reader.deserialize(raw, motor.msgtype)) for _, t, raw in reader.messages([motor])
        ]
    assert len(states) == motion.time.size
    start = messages[0][1]
    for k, (t, state) in enumerate(states):
        assert list(state.name) == ["joint1", "joint2"]
        np.testing.assert_array_equal(state.position, motion.theta[k])
        np.testing.assert_array_equal(state.velocity, motion.dtheta[k])
        np.testing.assert_array_equal(state.effort, motion.u[k])
        stamp = state.header.stamp.sec + 1e-9 * state.header.stamp.nanosec
        assert stamp == pytest.approx(motion.time[k], abs=1e-9)
        assert (t - start) * 1e-9 == pytest.approx(motion.time[k], abs=1e-9)
    # the jerk message: q⁽³⁾ as positions, q⁽⁴⁾ as velocities
    assert jerk.header.frame_id == JERK_FRAME and len(jerk.points) == motion.time.size
    for k, point in enumerate(jerk.points):
        np.testing.assert_array_equal(point.positions, motion.d3q[k])
        np.testing.assert_array_equal(point.velocities, motion.d4q[k])
    # read back as samples: the motor and jerk topics are no trajectories of their own
    back = read_samples(folder)
    np.testing.assert_array_equal(back.positions, motion.q)
    np.testing.assert_array_equal(back.rates[3], motion.d4q)
    assert list(msg.joint_names) == ["joint1", "joint2"]
    points = [
        {
            "positions": p.positions,
            "velocities": p.velocities,
            "accelerations": p.accelerations,
            "effort": p.effort,
            "time_from_start": {"sec": p.time_from_start.sec, "nanosec": p.time_from_start.nanosec},
        }
        for p in msg.points
    ]
    _check_points(points, motion)


def test_a_bag_is_replaced_but_nothing_else(motion, tmp_path):
    from rosbags.highlevel import AnyReader

    first = write_motion(motion, tmp_path / "run.mcap")
    again = write_motion(motion, tmp_path / "run.mcap")  # replaced, in place
    folder = write_motion(motion, tmp_path / "run.db3")  # another folder: both stay
    assert first == again == tmp_path / "run" and folder == tmp_path / "run_db3"
    assert sorted(p.name for p in first.iterdir()) == ["metadata.yaml", "run.mcap"]
    assert sorted(p.name for p in folder.iterdir()) == ["metadata.yaml", "run_db3.db3"]
    for bag in (first, folder):
        with AnyReader([bag]) as reader:
            # the trajectory, its jerk message, the states
            assert reader.message_count == 2 + motion.time.size
    other = tmp_path / "notes"
    other.mkdir()
    (other / "keep.txt").write_text("mine")
    with pytest.raises(OutputError, match="not a ROS 2 bag"):
        write_motion(motion, tmp_path / "notes.mcap")
    assert [p.name for p in other.iterdir()] == ["keep.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes", "run", "run_db3"]  # only


def test_unwritable_target_raises_output_error(motion, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    for name in ("m.csv", "m.npz", "m.yaml", "m.mcap"):
        with pytest.raises(OutputError, match="is a file") as info:
            write_motion(motion, blocker / name)
        assert isinstance(info.value, OSError)
    (tmp_path / "d.csv").mkdir()
    with pytest.raises(OutputError, match="cannot write"):
        write_motion(motion, tmp_path / "d.csv")  # a folder where the file should go
    with pytest.raises(InputError, match=r"export: expected a file ending in \.csv"):
        write_motion(motion, tmp_path / "m.txt")
    with pytest.raises(InputError, match="motion: expected a Motion"):
        write_motion({"q": 1}, tmp_path / "m.csv")


def test_a_failed_write_leaves_the_earlier_file(motion, tmp_path, monkeypatch):
    path = write_motion(motion, tmp_path / "m.csv")
    before = path.read_bytes()

    def broken(m, target):
        target.write_text("half a fi")
        raise OSError(28, "No space left on device")

    monkeypatch.setitem(export._FILE_WRITERS, ".csv", broken)
    with pytest.raises(OutputError, match="No space left on device"):
        write_motion(motion, path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["m.csv"]


def test_a_failed_bag_rewrite_leaves_the_earlier_bag(motion, tmp_path, monkeypatch):
    # the earlier bag is moved aside before the new one is moved in: when that last move
    # failed, only the hidden folder aside was left
    folder = write_motion(motion, tmp_path / "run.mcap")
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    real = os.replace

    def full_disk(src, dst):
        if Path(dst) == folder and Path(src).parent != tmp_path:  # the new bag moved in
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(src, dst)

    monkeypatch.setattr(export.os, "replace", full_disk)
    with pytest.raises(OutputError) as info:
        write_motion(motion, tmp_path / "run.mcap")
    assert str(info.value) == f"{folder}: cannot write: No space left on device"
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before
    assert [p.name for p in tmp_path.iterdir()] == ["run"]  # no temporary folder left

    # when it cannot be moved back either, the message says where it is
    def fuller(src, dst):
        if Path(dst) == folder:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(src, dst)

    monkeypatch.setattr(export.os, "replace", fuller)
    with pytest.raises(OutputError, match="the earlier bag is kept in ") as info:
        write_motion(motion, tmp_path / "run.mcap")
    kept = Path(str(info.value).rpartition(" kept in ")[2])
    assert kept.parent == tmp_path and {p.name: p.read_bytes() for p in kept.iterdir()} == before


@pytest.mark.parametrize("suffix", [".mcap", ".db3"])
def test_a_bag_too_large_to_write_is_an_output_error(suffix, motion, tmp_path):
    """A file size limit (as a full disk) stops the bag's storage: an OutputError naming the
    folder, the earlier bag kept, nothing else left (SQLite raised its own error)."""
    import resource

    folder = write_motion(motion, tmp_path / f"run{suffix}")
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
    resource.setrlimit(resource.RLIMIT_FSIZE, (4096, hard))
    try:
        with pytest.raises(OutputError, match=f"^{re.escape(str(folder))}: cannot write: "):
            write_motion(motion, tmp_path / f"run{suffix}")
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before
    assert [p.name for p in tmp_path.iterdir()] == [folder.name]


def test_every_format_reads_back_the_same_lambda_max_off_the_nanosecond_grid(tmp_path):
    """At 300 Hz the steps k / 300 s are no whole nanoseconds: the ROS formats, which hold
    only those, read back 1.3e-5 off in λ_max (the motion's derivatives were at k / 300 s),
    100 times READ_BACK_TOLERANCE; the motion is now computed at the rounded times."""
    robot = planar_2r().with_gravity(False)
    traj = RestToRest(Q0, QF, 1.0)
    motion = scaled_motion(robot, traj, 1 / 0.3940000123, rate=300.0, tolerance=READ_BACK_TOLERANCE)
    job = {
        "models": ["elastic"],
        "robot": {"model": "planar_2r", "gravity": False},
        "elasticity": {"stiffness": 100.0, "rotor_inertia": 0.05},
        "limits": {"torque": [90, 30]},
    }
    lams = {}
    for suffix in (".csv", ".yaml", ".mcap"):
        written = write_motion(motion, tmp_path / f"x{suffix}")
        trajectory = {"type": "samples", "file": written.name}
        again = job_from_dict({**job, "trajectory": trajectory}, base=tmp_path)
        lams[suffix] = again.run()["elastic"].lambda_max
    assert lams[".csv"] == pytest.approx(0.9991376, abs=1e-6)  # the motion's, λ_max 1/0.394
    for suffix in (".yaml", ".mcap"):
        assert abs(lams[suffix] - lams[".csv"]) <= READ_BACK_TOLERANCE, lams
    assert np.array_equal(motion.time, np.round(motion.time * 1e9) / 1e9)


# -- round trip (issue 10, item 8) ---------------------------------------------------------


def _samples_job(example: Path, tmp_path: Path, data_file: str) -> Path:
    """The example job with its trajectory replaced by the samples in ``data_file``."""
    text = example.read_text()
    table = '[trajectory]\ntype = "samples"\nfile = "' + data_file + '"\n\n'
    text = re.sub(r"^\[trajectory\]\n(?:(?!^\[).*\n)*", table, text, flags=re.M)
    job = tmp_path / example.name
    job.write_text(text)
    return job


def _round_trip(name: str, model: str, tmp_path: Path, suffix: str = ".npz"):
    job = load_job(EXAMPLES / f"{name}.toml")
    first = job.run()[model]
    motion = first.motion(first.lambda_max)
    if suffix == ".npz":
        write_motion(motion, tmp_path / "motion.npz")
    else:  # positions only: what today's sample reader takes
        with (tmp_path / "motion.csv").open("w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(["t", *motion.joint_names])
            writer.writerows(np.column_stack([motion.time, motion.q]).tolist())
    again = load_job(_samples_job(EXAMPLES / f"{name}.toml", tmp_path, f"motion{suffix}"))
    assert again.trajectory.duration == pytest.approx(motion.duration, rel=1e-12)
    return first, again.run()[model]


ROUND_TRIP = [
    ("case1", "elastic"),
    ("case1", "rigid"),
    ("case2", "elastic"),
    ("case2", "rigid"),
    ("panda", "elastic"),
    ("ur5", "elastic"),
]


@pytest.mark.parametrize("name,model", ROUND_TRIP)
def test_round_trip_at_lambda_max_gives_lambda_max_1(name, model, tmp_path):
    first, second = _round_trip(name, model, tmp_path)
    assert first.certified and second.certified
    assert second.lambda_max == pytest.approx(1.0, abs=1e-4)
    # the whole set scales by 1 / λ_max: case 2's lower end as well
    assert second.lambda_min == pytest.approx(first.lambda_min / first.lambda_max, abs=1e-4)


def test_round_trip_through_a_positions_csv(tmp_path):
    _, second = _round_trip("case2", "elastic", tmp_path, suffix=".csv")
    assert second.lambda_max == pytest.approx(1.0, abs=1e-4)


@pytest.mark.parametrize("name", ["case1", "case2", "panda", "ur5"])
def test_round_trip_through_the_exported_csv(name, tmp_path):
    job = load_job(EXAMPLES / f"{name}.toml")
    first = job.run()["elastic"]
    write_motion(first.motion(first.lambda_max), tmp_path / "motion.csv")
    again = load_job(_samples_job(EXAMPLES / f"{name}.toml", tmp_path, "motion.csv"))
    assert again.run()["elastic"].lambda_max == pytest.approx(1.0, abs=1e-4)


# -- command line --------------------------------------------------------------------------


def test_cli_scale_export_default_is_the_elastic_lambda_max(tmp_path, capsys):
    target = tmp_path / "case2.npz"
    code = main(["scale", str(EXAMPLES / "case2.toml"), "--export", str(target), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    res = load_job(EXAMPLES / "case2.toml").run()["elastic"]
    info = out["export"]
    assert info["path"] == str(target) and info["model"] == "elastic" and info["feasible"]
    assert info["lam"] == res.lambda_max and info["rate"] == 1000.0
    with np.load(target) as data:
        # the steps of 1 ms, halved where the reading of the file needs it: nowhere for a
        # rest-to-rest motion, whose time scale is far above 1 ms
        ref = res.motion(res.lambda_max, tolerance=READ_BACK_TOLERANCE)
        # (at whole nanoseconds, the end rounded down)
        grid = res.motion(res.lambda_max).time
        assert np.array_equal(ref.time[:-1], np.round(grid[:-1] * 1e9) / 1e9)
        assert 0 <= grid[-1] - ref.time[-1] < 1e-9
        assert np.array_equal(data["t"], ref.time) and np.array_equal(data["u"], ref.u)
    assert info["samples"] == ref.time.size and info["duration"] == ref.duration


def test_cli_scale_export_lam_min_rigid_rate(tmp_path, capsys):
    target = tmp_path / "c2.yaml"
    argv = ["scale", str(EXAMPLES / "case2.toml"), "--samples", "51", "--export", str(target)]
    code = main([*argv, "--lam", "min", "--model", "rigid", "--rate", "250"])
    out, err = capsys.readouterr()
    assert code == 0 and err == ""
    res = scale(
        planar_2r(gravity=True), RestToRest(Q0, QF, 1.0), [9.0, 3.0], samples=51, model="rigid"
    )
    assert f"wrote {target} (rigid model, λ = {res.lambda_min:.6g})" in out
    msg = next(yaml.safe_load_all(target.read_text()))  # the trajectory, its jerk message
    # the motion of a file: at whole nanoseconds, as the YAML holds them
    _check_points(
        msg["points"], res.motion(res.lambda_min, rate=250.0, tolerance=READ_BACK_TOLERANCE)
    )


def test_cli_scale_export_outside_lambda_warns(tmp_path, capsys):
    code = main(
        [
            *("scale", str(EXAMPLES / "case1.toml"), "--samples", "51"),
            *("--export", str(tmp_path / "fast.csv"), "--lam", "3"),
        ]
    )
    _, err = capsys.readouterr()
    assert code == 0
    assert "warning: λ = 3 is outside Λ = (0, 2.53654] of the elastic model" in err


@pytest.mark.parametrize(
    "extra,message",
    [
        (["--export", "x.csv", "--lam", "-1"], "argument --lam: expected a number > 0"),
        (["--export", "x.csv", "--lam", "fast"], "argument --lam: expected a number > 0"),
        (["--export", "x.csv", "--rate", "0"], "argument --rate: expected a rate > 0"),
    ],
)
def test_cli_scale_export_bad_arguments_are_usage_errors(extra, message, capsys):
    with pytest.raises(SystemExit) as info:
        main(["scale", str(EXAMPLES / "case1.toml"), *extra])
    assert info.value.code == 2
    assert message in capsys.readouterr().err


def test_cli_scale_export_unknown_format_is_refused_before_solving(capsys):
    assert main(["scale", str(EXAMPLES / "case1.toml"), "--export", "x.txt"]) == 2
    err = capsys.readouterr().err
    assert "--export: expected a file ending in .csv" in err and len(err.splitlines()) == 1


def test_cli_scale_export_errors(tmp_path, capsys):
    job = str(EXAMPLES / "case3.toml")
    assert main(["scale", job, "--samples", "51", "--lam", "2"]) == 2
    assert "--lam, --model, --rate: expected with --export FILE" in capsys.readouterr().err
    out = str(tmp_path / "x.csv")
    assert main(["scale", job, "--samples", "51", "--export", out, "--lam", "min"]) == 2
    assert "λ_min of the elastic model is 0 (Λ reaches down to 0)" in capsys.readouterr().err
    (tmp_path / "file").write_text("")
    blocked = str(tmp_path / "file" / "x.csv")
    assert main(["scale", job, "--samples", "51", "--export", blocked]) == 3
    assert "cannot make the folder: Not a directory" in capsys.readouterr().err
    assert not (tmp_path / "x.csv").exists()


@pytest.mark.parametrize(
    ("target", "extra", "code", "message"),
    [
        ("x.csv", ["--lam", "min"], 2, "--lam: λ_min of the elastic model is 0"),
        ("folder.csv", [], 3, "folder.csv: cannot write: it is a folder"),
        ("file/x.csv", [], 3, "cannot make the folder: Not a directory"),
        ("run.mcap", [], 3, "it exists and is not a ROS 2 bag"),
        ("x.csv", ["--model", "rigid"], 2, "--model: expected one of the job's models (elastic)"),
    ],
)
def test_a_refused_export_writes_no_figure_or_report(
    tmp_path, capsys, target, extra, code, message
):
    # the figures and the report were written before the export was refused (bad input
    # changed files on disk); the target's checks come before the scaling, λ's before
    # anything is written
    (tmp_path / "folder.csv").mkdir()
    (tmp_path / "file").write_text("")
    (tmp_path / "run").mkdir()
    job = tmp_path / "job.toml"
    text = (EXAMPLES / "case1.toml").read_text()
    job.write_text(text.replace('models = ["elastic", "rigid"]', 'models = ["elastic"]'))
    before = sorted(p.name for p in tmp_path.iterdir())
    argv = ["scale", str(job), "--samples", "51", "--plots", str(tmp_path / "figs")]
    argv += ["--report", str(tmp_path / "r.md"), "--export", str(tmp_path / target), *extra]
    assert main(argv) == code
    assert message in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == before


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("lam", "banana", "lam: expected 'max', 'min' or a number > 0, got 'banana'"),
        ("lam", 0.0, "lam: expected 'max', 'min' or a finite number > 0, got 0.0"),
        ("lam", True, "lam: expected 'max', 'min' or a number > 0, got True"),
        ("rate", -5.0, "rate: expected a finite number > 0 (per second), got -5.0"),
        ("model", "stiff", "model: expected one of elastic, rigid, got 'stiff'"),
    ],
)
def test_export_options_are_checked_where_they_are_made(field, value, message):
    with pytest.raises(InputError, match=re.escape(message)):
        export.ExportOptions(Path("x.csv"), **{field: value})


def test_export_options_take_numpy_numbers():
    options = export.ExportOptions(Path("x.csv"), lam=np.int64(2), rate=np.int32(500))
    assert options.lam == 2 and options.rate == 500


def test_a_long_export_says_what_it_writes(tmp_path, capsys, monkeypatch):
    # 200,000 samples took 21 s with nothing on stderr; from LONG_EXPORT samples on, a line
    argv = ["scale", str(EXAMPLES / "case1.toml"), "--samples", "51", "--lam", "2"]
    argv += ["--export", str(tmp_path / "m.csv")]
    assert main(argv) == 0
    assert "export:" not in capsys.readouterr().err  # 500 samples
    monkeypatch.setattr(export, "LONG_EXPORT", 400)
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "export: 500 samples of the elastic model's motion at 1000 Hz (λ = 2) to " in err


def _cli(*argv: str) -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", "dynscale.cli", *argv]
    return subprocess.run(command, capture_output=True, text=True, check=False)


def test_cli_scale_export_as_a_subprocess(tmp_path):
    target = tmp_path / "bag.mcap"
    proc = _cli("scale", str(EXAMPLES / "case1.toml"), "--samples", "51", "--export", str(target))
    assert proc.returncode == 0, proc.stderr
    assert f"wrote {tmp_path / 'bag'} (elastic model, λ = 2.53654)" in proc.stdout
    assert (tmp_path / "bag" / "bag.mcap").is_file()


@pytest.fixture(scope="module")
def case_i_timing():
    from dynscale.paper import paper_case
    from dynscale.timing import optimize_timing

    case = paper_case("I")
    return optimize_timing(case.robot, case.trajectory, case.limits, levels=1)


def test_optimize_export_writes_the_optimized_motion(case_i_timing, tmp_path):
    from dynscale.timing import direct_quantities

    res = case_i_timing
    target = tmp_path / "opt.npz"
    targets = [
        export.ExportOptions(target, rate=500.0),
        export.ExportOptions(tmp_path / "old" / "case_I_elastic.csv", model="elastic", rate=500.0),
    ]
    info = export.export_timings(targets, {"elastic": res})["elastic"]
    assert info["path"] == str(target) and info["rate"] == 500.0 and info["lam"] == 1.0
    assert 0 <= res.T - info["duration"] < 1e-9  # rounded down to the nanosecond
    with np.load(target) as data:
        t = data["t"]
        # steps of 2 ms, a sample at each knot of the timing (where q⁽⁵⁾ steps; a grid time
        # within 0.5 ms of one moves onto it), halved steps where the reading needs them
        knots = np.round(res.motion.knot_times * 1e9) / 1e9
        assert knots.size == 11 and np.isin(knots, t).all()
        grid = np.arange(0.0, res.T, 2e-3)
        off = grid[~np.isclose(grid[:, None], t[None, :], rtol=0, atol=1e-12).any(axis=1)]
        assert (np.abs(off[:, None] - knots[None, :]).min(axis=1) < 0.5e-3).all()
        assert np.diff(t).max() <= 1.25 * 2e-3 + 1e-12
        # the optimizer's own evaluation of its timing, at the exported times
        derivs = res.motion.derivatives(t)
        values = direct_quantities(res.robot, derivs, "elastic")
        assert np.array_equal(data["q"], derivs[0])
        assert _close(data["u"], values["torque"])
        assert _close(data["dtheta"], values["motor_velocity"])
        assert _close(data["theta"] - data["q"], values["deflection"])
    with (tmp_path / "old" / "case_I_elastic.csv").open(newline="") as f:
        rows = list(csv.reader(f))  # the deprecated alias writes the same motion as CSV
    assert rows[0] == csv_header(["joint1", "joint2"])
    assert np.array_equal(np.array(rows[1:], dtype=float)[:, 0], t)


@pytest.mark.parametrize("rate", [10.0, 100.0])
def test_optimize_export_at_a_low_rate_reads_back_as_the_motion(case_i_timing, rate):
    """Halving a coarse step first shrinks its reading's error by less than half (the
    optimized q⁽⁴⁾ rises within the last milliseconds): that is no rounding floor, and the
    steps there were left unresolved, the file read back 2 % over the torque limit."""
    from dynscale.motion import GivenSamples

    res = case_i_timing
    motion = scaled_motion(
        res.robot, res.motion, 1.0, model="elastic", rate=rate, tolerance=READ_BACK_TOLERANCE
    )
    derivs = np.stack([getattr(motion, k) for k in ("q", "dq", "ddq", "d3q", "d4q")])
    reading = GivenSamples(motion.time, derivs[0], tuple(derivs[1:]))
    t = np.linspace(0.0, motion.time[-1], 100_001)
    exact = np.asarray(res.motion.derivatives(t))
    peak = np.abs(exact).max(axis=1, keepdims=True)
    assert (np.abs(reading.derivatives(t) - exact) / peak).max() < 1e-4
    back = scale(res.robot, reading, res.limits, samples=4001)
    own = scale(res.robot, res.motion, res.limits, samples=4001)
    assert back.lambda_max == pytest.approx(own.lambda_max, abs=1e-6)


def test_optimize_export_of_two_models_names_one_file_each(case_i_timing, tmp_path):
    targets = [export.ExportOptions(tmp_path / "opt.csv", rate=100.0)]
    done = export.export_timings(targets, {"elastic": case_i_timing, "rigid": case_i_timing})
    assert [Path(d["path"]).name for d in done.values()] == ["opt_elastic.csv", "opt_rigid.csv"]


@pytest.mark.slow
def test_cli_optimize_export(tmp_path, capsys):
    target = tmp_path / "opt.yaml"
    argv = ["optimize", "--case", "I", "--levels", "1", "--model", "elastic", "--quiet"]
    assert main([*argv, "--json", "--export", str(target)]) == 0
    out = json.loads(capsys.readouterr().out)
    msg = next(yaml.safe_load_all(target.read_text()))
    end = msg["points"][-1]["time_from_start"]
    assert end["sec"] + 1e-9 * end["nanosec"] == pytest.approx(out["elastic"]["T"], abs=1e-9)
    assert out["export"]["elastic"]["path"] == str(target)


def test_optimize_export_refuses_every_target_before_writing_any(case_i_timing, tmp_path):
    """The rigid bag's folder is not a bag: the elastic bag is not written either."""
    (tmp_path / "opt_rigid").mkdir()
    (tmp_path / "opt_rigid" / "keep.txt").write_text("mine")
    targets = [export.ExportOptions(tmp_path / "opt.mcap", rate=100.0)]
    results = {"elastic": case_i_timing, "rigid": case_i_timing}
    with pytest.raises(OutputError, match="opt_rigid: cannot write the bag folder"):
        export.export_timings(targets, results)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["opt_rigid"]
    assert [p.name for p in (tmp_path / "opt_rigid").iterdir()] == ["keep.txt"]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["--model", "rigid", "--export", "{dir}/opt.csv"],
            "opt.csv: cannot write: it is a folder",
        ),
        (["--export", "{dir}/opt.mcap"], "opt_rigid: cannot write the bag folder"),
    ],
)
def test_cli_optimize_export_unwritable_is_refused_before_optimizing(
    argv, message, tmp_path, capsys, monkeypatch
):
    import dynscale.timing

    (tmp_path / "opt.csv").mkdir()
    (tmp_path / "opt_rigid").mkdir()  # a folder that is not a bag

    def never(*args, **kwargs):
        raise AssertionError("optimized before refusing the export target")

    monkeypatch.setattr(dynscale.timing, "optimize_timing", never)
    given = [a.format(dir=tmp_path) for a in argv]
    assert main(["optimize", "--case", "I", "--quiet", *given]) == 3
    assert message in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["opt.csv", "opt_rigid"]


def test_optimize_export_that_cannot_fit_is_refused_before_writing(case_i_timing, tmp_path):
    """The optimized motion at 1e12 Hz: refused saying how much memory, nothing written."""
    from dynscale.errors import InputError

    targets = [export.ExportOptions(tmp_path / "opt.csv", rate=1e12)]
    with pytest.raises(InputError, match=r"^rate: expected at most about .* GiB of memory"):
        export.export_timings(targets, {"elastic": case_i_timing})
    assert list(tmp_path.iterdir()) == []


def test_cli_optimize_export_unknown_format_is_refused_before_optimizing(capsys):
    assert main(["optimize", "--case", "I", "--export", "x.txt", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "--export: expected a file ending in .csv" in err and len(err.splitlines()) == 1
