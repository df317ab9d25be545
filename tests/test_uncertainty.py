"""Robust scaling over parameter boxes (issue 21), against independent oracles.

* brute force: the robust Λ of the 2R arm equals the intersection of the Λ of every model
  that puts each joint's K, J, Fθ, Fq independently at either end of its range and the
  payload at either end of its range (2^(4n+1) = 512 models, each scaled on its own);
* the law: every point of a random box has a certified Λ that contains the robust one;
* a box shrunk to a point gives that point's own Λ exactly.
"""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import dynscale as ds
from dynscale.intervals import IntervalSet
from dynscale.uncertainty import FACTOR_KINDS, vertex_models

FAST = settings(
    max_examples=4, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
SLOW = settings(max_examples=3, deadline=None, suppress_health_check=[HealthCheck.too_slow])

TRAJ = ds.RestToRest(np.radians([-90, 0]), np.radians([30, 60]), 1.0)


def arm(**params) -> ds.ElasticRobot:
    """The 2R arm under gravity with friction on both sides (every kind of the box counts)."""
    values = {"stiffness": [100.0, 80.0], "rotor_inertia": [0.05, 0.04]}
    values |= {"link_friction": [0.3, 0.2], "motor_friction": [0.2, 0.4]} | params
    return ds.planar_2r(gravity=True, **values)


LIMITS = (
    ds.MotorTorque([90.0, 40.0]),
    ds.MotorVelocity([6.0, 8.0]),
    ds.Deflection([0.3, 0.3]),
)
BOX = ds.Uncertainty(
    stiffness=[[0.8, 1.2], [0.7, 1.1]],
    rotor_inertia=[0.9, 1.1],
    motor_friction=[0.5, 1.5],
    link_friction=[[0.8, 1.0], [0.5, 2.0]],
    payload_mass=[0.0, 1.5],
    payload_com=[0.25, 0.0, 0.0],
    payload_inertia=[0.004, 0.006, 0.01],
)


def point_robot(base: ds.ElasticRobot, box: ds.Uncertainty, factors: dict, mass: float):
    """The robot at one point of the box: each kind's factor per joint, the payload's mass."""
    robot = ds.ElasticRobot.from_model(
        base.model,
        **{k: np.asarray(getattr(base, k)) * factors[k] for k in FACTOR_KINDS},
        gravity=base.gravity,
    )
    if mass == 0:
        return robot
    hi = float(box.payload_mass[1])
    inertia = np.asarray(box.payload_inertia) * mass / hi
    return ds.with_payload(robot, mass, com=box.payload_com, inertia=inertia)


def contains(outer: IntervalSet, inner: IntervalSet, rtol: float) -> bool:
    """Whether every interval of ``inner``, shrunk by ``rtol`` at both ends, is in ``outer``."""
    for lo, hi in inner:
        a, b = lo * (1 + rtol), hi * (1 - rtol) if np.isfinite(hi) else hi
        if not any(x <= a and b <= y for x, y in outer):
            return False
    return True


def same_sets(a: IntervalSet, b: IntervalSet, rtol: float) -> bool:
    if len(a) != len(b):
        return False
    x, y = np.concatenate([a.lo, a.hi]), np.concatenate([b.lo, b.hi])
    return bool(np.allclose(x, y, rtol=rtol, atol=0.0))


# -- the brute force --------------------------------------------------------------------------


def test_robust_set_is_the_intersection_over_every_corner_of_every_joint():
    base = arm()
    times = np.linspace(0.0, TRAJ.duration, 41)
    robust = ds.scale(base, TRAJ, LIMITS, samples=times, uncertainty=BOX)
    dof = base.dof
    ranges = {k: BOX.factors(k, dof) for k in FACTOR_KINDS}
    expected = IntervalSet.positive()
    per_joint = [IntervalSet.positive() for _ in range(dof)]
    count = 0
    # each joint's four factors independently at either end: 2^(4n) corners, times 2 masses
    for bits in itertools.product((0, 1), repeat=4 * dof):
        factors = {
            k: np.array([ranges[k][j, bits[4 * j + i]] for j in range(dof)])
            for i, k in enumerate(FACTOR_KINDS)
        }
        for mass in BOX.payload_mass:
            res = ds.scale(
                point_robot(base, BOX, factors, float(mass)), TRAJ, LIMITS, samples=times
            )
            expected = expected & res.feasible
            per_joint = [p & q for p, q in zip(per_joint, res.per_joint, strict=True)]
            count += 1
    assert count == 512
    assert robust.vertices == 32  # 2^5 vertex models stand for the 512
    assert not expected.is_empty and expected.sup < robust.nominal.lambda_max
    assert same_sets(robust.feasible, expected, 1e-12), (robust.feasible, expected)
    for got, want in zip(robust.per_joint, per_joint, strict=True):
        assert same_sets(got, want, 1e-12), (got, want)


def test_pruning_leaves_out_rows_but_not_the_answer():
    """Most vertex rows are implied before the root solves; the sets are those of all rows."""
    base = arm()
    res = ds.scale(base, TRAJ, LIMITS, samples=101, uncertainty=BOX)
    all_rows = 32 * 101 * 2 * len(LIMITS)
    solved = res.rows.coeffs.shape[0]
    assert solved < all_rows / 4, (solved, all_rows)
    vertices = vertex_models(BOX, base, "elastic")
    want = IntervalSet.positive()
    for v in vertices:
        want = want & ds.scale(v.robot, TRAJ, LIMITS, samples=101).feasible
    assert same_sets(res.feasible, want, 1e-12)


def crossed_arm() -> ds.ElasticRobot:
    """Two crossed axes (z, then x) through one point, link 2's centre of mass on both: a
    still joint 1 feels nothing of joint 2's motion, until a payload off the axes couples
    them."""
    model = pin.Model()
    diag = (np.diag([0.01, 0.01, 0.02]), np.diag([0.05, 0.03, 0.03]))
    parent = 0
    for k, (joint, mass) in enumerate(((pin.JointModelRZ(), 1.0), (pin.JointModelRX(), 2.0))):
        parent = model.addJoint(parent, joint, pin.SE3.Identity(), f"j{k + 1}")
        model.appendBodyToJoint(parent, pin.Inertia(mass, np.zeros(3), diag[k]), pin.SE3.Identity())
        model.addJointFrame(parent)
    return ds.ElasticRobot.from_model(model, stiffness=100.0, rotor_inertia=0.05)


def test_a_joint_whose_set_has_no_upper_end_keeps_the_rows_other_vertices_need():
    """The nominal joint 1 is still and uncoupled: its set is (0, ∞), so its rows of the
    payload vertex are pruned against B = ∞, where a torque polynomial whose every
    coefficient is within 2 N·m still grows past it (once taken as never reached). The
    robust Λ is the intersection of the vertex models' Λ, each scaled on its own, and
    joint 1 sets it."""
    robot = crossed_arm()
    traj = ds.RestToRest(np.array([0.0, -0.5]), np.array([0.0, 1.0]), 1.0)
    box = ds.Uncertainty(payload_mass=[0.0, 2.0], payload_com=[0.2, 0.3, 0.0], payload_frame="j2")
    limits = ds.MotorTorque([2.0, 20.0])
    robust = ds.scale(robot, traj, limits, samples=101, uncertainty=box)
    assert robust.nominal.per_joint[0].sup == np.inf
    want = ds.IntervalSet.positive()
    for v in vertex_models(box, robot, "elastic"):
        want = want & ds.scale(v.robot, traj, limits, samples=101).feasible
    assert same_sets(robust.feasible, want, 1e-12), (robust.feasible, want)
    assert robust.lambda_max == pytest.approx(1.16062, rel=1e-5)
    assert robust.lambda_max == robust.per_joint[0].sup < robust.per_joint[1].sup


# -- a box shrunk to a point ------------------------------------------------------------------


def test_a_box_of_one_point_is_that_model_exactly():
    base = arm()
    one = ds.Uncertainty(stiffness=[1.0, 1.0], rotor_inertia=[1.0, 1.0], payload_mass=[0.0, 0.0])
    robust = ds.scale_certified(base, TRAJ, LIMITS, uncertainty=one)
    nominal = ds.scale_certified(base, TRAJ, LIMITS)
    assert robust.vertices == 1
    np.testing.assert_array_equal(robust.feasible.lo, nominal.feasible.lo)
    np.testing.assert_array_equal(robust.feasible.hi, nominal.feasible.hi)
    for a, b in zip(robust.per_joint, nominal.per_joint, strict=True):
        np.testing.assert_array_equal(np.r_[a.lo, a.hi], np.r_[b.lo, b.hi])
    # a point away from the nominal: the model at that point, exactly
    shifted = ds.Uncertainty(stiffness=[0.9, 0.9], motor_friction=[2, 2], payload_mass=[1, 1])
    got = ds.scale_certified(base, TRAJ, LIMITS, uncertainty=shifted)
    factors = {k: np.ones(2) for k in FACTOR_KINDS} | {
        "stiffness": np.full(2, 0.9),
        "motor_friction": np.full(2, 2.0),
    }
    want = ds.scale_certified(point_robot(base, shifted, factors, 1.0), TRAJ, LIMITS)
    np.testing.assert_array_equal(got.feasible.hi, want.feasible.hi)
    np.testing.assert_array_equal(got.feasible.lo, want.feasible.lo)
    assert got.certified and want.certified


# -- the law ----------------------------------------------------------------------------------


@st.composite
def boxes(draw):
    """A random box around the 2R arm's parameters (some kinds absent, some per joint)."""
    ranges = {}
    for kind in FACTOR_KINDS:
        if draw(st.booleans()):
            lo = draw(st.floats(0.5, 1.0))
            hi = draw(st.floats(1.0, 1.6))
            ranges[kind] = [lo, hi] if draw(st.booleans()) else [[lo, hi], [lo, 1.0]]
    mass = draw(st.one_of(st.none(), st.floats(0.0, 2.0)))
    payload = {} if mass is None else {"payload_mass": [0.0, mass], "payload_com": [0.2, 0, 0]}
    return ds.Uncertainty(**ranges, **payload)


def _interior(rng: np.random.Generator, box: ds.Uncertainty, dof: int) -> tuple[dict, float]:
    factors = {}
    for kind in FACTOR_KINDS:
        f = box.factors(kind, dof)
        factors[kind] = rng.uniform(f[:, 0], f[:, 1])
    mass = 0.0 if box.payload_mass is None else float(rng.uniform(*box.payload_mass))
    return factors, mass


def _law(box: ds.Uncertainty, points: int, seed: int) -> None:
    base = arm()
    robust = ds.scale_certified(base, TRAJ, LIMITS, uncertainty=box)
    assert robust.certified
    rtol = 4 * robust.tolerance
    assert contains(robust.nominal.feasible, robust.feasible, rtol)  # the nominal is a point
    rng = np.random.default_rng(seed)
    for _ in range(points):
        factors, mass = _interior(rng, box, base.dof)
        point = ds.scale_certified(point_robot(base, box, factors, mass), TRAJ, LIMITS)
        assert point.certified
        assert contains(point.feasible, robust.feasible, rtol), (factors, mass, point.feasible)


@FAST
@given(boxes(), st.integers(0, 2**32 - 1))
def test_every_point_of_the_box_holds_the_robust_set(box, seed):
    _law(box, 8, seed)


@pytest.mark.slow
@SLOW
@given(boxes(), st.integers(0, 2**32 - 1))
def test_every_point_of_the_box_holds_the_robust_set_1000_points(box, seed):
    _law(box, 1000, seed)


# -- what sets an end, and what is refused ----------------------------------------------------


def test_each_end_names_its_vertex_and_the_nominal_is_beside_it():
    res = ds.scale_certified(arm(), TRAJ, LIMITS, uncertainty=BOX)
    upper = [e for e in res.ends if e.end == "upper"][-1]
    assert upper.lam == res.lambda_max
    text = upper.describe()
    assert "payload" in text or "K =" in text, text
    assert res.lambda_max < res.nominal.lambda_max
    shown = str(res)
    assert "robust over K ∈" in shown and "32 vertex models" in shown and "nominal Λ = " in shown
    data = res.to_dict()
    assert data["nominal"]["lambda_max"] == res.nominal.lambda_max
    assert data["uncertainty"]["vertex_models"] == 32


def test_kinds_that_change_nothing_add_no_vertex():
    robot = ds.planar_2r()  # no friction: the friction ranges scale zeros
    box = ds.Uncertainty(stiffness=[0.8, 1.2], motor_friction=[0.5, 2.0])
    assert len(vertex_models(box, robot, "elastic")) == 2
    assert len(vertex_models(box, robot, "rigid")) == 1  # no K in the rigid model


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"stiffness": [1.2, 0.8]}, "stiffness: expected ranges with lo <= hi, got [1.2, 0.8]"),
        ({"rotor_inertia": [0.0, 1.0]}, "rotor_inertia: expected positive finite factors"),
        ({"link_friction": [1, 2, 3]}, "link_friction: expected a range [lo, hi] or one range"),
        ({"payload_mass": [-1, 2]}, "payload_mass: expected [lo, hi] kg with 0 <= lo <= hi"),
        (
            {"payload_mass": [0, 1], "payload_com": [[0, 0, 0], [0.1, 0, 0]]},
            "payload_com: expected one centre of mass (3 values, m), got a range",
        ),
        ({"payload_inertia": [1.0, 0.1, 0.1]}, "payload_inertia: expected principal moments"),
    ],
)
def test_bad_boxes_are_refused_naming_the_field(kwargs, message):
    with pytest.raises(ds.InputError) as info:
        ds.Uncertainty(**kwargs)
    assert message in str(info.value)


def test_one_range_in_a_list_holds_for_every_joint():
    # [[lo, hi]] is one range for all joints, as the refusal of 3 ranges for 2 joints says
    # ("expected 1 or 2 ranges"): its robust Λ is the intersection over the 4 corner models
    base = arm()
    times = np.linspace(0.0, TRAJ.duration, 41)
    box = ds.Uncertainty(stiffness=[[0.8, 1.2]], rotor_inertia=[[0.9, 1.1]])
    robust = ds.scale(base, TRAJ, LIMITS, samples=times, uncertainty=box)
    expected = IntervalSet.positive()
    for k, j in itertools.product((0.8, 1.2), (0.9, 1.1)):
        corner = base.with_parameters(
            stiffness=base.stiffness * k, rotor_inertia=base.rotor_inertia * j
        )
        expected = expected & ds.scale(corner, TRAJ, LIMITS, samples=times).feasible
    assert robust.vertices == 4
    assert str(box) == "K ∈ [0.8, 1.2] K₀, J ∈ [0.9, 1.1] J₀"
    assert expected.sup < robust.nominal.lambda_max
    assert same_sets(robust.feasible, expected, 1e-12), (robust.feasible, expected)


def test_a_box_that_does_not_fit_the_robot_is_refused():
    robot = ds.planar_2r()
    with pytest.raises(ds.InputError, match=r"stiffness: expected 1 or 2 ranges \[lo, hi\]"):
        ds.scale(robot, TRAJ, [90, 30], uncertainty=ds.Uncertainty(stiffness=[[1, 1]] * 3))
    with pytest.raises(ds.InputError, match="payload_frame: expected a link of the model"):
        box = ds.Uncertainty(payload_mass=[0, 1], payload_frame="nowhere")
        ds.scale(robot, TRAJ, [90, 30], uncertainty=box)
    with pytest.raises(ds.InputTypeError, match=r"uncertainty: expected a dynscale\.Uncertainty"):
        ds.scale(robot, TRAJ, [90, 30], uncertainty={"stiffness": [0.8, 1.2]})
