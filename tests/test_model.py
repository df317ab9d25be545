"""The robot model: built-in arm, constructor checks, frozen data."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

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


# -- invalid physics in URDF files (issue 8, item 3) --------------------------------------------

_URDF = """<?xml version="1.0"?>
<robot name="tiny">
  <link name="base"/>
  <link name="arm">
    <inertial><origin xyz="0.1 0 0"/><mass value="{mass}"/>
      <inertia ixx="{ixx}" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="tool">
    <inertial><origin xyz="0 0 0"/><mass value="0.5"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="arm"/><axis xyz="{axis}"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="arm"/><child link="tool"/><origin xyz="0.2 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/>{extra}
  </joint>
</robot>
"""


def _urdf(tmp_path, **fields) -> str:
    values = {"mass": "1", "ixx": "0.01", "axis": "0 0 1", "extra": ""} | fields
    path = tmp_path / "tiny.urdf"
    path.write_text(_URDF.format(**values))
    return str(path)


def _load(path: str, **kwargs) -> ds.ElasticRobot:
    return ds.ElasticRobot.from_urdf(path, stiffness=100.0, rotor_inertia=0.01, **kwargs)


def test_a_valid_urdf_with_a_point_mass_loads(tmp_path):
    robot = _load(_urdf(tmp_path))
    assert robot.joint_names == ("shoulder", "elbow")
    assert robot.tree.mass.tolist() == [1.0, 0.5]
    assert robot.tree.inertia[1].tolist() == np.zeros((3, 3)).tolist()  # a point mass is valid


@pytest.mark.parametrize(
    ("fields", "what", "message"),
    [
        ({"mass": "-1"}, "link 'arm'", "expected a finite mass ≥ 0 kg, got '-1'"),
        ({"mass": "nan"}, "link 'arm'", "expected a finite mass ≥ 0 kg, got 'nan'"),
        ({"mass": "1kg"}, "link 'arm'", "expected a finite mass ≥ 0 kg, got '1kg'"),
        (
            {"ixx": "-0.001"},
            "link 'arm'",
            "expected a positive semi-definite inertia, got principal moments "
            "[-0.001, 0.01, 0.01] kg m²",
        ),
        (
            {"ixx": "0.03"},
            "link 'arm'",
            "expected principal moments that satisfy the triangle inequality, got "
            "[0.01, 0.01, 0.03] kg m²",
        ),
        ({"axis": "0 0 0"}, "joint 'shoulder'", "expected a joint axis of nonzero length"),
        ({"axis": "0 0 x"}, "joint 'shoulder'", "expected a joint axis of 3 finite numbers"),
        (
            {"extra": '<mimic joint="shoulder" multiplier="2"/>'},
            "joint 'elbow'",
            "expected independent joints, got a <mimic> joint that follows 'shoulder'",
        ),
    ],
)
def test_invalid_physics_in_a_urdf_is_refused(tmp_path, fields, what, message):
    path = _urdf(tmp_path, **fields)
    with pytest.raises(ds.InputError) as info:
        _load(path)
    assert str(info.value).startswith(f"urdf: {what} in {path!r}: {message}")


def test_the_triangle_inequality_holds_at_equality(tmp_path):
    # A thin rod: ixx = iyy + izz exactly is a valid (limiting) inertia.
    robot = _load(_urdf(tmp_path, ixx="0.02"))
    assert robot.tree.inertia[0, 0, 0] == pytest.approx(0.02)


def test_a_mimic_joint_locked_with_its_leader_is_accepted(tmp_path):
    path = _urdf(tmp_path, extra='<mimic joint="shoulder"/>')
    with pytest.raises(ds.InputError, match="lock both with locked_joints"):
        _load(path, locked_joints=("elbow",))  # the follower alone is not enough
    model = ds.model.read_urdf(path, locked_joints=("shoulder", "elbow"))
    assert model.nq == 0


_PARAMETER = st.floats(-1.0, 1.0) | st.sampled_from([0.0, 1e-16, -1e-16, np.inf, np.nan])


@settings(max_examples=60, deadline=None)
@given(st.lists(st.lists(_PARAMETER, min_size=10, max_size=10), min_size=2, max_size=2))
def test_bodies_are_refused_exactly_as_inertia_problem_says(bodies):
    """check_inertias tests every body at once; it refuses a model exactly when
    inertia_problem (without the triangle inequality) or a centre of mass that is not finite
    finds something wrong with a body, and names the first such body with that message.
    Bodies from dynamic parameters [m, m c, I at the origin]: negative, zero (c = m c / 0)
    and NaN masses, indefinite and infinite inertias, all of which pin.Inertia takes so."""
    model = ds.planar_2r().model
    expected = None
    for joint, params in enumerate(bodies, start=1):
        body = pin.Inertia.FromDynamicParameters(np.array(params))
        model.inertias[joint] = body
        problem = ds.model.inertia_problem(
            float(body.mass), np.asarray(body.inertia), triangle=False
        )
        if problem is None and not np.isfinite(body.lever).all():
            problem = f"expected a finite centre of mass, got {np.asarray(body.lever).tolist()}"
        if expected is None and problem is not None:
            expected = f"joint 'joint{joint}' (link 'link{joint}'): {problem}"
    if expected is None:
        ds.model.check_inertias(model)
    else:
        with pytest.raises(ds.InputError) as info:
            ds.model.check_inertias(model)
        assert str(info.value) == expected


def test_invalid_physics_in_code_is_refused():
    model = ds.planar_2r().model
    model.inertias[2] = pin.Inertia(-1.0, np.zeros(3), np.eye(3) * 0.01)
    with pytest.raises(ds.InputError, match=r"joint 'joint2' \(link 'link2'\): expected a finite"):
        ds.ElasticRobot.from_model(model, stiffness=100.0, rotor_inertia=0.05)
    model = ds.planar_2r().model
    # pin.Inertia refuses this; dynamic parameters [m, m c, I_origin] do not
    params = np.array([1.0, 0.0, 0.0, 0.0, -0.1, 0.0, 0.1, 0.0, 0.0, 0.1])
    model.inertias[1] = pin.Inertia.FromDynamicParameters(params)
    with pytest.raises(ds.InputError, match=r"joint 'joint1' \(link 'link1'\): .*semi-definite"):
        ds.ElasticRobot.from_model(model, stiffness=100.0, rotor_inertia=0.05)
    model = pin.Model()
    joint = pin.JointModelRevoluteUnaligned(0.0, 0.0, 0.0)
    jid = model.addJoint(0, joint, pin.SE3.Identity(), "spin")
    model.appendBodyToJoint(jid, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3.Identity())
    with pytest.raises(ds.InputError, match=r"joint 'spin': expected a joint axis of nonzero"):
        ds.ElasticRobot.from_model(model, stiffness=1.0, rotor_inertia=1.0)


def test_the_urdf_parser_prints_nothing(tmp_path, capfd):
    # Well-formed XML that urdfdom refuses (a revolute joint needs <limit>): its multi-line
    # diagnostics must not reach the terminal; the error says what failed, in one message.
    path = _urdf(tmp_path).replace("tiny.urdf", "nolimit.urdf")
    text = _URDF.format(mass="1", ixx="0.01", axis="0 0 1", extra="")
    Path(path).write_text(
        text.replace('<limit lower="-3" upper="3" effort="10" velocity="1"/>', "")
    )
    with pytest.raises(ds.InputError, match="urdf: could not parse"):
        _load(path)
    _load(_urdf(tmp_path))
    out, err = capfd.readouterr()
    assert (out, err) == ("", "")


def test_a_job_file_refuses_invalid_physics(tmp_path):
    from dynscale.io import JobFileError
    from dynscale.jobs import job_from_dict

    _urdf(tmp_path, mass="nan")
    data = {
        "robot": {"urdf": "tiny.urdf", "gravity": False},
        "elasticity": {"stiffness": 100.0, "rotor_inertia": 0.05},
        "trajectory": {"type": "rest_to_rest", "q0": [0, 0], "qf": [1, 1], "duration": 1.0},
        "limits": {"torque": [90, 30]},
    }
    with pytest.raises(JobFileError, match=r"^robot\.urdf: link 'arm' in '.*': expected a finite"):
        job_from_dict(data, base=tmp_path)
