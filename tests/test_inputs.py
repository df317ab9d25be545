"""Bad input at the public boundary: every error names the argument and says what was expected.

Messages follow "name: expected X, got Y"; errors are ValueError or TypeError (subclasses).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import dynscale
from dynscale import (
    ConstantVelocity,
    Deflection,
    ElasticRobot,
    MotorTorque,
    RestToRest,
    SplineTrajectory,
    TorqueSpeed,
    UnsupportedJointError,
    Velocity,
    planar_2r,
    scale,
    simulate,
    verify,
)
from dynscale.cli import main


@pytest.fixture(scope="module")
def case():
    return dynscale.paper_case("I")


def raises(exc: type[Exception], message: str):
    """pytest.raises matching a literal message fragment."""
    return pytest.raises(exc, match=re.escape(message))


class NanTrajectory:
    """Case I's trajectory with a NaN in q⁽³⁾ of joint 2 at the middle sample."""

    duration = 1.0
    dof = 2

    def derivatives(self, t: object) -> np.ndarray:
        base = RestToRest(np.radians([-90.0, 0.0]), np.radians([30.0, 60.0]), 1.0)
        d = base.derivatives(t)
        d[3, d.shape[1] // 2, 1] = np.nan
        return d


# -- trajectories ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("build", "exc", "message"),
    [
        (
            lambda: RestToRest([0, 0], [1, 2, 3], 1.0),
            ValueError,
            "qf: expected 2 values like q0, got 3",
        ),
        (
            lambda: ConstantVelocity([0, 0], [1], 1.0),
            ValueError,
            "qf: expected 2 values like q0, got 1",
        ),
        (
            lambda: RestToRest([[0, 0]], [[1, 2]], 1.0),
            ValueError,
            "q0: expected shape (n), got (1, 2)",
        ),
        (
            lambda: RestToRest([np.nan, 0], [1, 2], 1.0),
            ValueError,
            "q0: expected finite values, got [nan, 0]",
        ),
        (
            lambda: RestToRest([0, 0], [np.inf, 2], 1.0),
            ValueError,
            "qf: expected finite values, got [inf, 2]",
        ),
        (
            lambda: RestToRest([0, 0], [1, 2], 0.0),
            ValueError,
            "duration: expected a positive number, got 0.0",
        ),
        (
            lambda: RestToRest([0, 0], [1, 2], np.nan),
            ValueError,
            "duration: expected a positive number, got nan",
        ),
        (lambda: RestToRest(["a"], [1], 1.0), TypeError, "q0: expected numbers, got ['a']"),
        (
            lambda: SplineTrajectory([0, 1, 2], [[0, 0], [np.nan, 1], [0, 0]]),
            ValueError,
            "waypoints: expected finite values",
        ),
        (
            lambda: SplineTrajectory([0, 1, 2], [[0, 0], [1, 1]]),
            ValueError,
            "waypoints: expected shape (3, n), got (2, 2)",
        ),
        (
            lambda: SplineTrajectory([0, 1, 1], [[0], [1], [0]]),
            ValueError,
            "times: expected at least 2 strictly increasing values",
        ),
    ],
)
def test_bad_trajectories(build, exc, message) -> None:
    with raises(exc, message):
        build()


def test_nan_in_trajectory_derivatives(case) -> None:
    message = "trajectory: expected finite values, got nan in derivative 3 of joint 2 at t = 0.5 s"
    with raises(ValueError, message):
        scale(case.robot, NanTrajectory(), case.limits, samples=51)
    with raises(ValueError, message):
        simulate(case.robot, NanTrajectory(), 1.0, samples=101)
    with raises(ValueError, message):
        verify(case.robot, NanTrajectory(), case.limits, 1.0, samples=101)


# -- robots ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "exc", "message"),
    [
        (
            {"stiffness": [100.0, 100.0, 100.0]},
            ValueError,
            "stiffness: expected 1 or 2 positive values (one per joint), got 3 values",
        ),
        ({"stiffness": 0.0}, ValueError, "stiffness: expected 2 positive values, got [0, 0]"),
        ({"stiffness": [100.0, -1.0]}, ValueError, "stiffness: expected 2 positive values"),
        (
            {"stiffness": np.nan},
            ValueError,
            "stiffness: expected 2 positive values, got [nan, nan]",
        ),
        ({"stiffness": "stiff"}, TypeError, "stiffness: expected numbers, got 'stiff'"),
        (
            {"rotor_inertia": 0.0},
            ValueError,
            "rotor_inertia: expected 2 positive values, got [0, 0]",
        ),
        ({"rotor_inertia": [0.05, -0.05]}, ValueError, "rotor_inertia: expected 2 positive"),
        (
            {"link_friction": -0.1},
            ValueError,
            "link_friction: expected 2 non-negative values, got [-0.1, -0.1]",
        ),
        (
            {"motor_friction": [0.0, -0.1]},
            ValueError,
            "motor_friction: expected 2 non-negative values, got [0, -0.1]",
        ),
        (
            {"motor_friction": [0.1, 0.1, 0.1]},
            ValueError,
            "motor_friction: expected 1 or 2 non-negative values",
        ),
    ],
)
def test_bad_elasticity(kwargs, exc, message) -> None:
    with raises(exc, message):
        planar_2r(**kwargs)


def test_zero_friction_is_fine() -> None:
    robot = planar_2r(link_friction=0.0, motor_friction=[0.0, 0.01])
    assert robot.motor_friction.tolist() == [0.0, 0.01]


def test_bad_gravity_and_locked_joints(case) -> None:
    with raises(ValueError, "gravity: expected shape (3), got (2,)"):
        ElasticRobot.from_model(
            case.robot.model, stiffness=1.0, rotor_inertia=1.0, gravity=[0.0, -9.81]
        )
    with raises(ValueError, "locked_joints: no joint named 'elbow' in the model"):
        ElasticRobot.from_urdf(
            _data_urdf(), locked_joints=("elbow",), stiffness=1.0, rotor_inertia=1.0
        )


def _data_urdf() -> Path:
    return Path(dynscale.__file__).parent / "data" / "planar_2r.urdf"


_URDF = """<?xml version="1.0"?>
<robot name="tiny">
  <link name="base"/>
  <link name="arm">
    <inertial><origin xyz="0.1 0 0"/><mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="tool">
    <inertial><origin xyz="0 0 0"/><mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/>
  </joint>
  <joint name="{name}" type="{kind}">
    <parent link="arm"/><child link="tool"/><origin xyz="0.2 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/>
  </joint>
</robot>
"""


@pytest.mark.parametrize(
    ("kind", "name", "pinocchio_type"),
    [
        ("continuous", "wrist_spin", "JointModelRUBZ"),
        ("floating", "free_tool", "JointModelFreeFlyer"),
        ("planar", "planar_tool", "JointModelPlanar"),
    ],
)
def test_unsupported_urdf_joint(tmp_path, kind: str, name: str, pinocchio_type: str) -> None:
    path = tmp_path / f"{kind}.urdf"
    path.write_text(_URDF.format(name=name, kind=kind))
    message = f"joint {name!r}: expected a 1-DoF revolute or prismatic joint, got {pinocchio_type}"
    with raises(UnsupportedJointError, message) as info:
        ElasticRobot.from_urdf(path, stiffness=100.0, rotor_inertia=0.01)
    assert isinstance(info.value, ValueError)
    # Locking the offending joint leaves a supported one-joint robot.
    robot = ElasticRobot.from_urdf(path, locked_joints=(name,), stiffness=100.0, rotor_inertia=0.01)
    assert robot.joint_names == ("shoulder",)


def test_unsupported_joint_built_in_code() -> None:
    model = pin.Model()
    jid = model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    model.appendBodyToJoint(jid, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3.Identity())
    with raises(UnsupportedJointError, "joint 'ball': expected a 1-DoF revolute or prismatic"):
        ElasticRobot.from_model(model, stiffness=1.0, rotor_inertia=1.0)


def test_bad_urdf_files(tmp_path) -> None:
    with raises(ValueError, "urdf: expected a readable URDF file, got '"):
        ElasticRobot.from_urdf(tmp_path / "missing.urdf", stiffness=1.0, rotor_inertia=1.0)
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='x'><link name='a'/>")
    with raises(ValueError, f"urdf: could not parse {str(broken)!r}"):
        ElasticRobot.from_urdf(broken, stiffness=1.0, rotor_inertia=1.0)


# -- limits ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("limits", "exc", "message"),
    [
        (
            [90.0, 30.0, 10.0],
            ValueError,
            "limits: expected 1 or 2 positive motor torque limits U (N·m), got [90.0, 30.0, 10.0]",
        ),
        ([90.0, 0.0], ValueError, "limits: expected 1 or 2 positive motor torque limits"),
        ([90.0, -30.0], ValueError, "limits: expected 1 or 2 positive motor torque limits"),
        ([np.inf, 30.0], ValueError, "limits: expected 1 or 2 positive motor torque limits"),
        ("fast", TypeError, "limits: expected numbers, got 'fast'"),
        ([], ValueError, "limits: expected at least one limit, got none"),
        (
            MotorTorque([1.0, 2.0, 3.0]),
            ValueError,
            "torque.upper: expected 1 or 2 values, got shape (3,)",
        ),
        (MotorTorque(-1.0), ValueError, "torque.upper: expected 2 positive values, got [-1.0]"),
        (Velocity(0.0), ValueError, "velocity.maximum: expected 2 positive values, got [0.0]"),
        (
            Deflection(np.nan),
            ValueError,
            "deflection.maximum: expected 2 positive values, got [nan]",
        ),
        (
            [Velocity(1.0), Velocity([1.0, 2.0, 3.0])],
            ValueError,
            "velocity.maximum: expected 1 or 2 values, got shape (3,)",
        ),
        (
            TorqueSpeed(10.0, -1.0),
            ValueError,
            "torque_speed.slope: expected 2 non-negative values, got [-1.0]",
        ),
        (
            MotorTorque(upper=[1.0, 1.0], lower=[2.0, 0.0]),
            ValueError,
            "torque.lower: expected values below torque.upper, got 2 >= 1 for joint 1",
        ),
    ],
)
def test_bad_limits(case, limits, exc, message) -> None:
    with raises(exc, message):
        scale(case.robot, case.trajectory, limits)
    with raises(exc, message):
        verify(case.robot, case.trajectory, limits, 1.0, samples=101)


def test_gravity_alone_exceeds_the_limits() -> None:
    """Case II's arm with U = (1, 1) N·m cannot even hold itself: Λ is empty, with a reason."""
    case = dynscale.paper_case("II")
    result = scale(case.robot, case.trajectory, [1.0, 1.0])
    assert not result.success and result.feasible.is_empty
    assert result.lambda_max == 0.0 and result.fastest_time == float("inf")
    assert re.search(
        r"no scaling meets the torque limit of joint 1 at t = \S+ s: .*gravity", result.message
    ), result.message
    assert "Λ = ∅" in str(result)
    # Any λ then breaks the limit, though the simulation still tracks the motion.
    check = verify(case.robot, case.trajectory, [1.0, 1.0], 0.4, samples=1001)
    assert check.tracks and not check.ok
    assert check.violations[0].joint == 0 and check.violations[0].ratio > 5.0


# -- samples, model, types ---------------------------------------------------------------------


@pytest.mark.parametrize(
    ("samples", "message"),
    [
        (1, "samples: expected an integer >= 2, got 1"),
        (0, "samples: expected an integer >= 2, got 0"),
        ([0.5], "samples: expected an int >= 2 or at least 2 times, got [0.5]"),
        (5.0, "samples: expected an int >= 2 or at least 2 times, got 5.0"),
        ([0.0, 2.0], "samples: expected times in [0, 1] s, got [0, 2]"),
        ([0.0, np.nan, 1.0], "samples: expected finite times, got [nan]"),
        ([0.5, 0.1, 0.9], "samples: expected strictly increasing times, got 0.5 then 0.1"),
        ([0.0, 0.5, 0.5, 1.0], "samples: expected strictly increasing times, got 0.5 then 0.5"),
    ],
)
def test_bad_samples(case, samples, message) -> None:
    with raises(ValueError, message):
        scale(case.robot, case.trajectory, case.limits, samples=samples)


def test_bad_simulation_samples(case) -> None:
    with raises(ValueError, "samples: expected at least 11 samples, got 3"):
        simulate(case.robot, case.trajectory, 1.0, samples=3)
    with raises(TypeError, "samples: expected an int, got float"):
        simulate(case.robot, case.trajectory, 1.0, samples=1001.0)
    with raises(ValueError, "samples: expected at least 11 samples, got 1"):
        verify(case.robot, case.trajectory, case.limits, 1.0, samples=1)


def test_unknown_model(case) -> None:
    message = "model: expected one of 'elastic', 'rigid', got 'flexible'"
    with raises(ValueError, message):
        scale(case.robot, case.trajectory, case.limits, model="flexible")
    with raises(ValueError, message):
        simulate(case.robot, case.trajectory, 1.0, model="flexible")
    with raises(ValueError, message):
        verify(case.robot, case.trajectory, case.limits, 1.0, model="flexible")


def test_wrong_types_and_joint_counts(case) -> None:
    with raises(TypeError, "robot: expected an ElasticRobot, got str"):
        scale("planar_2r", case.trajectory, case.limits)
    with raises(TypeError, "trajectory: expected a Trajectory (with duration and derivatives)"):
        simulate(case.robot, [0.0, 1.0], 1.0)
    short = RestToRest([0.0], [1.0], 1.0)
    for call in (
        lambda: scale(case.robot, short, case.limits),
        lambda: simulate(case.robot, short, 1.0),
        lambda: verify(case.robot, short, case.limits, 1.0),
    ):
        with raises(ValueError, "trajectory: expected 2 joints like the robot, got 1"):
            call()


@pytest.mark.parametrize(
    ("kwargs", "exc", "message"),
    [
        ({"lam": 0.0}, ValueError, "lam: expected a positive number, got 0.0"),
        ({"lam": -1.0}, ValueError, "lam: expected a positive number, got -1.0"),
        ({"lam": np.inf}, ValueError, "lam: expected a positive number, got inf"),
        ({"lam": np.nan}, ValueError, "lam: expected a positive number, got nan"),
        ({"lam": [1.0, 2.0]}, ValueError, "lam: expected a positive number, got [1, 2]"),
        ({"lam": "fast"}, TypeError, "lam: expected numbers, got 'fast'"),
        (
            {"lam": 1.0, "method": "RK45"},
            ValueError,
            "method: expected one of 'auto', 'LSODA', 'DOP853', 'Radau', got 'RK45'",
        ),
        ({"lam": 1.0, "rtol": 0.0}, ValueError, "rtol: expected a positive number, got 0.0"),
        ({"lam": 1.0, "atol": -1.0}, ValueError, "atol: expected a positive number, got -1.0"),
        ({"lam": 1.0, "plant": "robot"}, TypeError, "plant: expected an ElasticRobot, got str"),
    ],
)
def test_bad_simulation_arguments(case, kwargs, exc, message) -> None:
    with raises(exc, message):
        simulate(case.robot, case.trajectory, **kwargs)


def test_plant_with_other_joint_count(case) -> None:
    plant = ElasticRobot.from_model(
        pin.buildSampleModelManipulator(), stiffness=1.0, rotor_inertia=1.0
    )
    with raises(ValueError, "plant: expected 2 joints like the robot, got 6"):
        simulate(case.robot, case.trajectory, 1.0, plant=plant)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"rtol": -1e-6}, "rtol: expected a positive number, got -1e-06"),
        ({"tracking_tolerance": 0.0}, "tracking_tolerance: expected a positive number, got 0.0"),
        (
            {"integration_tolerance": 0.0},
            "integration_tolerance: expected a positive number, got 0.0",
        ),
    ],
)
def test_bad_verify_tolerances(case, kwargs, message) -> None:
    with raises(ValueError, message):
        verify(case.robot, case.trajectory, case.limits, 1.0, **kwargs)


@pytest.mark.parametrize("progress", ["yes", "no", 1, 0.0])
def test_a_progress_that_is_not_a_flag_is_refused_before_any_work(
    case, progress, monkeypatch
) -> None:
    # "no" was taken as true and printed progress lines; refused before the work starts
    calls = []
    spy = lambda *a, **k: calls.append(a)  # noqa: E731
    monkeypatch.setattr("dynscale.simulation.feedforward", spy)
    monkeypatch.setattr("dynscale.verification.feedforward", spy)
    monkeypatch.setattr("dynscale.certify.solve_at", spy)
    for call in (
        lambda: simulate(case.robot, case.trajectory, 1.0, samples=101, progress=progress),
        lambda: verify(case.robot, case.trajectory, case.limits, 1.0, progress=progress),
        lambda: dynscale.scale_certified(
            case.robot, case.trajectory, case.limits, progress=progress
        ),
    ):
        with raises(ValueError, "progress: expected True, False"):
            call()
    assert calls == []


# -- command line ------------------------------------------------------------------------------


def test_cli_unknown_case_exits_2(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["paper", "--case", "IV"])
    assert exc.value.code == 2
    assert "argument --case: invalid choice: 'IV'" in capsys.readouterr().err


def test_cli_too_few_samples_exits_2(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["paper", "--case", "I", "--samples", "1"])
    assert exc.value.code == 2
    assert "--samples: expected at least 2, got 1" in capsys.readouterr().err


def test_cli_unknown_command_exits_2(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["scale-everything"])
    assert exc.value.code == 2
    assert "invalid choice: 'scale-everything'" in capsys.readouterr().err


# -- no motion (issue 8, item 4) ---------------------------------------------------------------


@pytest.mark.parametrize(("degree", "rest"), [(5, True), (7, False), (9, True)])
def test_a_spline_through_identical_waypoints_does_not_move(degree: int, rest: bool) -> None:
    times = np.arange(9.0)
    traj = SplineTrajectory(times, [[0.3, -0.2]] * 9, degree=degree, rest=rest)
    d = traj.derivatives(np.linspace(0.0, 8.0, 101))
    assert np.all(d[0] == [0.3, -0.2])
    assert np.all(d[1:] == 0.0)  # exactly: round-off here gave a finite λ_max
    everything = dynscale.IntervalSet.positive()
    assert scale(planar_2r(), traj, [90.0, 30.0]).feasible == everything
    assert dynscale.scale_certified(planar_2r(), traj, [90.0, 30.0]).feasible == everything
    # Under gravity the static torque is within the limits at every λ: (0, ∞) too.
    heavy = planar_2r(gravity=True)
    assert scale(heavy, traj, [90.0, 30.0], model="rigid").feasible == everything
    # ... and beyond them at every λ: the empty set.
    assert scale(heavy, traj, [1.0, 30.0]).feasible.is_empty


def test_a_joint_that_stays_put_has_zero_derivatives() -> None:
    from scipy.interpolate import make_interp_spline

    times = np.array([0.0, 0.7, 1.5, 2.0])
    pts = np.array([[0.3, 0.0], [0.3, 1.0], [0.3, -0.5], [0.3, 0.2]])
    traj = SplineTrajectory(times, pts)
    t = np.linspace(0.0, 2.0, 57)
    d = traj.derivatives(t)
    assert np.all(d[1:, :, 0] == 0.0) and np.all(d[0, :, 0] == 0.3)
    # The moving joint is scipy's interpolating spline (an independent fit of joint 2 alone).
    zeros = [(1, np.zeros(1)), (2, np.zeros(1))]
    ref = make_interp_spline(times, pts[:, 1:], k=5, bc_type=(zeros, zeros))
    for k in range(5):
        assert d[k, :, 1] == pytest.approx(ref(t, nu=k)[:, 0], rel=1e-9, abs=1e-9)
    assert traj.spline(t)[:, 1] == pytest.approx(d[0, :, 1], abs=1e-15)


def test_sampled_positions_of_a_joint_that_stays_put() -> None:
    from dynscale.trajectory import fit_samples

    t = np.linspace(0.0, 2.0, 41)
    q = np.column_stack([np.full(t.size, -0.4), np.sin(t)])
    traj = fit_samples(t, q)
    d = traj.derivatives(np.linspace(0.0, 2.0, 77))
    assert np.all(d[0, :, 0] == -0.4) and np.all(d[1:, :, 0] == 0.0)
    assert d[1, :, 1] == pytest.approx(np.cos(np.linspace(0.0, 2.0, 77)), abs=1e-5)


# -- issue 17: sizes, [U], booleans and file names at the Python boundary ---------------------


def test_samples_beyond_memory_are_refused_saying_how_much(case, monkeypatch) -> None:
    """Not a MemoryError from numpy: the input-check kit refuses the count, naming it."""
    from dynscale import _checks

    monkeypatch.setattr(_checks, "machine_memory", lambda: 16 * 2**30)
    need = 10**12 * 2 * 1000 / 2**30  # samples x joints x bytes per sample and joint, GiB
    most = 16 * 2**30 // 2000
    with raises(ValueError, "samples: expected at most about") as info:
        scale(case.robot, case.trajectory, case.limits, samples=10**12)
    assert str(info.value) == (
        f"samples: expected at most about {most:.3g} samples for 2 joints (this machine has 16 "
        f"GiB of memory), got 1e+12, which would need about {need:.3g} GiB"
    )
    with raises(ValueError, "got an integer of about 401 digits"):
        scale(case.robot, case.trajectory, case.limits, samples=10**400)


def test_a_motion_beyond_memory_is_refused(case) -> None:
    result = scale(case.robot, case.trajectory, case.limits, samples=11)
    with raises(ValueError, "lam, rate: expected at most about"):
        result.motion(1e-6)  # 1e9 samples
    with raises(ValueError, "got inf samples"):
        result.motion(1e-320)  # T/λ overflows
    with raises(ValueError, "got 1e+12 samples (T/λ = 1 s at 1e+12 Hz)"):
        result.motion(1.0, rate=1e12)
    with raises(ValueError, "lam: expected a scaling whose derivatives λʰ q⁽ʰ⁾ (h ≤ 4) stay"):
        result.motion(1e300, rate=1e-300)  # 2 samples, but λ⁴ overflows


@pytest.mark.parametrize("value", [True, False, np.True_])
def test_booleans_are_no_lambda_or_rate(case, value) -> None:
    result = scale(case.robot, case.trajectory, case.limits, samples=11)
    with raises(TypeError, f"lam: expected a positive number, got {value!r}"):
        result.motion(value)
    with raises(TypeError, f"rate: expected a positive number, got {value!r}"):
        result.motion(1.0, rate=value)


@pytest.mark.parametrize(
    "limits",
    [[90.0], MotorTorque([90.0]), MotorTorque([90.0], [-90.0]), Velocity([3.0])],
)
def test_one_value_in_an_array_is_no_bound_for_all_joints(case, limits) -> None:
    """One rule with job files: a number for all joints, or one value per joint."""
    with raises(ValueError, "(one value in an array; give the number") as info:
        scale(case.robot, case.trajectory, limits, samples=11)
    assert "itself for all joints)" in str(info.value)


def test_one_number_is_the_bound_of_every_joint(case) -> None:
    one = scale(case.robot, case.trajectory, MotorTorque(90.0), samples=21)
    each = scale(case.robot, case.trajectory, MotorTorque([90.0, 90.0]), samples=21)
    assert one.feasible == each.feasible and one.lambda_max > 0


@pytest.mark.parametrize("path", [123, None, b"case1.toml", ["case1.toml"]])
def test_load_job_names_a_path_that_is_no_file_name(path) -> None:
    from dynscale.jobs import load_job

    with raises(TypeError, "path: expected the name of a job file (str or Path), got"):
        load_job(path)


class _WrongShape:
    """A user's trajectory that says 2 joints and returns ``joints`` columns (and
    ``samples`` rows, whatever the times asked): the compiled kernels would read past it."""

    duration, dof = 1.0, 2

    def __init__(self, joints: int, samples: int | None = None) -> None:
        self.joints, self.samples = joints, samples

    def derivatives(self, t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.zeros((5, self.samples or t.size, self.joints))
        out[0], out[1] = 0.3, 0.1
        return out


@pytest.mark.parametrize(
    ("joints", "samples", "got"),
    [
        (1, None, "(5, 51, 1)"),
        (3, None, "(5, 51, 3)"),
        (8, None, "(5, 51, 8)"),
        (2, 1, "(5, 1, 2)"),
    ],
)
def test_a_trajectory_whose_derivatives_have_another_shape_is_refused(joints, samples, got):
    # Before: Λ of the wrong joints (1 or 3 columns), all samples but one at rest (1 row), or
    # a segmentation fault (8 columns).
    traj = _WrongShape(joints, samples)
    expected = "trajectory: expected derivatives of shape (5, 51, 2)"
    with raises(dynscale.InputError, expected) as err:
        scale(planar_2r(), traj, [90.0, 30.0], samples=51)
    assert got in str(err.value)
    with raises(dynscale.InputError, "trajectory: expected derivatives of shape (5, "):
        dynscale.scale_certified(planar_2r(), traj, [90.0, 30.0])


def test_dynamics_jets_refuses_a_column_count_other_than_the_joints():
    with raises(
        dynscale.InputError, "derivs: expected q and 4 derivatives (5, S, 2), got (5, 4, 7)"
    ):
        dynscale.dynamics_jets(planar_2r(), np.ones((5, 4, 7)))


def test_lambda_polynomials_refuses_an_unknown_model(case):
    derivs = case.trajectory.derivatives(np.linspace(0.0, case.trajectory.duration, 5))
    jets = dynscale.dynamics_jets(case.robot, derivs)
    with raises(dynscale.InputError, "model: expected one of 'elastic', 'rigid', got 'Rigid'"):
        dynscale.lambda_polynomials(case.robot, derivs, jets, "Rigid")


def test_scaled_quantity_refuses_a_name_not_in_the_table(case):
    res = scale(case.robot, case.trajectory, case.limits, samples=11)
    for name in ("bogus", "model"):
        with raises(dynscale.InputError, "name: expected one of 'torque', "):
            res.scaled_quantity(1.0, name)


@pytest.mark.parametrize(
    ("s", "values", "message"),
    [
        ([0.0, np.nan, 1.0], [1.0, 2.0, 3.0], "s: expected increasing values from 0 to 1"),
        ([0.0, 0.5, 1.0], [1.0, np.inf, 3.0], "values: expected finite values, got inf"),
    ],
)
def test_path_profile_refuses_nan_points_and_infinite_values(s, values, message):
    # A NaN in s passed the increasing check (NaN ≤ 0 is false) and failed later, at the
    # limit's rows, under another name.
    with raises(dynscale.InputError, message):
        dynscale.PathProfile(s, values)


@pytest.mark.parametrize("duration", [1e100, 1e80, 1.01e9, 9.9e-7, 1e-90])
@pytest.mark.parametrize("kind", ["RestToRest", "ConstantVelocity", "PathRestToRest"])
def test_durations_beyond_the_float_range_are_refused(kind, duration) -> None:
    """Beyond 1e-6 to 1e9 s the derivatives (T⁻⁴) and the λ-polynomials near the range of a
    double: at 1e100 s T⁻⁴ underflowed to the rigid answer, marked certified; at 1e80 s
    Λ = (0, ∞); at 1e-90 s a NaN in derivative 4 that did not name the duration."""
    from dynscale.trajectory import PathRestToRest

    build = {
        "RestToRest": lambda d: RestToRest([0, 0], [1, 2], d),
        "ConstantVelocity": lambda d: ConstantVelocity([0, 0], [1, 2], d),
        "PathRestToRest": lambda d: PathRestToRest(SplineTrajectory([0, 1], [[0], [1]]), d),
    }[kind]
    with raises(ValueError, "duration: expected a duration in [1e-06, 1e+09] s") as info:
        build(duration)
    assert str(info.value).endswith(f"got {duration:g}")


@pytest.mark.parametrize("duration", [1e-6, 1e9])
def test_durations_at_the_ends_scale_exactly(duration) -> None:
    """Λ(cT) = c Λ(T) holds at both ends of the accepted durations, for both models."""
    robot, limits = planar_2r(), [90.0, 30.0]
    q0, qf = np.radians([-90, 0]), np.radians([30, 60])
    for model in ("elastic", "rigid"):
        unit = scale(robot, RestToRest(q0, qf, 1.0), limits, samples=51, model=model)
        got = scale(robot, RestToRest(q0, qf, duration), limits, samples=51, model=model)
        assert got.lambda_max == pytest.approx(duration * unit.lambda_max, rel=1e-9)
