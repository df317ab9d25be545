"""Sample files name their joints: CSV headers and .npz joint_names are matched by name."""

from pathlib import Path

import numpy as np
import pytest

import dynscale
from dynscale.io import JobFileError, read_samples
from dynscale.jobs import job_from_dict
from dynscale.trajectory import fit_samples

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
NAMES = ("joint1", "joint2")
REF = dynscale.RestToRest([0.3, -0.2], [1.1, 0.6], 1.0)
T = np.linspace(0.0, 1.0, 201)
Q = REF.derivatives(T)[0]


def _job(file: str, base: Path, **extra) -> dict:
    return {
        "robot": {"model": "planar_2r", "gravity": True},
        "elasticity": {"stiffness": [100.0, 60.0], "rotor_inertia": 0.05},
        "trajectory": {"type": "samples", "file": file, **extra},
        "limits": {"torque": [90, 30]},
        "samples": 41,
    }


def _csv(path: Path, header: list[str] | None, columns: list[np.ndarray]) -> Path:
    rows = [",".join(f"{x:.17g}" for x in row) for row in np.column_stack(columns)]
    lines = ([",".join(header)] if header else []) + rows
    path.write_text("\n".join(lines) + "\n")
    return path


def _sets(data: dict, base: Path) -> dict:
    result = job_from_dict(data, base=base).run()
    return {m: (r.feasible.lo.tolist(), r.feasible.hi.tolist()) for m, r in result.items()}


def _error(data: dict, base: Path) -> str:
    with pytest.raises(JobFileError) as info:
        job_from_dict(data, base=base)
    return str(info.value)


def test_permuted_csv_columns_give_the_same_sets(tmp_path):
    _csv(tmp_path / "ordered.csv", ["t", *NAMES], [T, Q[:, 0], Q[:, 1]])
    _csv(tmp_path / "permuted.csv", ["t", "joint2", "joint1"], [T, Q[:, 1], Q[:, 0]])
    _csv(tmp_path / "bare.csv", None, [T, Q[:, 0], Q[:, 1]])  # no header: model order
    ordered = _sets(_job("ordered.csv", tmp_path), tmp_path)
    assert _sets(_job("permuted.csv", tmp_path), tmp_path) == ordered
    assert _sets(_job("bare.csv", tmp_path), tmp_path) == ordered
    # and the sets are those of the trajectory the samples came from (a fit: to 1e-3)
    exact = dynscale.scale(
        job_from_dict(_job("bare.csv", tmp_path), base=tmp_path).robot, REF, [90, 30], samples=41
    )
    assert ordered["elastic"][1][-1] == pytest.approx(exact.lambda_max, rel=1e-3)


def test_permuted_panda_file_gives_the_same_sets(tmp_path):
    """The shipped 200 Hz Panda file with its seven columns (and header) reversed."""
    lines = (EXAMPLES / "panda_samples.csv").read_text().splitlines()
    rows = [line.split(",") for line in lines if not line.startswith("#")]
    reversed_rows = [[r[0], *r[1:][::-1]] for r in rows]
    (tmp_path / "rev.csv").write_text("\n".join(",".join(r) for r in reversed_rows) + "\n")
    text = (EXAMPLES / "panda_samples.toml").read_text()
    (tmp_path / "rev.toml").write_text(text.replace("panda_samples.csv", "rev.csv"))
    from dynscale.jobs import load_job

    mine = load_job(tmp_path / "rev.toml").run(samples=31)
    ref = load_job(EXAMPLES / "panda_samples.toml").run(samples=31)
    for model in ("elastic", "rigid"):
        assert mine[model].to_dict() == ref[model].to_dict()


def test_quantity_columns_are_ignored(tmp_path):
    junk = np.full_like(T, 1e9)
    _csv(
        tmp_path / "more.csv",
        ["t", "dq:joint2", "joint2", "u:joint1", "joint1", "spring_torque:joint2"],
        [T, junk, Q[:, 1], junk, Q[:, 0], junk],
    )
    _csv(tmp_path / "plain.csv", ["t", *NAMES], [T, Q[:, 0], Q[:, 1]])
    assert _sets(_job("more.csv", tmp_path), tmp_path) == _sets(
        _job("plain.csv", tmp_path), tmp_path
    )


def test_npz_joint_names(tmp_path):
    np.savez(tmp_path / "named.npz", t=T, q=Q[:, ::-1], joint_names=np.array(["joint2", "joint1"]))
    np.savez(tmp_path / "plain.npz", t=T, q=Q)
    assert read_samples(tmp_path / "named.npz").joint_names == ("joint2", "joint1")
    assert _sets(_job("named.npz", tmp_path), tmp_path) == _sets(
        _job("plain.npz", tmp_path), tmp_path
    )
    np.savez(tmp_path / "short.npz", t=T, q=Q, joint_names=np.array(["joint1"]))
    assert "q with one column per joint name (1)" in _error(_job("short.npz", tmp_path), tmp_path)


def test_npz_joint_names_stored_as_bytes_are_decoded(tmp_path):
    # dtype "S" (bytes) names were read as "b'joint1'", an unknown joint
    raw = np.array(["joint2", "joint1"], dtype="S")
    np.savez(tmp_path / "bytes.npz", t=T, q=Q[:, ::-1], joint_names=raw)
    assert read_samples(tmp_path / "bytes.npz").joint_names == ("joint2", "joint1")
    np.savez(tmp_path / "plain.npz", t=T, q=Q)
    assert _sets(_job("bytes.npz", tmp_path), tmp_path) == _sets(
        _job("plain.npz", tmp_path), tmp_path
    )
    utf8 = np.array(["épaule".encode(), b"joint1"], dtype="S")  # UTF-8, not ASCII
    np.savez(tmp_path / "utf8.npz", t=T, q=Q, joint_names=utf8)
    assert read_samples(tmp_path / "utf8.npz").joint_names == ("épaule", "joint1")
    latin = np.array(["épaule".encode("latin-1"), b"joint1"], dtype="S")
    np.savez(tmp_path / "latin.npz", t=T, q=Q, joint_names=latin)
    assert _error(_job("latin.npz", tmp_path), tmp_path) == (
        "trajectory.file: expected joint_names as UTF-8 text in the .npz, got "
        "b'\\xe9paule' in latin.npz"
    )


@pytest.mark.parametrize(
    "header,message",
    [
        (
            ["t", "joint1", "elbow"],
            "trajectory.file: expected joint names of the model (joint1, joint2), "
            "got unknown joint 'elbow' in s.csv",
        ),
        (
            ["t", "joint1", "velocity:joint2"],
            "trajectory.file: expected joint names of the model (joint1, joint2), "
            "got unknown joint 'velocity:joint2' in s.csv",
        ),
        (
            ["t", "joint1", "joint1"],
            "trajectory.file: expected each joint named once, got repeated 'joint1'",
        ),
        (
            ["t", "joint1", "0.5"],
            "trajectory.file: expected a header of names 't,<joint name>,...' (or no header), "
            "got 't,joint1,0.5' on line 1 of s.csv",
        ),
        (
            ["joint1", "joint2", "x"],
            "trajectory.file: expected a header of names 't,<joint name>,...' (or no header), "
            "got 'joint1,joint2,x' on line 1 of s.csv",
        ),
    ],
)
def test_bad_headers_are_refused_naming_the_name(tmp_path, header, message):
    _csv(tmp_path / "s.csv", header, [T, Q[:, 0], Q[:, 1]])
    assert _error(_job("s.csv", tmp_path), tmp_path) == message


def test_missing_joint_is_refused_naming_it(tmp_path):
    _csv(tmp_path / "s.csv", ["t", "joint2"], [T, Q[:, 1]])
    assert _error(_job("s.csv", tmp_path), tmp_path) == (
        "trajectory.file: expected a column for every joint of the model, "
        "got none for 'joint1' in s.csv"
    )


def test_waypoints_from_a_file_match_inline_waypoints(tmp_path):
    times = np.array([0.0, 0.4, 1.0, 1.5])
    pts = np.array([[0.0, 0.0], [0.5, -0.3], [1.0, 0.2], [0.8, 0.9]])
    _csv(tmp_path / "w.csv", ["t", "joint2", "joint1"], [times, pts[:, 1], pts[:, 0]])
    spline = {"type": "spline", "degree": 7}
    inline = {
        **_job("", tmp_path),
        "trajectory": {**spline, "times": times.tolist(), "waypoints": pts.tolist()},
    }
    from_file = {**_job("", tmp_path), "trajectory": {**spline, "waypoints": "w.csv"}}
    a = job_from_dict(inline, base=tmp_path)
    b = job_from_dict(from_file, base=tmp_path)
    grid = np.linspace(0.0, 1.5, 31)
    np.testing.assert_array_equal(a.trajectory.derivatives(grid), b.trajectory.derivatives(grid))
    assert "waypoints of w.csv" in b.trajectory_source
    both = {**from_file, "trajectory": {**from_file["trajectory"], "times": [0, 1]}}
    assert _error(both, tmp_path).startswith("trajectory.times: expected no times with a")


def test_a_waypoints_file_with_repeated_times_names_the_waypoints_and_the_file(tmp_path):
    # the spline's own check named trajectory.times, which the job does not give
    (tmp_path / "wp.csv").write_text("t,joint1,joint2\n0,0,0\n0.5,1,1\n0.5,1,2\n1,2,2\n")
    (tmp_path / "one.csv").write_text("t,joint1,joint2\n0,0,0\n")
    spline = {"type": "spline", "waypoints": "wp.csv"}
    assert _error({**_job("", tmp_path), "trajectory": spline}, tmp_path) == (
        "trajectory.waypoints: expected strictly increasing times, got t = 0.5 s then 0.5 s "
        "at waypoints 2 and 3 of wp.csv"
    )
    one = {**spline, "waypoints": "one.csv"}
    assert _error({**_job("", tmp_path), "trajectory": one}, tmp_path) == (
        "trajectory.waypoints: expected at least 2 waypoints, got 1 in one.csv"
    )


def test_rigid_only_job_needs_only_the_second_derivative(tmp_path):
    """q = (t - 0.5)³ for t > 0.5: C², its q⁽³⁾ jumps. The elastic model needs q⁽⁴⁾ (refused);
    the rigid model needs q̈ only, and gets the sets of the exact motion."""

    class Cubic:
        duration = 1.0
        dof = 2

        def derivatives(self, t):
            x = np.clip(np.asarray(t, dtype=float) - 0.5, 0.0, None)
            d = np.stack([x**3, 3 * x**2, 6 * x, 6.0 * (x > 0), 0 * x])
            return np.stack([d, -0.5 * d], axis=-1)

    t = np.linspace(0.0, 1.0, 401)
    q = Cubic().derivatives(t)[0]
    _csv(tmp_path / "c.csv", ["t", *NAMES], [t, q[:, 0], q[:, 1]])
    data = _job("c.csv", tmp_path)
    msg = _error(data, tmp_path)
    assert "resolve the 4th derivative" in msg and 'type = "path"' in msg
    job = job_from_dict({**data, "models": "rigid"}, base=tmp_path)
    assert "q⁽²⁾" in job.trajectory_source
    mine = job.run()["rigid"]
    exact = dynscale.scale(job.robot, Cubic(), [90, 30], samples=41, model="rigid")
    assert mine.lambda_max == pytest.approx(exact.lambda_max, rel=1e-3)


def test_shipped_ros_yaml_job_gives_the_sets_of_the_csv_job():
    from dynscale.jobs import load_job

    ros = load_job(EXAMPLES / "panda_ros.toml").run(samples=31)
    csv = load_job(EXAMPLES / "panda_samples.toml").run(samples=31)
    for model in ("elastic", "rigid"):
        a, b = ros[model].feasible, csv[model].feasible
        np.testing.assert_allclose(a.hi, b.hi, rtol=1e-9)  # times differ by < 1 ns
        np.testing.assert_allclose(a.lo, b.lo, rtol=1e-9)


def test_topic_and_message_only_for_ros_files(tmp_path):
    _csv(tmp_path / "s.csv", ["t", *NAMES], [T, Q[:, 0], Q[:, 1]])
    assert _error(_job("s.csv", tmp_path, topic="/x"), tmp_path) == (
        "trajectory.topic: expected it only for ROS files (.yaml, .bag, .db3, .mcap, a ROS 2 "
        "bag folder), got s.csv"
    )
    assert _error(_job("s.csv", tmp_path, message=1), tmp_path).startswith("trajectory.message:")


# -- spreadsheets, broken times and absolute timestamps (issue 17) ---------------------------


def test_csv_with_a_byte_order_mark_is_read(tmp_path):
    """Spreadsheets write a UTF-8 BOM first: it is no part of the header's "t"."""
    plain = _csv(tmp_path / "plain.csv", ["t", *NAMES], [T, Q[:, 0], Q[:, 1]])
    (tmp_path / "bom.csv").write_bytes(b"\xef\xbb\xbf" + plain.read_bytes())
    assert read_samples(tmp_path / "bom.csv").joint_names == NAMES
    assert _sets(_job("bom.csv", tmp_path), tmp_path) == _sets(
        _job("plain.csv", tmp_path), tmp_path
    )


@pytest.mark.parametrize("kind", ["samples", "path"])
@pytest.mark.parametrize(
    ("time", "message"),
    [
        ("nan", "expected finite times, got t = nan at sample 51 of s.csv"),
        (
            "0.1",
            "expected times that never decrease, got t = 0.245 s then 0.1 s at samples 50 "
            "and 51 of s.csv",
        ),
    ],
)
def test_broken_times_say_what_is_wrong(tmp_path, kind, time, message):
    """Not "missing duration" (a path's duration is the span of its times)."""
    cells = [f"{x:.17g}" for x in T]
    cells[50] = time
    lines = ["t,joint1,joint2"] + [
        f"{c},{a:.17g},{b:.17g}" for c, (a, b) in zip(cells, Q, strict=True)
    ]
    (tmp_path / "s.csv").write_text("\n".join(lines) + "\n")
    data = _job("s.csv", tmp_path)
    data["trajectory"]["type"] = kind
    assert _error(data, tmp_path) == f"trajectory.file: {message}"


def _stamped_csv(path: Path, stamps: list[str]) -> None:
    rows = [f"{c},{a!r},{b!r}" for c, (a, b) in zip(stamps, Q.tolist(), strict=True)]
    path.write_text("t,joint1,joint2\n" + "\n".join(rows) + "\n")


def test_unix_time_stamps_in_a_csv_are_read_from_the_first(tmp_path):
    """Times of 1.7e9 s + k·5 ms: as 64-bit floats they resolve 2.4e-7 s, which drowns q⁽⁴⁾;
    read from their text exactly (decimals, or the shortest repr of the floats), they give
    the sets of the same samples from 0."""
    ms = np.arange(201) * 5
    t = ms / 1000.0
    _stamped_csv(tmp_path / "zero.csv", [repr(x) for x in t.tolist()])
    _stamped_csv(tmp_path / "text.csv", [f"{1_700_000_000 + m // 1000}.{m % 1000:03d}" for m in ms])
    _stamped_csv(tmp_path / "floats.csv", [repr(x) for x in (1.7e9 + t).tolist()])
    ref = _sets(_job("zero.csv", tmp_path), tmp_path)
    for name in ("text.csv", "floats.csv"):
        samples = read_samples(tmp_path / name)
        assert samples.offset == 1.7e9
        np.testing.assert_allclose(samples.times, t, rtol=0, atol=1e-15)
        assert _sets(_job(name, tmp_path), tmp_path) == ref


@pytest.mark.parametrize("kind", ["samples", "path"])
def test_unix_time_stamps_that_go_back_by_less_than_a_float_resolves_are_refused(tmp_path, kind):
    # as floats the first two times are equal, so they passed, and the exact times since
    # the first were returned going back: [0, -1e-07, 0.0999999]
    (tmp_path / "back.csv").write_text(
        "t,joint1,joint2\n1700000000.0000001,0,0\n1700000000.0,1,1\n1700000000.1,2,2\n"
    )
    message = (
        "trajectory.file: expected times that never decrease, got t = 0 s then -1e-07 s "
        "(counted from the first) at samples 1 and 2 of back.csv"
    )
    with pytest.raises(JobFileError) as info:
        read_samples(tmp_path / "back.csv", "trajectory.file")
    assert str(info.value) == message
    data = _job("back.csv", tmp_path)
    data["trajectory"]["type"] = kind
    assert _error(data, tmp_path) == message
    # the same times in order are read, exactly from the first
    (tmp_path / "ok.csv").write_text(
        "t,joint1,joint2\n1700000000.0,0,0\n1700000000.0000001,1,1\n1700000000.1,2,2\n"
    )
    assert read_samples(tmp_path / "ok.csv").times.tolist() == [0.0, 1e-07, 0.1]


def test_unix_time_stamps_as_floats_are_refused_with_a_hint_at_the_offset(tmp_path):
    """An .npz holds the floats themselves: the rounding is in the file, so the fit is
    refused, and the message says why (the offset) instead of only "too coarse, noisy"."""
    t = np.arange(201) * 0.005
    np.savez(tmp_path / "unix.npz", t=1.7e9 + t, q=Q)
    np.savez(tmp_path / "zero.npz", t=t, q=Q)
    job_from_dict(_job("zero.npz", tmp_path), base=tmp_path)  # the same samples from 0: fine
    msg = _error(_job("unix.npz", tmp_path), tmp_path)
    assert msg.startswith("trajectory.file: expected samples that resolve the 4th derivative")
    assert msg.endswith(
        "(the times of unix.npz start at 1700000000 s, absolute timestamps: stored as 64-bit "
        "floats they resolve only 2.4e-07 s, 4.8e-05 of the 0.005 s step; write the time since "
        "the first sample, or exact decimals or nanoseconds)"
    )


def test_read_samples_refuses_a_path_that_is_no_file_name():
    with pytest.raises(TypeError, match=r"^samples: expected the name of a file of samples"):
        read_samples(123)  # type: ignore[arg-type]


@pytest.mark.parametrize("offset", [0.0, 0.1, 3.0, -2.5])
def test_samples_at_rest_are_at_rest_wherever_the_joints_sit(offset):
    # the fit's error was estimated on q, not q − q₀: a joint resting at 0.1 rad had
    # round-off derivatives that were their own peak, and the samples were refused
    # ("q⁽⁴⁾ changes by 101 % of its peak"); at 0 they were accepted, Λ = (0, ∞)
    t = np.linspace(0.0, 2.0, 80)
    q = np.full((t.size, 2), offset)
    q[:, 1] += 0.3
    traj = fit_samples(t, q)
    assert np.array_equal(traj.fit_error, np.zeros(5))
    assert np.all(traj.derivatives(np.linspace(0.0, 2.0, 7))[1:] == 0.0)
    robot = dynscale.planar_2r().with_gravity(False)
    result = dynscale.scale(robot, traj, [90.0, 30.0], samples=51)
    assert result.feasible == dynscale.IntervalSet([0.0], [np.inf])


def test_a_moving_joint_beside_one_at_rest_keeps_its_fit():
    # the motion is fitted as q − q₀: the moving joint's fit, error estimate and λ_max do
    # not depend on where the resting joint sits, nor on where the moving one starts
    t = np.linspace(0.0, 1.0, 400)
    move = dynscale.RestToRest(np.zeros(1), np.ones(1), 1.0).derivatives(t)[0][:, 0]
    robot = dynscale.planar_2r().with_gravity(False)
    lams, errors = [], []
    for start in (0.0, 1.5):
        traj = fit_samples(t, np.column_stack([start + move, np.full(t.size, 0.4)]))
        errors.append(traj.fit_error[1:])
        lams.append(dynscale.scale(robot, traj, [90.0, 30.0], samples=201).lambda_max)
    np.testing.assert_allclose(errors[1], errors[0], rtol=1e-4)  # q₀ + move: its round-off
    assert lams[1] == pytest.approx(lams[0], rel=1e-6)  # M(q) of the 2R arm: q₂ alone
