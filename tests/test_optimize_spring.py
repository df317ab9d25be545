"""``optimize`` with nonlinear springs (issue 22, item 4): the timing monomials of a cubic or
quintic compliance, their coefficients against the core's dynamics, and the optimized timing
of the 2R arm checked by direct inverse dynamics (Pinocchio's RNEA and its derivatives, with
the spring's φ written out here), by the certificate and by forward simulation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import dynscale as ds
from dynscale import limits as L
from dynscale.jets import dynamics_jets
from dynscale.polynomials import lambda_polynomials
from dynscale.quantities import NAMES
from dynscale.timing import (
    MONOMIALS,
    chain_rule,
    direct_quantities,
    monomial_table,
    path_derivatives,
    timing_polynomials,
)
from oracles.drives import pinocchio_jets

ARM = ds.planar_2r(gravity=True)
TRAJ = ds.RestToRest([0.0, 0.0], [1.0, 1.5], 1.0)
CUBIC, QUINTIC = [0.01, 5e-5, 0.0], [0.01, -2e-5, 2e-8]


def _robot(c, *, fq=(0.02, 0.0), ft=(0.0, 0.04)):
    return ds.ElasticRobot.from_model(
        ARM.model, rotor_inertia=0.05, compliance=c, link_friction=fq, motor_friction=ft
    )


@pytest.mark.parametrize("degree", [3, 5])
def test_monomial_table_is_the_closed_form_set(degree):
    """The products of the spring's formulas are exactly the monomials of weight ≤ 2d + 2
    with s⁽³⁾ at most squared, s⁽⁴⁾ at most once and never both: 50 and 120, the twelve
    of the linear spring first."""
    table = monomial_table(degree)
    weight = 2 * degree + 2
    want = {
        (a, b, c, d)
        for a in range(weight + 1)
        for b in range(weight // 2 + 1)
        for c in range(3)
        for d in range(2)
        if a + 2 * b + 3 * c + 4 * d <= weight and c * d == 0
    }
    assert len(table) == len(set(table)) == len(want) == {3: 50, 5: 120}[degree]
    assert set(table) == want and table[:12] == MONOMIALS


@settings(max_examples=8, deadline=None)
@given(
    timing=st.lists(st.floats(-3.0, 3.0), min_size=4, max_size=4),
    quintic=st.booleans(),
)
def test_timing_polynomial_equals_the_dynamics_at_any_timing(timing, quintic):
    """At any (ṡ, s̈, s⁽³⁾, s⁽⁴⁾) every quantity from the table's coefficients equals the
    core's dynamics of the timed motion (its λ-polynomials at λ = 1, univariate products)."""
    robot = _robot(QUINTIC if quintic else CUBIC)
    s = np.linspace(0.0, 1.0, 7)
    path = path_derivatives(TRAJ, s)
    poly = timing_polynomials(robot, path, s=s)
    x = np.tile(np.array(timing)[:, None], (1, s.size))
    want = direct_quantities(robot, chain_rule(path, x), "elastic")
    for name in NAMES:
        got = poly.evaluate(name, x)
        scale = max(float(np.abs(want[name]).max()), 1e-12)
        np.testing.assert_allclose(got, want[name], rtol=0, atol=1e-11 * scale, err_msg=name)


def test_uniform_timing_is_the_nonlinear_lambda_polynomial():
    """ṡ = λ/T0 collapses the 120 monomials to the degree-12 λ-polynomials of ``scale``."""
    robot = _robot(QUINTIC)
    t = np.linspace(0.0, 1.0, 9)
    derivs = np.asarray(TRAJ.derivatives(t))
    want = lambda_polynomials(robot, derivs, dynamics_jets(robot, derivs), "elastic")
    got = timing_polynomials(robot, path_derivatives(TRAJ, t), s=t).uniform(TRAJ.duration)
    assert got.torque.shape[-1] == 13
    for name in NAMES:
        w = getattr(want, name)
        np.testing.assert_allclose(getattr(got, name), w, rtol=1e-10, atol=1e-12 * np.abs(w).max())


def _direct_motor(robot, motion, times):
    """u, θ − q and θ̇ of a timed motion by Pinocchio (oracles.drives) and φ written out:
    θ − q = φ(τ_L), θ̇ = q̇ + φ'(τ_L) τ̇_L, u = τ_L + J (q̈ + φ'(τ_L) τ̈_L + φ''(τ_L) τ̇_L²)
    + Fθ θ̇, with τ_L = τ + g + Fq q̇."""
    jets = pinocchio_jets(robot, motion, times, 1.0)
    d = np.asarray(motion.derivatives(times))
    c1, c3, c5 = robot.compliance.T
    fq = robot.link_friction
    spring, rate, accel = jets[0] + fq * d[1], jets[1] + fq * d[2], jets[2] + fq * d[3]
    phi = c1 * spring + c3 * spring**3 + c5 * spring**5
    slope = c1 + 3 * c3 * spring**2 + 5 * c5 * spring**4
    bend = 6 * c3 * spring + 20 * c5 * spring**3
    dtheta = d[1] + slope * rate
    u = spring + robot.rotor_inertia * (d[2] + slope * accel + bend * rate**2)
    return u + robot.motor_friction * dtheta, phi, dtheta


@pytest.fixture(scope="module")
def optimized():
    pytest.importorskip("casadi")
    robot = _robot(CUBIC)
    lims = [L.MotorTorque([20.0, 10.0]), L.Deflection([0.2, 0.1]), L.MotorVelocity([5.0, 5.0])]
    res = ds.optimize_timing(robot, TRAJ, lims, levels=1, initial_intervals=8)
    return robot, lims, res


def test_optimized_timing_meets_the_limits_by_direct_inverse_dynamics(optimized):
    """The optimized law of the cubic-spring 2R arm, on 1,501 points by Pinocchio and the
    spring's φ (no dynscale dynamics): every limit met to 1e-6 and one at its bound, T below
    the uniform optimum; the certificate holds and the simulation with the nonlinear spring
    tracks to 1e-8 rad."""
    robot, lims, res = optimized
    assert res.success and res.certified, res.message
    assert res.T < 0.95 * res.uniform_T
    times = np.linspace(0.0, res.T, 1501)
    u, delta, dtheta = _direct_motor(robot, res.motion, times)
    ratio = max(
        float(np.max(np.abs(u) / lims[0].upper)),
        float(np.max(np.abs(delta) / lims[1].maximum)),
        float(np.max(np.abs(dtheta) / lims[2].maximum)),
    )
    assert 0.99 < ratio <= 1.0 + 1e-6
    assert res.tracking_error < 1e-8 and res.final_velocity < 1e-6


@pytest.mark.slow
def test_the_spring_matters_to_the_optimum(optimized):
    """The same problem with the linear spring K = 1/c1 has another optimum (the cubic term
    is felt), and both are certified."""
    _, lims, res = optimized
    linear = ds.optimize_timing(
        _robot([CUBIC[0], 0.0, 0.0]), TRAJ, lims, levels=1, initial_intervals=8, simulate=False
    )
    assert linear.certified and abs(linear.T - res.T) > 1e-3 * res.T


@pytest.mark.slow
def test_panda_harmonic_optimized():
    """examples/panda_harmonic.toml (datasheet quintic, 120 monomials), three levels: a
    certified T below the uniform optimum 0.388463 s, checked by direct inverse dynamics at
    1/4, 1/2 and 3/4 of every knot interval (the differences of τ̇ that give τ̈ straddle the
    kinks of q⁽⁵⁾ at the knots: measured 1e-3 of U there, 2e-5 between them) and simulated."""
    pytest.importorskip("casadi")
    from dynscale.jobs import load_job

    job = load_job(Path(__file__).resolve().parents[1] / "examples" / "panda_harmonic.toml")
    res = ds.optimize_timing(job.robot, job.trajectory, job.limits, levels=3)
    assert res.success and res.certified, res.message
    assert res.T < 0.7 * res.uniform_T
    ends = np.unique(res.motion.timing.knots) * res.T
    width = np.diff(ends)
    times = np.concatenate([ends[:-1] + f * width for f in (0.25, 0.5, 0.75)])
    u, _, dtheta = _direct_motor(job.robot, res.motion, times)
    torque, velocity = job.limits
    core = direct_quantities(job.robot, res.motion.derivatives(times), "elastic")
    assert np.max(np.abs(u - core["torque"]) / torque.upper) < 1e-4
    assert np.max(np.abs(u) / torque.upper) <= 1 + 1e-4
    assert np.max(np.abs(dtheta) / velocity.maximum) <= 1 + 1e-9
    assert res.tracking_error < 1e-8
