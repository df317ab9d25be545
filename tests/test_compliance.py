"""Nonlinear joint springs (issue 22, item 1): inputs, the linear fast path, sympy oracles of
Λ for a pendulum and the 2R arm (islands included), a brute-force λ scan by direct inverse
dynamics (Pinocchio, no λ-polynomials), and forward simulation at λ_max."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import dynscale as ds
from dynscale import limits as L
from dynscale.compliance import (
    check_compliance,
    datasheet_deflection,
    deflection,
    fit_datasheet,
    spring_torque,
)
from dynscale.jobs import job_from_dict, load_job
from oracles.compliant import feasible_set, pendulum_rows, planar_2r_rows

ARM = ds.planar_2r(gravity=True)


def _compliant(c, *, jm=0.05, fq=0.0, ft=0.0, gravity=True, model=None):
    return ds.ElasticRobot.from_model(
        ARM.model if model is None else model,
        rotor_inertia=jm,
        compliance=c,
        link_friction=fq,
        motor_friction=ft,
        gravity=gravity,
    )


def _pairs(s: ds.IntervalSet) -> list[tuple[float, float]]:
    return [(float(a), float(b)) for a, b in zip(s.lo, s.hi, strict=True)]


def _same(got: list, want: list, rtol: float) -> None:
    assert len(got) == len(want), (got, want)
    for (a, b), (c, d) in zip(got, want, strict=True):
        assert a == pytest.approx(c, rel=rtol, abs=0.0) and b == pytest.approx(d, rel=rtol)


# -- inputs -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ([0.01, -1e-6, 0.0], r"compliance: expected \[c1, c3, c5\] with c1 > 0.*joint 1"),
        ([0.0, 1e-6, 0.0], r"got \[0, 1e-06, 0\] for joint 1"),
        ([0.01, 0.0, -1e-9], r"c5 ≥ 0"),
        ([[0.01, 0, 0], [0.01, 0.1, -1.0]], r"for joint 2"),
        ([0.01, 0.0], r"compliance: expected \[c1, c3, c5\] or 2 such rows.*shape \(2,\)"),
        ([0.01, np.nan, 0.0], r"compliance: expected finite values"),
    ],
)
def test_bad_compliance_is_refused_naming_it(value, message):
    with pytest.raises(ValueError, match=message):
        _compliant(value)


def test_hardening_quintic_is_accepted_when_increasing():
    # c3 < 0 with c5 > 0: φ' = c1 + 3 c3 τ² + 5 c5 τ⁴ > 0 iff 9 c3² < 20 c1 c5
    c1, c3 = 0.01, -1e-4
    ok = 9 * c3 * c3 / (20 * c1) * 1.01
    assert check_compliance("c", [c1, c3, ok], 1).shape == (1, 3)
    with pytest.raises(ValueError, match="9 c3² < 20 c1 c5"):
        check_compliance("c", [c1, c3, ok / 1.02], 1)


def test_stiffness_must_match_c1():
    with pytest.raises(ValueError, match=r"compliance: expected c1 = 1/stiffness = 0.01"):
        ds.ElasticRobot(ARM.model, [100.0] * 2, [0.05] * 2, 0, 0, np.zeros(3), "x", [0.02, 0, 0])


def test_linear_compliance_is_the_linear_robot_bit_for_bit():
    """c3 = c5 = 0: the same sets, to the last bit, as the robot given by its stiffness."""
    traj = ds.RestToRest([0.0, 0.0], [1.0, 1.5], 1.0)
    lims = [L.MotorTorque([20.0, 10.0]), L.Deflection([0.2, 0.2]), L.MotorVelocity([6.0, 6.0])]
    linear = ds.planar_2r(gravity=True, stiffness=[100.0, 80.0], motor_friction=0.1)
    same = ds.ElasticRobot.from_model(
        ARM.model, rotor_inertia=0.05, compliance=[[0.01, 0, 0], [1 / 80.0, 0, 0]],
        motor_friction=0.1, gravity=True,
    )  # fmt: skip
    assert same.compliance_degree == 1 and np.array_equal(same.stiffness, linear.stiffness)
    a, b = ds.scale(linear, traj, lims, samples=41), ds.scale(same, traj, lims, samples=41)
    assert np.array_equal(a.feasible.lo, b.feasible.lo)
    assert np.array_equal(a.feasible.hi, b.feasible.hi)


def test_tiny_cubic_term_approaches_the_linear_sets():
    traj = ds.RestToRest([0.0, 0.0], [1.0, 1.5], 1.0)
    a = ds.scale(ds.planar_2r(gravity=True), traj, [20.0, 10.0], samples=41)
    # c3 τ³ is ~1e-10 of c1 τ here (τ ≤ 20 N·m)
    b = ds.scale(_compliant([0.01, 1e-15, 0.0]), traj, [20.0, 10.0], samples=41)
    assert b.feasible.sup == pytest.approx(a.feasible.sup, rel=1e-10)
    assert b.feasible.sup != a.feasible.sup  # the cubic path ran


def test_spring_torque_inverts_the_deflection():
    c = np.array([[0.01, 2e-4, 0.0], [2.7e-4, -2.9e-8, 2.6e-12]])
    tau = np.array([[-50.0, -80.0], [0.0, 0.0], [1e-9, 3.0], [37.0, 200.0]])
    back = spring_torque(c, deflection(c, tau))
    np.testing.assert_allclose(back, tau, rtol=1e-14, atol=1e-300)


@pytest.mark.parametrize(
    "c", [[0.01, 0.0, 1e-3], [1e-6, 1e-3, 0.0], [1e-4, -1e-9, 1e-14], [0.01, 2e-4, 1e-9]]
)
def test_spring_torque_inverts_strongly_hardening_springs(c):
    # far up a hardening spring φ(τ) ≫ c1 τ: the torque of the deflection φ(τ) is τ (the
    # Newton iteration from δ/c1 returned 2e5 τ for the first spring at τ = 1e4 N·m)
    coeffs = np.array([c])
    tau = np.logspace(-6.0, 6.0, 121)[:, None] * np.array([[1.0], [-1.0]])[:, :, None]
    tau = tau.reshape(-1, 1)
    back = spring_torque(coeffs, deflection(coeffs, tau))
    np.testing.assert_allclose(back, tau, rtol=1e-13, atol=0.0)


def test_datasheet_fit_reports_its_own_error():
    sheet = {"k1": 3000.0, "k2": 5000.0, "k3": 7000.0, "t1": 10.0, "t2": 40.0}
    fit = fit_datasheet(**sheet)
    tau = np.linspace(0.0, fit.span, 20001)
    dev = np.abs(deflection(fit.coefficients[None], tau[:, None])[:, 0] - datasheet_deflection(
        tau, *sheet.values()
    ))  # fmt: skip
    assert fit.max_error == pytest.approx(float(dev.max()), rel=1e-2)
    assert fit.relative_error < 0.05 and fit.coefficients[1] < 0 < fit.coefficients[2]
    # one segment: the fit is the linear spring
    flat = fit_datasheet(k1=5000.0, k2=5000.0, k3=5000.0, t1=10.0, t2=40.0)
    np.testing.assert_allclose(flat.coefficients, [2e-4, 0.0, 0.0], atol=1e-16)
    with pytest.raises(ValueError, match=r"datasheet.T1: expected a torque below T2"):
        fit_datasheet(k1=1.0, k2=2.0, k3=3.0, t1=5.0, t2=4.0)


def _job(elasticity: dict) -> dict:
    return {
        "robot": {"model": "planar_2r"},
        "elasticity": {"rotor_inertia": 0.05, **elasticity},
        "trajectory": {"type": "rest_to_rest", "q0": [0, 0], "qf": [1, 1.5], "duration": 1.0},
        "limits": {"torque": [20.0, 10.0]},
    }


def test_job_file_compliance_and_datasheet():
    job = job_from_dict(_job({"compliance": [0.01, 5e-5, 0.0]}))
    assert job.robot.compliance.tolist() == [[0.01, 5e-5, 0.0]] * 2
    assert job.robot.stiffness.tolist() == [100.0, 100.0]
    sheet = {"K1": 3000.0, "K2": 5000.0, "K3": [7000.0, 8000.0], "T1": 10.0, "T2": 40.0}
    job = job_from_dict(_job({"datasheet": sheet}))
    want = fit_datasheet(k1=3000.0, k2=5000.0, k3=8000.0, t1=10.0, t2=40.0).coefficients
    assert np.array_equal(job.robot.compliance[1], want)
    assert job.robot.compliance_degree == 5


@pytest.mark.parametrize(
    ("elasticity", "message"),
    [
        ({"stiffness": 100.0, "compliance": [0.01, 0, 0]}, r"elasticity: expected one of"),
        ({"compliance": [0.01, -1.0, 0]}, r"elasticity.compliance: expected \[c1, c3, c5\]"),
        ({"datasheet": {"K1": 1.0, "K2": 2.0, "K3": 3.0, "T1": 1.0}}, r"datasheet.T2: missing"),
        ({"datasheet": {"K1": 1, "K2": 2, "K3": 3, "T1": 1, "T2": 2, "T3": 1}}, r"T3: unknown"),
        ({"datasheet": {"K1": -1, "K2": 2, "K3": 3, "T1": 1, "T2": 2}}, r"datasheet.K1: expected"),
        # the Coulomb friction refused with a nonlinear spring is the one given
        (
            {"compliance": [0.01, 5e-5, 0.0], "motor_coulomb": [0.0, 0.5]},
            r"^elasticity.motor_coulomb: expected 0 .*got \[0.0, 0.5\]$",
        ),
        (
            {"compliance": [0.01, 5e-5, 0.0], "link_coulomb": 0.3},
            r"^elasticity.link_coulomb: expected 0 .*got \[0.3, 0.3\]$",
        ),
    ],
)
def test_job_file_spring_errors_name_the_field(elasticity, message):
    with pytest.raises(ValueError, match=message):
        job_from_dict(_job(elasticity))


# -- sympy oracles ---------------------------------------------------------------------------


def _pendulum(mass=1.2, length=0.4, inertia=0.03):
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "joint")
    model.appendBodyToJoint(
        joint,
        pin.Inertia(mass, np.array([length, 0, 0]), np.diag([0.01, 0.01, inertia])),
        pin.SE3.Identity(),
    )
    model.gravity.linear = np.array([0.0, -9.81, 0.0])
    return model


def test_pendulum_matches_sympy():
    """1-DoF joint, cubic softening spring with friction: Λ equal to the sympy oracle to 1e-9."""
    c, jm, fq, ft = [1 / 40.0, 4e-4, 0.0], 0.02, 0.05, 0.03
    robot = _compliant(c, jm=jm, fq=fq, ft=ft, model=_pendulum())
    traj = ds.RestToRest([-0.3], [1.2], 1.0)
    times = np.linspace(0.0, 1.0, 9)
    U = 9.0
    got = ds.scale(robot, traj, [U], samples=times).feasible
    derivs = np.asarray(traj.derivatives(times))[:, :, 0]
    polys = pendulum_rows(
        derivs, mass=1.2, length=0.4, inertia=0.03, g0=9.81, c=c, jm=jm, fq=fq, ft=ft
    )
    assert polys[3].degree() == 8
    _same(_pairs(got), feasible_set([(p, -U, U) for p in polys]), 1e-9)


ISLANDS = {  # a 2R case whose Λ has two intervals (found by a search, rounded)
    "c": [1 / 500.0, 1e-4, 0.0],
    "jm": 0.0032,
    "q0": [0.51, 0.95],
    "qf": [1.44, 1.2],
    "times": [0.25, 0.94],
    "upper": [16.2, 34.6],
    "lower": [-10.8, -14.2],
}


@pytest.mark.parametrize("case", ["paper", "islands", "quintic"])
def test_planar_2r_matches_sympy(case):
    """The 2R arm with a cubic (or quintic) spring: Λ, islands included, to 1e-9."""
    if case == "islands":
        p = ISLANDS
        c, jm = p["c"], p["jm"]
        traj, times = ds.RestToRest(p["q0"], p["qf"], 1.0), np.array(p["times"])
        upper, lower = np.array(p["upper"]), np.array(p["lower"])
    else:
        c = [0.01, 5e-5, 0.0] if case == "paper" else [0.01, -2e-5, 2e-8]
        jm, traj = 0.05, ds.RestToRest([0.0, 0.0], [1.0, 1.5], 1.0)
        times, upper = np.linspace(0.0, 1.0, 11), np.array([20.0, 10.0])
        lower = -upper
    fq, ft = np.array([0.02, 0.0]), np.array([0.0, 0.04])
    robot = _compliant(c, jm=jm, fq=fq, ft=ft)
    got = ds.scale(robot, traj, [L.MotorTorque(upper, lower)], samples=times).feasible
    derivs = np.asarray(traj.derivatives(times))
    rows = planar_2r_rows(derivs, gravity=True, c=[c, c], jm=[jm, jm], fq=fq, ft=ft)
    want = feasible_set([(p, lower[j], upper[j]) for sample in rows for j, p in enumerate(sample)])
    if case == "islands":
        assert len(want) == 2
    assert rows[1][0].degree() == (12 if case == "quintic" else 8)
    _same(_pairs(got), want, 1e-9)


# -- brute force: direct inverse dynamics at many λ ------------------------------------------


def _direct(robot, traj, times, lam, h=1e-4):
    """u and θ̇ at the samples of the motion scaled by λ, by Pinocchio's RNEA on q_λ(s) =
    q(t + λ s) and central differences (7 points, O(h⁶)) of θ(s) = q_λ(s) + φ(τ_L(s))."""
    model, data = robot.model, robot.model.createData()
    offsets = np.arange(-3, 4) * h
    theta = np.empty((offsets.size, times.size, robot.dof))
    spring0 = None
    for i, s in enumerate(offsets):
        d = np.asarray(traj.derivatives(np.clip(times + lam * s, 0.0, traj.duration)))
        q, v, a = d[0], lam * d[1], lam**2 * d[2]
        tau = np.array([pin.rnea(model, data, q[k], v[k], a[k]) for k in range(times.size)])
        tau += robot.link_friction * v
        theta[i] = q + deflection(robot.compliance, tau)
        if s == 0:
            spring0 = tau
    w1 = np.array([-1, 9, -45, 0, 45, -9, 1]) / (60 * h)
    w2 = np.array([2, -27, 270, -490, 270, -27, 2]) / (180 * h * h)
    dtheta = np.tensordot(w1, theta, axes=1)
    ddtheta = np.tensordot(w2, theta, axes=1)
    return spring0 + robot.rotor_inertia * ddtheta + robot.motor_friction * dtheta, dtheta


def test_brute_force_scan_agrees_with_the_sets():
    """At 60 λ over (0, 2 λ_max], a λ is in Λ exactly when the directly computed torques meet
    the limits (λ within 1e-4 of an end skipped: the differences are good to ~1e-7)."""
    c = [0.01, 5e-5, 0.0]
    robot = _compliant(c, fq=[0.02, 0.0], ft=[0.0, 0.04])
    traj = ds.RestToRest([0.2, -0.4], [1.0, 1.5], 1.0)
    times = np.linspace(0.0, 1.0, 9)[1:-1]  # the rests hold at any λ
    U = np.array([20.0, 10.0])
    got = ds.scale(robot, traj, [U], samples=times).feasible
    ends = np.array([x for x in (*got.lo, *got.hi) if 0 < x < np.inf])
    checked = 0
    for lam in np.linspace(0.02, 2.0 * got.sup, 60):
        if ends.size and np.min(np.abs(ends - lam)) <= 1e-4 * lam:
            continue
        u, _ = _direct(robot, traj, times, lam)
        assert bool(np.all(np.abs(u) <= U)) == bool(lam in got), lam
        checked += 1
    assert checked >= 55


# -- simulation ------------------------------------------------------------------------------


def test_simulation_tracks_at_lambda_max_within_every_limit():
    """Forward simulation with the nonlinear spring (τ = φ⁻¹(θ − q)) at λ_max: the links
    follow to 1e-8 rad, and the torque, deflection and motor velocity stay within bounds
    (to 1e-5 of them between the 201 samples Λ was computed on: measured 1.5e-6 for the
    deflection of joint 1, which sets λ_max)."""
    robot = _compliant([0.01, 5e-5, 0.0], ft=0.02)
    traj = ds.RestToRest([0.0, 0.0], [1.0, 1.5], 1.0)
    U, dmax, wmax = np.array([20.0, 10.0]), np.array([0.3, 0.3]), np.array([5.0, 5.0])
    lims = [L.MotorTorque(U), L.Deflection(dmax), L.MotorVelocity(wmax)]
    lam = ds.scale(robot, traj, lims, samples=201).lambda_max
    sim = ds.simulate(robot, traj, lam, samples=2001)
    assert sim.success and not sim.diverged
    assert sim.tracking_error < 1e-8, sim
    tol = 1 + 1e-5
    assert np.all(np.abs(sim.torque) <= U * tol)
    assert np.all(np.abs(sim.theta - sim.q) <= dmax * tol)
    assert np.all(np.abs(sim.dtheta) <= wmax * tol)
    # the spring is nonlinear: its torque differs from K (θ − q) by more than tracking noise
    spring = spring_torque(robot.compliance, sim.theta - sim.q)
    assert np.max(np.abs(spring - 100.0 * (sim.theta - sim.q))) > 1e-2


def test_panda_harmonic_example():
    """examples/panda_harmonic.toml: the datasheet quintic (degree-12 torque rows); at 201
    samples λ_max is where the directly computed torques and motor velocities (RNEA and
    finite differences) first break a limit: met 1e-4 below it, broken 1e-4 above."""
    job = load_job(Path(__file__).resolve().parents[1] / "examples" / "panda_harmonic.toml")
    robot, traj = job.robot, job.trajectory
    assert robot.compliance_degree == 5 and np.all(robot.compliance[:, 1] < 0)
    times = np.linspace(0.0, traj.duration, 201)
    res = ds.scale(robot, traj, job.limits, samples=times)
    torque, velocity = (lim for lim in job.limits)
    assert res.lambda_max == pytest.approx(0.9009, rel=1e-3)  # certified: 0.900985

    def met(lam):
        u, w = _direct(robot, traj, times, lam)
        return bool(np.all(np.abs(u) <= torque.upper) and np.all(np.abs(w) <= velocity.maximum))

    assert met(res.lambda_max * (1 - 1e-4)) and not met(res.lambda_max * (1 + 1e-4))


@pytest.mark.parametrize("factor", [1e-2, 3.7, 250.0])
def test_time_unit_law_with_a_nonlinear_spring(factor):
    """Λ(cT) = c Λ(T): the same path c times slower (degree-8 rows judged in the unit of T)."""
    robot = _compliant([0.01, 5e-5, 0.0], fq=0.02, ft=0.03)
    lims = [L.MotorTorque([20.0, 10.0]), L.Deflection([0.3, 0.3])]
    a = ds.scale(robot, ds.RestToRest([0.0, 0.0], [1.0, 1.5], 1.0), lims, samples=31)
    b = ds.scale(robot, ds.RestToRest([0.0, 0.0], [1.0, 1.5], factor), lims, samples=31)
    np.testing.assert_allclose(b.feasible.lo, factor * a.feasible.lo, rtol=1e-9)
    np.testing.assert_allclose(b.feasible.hi, factor * a.feasible.hi, rtol=1e-9)
