"""Tests of dynscale.jobs: the shipped job files, and every documented job-file error."""

import doctest
import shutil
import textwrap
from importlib import resources
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import dynscale
from dynscale.errors import InputTypeError
from dynscale.io import JobFileError, JobFileTypeError
from dynscale.jobs import Job, JobResult, job_from_dict, load_job
from dynscale.model import lock_joints
from dynscale.paper import paper_case
from dynscale.trajectory import SampledTrajectory, fit_samples

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"

CASE1 = """
[robot]
model = "planar_2r"
gravity = false

[elasticity]
stiffness = 100.0
rotor_inertia = 0.05

[trajectory]
type = "rest_to_rest"
units = "deg"
q0 = [-90, 0]
qf = [30, 60]
duration = 1.0

[limits]
torque = [90, 30]
"""


def _write(tmp_path: Path, text: str, name: str = "job.toml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def _base(**tables) -> dict:
    """The case-I job as a dict, with tables replaced (None removes one)."""
    data = {
        "robot": {"model": "planar_2r", "gravity": False},
        "elasticity": {"stiffness": 100.0, "rotor_inertia": 0.05},
        "trajectory": {
            "type": "rest_to_rest",
            "units": "deg",
            "q0": [-90, 0],
            "qf": [30, 60],
            "duration": 1.0,
        },
        "limits": {"torque": [90, 30]},
    }
    for key, value in tables.items():
        if value is None:
            data.pop(key)
        else:
            data[key] = value
    return data


def _error(data: dict, *, base: Path | None = None) -> str:
    with pytest.raises(JobFileError) as info:
        job_from_dict(data, base=base)
    return str(info.value)


def _panda(**tables) -> dict:
    data = {
        "robot": {"model": "panda"},
        "elasticity": {"stiffness": [12000] * 4 + [3000] * 3, "rotor_inertia": 0.1},
        "trajectory": {
            "type": "rest_to_rest",
            "q0": [0, 0, 0, -1.6, 0, 1.6, 0.8],
            "qf": [0.3, 0.3, 0, -1.3, 0.2, 1.8, 1.0],
            "duration": 0.8,
        },
        "limits": {"torque": "urdf"},
    }
    data.update(tables)
    return data


# -- the shipped job files ---------------------------------------------------------------------


@pytest.mark.parametrize("number,case", [(1, "I"), (2, "II"), (3, "III")])
def test_section5_job_files_give_the_paper_sets(number, case):
    job = load_job(EXAMPLES / f"case{number}.toml")
    mine = job.run(samples=51)
    paper = paper_case(case)
    for model in ("elastic", "rigid"):
        ref = dynscale.scale(paper.robot, paper.trajectory, paper.limits, samples=51, model=model)
        assert mine[model].to_dict() == ref.to_dict()
        np.testing.assert_array_equal(mine[model].feasible.lo, ref.feasible.lo)
        np.testing.assert_array_equal(mine[model].feasible.hi, ref.feasible.hi)


def test_section5_job_file_builds_the_paper_robot():
    job, case = load_job(EXAMPLES / "case3.toml"), paper_case("III")
    for field in ("stiffness", "rotor_inertia", "link_friction", "motor_friction", "gravity"):
        np.testing.assert_array_equal(getattr(job.robot, field), getattr(case.robot, field))
    assert isinstance(job.trajectory, dynscale.ConstantVelocity)
    np.testing.assert_array_equal(job.trajectory.qf, case.trajectory.qf)


def test_case2_has_gravity_and_a_positive_lower_end():
    result = load_job(EXAMPLES / "case2.toml").run(samples=51)
    assert result["elastic"].lambda_min == pytest.approx(0.343, abs=1e-3)
    assert result["elastic"].lambda_max == pytest.approx(0.474, abs=1e-3)


def test_panda_job_file():
    job = load_job(EXAMPLES / "panda.toml")
    assert job.name == "panda" and job.robot.dof == 7 and job.samples is None
    assert "panda_finger_joint1" not in job.robot.joint_names
    torque, velocity = job.limits
    np.testing.assert_array_equal(torque.upper, [87, 87, 87, 87, 12, 12, 12])
    np.testing.assert_array_equal(velocity.maximum, job.robot.model.velocityLimit)
    assert np.all((job.robot.stiffness >= 1e3) & (job.robot.stiffness <= 1e5))
    result = job.run(samples=51)
    for r in result.values():
        assert r.success and 0.5 < r.lambda_max < 2.0  # a non-trivial, finite λ_max


def test_ur5_job_file():
    job = load_job(EXAMPLES / "ur5.toml")
    assert job.robot.dof == 6 and isinstance(job.trajectory, dynscale.SplineTrajectory)
    np.testing.assert_array_equal(job.limits[0].upper, [150, 150, 150, 28, 28, 28])
    result = job.run(samples=51)
    assert all(r.success and 0.5 < r.lambda_max < 2.0 for r in result.values())


def test_sampled_panda_job_file():
    job = load_job(EXAMPLES / "panda_samples.toml")
    assert isinstance(job.trajectory, SampledTrajectory)
    assert job.trajectory.duration == pytest.approx(1.2)
    assert job.trajectory.fit_error[4] < 0.1
    assert job.run(samples=31)["elastic"].success


def test_examples_readme_runs(monkeypatch):
    monkeypatch.chdir(ROOT)
    result = doctest.testfile(
        str(EXAMPLES / "README.md"), module_relative=False, optionflags=doctest.ELLIPSIS
    )
    assert result.attempted > 5 and result.failed == 0


# -- fields and defaults -------------------------------------------------------------------------


def test_load_job_defaults(tmp_path):
    job = load_job(_write(tmp_path, CASE1, "my_case.toml"))
    assert job.name == "my_case" and job.models == ("elastic", "rigid")
    assert job.samples is None and job.rtol == 1e-6 and job.path.name == "my_case.toml"
    np.testing.assert_array_equal(job.trajectory.q0, np.radians([-90, 0]))
    assert not job.robot.gravity.any()


def test_models_samples_and_name_fields():
    job = job_from_dict({**_base(), "models": "rigid", "samples": 11, "name": "x"})
    assert job.models == ("rigid",) and job.samples == 11 and job.name == "x"
    result = job.run()
    assert list(result) == ["rigid"] and result.samples == 11 and not result.certified
    assert job_from_dict({**_base(), "models": "both"}).models == ("elastic", "rigid")


def test_default_run_is_certified():
    result = job_from_dict(_base()).run()
    assert result.certified and result.samples is None
    assert result.to_dict()["certified"] is True
    assert result.mode == "certified, rtol = 1e-06"
    assert all(r.certificate is not None and r.certificate.certified for r in result.values())
    # Case I of the paper: λ_max = 2.53588 certified (2.53654 at the 51 samples).
    assert result["elastic"].lambda_max == pytest.approx(2.53588, abs=1e-5)


def test_run_samples_override_is_checked_like_the_field():
    job = job_from_dict(_base())
    for bad, got in ((1, "1"), (5.5, "5.5"), ("9", "'9'")):
        with pytest.raises(JobFileError) as info:
            job.run(samples=bad)
        assert str(info.value) == f"samples: expected an integer >= 2, got {got}"
    assert isinstance(info.value, TypeError)  # the string
    result = job.run(samples=np.int64(11))
    assert result.samples == 11 and result.job.samples == 11 and job.samples is None
    assert result["elastic"].times.size == 11


def test_job_limits_as_in_scale():
    robot = dynscale.planar_2r()
    traj = dynscale.RestToRest(np.radians([-90, 0]), np.radians([30, 60]), 1.0)
    job = Job("x", robot, traj, [90.0, 30.0], samples=51)  # an array is |u| <= U, as in scale()
    (lim,) = job.limits
    assert isinstance(lim, dynscale.MotorTorque) and lim.upper.tolist() == [90.0, 30.0]
    assert job.run()["elastic"].lambda_max == pytest.approx(2.53654, abs=1e-5)
    with pytest.raises(JobFileError, match=r"^limits: expected at least one limit, got none$"):
        Job("x", robot, traj, [])
    with pytest.raises(JobFileTypeError, match=r"^limits: expected numbers, got 'fast'$") as info:
        Job("x", robot, traj, "fast")
    assert info.value.field == "limits"


def test_bad_torque_bounds_name_the_field():
    data = _base(limits={"torque": {"lower": [-90, 40], "upper": [90, 30]}})
    with pytest.raises(JobFileError) as info:
        job_from_dict(data)
    assert info.value.field == "limits.torque.lower"
    assert str(info.value) == (
        "limits.torque.lower: expected values below torque.upper, got 40 >= 30 for joint 2"
    )


def test_gravity_vector_and_friction():
    job = job_from_dict(
        _base(
            robot={"model": "planar_2r", "gravity": [0.0, -1.62, 0.0]},
            elasticity={
                "stiffness": [100, 200],
                "rotor_inertia": 0.05,
                "link_friction": 0.01,
                "motor_friction": [0.0, 0.02],
            },
        )
    )
    np.testing.assert_array_equal(job.robot.gravity, [0.0, -1.62, 0.0])
    np.testing.assert_array_equal(job.robot.stiffness, [100, 200])
    np.testing.assert_array_equal(job.robot.motor_friction, [0.0, 0.02])


def test_every_limit_kind():
    limits = {
        "torque": {"lower": [-80, -20], "upper": 90},
        "motor_velocity": 20.0,
        "transmission_torque": [200, 100],
        "deflection": 0.5,
        "velocity": "urdf",
        "acceleration": 500,
        "jerk": 1e5,
        "torque_speed": {"stall": "urdf", "slope": [0.1, 0.0]},
    }
    job = job_from_dict(_base(limits=limits))
    assert [lim.kind for lim in job.limits] == list(limits)
    np.testing.assert_array_equal(job.limits[0].lower, [-80, -20])
    np.testing.assert_array_equal(job.limits[4].maximum, job.robot.model.velocityLimit)
    np.testing.assert_array_equal(job.limits[-1].stall, job.robot.effort_limit)
    assert job.run(samples=11)["elastic"].success


def test_spline_trajectory_fields():
    job = job_from_dict(
        _base(
            trajectory={
                "type": "spline",
                "times": [0, 0.5, 1.2],
                "waypoints": [[0, 0], [0.5, 1], [1, 0]],
                "degree": 7,
                "rest": True,
            }
        )
    )
    assert job.trajectory.degree == 7 and job.trajectory.duration == pytest.approx(1.2)


def test_urdf_robot_with_locked_joint(tmp_path):
    src = resources.files("dynscale") / "data" / "planar_2r.urdf"
    with resources.as_file(src) as path:
        shutil.copy(path, tmp_path / "arm.urdf")
    job = job_from_dict(
        _base(
            robot={"urdf": "arm.urdf", "locked_joints": ["joint2"], "gravity": True},
            trajectory={"type": "rest_to_rest", "q0": [0.0], "qf": [1.0], "duration": 1.0},
            limits={"torque": "urdf"},
        ),
        base=tmp_path,
    )
    assert job.robot.dof == 1 and job.robot.joint_names == ("joint1",)
    np.testing.assert_array_equal(job.robot.gravity, [0, 0, -9.81])
    assert job.limits[0].upper.tolist() == [90.0]


def test_rotor_inertia_from_the_model():
    job = job_from_dict(
        {
            "robot": {"model": "talos_arm"},
            "elasticity": {"stiffness": 5000, "rotor_inertia": "model"},
            "trajectory": {"type": "rest_to_rest", "q0": [0] * 6, "qf": [0.2] * 6, "duration": 1},
            "limits": {"torque": 50},
        }
    )
    model = job.robot.model
    assert job.robot.dof == 6
    np.testing.assert_allclose(job.robot.rotor_inertia, 1e-5 * 100.0**2)
    np.testing.assert_allclose(
        job.robot.rotor_inertia, model.rotorInertia * model.rotorGearRatio**2
    )


@pytest.mark.parametrize("suffix", [".npy", ".npz", ".csv"])
def test_sample_files(tmp_path, suffix):
    t = np.linspace(0.0, 1.0, 201)
    q = dynscale.RestToRest([0.0, 0.0], [1.0, -0.5], 1.0).derivatives(t)[0]
    path = tmp_path / f"s{suffix}"
    if suffix == ".npy":
        np.save(path, np.column_stack([t, q]))
    elif suffix == ".npz":
        np.savez(path, t=t, q=q)
    else:
        rows = [f"{a:.17g},{b:.17g},{c:.17g}" for a, (b, c) in zip(t, q, strict=True)]
        lines = ["time,joint1,joint2", *rows]
        path.write_text("\n".join(lines) + "\n")
    job = job_from_dict(_base(trajectory={"type": "samples", "file": path.name}), base=tmp_path)
    d = job.trajectory.derivatives(np.array([0.3, 0.5]))
    ref = dynscale.RestToRest([0.0, 0.0], [1.0, -0.5], 1.0).derivatives(np.array([0.3, 0.5]))
    np.testing.assert_allclose(d[0], ref[0], atol=1e-9)
    np.testing.assert_allclose(d[4], ref[4], rtol=0.05, atol=0.05 * np.abs(ref[4]).max())


def test_dense_samples_are_fitted_by_least_squares():
    t = np.linspace(0.0, 2.0, 4001)
    q = dynscale.RestToRest([0.0], [1.2], 2.0).derivatives(t)[0]
    traj = fit_samples(t, q)
    x = np.linspace(0, 2, 301)
    ref = dynscale.RestToRest([0.0], [1.2], 2.0).derivatives(x)[4]
    err = np.abs(traj.derivatives(x)[4] - ref).max() / np.abs(ref).max()
    assert err < 0.01 and traj.fit_error[4] < 0.1


def test_sampled_trajectory_reproduces_a_quintic_exactly():
    """A quintic spline reproduces a degree-5 polynomial: q..q⁽⁴⁾ against the closed form."""
    t = np.linspace(1.0, 3.0, 40)  # shifted start: the trajectory runs over [0, 2]
    x = t - 1.0
    q = np.column_stack([x**5 - 2 * x**3 + x, 0.5 * x**4 - x])
    traj = fit_samples(t, q)
    assert traj.dof == 2 and traj.duration == pytest.approx(2.0)
    grid = np.linspace(0.0, 2.0, 17)
    want = np.stack(
        [
            np.column_stack([grid**5 - 2 * grid**3 + grid, 0.5 * grid**4 - grid]),
            np.column_stack([5 * grid**4 - 6 * grid**2 + 1, 2 * grid**3 - 1]),
            np.column_stack([20 * grid**3 - 12 * grid, 6 * grid**2]),
            np.column_stack([60 * grid**2 - 12, 12 * grid]),
            np.column_stack([120 * grid, np.full_like(grid, 12.0)]),
        ]
    )
    np.testing.assert_allclose(traj.derivatives(grid), want, rtol=0, atol=1e-6)
    assert np.all(traj.fit_error < 1e-6)
    with pytest.raises(ValueError, match=r"t: expected times in \[0, 2\]"):
        traj.derivatives([2.5])


def test_job_in_code_and_result_summary():
    job = Job(
        name="case1",
        robot=dynscale.planar_2r(),
        trajectory=dynscale.RestToRest(np.radians([-90, 0]), np.radians([30, 60]), 1.0),
        limits=dynscale.MotorTorque([90.0, 30.0]),
        samples=51,
    )
    result = job.run()
    assert isinstance(result, JobResult) and set(result) == {"elastic", "rigid"}
    text = str(result)
    assert "λ_max set by" in text and "torque upper bound of joint 2" in text
    assert "the motion as given (T = 1 s, λ = 1) meets the limits" in text
    md = result._repr_markdown_()
    assert "| Λ(joint 2) |" in md and "`(0, 2.53654]`" in md
    assert repr(result).startswith("<JobResult 'case1'")
    out = result.to_dict()
    assert out["samples"] == 51 and set(out["cases"]["case1"]) == {"elastic", "rigid"}


def test_job_in_code_is_checked():
    with pytest.raises(JobFileError, match="trajectory: expected 2 joints like the robot, got 3"):
        Job(
            "x",
            dynscale.planar_2r(),
            dynscale.RestToRest([0, 0, 0], [1, 1, 1], 1.0),
            dynscale.MotorTorque([1.0, 1.0]),
        )
    with pytest.raises(JobFileError, match=r"limits\.torque\.upper: expected 1 or 2 values"):
        Job(
            "x",
            dynscale.planar_2r(),
            dynscale.RestToRest([0, 0], [1, 1], 1.0),
            dynscale.MotorTorque([1.0, 1.0, 1.0]),
        )
    with pytest.raises(JobFileTypeError, match="robot: expected an ElasticRobot"):
        Job("x", "panda", dynscale.RestToRest([0], [1], 1.0), dynscale.MotorTorque(1.0))


def test_limits_are_checked_once_per_joint_count(monkeypatch):
    """A limit's bounds are evaluated on the check's grid of s (11 points) once per joint
    count: not again for a job made again with other models (as a sweep runs each model),
    nor for another robot of as many joints, nor by each scale() the job runs; a misfit is
    refused every time (a refusal is not remembered as a fit)."""
    import dataclasses

    checks = []
    rows = dynscale.MotorTorque.rows

    def spy(self, poly, s):
        if s.size == 11:  # the check's grid; the job scales at 51 samples
            checks.append(poly.torque.shape[1])
        return rows(self, poly, s)

    monkeypatch.setattr(dynscale.MotorTorque, "rows", spy)
    torque = dynscale.MotorTorque([90.0, 30.0])
    traj = dynscale.RestToRest([0, 0], [1, 1], 1.0)
    job = Job("x", dynscale.planar_2r(), traj, torque, samples=51)
    rigid = dataclasses.replace(job, models=("rigid",))
    assert checks == [2] and rigid.models == ("rigid",) and rigid.limits == job.limits
    other = dataclasses.replace(job, robot=dynscale.planar_2r(gravity=False))
    assert other.run().success and checks == [2] and other.limits == job.limits
    misfit = dynscale.MotorTorque([1.0, 1.0, 1.0])
    for _ in range(2):
        with pytest.raises(JobFileError, match=r"limits\.torque\.upper: expected 1 or 2"):
            dataclasses.replace(job, limits=misfit)
    with pytest.raises(dynscale.InputError, match=r"torque\.upper: expected 1 or 2"):
        dynscale.scale(job.robot, traj, misfit, samples=51)
    assert checks == [2, 2, 2, 2]


def test_job_file_robot_bodies_are_checked_once(monkeypatch):
    """Reading a job's robot derives its kinematic tree, which checks the link inertias,
    once (when the robot is built), not also while its joints are counted (the refusals:
    test_model.py)."""
    import dynscale.io.tables

    calls = []
    tree = dynscale.model.kinematic_tree

    def spy(model):
        calls.append(model.njoints)
        return tree(model)

    monkeypatch.setattr(dynscale.model, "kinematic_tree", spy)
    monkeypatch.setattr(dynscale.io.tables, "kinematic_tree", spy, raising=False)
    job = load_job(EXAMPLES / "panda.toml")
    assert job.robot.dof == 7 and calls == [8]


# -- documented errors: each message names the field ----------------------------------------------


def test_error_unreadable_job_file(tmp_path):
    with pytest.raises(JobFileError, match=r"nope\.toml: expected a readable job file"):
        load_job(tmp_path / "nope.toml")


def test_error_invalid_toml(tmp_path):
    path = _write(tmp_path, "[robot\nmodel = 1\n")
    with pytest.raises(JobFileError, match=r"job\.toml: expected valid TOML, got"):
        load_job(path)


def test_error_message_starts_with_the_file_and_names_the_field(tmp_path):
    path = _write(tmp_path, CASE1.replace("stiffness = 100.0", 'stiffness = "stiff"'))
    with pytest.raises(JobFileTypeError) as info:
        load_job(path)
    assert str(info.value) == (
        f"{path}: elasticity.stiffness: expected a number or an array of numbers, "
        "got a string ('stiff')"
    )
    assert info.value.field == "elasticity.stiffness" and isinstance(info.value, TypeError)


@pytest.mark.parametrize("table", ["robot", "elasticity", "trajectory", "limits"])
def test_error_missing_table(table):
    assert _error(_base(**{table: None})) == f"[{table}]: missing required table"


@pytest.mark.parametrize(
    "table,key,message",
    [
        ("elasticity", "stiffness", "elasticity.stiffness: missing required field (K, N·m/rad"),
        ("elasticity", "rotor_inertia", "elasticity.rotor_inertia: missing required field (J,"),
        ("trajectory", "duration", "trajectory.duration: missing required field (T in seconds)"),
        ("trajectory", "q0", "trajectory.q0: missing required field (2 start positions)"),
        ("trajectory", "type", "trajectory.type: missing required field (one of 'rest_to_rest',"),
    ],
)
def test_error_missing_field(table, key, message):
    data = _base()
    del data[table][key]
    assert _error(data).startswith(message)


def test_error_missing_robot_source():
    msg = _error(_base(robot={"gravity": False}))
    assert msg.startswith("robot: expected exactly one of robot.model")
    assert msg.endswith("got neither")
    assert _error(_base(robot={"model": "ur5", "urdf": "x.urdf"})).endswith("got both")


@pytest.mark.parametrize(
    "data,message",
    [
        (_base(robot={"model": 5}), "robot.model: expected a string, got a number (5)"),
        (
            _base(robot={"model": "planar_2r", "gravity": "yes"}),
            "robot.gravity: expected true, false or [gx, gy, gz] in m/s², got a string ('yes')",
        ),
        (
            _base(elasticity={"stiffness": True, "rotor_inertia": 0.05}),
            "elasticity.stiffness: expected a number or an array of numbers, got a boolean (true)",
        ),
        (
            _base(elasticity={"stiffness": [100, "a"], "rotor_inertia": 0.05}),
            "elasticity.stiffness: expected an array of numbers, got an array holding a string ('a')",  # noqa: E501
        ),
        (_base(robot=[1, 2]), "robot: expected a table, got an array of 2"),
        ({**_base(), "samples": 5.5}, "samples: expected an integer >= 2, got 5.5"),
        ({**_base(), "samples": "many"}, "samples: expected an integer >= 2, got 'many'"),
        ({**_base(), "name": 3}, "name: expected a string, got a number (3)"),
        (
            _base(trajectory={"type": "rest_to_rest", "q0": "zero", "qf": [0, 0], "duration": 1}),
            "trajectory.q0: expected a number or an array of numbers, got a string ('zero')",
        ),
        (
            _base(
                trajectory={
                    "type": "spline",
                    "times": [0, 1],
                    "waypoints": [[0, 0], [1, 1]],
                    "rest": "yes",
                }
            ),
            "trajectory.rest: expected true or false, got a string ('yes')",
        ),
        (
            _base(limits={"torque_speed": 3.0}),
            "limits.torque_speed: expected a table {stall = ..., slope = ...}, got a number (3.0)",
        ),
        (
            _base(limits={"torque": "effort"}),
            "limits.torque: expected numbers or 'urdf', got a string ('effort')",
        ),
    ],
)
def test_error_wrong_type(data, message):
    with pytest.raises(JobFileError) as info:
        job_from_dict(data)
    assert str(info.value) == message


@pytest.mark.parametrize(
    "data,message",
    [
        (
            _base(elasticity={"stiffness": -1.0, "rotor_inertia": 0.05}),
            "elasticity.stiffness: expected 2 positive values, got [-1, -1]",
        ),
        (
            _base(limits={"torque": [90, 0]}),
            "limits.torque: expected 2 positive values, got [90, 0]",
        ),
        (
            _base(trajectory={"type": "rest_to_rest", "q0": [0, 0], "qf": [1, 1], "duration": 0}),
            "trajectory.duration: expected a positive number, got 0",
        ),
        (
            _base(limits={"torque": {"lower": [100, -30], "upper": [90, 30]}}),
            "limits.torque.lower: expected values below torque.upper, got 100 >= 90 for joint 1",
        ),
        (
            _base(trajectory={"type": "spline", "times": [0, 1, 1], "waypoints": [[0, 0]] * 3}),
            "trajectory.times: expected at least 2 strictly increasing values",
        ),
        (
            _base(
                trajectory={
                    "type": "spline",
                    "times": [0, 1],
                    "waypoints": [[0, 0], [1, 1]],
                    "degree": 4,
                }
            ),
            "trajectory.degree: expected 5, 7 or 9 (a C⁴ spline), got a number (4)",
        ),
        (
            {**_base(), "models": ["elastic", "flexible"]},
            "models[1]: expected one of 'elastic', 'rigid', got 'flexible'",
        ),
        (
            _base(limits={"acceleration": "urdf"}),
            "limits.acceleration: expected numbers in rad/s² (the URDF has no acceleration limits), "  # noqa: E501
            "got 'urdf'",
        ),
        (
            _base(elasticity={"stiffness": 100.0, "rotor_inertia": "model"}),
            "elasticity.rotor_inertia: expected numbers for planar_2r (it has no rotor data), "
            "got 'model'",
        ),
    ],
)
def test_error_bad_value(data, message):
    assert _error(data).startswith(message)


@pytest.mark.parametrize(
    "data,message",
    [
        (
            _panda(elasticity={"stiffness": [1e4] * 6, "rotor_inertia": 0.1}),
            "elasticity.stiffness: expected 1 or 7 positive values (one per joint), got 6 values",
        ),
        (
            _panda(limits={"torque": [87, 87]}),
            "limits.torque: expected 1 or 7 positive values (one per joint), got 2 values",
        ),
        (
            _base(
                trajectory={"type": "rest_to_rest", "q0": [0, 0, 0], "qf": [1, 1], "duration": 1}
            ),
            "trajectory.q0: expected 2 values (one per joint), got 3 values",
        ),
        (
            _base(
                trajectory={"type": "spline", "times": [0, 1], "waypoints": [[0, 0, 0], [1, 1, 1]]}
            ),
            "trajectory.waypoints: expected 2 rows (one per time) of 2 values (one per joint), "
            "got shape (2, 3)",
        ),
        (
            _base(robot={"model": "planar_2r", "gravity": [0, -9.81]}),
            "robot.gravity: expected 3 values (gx, gy, gz in m/s²), got 2 values",
        ),
    ],
)
def test_error_wrong_number_of_joints(data, message):
    assert _error(data) == message


def test_error_wrong_number_of_joint_columns_in_a_file(tmp_path):
    t = np.linspace(0, 1, 50)
    np.save(tmp_path / "s.npy", np.column_stack([t, t, t, t]))
    msg = _error(_base(trajectory={"type": "samples", "file": "s.npy"}), base=tmp_path)
    assert msg == "trajectory.file: expected 2 joint columns after the time column, got 3 in s.npy"


def test_error_unknown_model_name():
    msg = _error(_base(robot={"model": "pand"}))
    assert msg == (
        "robot.model: expected one of 'planar_2r', 'panda', 'ur3', 'ur5', 'ur10', "
        "'xarm7', 'talos_arm', got 'pand' (did you mean 'panda'?)"
    )


def test_error_unknown_fields():
    assert _error(_base(elasticity={"stifness": 1, "rotor_inertia": 1})) == (
        "elasticity.stifness: unknown field (did you mean 'stiffness'?); expected one of "
        "stiffness, rotor_inertia, link_friction, motor_friction, compliance, datasheet, "
        "link_coulomb, motor_coulomb, damping"
    )
    assert _error({**_base(), "sample": 3}).startswith(
        "sample: unknown field (did you mean 'samples'?)"
    )
    msg = _error(
        _base(
            trajectory={
                "type": "rest_to_rest",
                "q0": [0, 0],
                "qf": [0, 0],
                "duration": 1,
                "times": [0, 1],
            }
        )
    )
    assert msg == ("trajectory.times: unknown field; expected one of type, units, q0, qf, duration")


def test_error_unknown_trajectory_type():
    msg = _error(_base(trajectory={"type": "spine"}))
    assert msg == (
        "trajectory.type: expected one of 'rest_to_rest', 'constant_velocity', "
        "'spline', 'samples', 'path', got 'spine' (did you mean 'spline'?)"
    )


def test_error_unknown_limit_kind():
    msg = _error(_base(limits={"torque": 90, "speed": 3}))
    assert msg == (
        "limits.speed: unknown limit kind; expected one of torque, motor_velocity, "
        "transmission_torque, deflection, velocity, acceleration, jerk, torque_speed"
    )
    assert "(did you mean 'torque'?)" in _error(_base(limits={"torques": 90}))
    assert _error(_base(limits={})).startswith("limits: expected at least one limit kind")


def test_error_unknown_joint_type_in_urdf(tmp_path):
    urdf = """<?xml version="1.0"?>
    <robot name="rover">
      <link name="base"/>
      <link name="wheel">
        <inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0"
          izz="0.1"/></inertial>
      </link>
      <joint name="wheel_joint" type="continuous">
        <parent link="base"/><child link="wheel"/><axis xyz="0 0 1"/>
      </joint>
    </robot>
    """
    _write(tmp_path, urdf, "rover.urdf")
    msg = _error(_base(robot={"urdf": "rover.urdf"}), base=tmp_path)
    assert msg.startswith(
        "robot.urdf: joint 'wheel_joint': expected a 1-DoF revolute or "
        "prismatic joint, got JointModelRUBZ"
    )


def test_error_missing_or_unparsable_urdf(tmp_path):
    msg = _error(_base(robot={"urdf": "none.urdf"}), base=tmp_path)
    assert msg.startswith("robot.urdf: expected a readable URDF file, got ")
    assert msg.endswith("none.urdf', which does not exist")
    _write(tmp_path, "<robot>", "bad.urdf")
    assert _error(_base(robot={"urdf": "bad.urdf"}), base=tmp_path).startswith(
        "robot.urdf: expected a URDF file Pinocchio can parse"
    )


def test_error_locked_joint_not_in_model():
    msg = _error(_panda(robot={"model": "panda", "locked_joints": ["finger"]}))
    assert msg == "robot.locked_joints: no joint named 'finger' in the model"


def _urdf_2r(tmp_path: Path, locked: list) -> dict:
    src = resources.files("dynscale") / "data" / "planar_2r.urdf"
    with resources.as_file(src) as path:
        shutil.copy(path, tmp_path / "arm.urdf")
    q = [0.0] * (2 - len(set(locked)))
    return _base(
        robot={"urdf": "arm.urdf", "locked_joints": locked},
        trajectory={"type": "rest_to_rest", "q0": q, "qf": [1.0] * len(q), "duration": 1.0},
        limits={"torque": 90.0},
    )


def test_error_locked_joint_named_twice(tmp_path):
    # once, joint2 locked leaves the URDF's other joint (Pinocchio's reduced model)
    once = job_from_dict(_urdf_2r(tmp_path, ["joint2"]), base=tmp_path)
    assert once.robot.joint_names == ("joint1",)
    msg = _error(_urdf_2r(tmp_path, ["joint2", "joint2"]), base=tmp_path)
    assert msg == "robot.locked_joints: expected each joint once, got 'joint2' more than once"


def test_error_every_joint_locked(tmp_path):
    msg = _error(_urdf_2r(tmp_path, ["joint1", "joint2"]), base=tmp_path)
    assert msg == (
        "robot.locked_joints: expected at least one joint left to move, got all 2 joints of "
        "the model locked"
    )


def test_lock_joints_refuses_a_string_of_names():
    model = pin.buildSampleModelManipulator()
    assert lock_joints(model, ("wrist1_joint",)).nq == model.nq - 1
    with pytest.raises(InputTypeError, match=r"expected a tuple of joint names, got a string"):
        lock_joints(model, "wrist1_joint")


def test_error_datasheet_not_a_table():
    data = _base(elasticity={"rotor_inertia": 0.05, "datasheet": 5})
    assert _error(data) == "elasticity.datasheet: expected a table, got a number (5)"


def test_error_rotor_inertia_model_without_rotor_data():
    msg = _error(_panda(elasticity={"stiffness": 1e4, "rotor_inertia": "model"}))
    assert msg.startswith(
        "elasticity.rotor_inertia: expected rotor data in the model "
        "(rotorInertia × rotorGearRatio², or armature; > 0), "
        "got [0, 0, 0, 0, 0, 0, 0]"
    )


# -- unreadable or too-coarse trajectory files --------------------------------------------------


def _samples_error(tmp_path: Path, name: str) -> str:
    return _error(_base(trajectory={"type": "samples", "file": name}), base=tmp_path)


def test_error_trajectory_file_missing(tmp_path):
    msg = _samples_error(tmp_path, "gone.csv")
    assert msg.startswith("trajectory.file: expected a readable file of samples, got ")
    assert msg.endswith("gone.csv', which does not exist")


def test_error_trajectory_file_unreadable(tmp_path):
    (tmp_path / "bad.csv").write_text("t,q1,q2\n0,0,0\n0.1,abc,0\n")
    assert _samples_error(tmp_path, "bad.csv") == (
        "trajectory.file: expected numbers in every column, got ['0.1', 'abc', '0'] on line 3 "
        "of bad.csv"
    )
    (tmp_path / "ragged.csv").write_text("0,0,0\n0.1,0\n")
    assert _samples_error(tmp_path, "ragged.csv") == (
        "trajectory.file: expected 3 columns on every line, got 2 on line 2 of ragged.csv"
    )
    (tmp_path / "empty.csv").write_text("t,q1,q2\n")
    assert _samples_error(tmp_path, "empty.csv") == (
        "trajectory.file: expected samples in the CSV file, got no data lines in empty.csv"
    )
    (tmp_path / "s.xlsx").write_text("")
    assert _samples_error(tmp_path, "s.xlsx").startswith(
        "trajectory.file: expected a .csv, .npy or .npz file, got "
    )
    np.savez(tmp_path / "s.npz", time=np.zeros(3), positions=np.zeros((3, 2)))
    assert _samples_error(tmp_path, "s.npz") == (
        "trajectory.file: expected arrays 't' (times) and 'q' (positions) in the .npz, got "
        "arrays ['positions', 'time']"
    )
    (tmp_path / "junk.npy").write_bytes(b"not numpy")
    assert _samples_error(tmp_path, "junk.npy").startswith(
        "trajectory.file: expected a readable file of samples, got "
    )


def test_error_trajectory_file_times_not_increasing(tmp_path):
    t = np.linspace(0, 1, 20)
    t[7] = t[6]
    np.save(tmp_path / "s.npy", np.column_stack([t, t, t]))
    assert _samples_error(tmp_path, "s.npy") == (
        "trajectory.file: expected strictly increasing times, got t = 0.315789 s then "
        "0.315789 s at samples 7 and 8"
    )


def test_error_trajectory_file_too_few_samples(tmp_path):
    t = np.linspace(0, 1, 8)
    np.save(tmp_path / "s.npy", np.column_stack([t, t, t]))
    assert _samples_error(tmp_path, "s.npy") == (
        "trajectory.file: expected at least 12 samples for a C⁴ (quintic) spline fit, got 8 samples"
    )


def _rest(t: np.ndarray) -> np.ndarray:
    return dynscale.RestToRest([0.0, 0.0], [1.0, -0.5], float(t[-1])).derivatives(t)[0]


@pytest.mark.parametrize(
    "what,make",
    [
        ("too coarse", lambda t: _rest(t[::5])),
        ("rounded to 1e-6 rad", lambda t: np.round(_rest(t), 6)),
        ("trapezoidal velocity", None),
    ],
)
def test_error_trajectory_file_does_not_resolve_the_fourth_derivative(tmp_path, what, make):
    t = np.linspace(0, 2, 401)
    if make is None:  # a trapezoidal velocity profile: C¹ positions, jerk impulses
        ta, v = 0.5, 1 / 1.5
        s = np.where(
            t < ta,
            0.5 * v / ta * t**2,
            np.where(t < 2 - ta, 0.5 * v * ta + v * (t - ta), 1 - 0.5 * v / ta * (2 - t) ** 2),
        )
        q = np.column_stack([s, -s])
    else:
        q = make(t)
        t = t[::5] if what == "too coarse" else t
    np.save(tmp_path / "s.npy", np.column_stack([t, q]))
    msg = _samples_error(tmp_path, "s.npy")
    assert msg.startswith(
        "trajectory.file: expected samples that resolve the 4th derivative, "
        "got a fit whose q⁽⁴⁾ changes by "
    )
    assert "between all" in msg and "(at most 10 % accepted)" in msg
    assert "too coarse, noisy or not smooth (C⁴)" in msg


def test_error_trajectory_file_non_finite(tmp_path):
    t = np.linspace(0, 1, 30)
    q = np.column_stack([t, t])
    q[4, 1] = np.nan
    np.save(tmp_path / "s.npy", np.column_stack([t, q]))
    assert _samples_error(tmp_path, "s.npy") == (
        "trajectory.file: expected finite times and positions, got a non-finite value in sample 5"
    )


def test_bound_along_the_path():
    """A bound given at path parameters is the same limit as PathProfile in the API."""
    from dynscale import MotorTorque, paper_case, scale
    from dynscale.limits import PathProfile

    table = {"s": [0, 0.5, 1], "values": [[90, 30], [50, 30], [90, 30]]}
    job = job_from_dict(_base(limits={"torque": table}))
    got = job.run(samples=51)["elastic"]
    case = paper_case("I")
    want = scale(
        case.robot,
        case.trajectory,
        [MotorTorque(PathProfile(table["s"], table["values"]))],
        samples=51,
    )
    assert got.feasible == want.feasible
    assert got.lambda_max < scale(case.robot, case.trajectory, case.limits).lambda_max
    lowered = [[-90, -30], [-50, -30], [-90, -30]]
    job = job_from_dict(
        _base(limits={"torque": {"upper": table, "lower": {"s": table["s"], "values": lowered}}})
    )
    assert job.run(samples=51)["elastic"].feasible == want.feasible


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({"s": [0, 1]}, "limits.torque.values: missing"),
        ({"s": [0, 0.6, 0.5, 1], "values": [1, 2, 3, 4]}, "limits.torque.s: expected increasing"),
        ({"s": [0, 1], "values": [[1, 2, 3], [1, 2, 3]]}, "limits.torque.values: expected rows of"),
        ({"s": [0, 1], "values": [[90, -1], [90, 30]]}, "limits.torque.values: expected positive"),
        (
            {"s": [0, 0.5], "values": [1, 2]},
            "limits.torque.s: expected increasing values from 0 to 1",
        ),
    ],
)
def test_bad_bound_along_the_path(table, message):
    assert message in _error(_base(limits={"torque": table}))
