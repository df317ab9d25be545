"""Every limit kind against brute force on a dense λ grid.

The brute force does not use the λ-polynomials: at each λ it builds the scaled trajectory's
derivatives λʰ q⁽ʰ⁾, evaluates the inverse dynamics directly (the sympy oracle for the 2R
arm, the jet Newton-Euler for the Panda, itself checked against Pinocchio in test_jets.py)
and applies the model's formulas for u, θ̇ and K(θ − q).
"""

from __future__ import annotations

import numpy as np
import pytest

import dynscale as ds
from dynscale.jets import dynamics_jets
from dynscale.trajectory import scale_derivatives
from oracles.planar2r import inverse_dynamics_jets

LAMS = np.geomspace(0.05, 20.0, 700)
#: Case III (constant velocity, friction) has feasible λ beyond 20: with its torque limits an
#: island [41.79, 43.57] of joint 1 and joint 2 up to 50.8. Its grid reaches 60, same density.
LAMS_III = np.geomspace(0.05, 60.0, 830)


def _oracle_jets(robot):
    def jets(derivs):
        tau, grav = inverse_dynamics_jets(derivs, gravity=bool(np.any(robot.gravity)))
        return tau, grav

    return jets


def _pipeline_jets(robot):
    def jets(derivs):
        j = dynamics_jets(robot, derivs)
        return j.inertial, j.gravity

    return jets


def direct_quantities(robot, derivs, lam, jets, model="elastic"):
    """Limited quantities of the motion scaled by lam, from the model equations."""
    d = scale_derivatives(derivs, lam)
    tau, grav = jets(d)
    fq, ft, jm = robot.link_friction, robot.motor_friction, robot.rotor_inertia
    k = robot.stiffness
    tl = tau + grav
    tl[0] += fq * d[1]
    tl[1] += fq * d[2]
    tl[2] += fq * d[3]
    if model == "rigid":
        u = tl[0] + jm * d[2] + ft * d[1]
        motor_velocity = d[1]
        deflection = np.zeros_like(u)
    else:
        u = tl[0] + jm * d[2] + ft * d[1] + jm / k * tl[2] + ft / k * tl[1]
        motor_velocity = d[1] + tl[1] / k
        deflection = tl[0] / k
    return {
        "torque": u,
        "motor_velocity": motor_velocity,
        "transmission_torque": tl[0],
        "deflection": deflection,
        "velocity": d[1],
        "acceleration": d[2],
        "jerk": d[3],
    }


def brute_feasible(robot, derivs, limits, jets, model="elastic", lams=LAMS):
    """Boolean membership of each λ of the grid ``lams``, from direct evaluation."""
    ok = np.ones(lams.size, dtype=bool)
    for i, lam in enumerate(lams):
        qty = direct_quantities(robot, derivs, lam, jets, model)
        for lim in limits:
            if isinstance(lim, ds.TorqueSpeed):
                lhs = np.abs(qty["torque"]) + lim.slope * np.abs(qty["motor_velocity"])
                ok[i] &= bool(np.all(lhs <= lim.stall * (1 + 1e-12)))
            elif isinstance(lim, ds.MotorTorque):
                up = np.asarray(lim.upper)
                lo = -up if lim.lower is None else np.asarray(lim.lower)
                u = qty["torque"]
                ok[i] &= bool(np.all((u <= up + 1e-12 * abs(up)) & (u >= lo - 1e-12 * abs(lo))))
            else:
                ok[i] &= bool(np.all(np.abs(qty[lim.kind]) <= lim.maximum * (1 + 1e-12)))
    return ok


def assert_matches(feasible, brute, *, rtol=1e-6, lams=LAMS):
    """Grid points well inside Λ are feasible, well outside are not."""
    inside = np.array([lam in feasible for lam in lams])
    near = np.zeros(lams.size, dtype=bool)
    for lo, hi in feasible:
        for end in (lo, hi):
            if 0 < end < np.inf:
                near |= np.abs(lams - end) <= rtol * end
    mismatch = (inside != brute) & ~near
    assert not mismatch.any(), f"mismatch at λ = {lams[mismatch][:5]}"


def _case_derivs(case, samples=41):
    t = np.linspace(0, case.trajectory.duration, samples)
    return case.trajectory.derivatives(t)


KIND_CASES = [
    ("torque_asym", lambda: [ds.MotorTorque(upper=[60.0, 25.0], lower=[-80.0, -10.0])]),
    ("motor_velocity", lambda: [ds.MotorVelocity([6.0, 5.0])]),
    ("transmission_torque", lambda: [ds.TransmissionTorque([40.0, 12.0])]),
    ("deflection", lambda: [ds.Deflection([0.3, 0.1])]),
    ("velocity", lambda: [ds.Velocity([6.0, 4.0])]),
    ("acceleration", lambda: [ds.Acceleration([50.0, 30.0])]),
    ("jerk", lambda: [ds.Jerk([500.0, 300.0])]),
    ("torque_speed", lambda: [ds.TorqueSpeed(stall=[90.0, 30.0], slope=[4.0, 2.0])]),
    (
        "combined",
        lambda: [
            ds.MotorTorque([90.0, 30.0]),
            ds.MotorVelocity([8.0, 8.0]),
            ds.Deflection([0.2, 0.2]),
        ],
    ),
]


@pytest.mark.parametrize("case_name", ["II", "III"])
@pytest.mark.parametrize(("kind", "make"), KIND_CASES, ids=[k for k, _ in KIND_CASES])
def test_limit_kinds_2r_against_brute_force(case_name, kind, make):
    case = ds.paper_case(case_name)
    limits = make()
    derivs = _case_derivs(case)
    times = np.linspace(0, case.trajectory.duration, derivs.shape[1])
    result = ds.scale(case.robot, case.trajectory, limits, samples=times)
    lams = LAMS_III if case_name == "III" else LAMS
    brute = brute_feasible(case.robot, derivs, limits, _oracle_jets(case.robot), lams=lams)
    assert brute.any() or result.feasible.is_empty
    assert_matches(result.feasible, brute, lams=lams)
    for end in result.ends:
        assert end.kind == limits[0].kind or kind == "combined"


def test_case_iii_brute_force_sees_the_island():
    """Case III's torque limits (12, 3 N·m): joint 1 is feasible on (0, 8.91] and again on the
    island [41.79, 43.57] (the paper's Fig. 8), joint 2 up to 50.82; the brute force on
    LAMS_III sees all three ends, and scale() agrees."""
    case = ds.paper_case("III")
    derivs = _case_derivs(case)
    jets = _oracle_jets(case.robot)
    u1, u2 = case.limits.upper
    joint1 = brute_feasible(case.robot, derivs, [ds.MotorTorque([u1, 1e9])], jets, lams=LAMS_III)
    island = (LAMS_III > 41.80) & (LAMS_III < 43.56)
    assert island.sum() >= 4 and joint1[island].all()
    gap = (LAMS_III > 8.92) & (LAMS_III < 41.78)
    assert not joint1[gap].any() and not joint1[LAMS_III > 43.58].any()
    assert joint1[LAMS_III < 8.90].all()
    joint2 = brute_feasible(case.robot, derivs, [ds.MotorTorque([1e9, u2])], jets, lams=LAMS_III)
    assert joint2[LAMS_III < 50.8].all() and not joint2[LAMS_III > 50.85].any()
    both = brute_feasible(case.robot, derivs, [case.limits], jets, lams=LAMS_III)
    np.testing.assert_array_equal(both, joint1 & joint2)
    times = np.linspace(0, case.trajectory.duration, derivs.shape[1])
    result = ds.scale(case.robot, case.trajectory, case.limits, samples=times)
    assert [(round(lo, 2), round(hi, 2)) for lo, hi in result.feasible] == [
        (0.0, 8.91),
        (41.79, 43.57),
    ]
    assert_matches(result.feasible, both, lams=LAMS_III)


@pytest.mark.parametrize("model", ["elastic", "rigid"])
def test_rigid_model_limits_2r(model):
    case = ds.paper_case("II")
    limits = [ds.MotorTorque([9.0, 3.0]), ds.MotorVelocity([3.0, 3.0]), ds.Deflection(0.01)]
    times = np.linspace(0, 1, 41)
    result = ds.scale(case.robot, case.trajectory, limits, samples=times, model=model)
    brute = brute_feasible(
        case.robot, case.trajectory.derivatives(times), limits, _oracle_jets(case.robot), model
    )
    assert_matches(result.feasible, brute)


def test_torque_speed_sets_lambda_max():
    """An envelope that binds before the plain torque bound is named as the limiting kind."""
    case = ds.paper_case("I")
    plain = ds.scale(case.robot, case.trajectory, case.limits)
    envelope = ds.TorqueSpeed(stall=[90.0, 30.0], slope=[3.0, 1.5])
    both = ds.scale(case.robot, case.trajectory, [case.limits, envelope])
    assert both.lambda_max < plain.lambda_max * 0.99
    top = [e for e in both.ends if e.end == "upper"][-1]
    assert top.kind == "torque_speed"
    brute = brute_feasible(
        case.robot, _case_derivs(case, 51), [case.limits, envelope], _oracle_jets(case.robot)
    )
    assert_matches(both.feasible, brute)


@pytest.fixture(scope="module")
def panda():
    pytest.importorskip("example_robot_data")
    import example_robot_data as erd
    import pinocchio as pin

    full = erd.load("panda").model
    fingers = [full.getJointId(n) for n in ("panda_finger_joint1", "panda_finger_joint2")]
    model = pin.buildReducedModel(full, fingers, pin.neutral(full))
    robot = ds.ElasticRobot.from_model(
        model,
        stiffness=[9000, 9000, 7000, 7000, 4000, 4000, 3000],
        rotor_inertia=[0.6, 0.6, 0.4, 0.4, 0.15, 0.15, 0.1],
        link_friction=0.1,
        motor_friction=0.2,
        gravity=True,
    )
    q0 = np.array([0.0, -0.6, 0.0, -2.2, 0.0, 1.6, 0.8])
    qf = np.array([1.2, 0.3, -0.5, -1.2, 0.6, 2.2, -0.4])
    return robot, ds.RestToRest(q0, qf, 2.0)


@pytest.mark.parametrize(
    ("kind", "make"),
    [
        ("torque", lambda r: [ds.MotorTorque(r.effort_limit)]),
        ("torque_asym", lambda r: [ds.MotorTorque(r.effort_limit, lower=-0.6 * r.effort_limit)]),
        ("motor_velocity", lambda r: [ds.MotorVelocity(2.0)]),
        ("deflection", lambda r: [ds.Deflection(0.01)]),
        ("torque_speed", lambda r: [ds.TorqueSpeed(stall=r.effort_limit, slope=5.0)]),
        ("jerk", lambda r: [ds.Jerk(100.0)]),
    ],
)
def test_limit_kinds_panda_against_brute_force(panda, kind, make):
    robot, traj = panda
    limits = make(robot)
    times = np.linspace(0, traj.duration, 31)
    result = ds.scale(robot, traj, limits, samples=times)
    brute = brute_feasible(robot, traj.derivatives(times), limits, _pipeline_jets(robot))
    assert_matches(result.feasible, brute)
    assert not result.feasible.is_empty


@pytest.mark.parametrize(
    ("limit", "match"),
    [
        (lambda: ds.MotorTorque([90.0, -1.0]), r"torque.upper: expected 2 positive values"),
        (lambda: ds.MotorTorque([90.0, 0.0]), r"torque.upper: expected 2 positive values"),
        (
            lambda: ds.MotorTorque([90.0, 30.0], lower=[100.0, -30.0]),
            r"torque.lower: expected values below torque.upper",
        ),
        (lambda: ds.MotorTorque([90.0, 30.0, 10.0]), r"torque.upper: expected 1 or 2 values"),
        (lambda: ds.MotorVelocity([1.0, 2.0, 3.0]), r"motor_velocity.maximum: expected 1 or 2"),
        (
            lambda: ds.TorqueSpeed(stall=[9.0, 3.0], slope=-1.0),
            r"torque_speed.slope: expected 2 non-negative values",
        ),
        (lambda: ds.Deflection(np.nan), r"deflection.maximum: expected 2 positive values"),
    ],
)
def test_bad_limits_name_the_field(limit, match):
    case = ds.paper_case("I")
    with pytest.raises(ValueError, match=match):
        ds.scale(case.robot, case.trajectory, [limit()])


def test_bounds_varying_along_the_path():
    """A torque bound given as a function of s = t/T is read at each sample's s, not at t/λ."""
    case = ds.paper_case("I")

    def upper(s):
        return np.stack([90.0 - 40.0 * s, 30.0 + 0.0 * s], axis=-1)

    limit = ds.MotorTorque(upper)
    times = np.linspace(0, 1, 41)
    result = ds.scale(case.robot, case.trajectory, [limit], samples=times)
    bounds = upper(times / case.trajectory.duration)
    derivs = case.trajectory.derivatives(times)
    brute = np.array(
        [
            bool(
                np.all(
                    np.abs(
                        direct_quantities(case.robot, derivs, lam, _oracle_jets(case.robot))[
                            "torque"
                        ]
                    )
                    <= bounds
                )
            )
            for lam in LAMS
        ]
    )
    assert_matches(result.feasible, brute)
    constant = ds.scale(case.robot, case.trajectory, case.limits, samples=times)
    assert result.lambda_max < constant.lambda_max  # the falling bound of joint 1 binds
    assert result.ends[-1].joint == 0


def test_result_api_checks_its_arguments():
    """Issue 8: sample_sets(5) on a 2-joint robot, text as a number, λ <= 0 are refused."""
    traj = ds.RestToRest(np.radians([-90, 0]), np.radians([30, 60]), 1.0)
    result = ds.scale(ds.planar_2r(), traj, [90.0, 30.0])
    with pytest.raises(ds.InputError, match=r"joint: expected an index in \[0, 2\), got 5"):
        result.sample_sets(5)
    with pytest.raises(ds.InputError, match="joint: expected an index"):
        result.sample_sets(-1)
    with pytest.raises(ds.InputTypeError, match="joint: expected an int"):
        result.sample_sets(1.0)  # type: ignore[arg-type]
    assert len(result.sample_sets(1)) == result.times.size
    with pytest.raises(ds.InputTypeError, match="limits: expected numbers, got '90'"):
        ds.scale(ds.planar_2r(), traj, "90")
    with pytest.raises(ds.InputTypeError, match="limits: expected numbers"):
        ds.scale(ds.planar_2r(), traj, ["90", 30])
    with pytest.raises(ds.InputTypeError, match="samples: expected numbers"):
        ds.scale(ds.planar_2r(), traj, [90.0, 30.0], samples="51")  # type: ignore[arg-type]
    for bad in (-1, 0.0, np.inf, np.nan):
        with pytest.raises(ds.InputError, match="lam: expected a finite number > 0"):
            result.scaled_torque(bad)
    with pytest.raises(ds.InputTypeError, match="lam: expected a number"):
        result.scaled_torque("2")  # type: ignore[arg-type]
    assert result.scaled_torque(1).shape == (result.times.size, 2)
