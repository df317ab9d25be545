"""``optimize`` with Coulomb friction (issue 22, item 4): the optimized timing checked against
oracles that share nothing with the NLP's rows: the closed-form bang-bang optimum of a 1-DoF
joint, direct inverse dynamics with sign(q̇) and sign(θ̇) on a dense grid
(tests/oracles/drives.py, the sympy 2R model), the core's certificate and the simulation."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest

import dynscale as ds
from oracles import drives

pytest.importorskip("casadi")

CASE_I = ds.RestToRest(np.radians([-90, 0]), np.radians([30, 60]), 1.0)
LIMITS = [90.0, 30.0]
FRICTION = {"motor_coulomb": [5.0, 2.5], "link_coulomb": [2.0, 1.0]}
FAST = {"levels": 1, "initial_intervals": 8}

# -- a 1-DoF joint in closed form ------------------------------------------------------------

INERTIA = 0.01 + 2.0 * 0.3**2  # the link about its axis
ROTOR, TORQUE, DISTANCE = 0.04, 10.0, 1.0


def _one_dof(**drive) -> ds.ElasticRobot:
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j")
    body = pin.Inertia(2.0, np.array([0.3, 0.0, 0.0]), np.diag([0.01] * 3))
    model.appendBodyToJoint(joint, body, pin.SE3.Identity())
    return ds.ElasticRobot.from_model(model, rotor_inertia=ROTOR, **{"stiffness": 1e4, **drive})


def bang_bang(friction: float, torque: float = TORQUE) -> float:
    """Least time of the rigid joint (inertia m = link + rotor) over DISTANCE, rest to rest,
    |u| ≤ U with u = m q̈ + Fc sign(q̇): accelerate at (U − Fc)/m, brake at (U + Fc)/m."""
    m = INERTIA + ROTOR
    a1, a2 = (torque - friction) / m, (torque + friction) / m
    return float(np.sqrt(2.0 * DISTANCE * (a1 + a2) / (a1 * a2)))


def test_one_dof_rigid_timing_approaches_the_bang_bang_law_and_grows_with_friction():
    """The friction brakes the motion, so the optimum accelerates at U − Fc but brakes at
    U + Fc: the rigid rows take sign(q̇) = sign(q'(s)) exactly, so T falls below the
    symmetric law of U − Fc (2·sqrt(D m / (U − Fc)), what rows valid for either sign
    would give) and stays above the bang-bang optimum, which no smooth timing beats."""
    path = ds.RestToRest([0.0], [DISTANCE], 1.0)
    times = []
    for fc in (0.0, 1.0, 3.0):
        robot = _one_dof(link_coulomb=fc / 3, motor_coulomb=2 * fc / 3)
        res = ds.optimize_timing(robot, path, [TORQUE], model="rigid", levels=2, simulate=False)
        assert res.success and res.certified and res.continuous, res.message
        symmetric = 2.0 * np.sqrt(DISTANCE * (INERTIA + ROTOR) / (TORQUE - fc))
        assert bang_bang(fc) <= res.T <= 1.03 * bang_bang(fc)
        if fc:
            assert res.T < symmetric - 0.5 * (symmetric - bang_bang(fc))
        times.append(res.T)
    assert times[0] < times[1] < times[2]


def test_one_dof_elastic_signed_rows_use_the_braking_friction():
    """Rows valid for either sign of θ̇ (conservative) accelerate and brake at U − Fc,θ:
    no such timing beats the bang-bang law of U − Fc,θ with the link friction alone. The
    signed rows (θ̇ > 0 on the way) brake at U + Fc,θ and do beat it; neither beats the
    exact bang-bang law (a stiff spring: the rigid law to within 1 %)."""
    path = ds.RestToRest([0.0], [DISTANCE], 1.0)
    robot = _one_dof(link_coulomb=1.0, motor_coulomb=2.0)
    signed = ds.optimize_timing(robot, path, [TORQUE], levels=2, simulate=False)
    cons = ds.optimize_timing(
        robot, path, [TORQUE], levels=2, simulate=False, coulomb="conservative"
    )
    assert signed.certified and signed.continuous and cons.certified, (signed.message, cons.message)
    assert 0.99 * bang_bang(3.0) <= signed.T < bang_bang(1.0, TORQUE - 2.0) <= 1.01 * cons.T


# -- the 2R arm, checked by direct inverse dynamics ----------------------------------------


def _arm(model: str) -> tuple[str, ds.ElasticRobot, ds.TimingResult]:
    robot = ds.planar_2r(**FRICTION)
    return model, robot, ds.optimize_timing(robot, CASE_I, LIMITS, model=model, **FAST)


@pytest.fixture(scope="module")
def rigid_run():
    return _arm("rigid")


@pytest.fixture(scope="module")
def elastic_run():
    return _arm("elastic")


def _meets_every_limit(run) -> None:
    """On a grid of 4001 points the drive model written out (tests/oracles/drives.py) with
    Fc,q sign(q̇) and Fc,θ sign(θ̇), both signs where a velocity is 0 (the ends), meets
    |u| ≤ U, with some torque at its bound (time-optimal)."""
    model, robot, res = run
    assert res.success and res.certified and res.continuous, res.message
    times = np.linspace(0.0, res.T, 4001)
    margin = drives.margin(
        robot, res.motion, times, 1.0, np.array(LIMITS), model=model, jets=drives.sympy_jets
    )
    assert -1e-6 <= margin <= 1e-3
    assert res.tracking_error < 1e-7 and res.final_velocity < 1e-5


def test_rigid_timing_meets_every_limit_by_direct_inverse_dynamics(rigid_run):
    _meets_every_limit(rigid_run)


def test_samples_and_figures_hold_the_friction(rigid_run):
    """The result's samples (its CSV) and the figures' normalized torque are the drive's u
    with the kinetic friction (0 at rest, as the core's motion)."""
    _, robot, res = rigid_run
    data = res.samples(801)
    want = drives.drive_values(
        robot, res.motion, data["t"], 1.0, model="rigid", jets=drives.sympy_jets
    )
    inner = slice(1, -1)  # the ends are at rest
    np.testing.assert_allclose(data["u"][inner], want[0][0][inner], rtol=0, atol=1e-6)
    _, ratio = ds.timing.torque_ratios(res)["optimized"]
    assert 0.999 <= np.max(np.abs(ratio)) <= 1 + 1e-6


@pytest.mark.slow
def test_elastic_timing_meets_every_limit_by_direct_inverse_dynamics(elastic_run):
    _meets_every_limit(elastic_run)


def test_friction_costs_time_and_zero_friction_is_today(rigid_run):
    _, _, res = rigid_run
    zero = ds.planar_2r(motor_coulomb=0.0, link_coulomb=0.0)
    plain = ds.optimize_timing(ds.planar_2r(), CASE_I, LIMITS, model="rigid", **FAST)
    again = ds.optimize_timing(zero, CASE_I, LIMITS, model="rigid", **FAST)
    assert again.T == plain.T  # bit for bit: the friction-free path
    np.testing.assert_array_equal(again.timing.coefficients, plain.timing.coefficients)
    assert res.T > plain.T and res.uniform_T > plain.uniform_T


@pytest.mark.slow
def test_signed_motor_rows_are_faster_than_conservative_ones_on_the_arm(elastic_run):
    _, robot, signed = elastic_run
    cons = ds.optimize_timing(robot, CASE_I, LIMITS, coulomb="conservative", **FAST)
    assert signed.certified and cons.certified
    assert signed.T < cons.T


BACK = ds.SplineTrajectory([0.0, 0.5, 1.0], np.radians([[0, 0], [30, 20], [0, 40]]))


def test_a_reversal_in_the_elastic_model_is_refused_naming_joint_and_times():
    robot = ds.planar_2r(link_coulomb=[0.5, 0.0])
    with pytest.raises(ds.InputError, match=r"expected joint 1 not to reverse.*between t = "):
        ds.optimize_timing(robot, BACK, LIMITS, **FAST)


@pytest.mark.slow
def test_the_rigid_model_takes_the_step_of_a_reversal():
    robot = ds.planar_2r(link_coulomb=[0.5, 0.0])
    res = ds.optimize_timing(robot, BACK, LIMITS, model="rigid", **FAST)
    assert res.certified and res.continuous, res.message
    times = np.linspace(0.0, res.T, 4001)
    margin = drives.margin(
        robot, res.motion, times, 1.0, np.array(LIMITS), model="rigid", jets=drives.sympy_jets
    )
    assert margin >= -1e-6


def test_options_refuse_an_unknown_coulomb_formulation():
    with pytest.raises(ds.InputError, match=r"coulomb: expected one of"):
        ds.TimingOptions(coulomb="exact")


def test_cli_optimizes_a_job_with_coulomb_friction(tmp_path, rigid_run):
    _, _, direct = rigid_run
    job = tmp_path / "job.toml"
    job.write_text(
        '[robot]\nmodel = "planar_2r"\ngravity = false\n\n[elasticity]\nstiffness = 100.0\n'
        "rotor_inertia = 0.05\nmotor_coulomb = [5.0, 2.5]\nlink_coulomb = [2.0, 1.0]\n\n"
        '[trajectory]\ntype = "rest_to_rest"\nunits = "deg"\nq0 = [-90, 0]\nqf = [30, 60]\n'
        "duration = 1.0\n\n[limits]\ntorque = [90, 30]\n"
    )
    out = tmp_path / "run.csv"
    argv = ["optimize", str(job), "--model", "rigid", "--intervals", "8", "--levels", "1"]
    entry = "import sys; from dynscale.cli import main; sys.exit(main(sys.argv[1:]))"
    cmd = [sys.executable, "-c", entry, *argv, "--json", "--export", str(out)]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    record = json.loads(done.stdout)
    assert record["drive"]["motor_coulomb"] == [5.0, 2.5]
    assert record["rigid"]["certified"] and record["rigid"]["T"] == pytest.approx(direct.T, 1e-9)
    # The motion written is the one that runs: its u holds Fc,θ sign(θ̇) and Fc,q sign(q̇).
    table = np.genfromtxt(out, delimiter=",", names=True)
    t = table["t"]
    u = np.column_stack([table["ujoint1"], table["ujoint2"]])
    want = drives.drive_values(
        ds.planar_2r(**FRICTION), direct.motion, t, 1.0, model="rigid", jets=drives.sympy_jets
    )
    moving = slice(1, -1)  # at rest (the ends) the file has the static friction 0
    np.testing.assert_allclose(u[moving], want[0][0][moving], rtol=0, atol=1e-6)


@pytest.mark.slow
def test_panda_with_coulomb_friction_meets_its_limits_by_pinocchio():
    """examples/panda.toml with Fc,θ = 4 / 1 N·m and Fc,q = 2 / 0.5 N·m (joints 1-4 / 5-7),
    elastic, signed rows: certified, and on 2001 points the drive model written out with
    Pinocchio's RNEA and its derivatives meets |u| ≤ U and |θ̇| ≤ the motor speed limit."""
    from pathlib import Path

    from dynscale.jobs import load_job

    job = load_job(Path(__file__).resolve().parents[1] / "examples" / "panda.toml")
    friction = {"motor_coulomb": [4.0] * 4 + [1.0] * 3, "link_coulomb": [2.0] * 4 + [0.5] * 3}
    robot = dataclasses.replace(job.robot, **friction)
    res = ds.optimize_timing(robot, job.trajectory, job.limits, levels=2)
    plain = ds.optimize_timing(job.robot, job.trajectory, job.limits, levels=2, simulate=False)
    assert res.success and res.certified and res.continuous, res.message
    assert res.T > plain.T
    torque, velocity = job.limits
    times = np.linspace(0.0, res.T, 2001)
    margin = drives.margin(robot, res.motion, times, 1.0, torque.upper)
    assert margin >= -1e-5
    speed = drives.motor_velocity(robot, res.motion, times, 1.0)
    assert np.max(np.abs(speed) / velocity.maximum) <= 1 + 1e-5
    assert res.tracking_error < 1e-7


@pytest.fixture(scope="module")
def steep_run():
    """The rigid law with friction at the default options: it starts and ends steep (ṡ(0) >
    0), so the torque peaks there are a few µs wide; and the oracle's grid, 0.5 µs over the
    first and last 3 ms."""
    robot = ds.planar_2r(**FRICTION)
    res = ds.optimize_timing(robot, CASE_I, LIMITS, model="rigid", simulate=False)
    assert res.success and res.certified, res.message
    ends = np.linspace(0.0, 3e-3, 6001)
    times = np.unique(np.r_[ends, np.linspace(0.0, res.T, 2001), res.T - ends])
    return robot, res, times


def test_a_certified_law_steep_at_its_ends_meets_the_limits_between_the_grid_points(steep_run):
    # The certificate's grid (5 µs) stepped over a peak of ratio 1.0000115 at 0.5 ms and
    # called the law certified. The oracle: the drive model written out.
    robot, res, times = steep_run
    margin = drives.margin(
        robot, res.motion, times, 1.0, np.array(LIMITS), model="rigid", jets=drives.sympy_jets
    )
    assert -1e-6 <= margin <= 1e-3


def test_the_certified_scaling_of_a_steep_law_holds_between_its_dense_points(steep_run):
    # scale_certified did not refine the peaks between its dense points with friction: on
    # this law its λ_max was 8e-6 above what the drive model meets (rtol 1e-6)
    robot, res, times = steep_run
    cert = ds.scale_certified(robot, res.motion, LIMITS, model="rigid", rtol=1e-6)
    assert cert.certified, cert.certificate.message
    assert "its peaks refined between its points" in cert.certificate.message
    lam = cert.lambda_max
    limits = np.array(LIMITS)
    kw = dict(model="rigid", jets=drives.sympy_jets)
    assert drives.margin(robot, res.motion, times, lam, limits, **kw) >= -1e-6
    # and it is the end: 1e-5 beyond it the drive model breaks a limit
    assert drives.margin(robot, res.motion, times, lam * (1 + 1e-5), limits, **kw) < 0
