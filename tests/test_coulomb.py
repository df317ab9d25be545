"""Coulomb friction (issue 22): the feasible sets against a brute-force λ scan of the drive
model evaluated by direct inverse dynamics (tests/oracles/drives.py), a sympy 1-DoF oracle,
and the laws (Fc → 0, refusals)."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import dynscale as ds
from dynscale.coulomb import FREE_KINDS, LINK_KINDS
from dynscale.limits import KINDS
from dynscale.polynomials import polyval
from oracles import drives
from test_io_edges import CASE1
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
    robot = dataclasses.replace(robot, **fc)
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
    # the peaks between the dense points are refined with friction too (the largest excess
    # per time; tests/test_optimize_coulomb.py checks it on a law steep at its ends)
    assert "its peaks refined between its points" in result.certificate.message


# -- job files and the command line ------------------------------------------------------

REST = 'type = "rest_to_rest"\nunits = "deg"\nq0 = [-90, 0]\nqf = [30, 60]\nduration = 1.0'
BACK = (
    'type = "spline"\nunits = "deg"\ntimes = [0, 0.5, 1]\nwaypoints = [[0, 0], [30, 20], [0, 40]]'
)


def _job(tmp_path, coulomb, motion=REST):
    """Case I's job file of tests/test_io_edges.py with Coulomb friction (and a motion)."""
    path = tmp_path / "job.toml"
    text = CASE1.replace("rotor_inertia = 0.05\n", f"rotor_inertia = 0.05\n{coulomb}\n")
    path.write_text(text.replace(REST, motion))
    return path


def test_job_file_fields_reach_the_robot_and_the_sets(tmp_path):
    from dynscale.jobs import load_job

    job = load_job(_job(tmp_path, "motor_coulomb = [2.0, 1.0]\nlink_coulomb = 0.5"))
    np.testing.assert_array_equal(job.robot.motor_coulomb, [2.0, 1.0])
    np.testing.assert_array_equal(job.robot.link_coulomb, [0.5, 0.5])
    robot = ds.planar_2r(motor_coulomb=[2.0, 1.0], link_coulomb=0.5)
    direct = ds.scale(robot, CASE_I, [90.0, 30.0])
    got = job.run(samples=51).results["elastic"].feasible
    assert got.isclose(direct.feasible, rtol=1e-12), (got, direct.feasible)


def test_cli_refuses_bad_coulomb_and_a_reversal_with_exit_2(tmp_path):
    from clirun import run_cli

    code, _, err = run_cli(["scale", str(_job(tmp_path, "motor_coulomb = [1, -1]"))])
    assert code == 2
    assert "elasticity.motor_coulomb: expected 2 non-negative values, got [1, -1]" in err
    back = _job(tmp_path, "link_coulomb = [0.5, 0]", motion=BACK)
    code, _, err = run_cli(["scale", str(back)])
    assert code == 2
    assert "link_coulomb: expected joint 1 not to reverse" in err
    assert "between t = " in err


# -- sympy: a 1-DoF elastic joint under gravity, exact sets --------------------------------


def _one_dof(**coulomb):
    import pinocchio as pin

    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j")
    model.appendBodyToJoint(
        joint, pin.Inertia(2.0, np.array([0.3, 0.0, 0.0]), np.diag([0.01] * 3)), pin.SE3.Identity()
    )
    return ds.ElasticRobot.from_model(
        model,
        stiffness=60.0,
        rotor_inertia=0.04,
        motor_friction=0.01,
        gravity=[0.0, -9.81, 0.0],
        **coulomb,
    )


def _sympy_set(robot, q0, qf, duration, times, upper):
    """Λ of |u| ≤ upper at the times, from the drive model derived by sympy: candidate ends
    are the positive roots of u(λ) ∓ upper on each sign of the frictions and of θ̇(λ), each
    gap decided at its midpoint (static friction at rest: both signs)."""
    import sympy as sp

    t, lam, sl, sm = sp.symbols("t lam s_l s_m", real=True)
    x = t / duration
    s = 126 * x**5 - 420 * x**6 + 540 * x**7 - 315 * x**8 + 70 * x**9
    q = q0 + (qf - q0) * s
    m, c, izz = 2.0, 0.3, 0.01
    inertia, k, jm, ft = izz + m * c**2, 60.0, 0.04, 0.01
    cq, cm = float(robot.link_coulomb[0]), float(robot.motor_coulomb[0])
    dt = lambda f: lam * sp.diff(f, t)  # noqa: E731  (d/dτ of the motion λ times faster)
    tau_l = inertia * lam**2 * sp.diff(q, t, 2) + m * 9.81 * c * sp.cos(q) + cq * sl
    dtheta = lam * sp.diff(q, t) + dt(tau_l) / k
    u = tau_l + jm * (lam**2 * sp.diff(q, t, 2) + dt(dt(tau_l)) / k) + ft * dtheta + cm * sm
    ends, checks = {0.0}, []
    for tk in times:
        tk = sp.Rational(str(tk))
        at_rest = sp.diff(q, t).subs(t, tk) == 0
        th = sp.Poly(sp.expand(dtheta.subs(t, tk)), lam)
        roots = (
            [float(r) for r in th.nroots(n=30) if abs(sp.im(r)) < 1e-25 and sp.re(r) > 0]
            if th.degree() > 0 and any(th.coeffs())
            else []
        )
        ends.update(roots)
        for a in (1, -1):
            for b in (1, -1):
                for bound in (upper, -upper):
                    p = sp.Poly(sp.expand((u - bound).subs({t: tk, sl: a, sm: b})), lam)
                    ends.update(
                        float(sp.re(r))
                        for r in p.nroots(n=30, maxsteps=200)
                        if abs(sp.im(r)) < 1e-20 and sp.re(r) > 0
                    )
        checks.append(
            (
                tk,
                at_rest,
                sp.lambdify(lam, dtheta.subs(t, tk)),
                {
                    (a, b): sp.lambdify(lam, u.subs({t: tk, sl: a, sm: b}))
                    for a in (1, -1)
                    for b in (1, -1)
                },
            )
        )
    pts = [*sorted(ends), max(ends) * 2 + 10]

    def feasible(lm):
        for _, at_rest, th, us in checks:
            v = th(lm)
            sm_opts = (1, -1) if v == 0 else (int(np.sign(v)),)
            sl_opts = (1, -1) if at_rest else (1,)  # q̇ ≥ 0 here: sign +1 while moving
            if any(abs(us[(a, b)](lm)) > upper for a in sl_opts for b in sm_opts):
                return False
        return True

    pairs = []
    for lo, hi in itertools.pairwise(pts):
        if hi - lo > 1e-12 and feasible(0.5 * (lo + hi)):
            if pairs and abs(pairs[-1][1] - lo) <= 1e-12:
                pairs[-1] = (pairs[-1][0], hi)
            else:
                pairs.append((lo, hi))
    return ds.IntervalSet.from_pairs([(a, None if b == pts[-1] else b) for a, b in pairs])


@pytest.mark.parametrize(
    ("coulomb", "upper"),
    [
        ({"motor_coulomb": 0.8}, 9.0),
        ({"link_coulomb": 0.8}, 9.0),
        ({"motor_coulomb": 0.5, "link_coulomb": 0.3}, 8.0),
        ({"link_coulomb": 0.8}, 5.5),  # at rest g ± Fc: only the static extreme decides
    ],
)
def test_one_dof_sets_equal_the_sympy_oracle(coulomb, upper):
    robot = _one_dof(**coulomb)
    q0, qf = -1.2, 0.4  # g(q0) = m g c cos(q0) ≈ 2.1 N·m; a fast motion reverses θ̇
    traj = ds.RestToRest([q0], [qf], 1.0)
    times = np.linspace(0.0, 1.0, 11)
    result = ds.scale(robot, traj, [upper], samples=times)
    expected = _sympy_set(robot, q0, qf, 1.0, times, upper)
    assert result.feasible.isclose(expected, rtol=1e-9), (result.feasible, expected)


# -- simulation: the same drive model, friction smoothed only in the plant ------------------


@pytest.mark.parametrize(
    ("coulomb", "model"),
    [
        pytest.param(
            {"motor_coulomb": [2.0, 1.0], "link_coulomb": [1.0, 0.5]},
            "elastic",
            marks=pytest.mark.slow,
        ),
        ({"motor_coulomb": [2.0, 1.0], "link_coulomb": [1.0, 0.5]}, "rigid"),
    ],
)
def test_verify_tracks_and_holds_the_limits_at_the_certified_lambda_max(coulomb, model):
    robot = ds.planar_2r(**coulomb)
    limits = [90.0, 30.0]
    result = ds.scale_certified(robot, CASE_I, limits, model=model, rtol=1e-7)
    lam = result.lambda_max
    check = ds.verify(robot, CASE_I, limits, lam, model=model, samples=1001)
    assert check.tracking_error < 1e-7  # the smoothing's share, see dynscale.simulation
    assert check.max_ratio <= 1.0 + 1e-6
    assert ds.verify(robot, CASE_I, limits, 1.01 * lam, model=model, samples=1001).max_ratio > 1.0
    # the plant has the friction: without it, the same feed-forward leaves the path
    plant = ds.planar_2r()
    lost = ds.simulate(robot, CASE_I, lam, model=model, samples=1001, plant=plant)
    assert lost.tracking_error > 1e-3


def test_elastic_simulation_tracks_with_the_friction_in_plant_and_feed_forward():
    robot = ds.planar_2r(motor_coulomb=[2.0, 1.0], link_coulomb=[1.0, 0.5])
    sim = ds.simulate(robot, CASE_I, 2.0, samples=401)
    assert sim.tracking_error < 1e-7
    # θ(0) holds the spring preloaded to the break-away friction: θ − q = (g + Fc,q) / K
    np.testing.assert_allclose(sim.theta_desired[0] - sim.q_desired[0], [0.01, 0.005])
    assert ds.simulate(robot, CASE_I, 2.0, samples=401, plant=ds.planar_2r()).tracking_error > 1e-3


@pytest.mark.slow
def test_a_resting_joint_with_friction_is_simulated_with_radau():
    traj = ds.RestToRest(np.radians([-90, 0]), np.radians([30, 0]), 1.0)
    robot = ds.planar_2r(motor_coulomb=[2.0, 1.0], link_coulomb=[1.0, 0.5])
    sim = ds.simulate(robot, traj, 2.0, samples=401)
    assert sim.success and sim.tracking_error < 1e-7


def test_scaled_motion_and_torque_hold_the_motor_friction(paper_i):
    robot = ds.planar_2r(motor_coulomb=[2.0, 1.0])
    result = ds.scale(robot, paper_i.trajectory, paper_i.limits)
    plain = ds.scale(ds.planar_2r(), paper_i.trajectory, paper_i.limits)
    lam = 1.5
    theta_dot = polyval(result.polynomials.motor_velocity, lam)
    expected = plain.scaled_torque(lam) + np.where(
        theta_dot == 0, 0.0, [2.0, 1.0] * np.sign(theta_dot)
    )
    np.testing.assert_allclose(result.scaled_torque(lam), expected, rtol=0, atol=1e-12)
    motion = result.motion(lam, rate=200.0)
    moving = np.abs(motion.dtheta) > 1e-6
    base = plain.motion(lam, rate=200.0)
    np.testing.assert_allclose(
        (motion.u - base.u)[moving], ([2.0, 1.0] * np.sign(motion.dtheta))[moving], atol=1e-9
    )


def test_a_sweep_varies_the_coulomb_friction(tmp_path):
    pytest.importorskip("dask")
    from dynscale.jobs import sweep_from_dict
    from dynscale.sweep import run_sweep

    base = str(_job(tmp_path, ""))  # Case I's job file
    sweep = sweep_from_dict(
        {"base": base, "samples": 41, "vary": {"elasticity.motor_coulomb": [0.0, 2.0]}}
    )
    table = run_sweep(sweep, workers=0)
    table = table[table["model"] == "elastic"].sort_values("elasticity.motor_coulomb")
    expected = [
        ds.scale(ds.planar_2r(motor_coulomb=f), CASE_I, [90.0, 30.0], samples=41).lambda_max
        for f in (0.0, 2.0)
    ]
    np.testing.assert_allclose(table["lambda_max"].to_numpy(), expected, rtol=1e-12)
    assert expected[1] < expected[0]


def test_static_friction_at_rest_empties_the_set_and_says_where():
    """At the end (at rest, g(qf) ≈ 5.4 N·m) the static friction may add 0.8 N·m: 6.2 > 5.5."""
    result = ds.scale(_one_dof(link_coulomb=0.8), ds.RestToRest([-1.2], [0.4], 1.0), [5.5])
    assert result.feasible.is_empty
    assert "torque limit of joint 1 at t = 1 s" in result.message
    assert "is 6.22137, outside [-5.5, 5.5]" in result.message
    assert not ds.scale(_one_dof(), ds.RestToRest([-1.2], [0.4], 1.0), [5.5]).feasible.is_empty


def test_torque_speed_envelope_holds_the_motor_friction():
    robot = ds.planar_2r(stiffness=[30.0, 20.0], motor_coulomb=[3.0, 2.0])
    stall, slope = np.array([200.0, 80.0]), np.array([4.0, 2.0])
    limits = [ds.MotorTorque([500.0, 500.0]), ds.TorqueSpeed(stall, slope)]
    result = ds.scale(robot, CASE_I, limits, samples=41)
    lams = np.linspace(0.05, 6.0, 240)
    feasible = assert_matches(
        result, robot, CASE_I, np.array([500.0, 500.0]), lams, torque_speed=(stall, slope)
    )
    assert feasible.any() and not feasible.all()


def test_time_unit_law_holds_with_coulomb_friction():
    """Λ(cT) = c Λ(T): the friction does not depend on the speed, so the sets scale exactly."""
    robot = ds.planar_2r(stiffness=[30.0, 20.0], motor_coulomb=[3.0, 2.0], link_coulomb=0.5)
    q0, qf = np.radians([-90, 0]), np.radians([30, 60])
    fast = ds.scale(robot, ds.RestToRest(q0, qf, 1.0), [200.0, 80.0], samples=41)
    slow = ds.scale(robot, ds.RestToRest(q0, qf, 1000.0), [200.0, 80.0], samples=41)
    assert fast.rows.coulomb is not None  # rows whose θ̇ changes sign with λ are in it
    assert len(fast.feasible) >= 1
    np.testing.assert_allclose(slow.feasible.lo, 1000.0 * fast.feasible.lo, rtol=1e-12)
    np.testing.assert_allclose(slow.feasible.hi, 1000.0 * fast.feasible.hi, rtol=1e-12)


@pytest.mark.parametrize("model", ["elastic", "rigid"])
def test_peaks_near_a_rest_end_are_judged_with_the_grids_rest(model):
    # The excess between the dense points re-solves the rows at the times it looks at. A
    # velocity is at rest relative to its largest over the samples: times within 1e-4 s of
    # the rest end alone took round-off velocities for motion (the elastic model refused a
    # "reversal", the rigid one gave the friction a sign and an excess of -0.356 for
    # -0.134). Judged with the sample grid, it is the excess of those times on that grid.
    from dynscale._rows import sample_series
    from dynscale.certify import _time_excess

    case = ds.paper_case("II")
    robot = ds.planar_2r(gravity=True, link_coulomb=[0.5, 0.5], motor_coulomb=[0.5, 0.5])
    traj, limits = case.trajectory, (ds.MotorTorque(case.limits.upper),)
    t = traj.duration - np.linspace(0.0, 1e-4, 9)
    grid = np.linspace(0.0, traj.duration, 51)
    got = _time_excess((robot, traj, limits, model), (), grid, np.full(9, -1), np.full(9, 0.4), t)
    on_grid = ds.scale(robot, traj, limits, model=model, samples=np.union1d(grid, t))
    series = sample_series(on_grid.rows, on_grid.times.size, 0.4)
    np.testing.assert_array_equal(got, series[np.searchsorted(on_grid.times, t)])
