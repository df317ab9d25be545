"""Coulomb friction (issue 22): the feasible sets against a brute-force λ scan of the drive
model evaluated by direct inverse dynamics (tests/oracles/drives.py), a sympy 1-DoF oracle,
and the laws (Fc → 0, refusals)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import dynscale as ds
from dynscale.coulomb import FREE_KINDS, LINK_KINDS
from dynscale.limits import KINDS
from oracles import drives
from test_laws import chain, motion

CASE_I = ds.RestToRest(np.radians([-90, 0]), np.radians([30, 60]), 1.0)
AMBIGUOUS = 1e-6  # oracle margins this close to 0 are left undecided (its round-off)


def scan(result, robot, traj, torque, lams, *, model="elastic", jets=drives.sympy_jets, **kw):
    """λ of the grid where the oracle decides, and whether each is feasible there."""
    times = result.times
    decided, feasible = [], []
    for lam in lams:
        m = drives.margin(robot, traj, times, lam, torque, model=model, jets=jets, **kw)
        if abs(m) > AMBIGUOUS:
            decided.append(lam)
            feasible.append(m > 0)
    return np.array(decided), np.array(feasible)


def assert_matches(result, robot, traj, torque, lams, **kw):
    decided, feasible = scan(result, robot, traj, torque, lams, **kw)
    assert decided.size > 0.9 * len(lams)
    got = result.feasible.contains(decided)
    wrong = decided[got != feasible]
    assert wrong.size == 0, f"Λ = {result.feasible}, oracle disagrees at λ = {wrong[:5]}"
    return feasible


def sign_changes(robot, traj, times, lams, jets=drives.sympy_jets) -> int:
    """(sample, joint) pairs whose θ̇ changes sign between λ of the grid."""
    signs = np.array(
        [np.sign(drives.motor_velocity(robot, traj, times, lam, jets=jets)) for lam in lams]
    )
    return int(np.sum((signs > 0).any(axis=0) & (signs < 0).any(axis=0)))


@pytest.mark.parametrize(
    ("gravity", "limits", "coulomb", "lams"),
    [
        (False, [90.0, 30.0], {"motor_coulomb": [2.0, 1.0]}, np.linspace(0.05, 4.0, 240)),
        (False, [90.0, 30.0], {"link_coulomb": [2.0, 1.0]}, np.linspace(0.05, 4.0, 240)),
        (
            False,
            [90.0, 30.0],
            {"motor_coulomb": 1.5, "link_coulomb": 0.5},
            np.linspace(0.05, 4.0, 240),
        ),
        (
            True,
            [12.0, 4.0],
            {"motor_coulomb": [0.3, 0.2], "link_coulomb": 0.1},
            np.linspace(0.05, 1.2, 240),
        ),
    ],
)
def test_2r_sets_equal_the_brute_force_scan(gravity, limits, coulomb, lams):
    robot = ds.planar_2r(gravity=gravity, link_friction=0.01, motor_friction=0.02, **coulomb)
    result = ds.scale(robot, CASE_I, limits, samples=41)
    feasible = assert_matches(result, robot, CASE_I, np.array(limits), lams)
    assert feasible.any() and not feasible.all()
    # the friction matters: the set differs from the one without it
    plain = ds.scale(
        ds.planar_2r(gravity=gravity, link_friction=0.01, motor_friction=0.02),
        CASE_I,
        limits,
        samples=41,
    )
    assert not plain.feasible.isclose(result.feasible, rtol=1e-4)


def test_2r_motor_velocity_changes_sign_with_lambda_and_sets_match():
    """A fast case where θ̇ reverses with λ at many samples (the spring's τ̇_L term, λ³,
    against λ q̇): the λ axis is split there and each piece is exact."""
    robot = ds.planar_2r(stiffness=[30.0, 20.0], motor_coulomb=[3.0, 2.0])
    limits = [200.0, 80.0]
    lams = np.linspace(0.05, 6.0, 300)
    result = ds.scale(robot, CASE_I, limits, samples=41)
    assert sign_changes(robot, CASE_I, result.times, lams) > 5
    feasible = assert_matches(result, robot, CASE_I, np.array(limits), lams)
    assert feasible.any() and not feasible.all()
    assert result.rows.coulomb is not None and np.count_nonzero(result.rows.coulomb) > 0


def test_rigid_model_takes_both_frictions_on_the_link_velocity():
    robot = ds.planar_2r(motor_coulomb=[2.0, 1.0], link_coulomb=[1.0, 0.5])
    result = ds.scale(robot, CASE_I, [90.0, 30.0], samples=41, model="rigid")
    lams = np.linspace(0.05, 4.0, 240)
    assert_matches(result, robot, CASE_I, np.array([90.0, 30.0]), lams, model="rigid")


def test_transmission_torque_and_deflection_limits_hold_the_link_friction():
    robot = ds.planar_2r(link_coulomb=[3.0, 1.0])
    limits = [ds.MotorTorque([90.0, 30.0]), ds.TransmissionTorque([40.0, 12.0])]
    result = ds.scale(robot, CASE_I, limits, samples=41)
    lams = np.linspace(0.05, 4.0, 240)
    assert_matches(
        result, robot, CASE_I, np.array([90.0, 30.0]), lams, transmission=np.array([40.0, 12.0])
    )
    # at rest (t = 0: q̇ = 0) the static friction may be ±Fc: |g + Fc| ≤ 12 must hold there,
    # so a transmission limit just below Fc,q at rest leaves nothing
    tight = ds.scale(robot, CASE_I, [ds.TransmissionTorque([2.9, 12.0])], samples=41)
    assert tight.feasible.is_empty


@settings(max_examples=6, deadline=None, suppress_health_check=list(HealthCheck))
@given(data=st.data())
def test_random_chains_equal_the_brute_force_scan(data):
    robot = data.draw(chain(max_dof=4))
    fc = {
        "motor_coulomb": [data.draw(st.floats(0.0, 2.0)) for _ in range(robot.dof)],
        "link_coulomb": [data.draw(st.floats(0.0, 2.0)) for _ in range(robot.dof)],
    }
    robot = ds.ElasticRobot.from_model(
        robot.model,
        stiffness=robot.stiffness,
        rotor_inertia=robot.rotor_inertia,
        link_friction=robot.link_friction,
        motor_friction=robot.motor_friction,
        gravity=robot.gravity,
        **fc,
    )
    traj = data.draw(motion(robot.dof))
    if isinstance(traj, ds.ConstantVelocity):
        traj = ds.RestToRest(traj.q0, traj.qf, traj.duration)
    free = ds.scale(robot, traj, np.full(robot.dof, 1e9), samples=21)
    peak = np.max(np.abs(free.scaled_torque(1.0)), axis=0)
    torque = peak * data.draw(st.floats(0.5, 3.0)) + 1e-3
    result = ds.scale(robot, traj, torque, samples=21)
    lams = np.geomspace(0.05, 8.0, 40)
    assert_matches(result, robot, traj, torque, lams, jets=drives.pinocchio_jets)


def test_small_friction_moves_the_sets_continuously_and_zero_changes_nothing(paper_i):
    base = ds.scale(paper_i.robot, paper_i.trajectory, paper_i.limits)
    tiny = ds.planar_2r(motor_coulomb=1e-10, link_coulomb=1e-10)
    near = ds.scale(tiny, paper_i.trajectory, paper_i.limits)
    assert near.feasible.isclose(base.feasible, rtol=1e-9)
    assert near.lambda_max < base.lambda_max  # friction only takes torque away here
    zero = ds.scale(
        ds.planar_2r(motor_coulomb=0.0, link_coulomb=0.0), paper_i.trajectory, paper_i.limits
    )
    assert zero.feasible == base.feasible
    np.testing.assert_array_equal(zero.polynomials.torque, base.polynomials.torque)


def test_link_reversal_is_refused_in_the_elastic_model_with_where():
    traj = ds.SplineTrajectory([0.0, 0.5, 1.0], [[0.0, 0.0], [0.6, 0.3], [0.0, 0.6]])
    robot = ds.planar_2r(link_coulomb=[0.5, 0.0])
    with pytest.raises(
        ds.InputError,
        match=r"link_coulomb: expected joint 1 not to reverse.*between t = 0\.4\d* s and t = 0\.5",
    ):
        ds.scale(robot, traj, [90.0, 30.0])
    # joint 2 moves one way only: its link friction is fine; the rigid model takes reversals
    ds.scale(ds.planar_2r(link_coulomb=[0.0, 0.5]), traj, [90.0, 30.0])
    ds.scale(robot, traj, [90.0, 30.0], model="rigid")


def test_negative_coulomb_is_refused_naming_the_argument():
    with pytest.raises(
        ds.InputError, match=r"motor_coulomb: expected 2 non-negative values, got \[1, -1\]"
    ):
        ds.planar_2r(motor_coulomb=[1.0, -1.0])


def test_every_limit_kind_is_classified():
    assert set(KINDS) == set(LINK_KINDS) | set(FREE_KINDS)


def test_certified_and_dense_excess_see_the_friction(paper_i):
    robot = ds.planar_2r(motor_coulomb=[2.0, 1.0], stiffness=[40.0, 30.0])
    result = ds.scale_certified(robot, paper_i.trajectory, paper_i.limits, rtol=1e-6)
    assert result.certified
    lam = result.lambda_max
    # just beyond λ_max some row exceeds its bound, at it none does (the friction included)
    from dynscale._rows import excess

    assert excess(result.rows, lam).max() <= 1e-6
    assert excess(result.rows, lam * (1 + 1e-4)).max() > 0
