"""The exact Hessian of the optimizer's NLP (issue 20) against finite differences."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dynscale.limits import Jerk, MotorTorque, MotorVelocity, Velocity
from dynscale.paper import paper_case
from dynscale.timing import MONOMIALS, SplineTiming, monomial_values, optimize_timing
from dynscale.timing.nlp import NormalizedRows, SlotNlp, Slots, monomial_hessian
from dynscale.timing.polynomials import monomial_gradient
from dynscale.timing.rows import row_table
from dynscale.timing.spline import greville, uniform_knots

pytest.importorskip("casadi")

EXPONENTS = np.asarray(MONOMIALS)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(-2.0, 2.0), min_size=4, max_size=4))
def test_monomial_hessian_is_the_derivative_of_the_gradient(x):
    # Central differences of the (exact, doctested) gradient: exact for these polynomials
    # of degree ≤ 4 up to rounding and the h² term of a cubic gradient.
    x = np.asarray(x)
    h = 1e-5
    fd = np.stack(
        [
            (monomial_gradient(x + h * e) - monomial_gradient(x - h * e)) / (2 * h)
            for e in np.eye(4)
        ],
        axis=-1,
    )
    exact = monomial_hessian(x, EXPONENTS)
    assert np.abs(exact - fd).max() < 1e-6
    assert np.array_equal(exact, exact.transpose(0, 2, 1))


def test_monomial_hessian_of_s4_is_zero_and_of_sdot4_is_12_sdot2():
    x = np.array([1.5, -0.5, 2.0, 3.0])
    h = monomial_hessian(x, EXPONENTS)
    assert not h[MONOMIALS.index((0, 0, 0, 1))].any()
    assert h[MONOMIALS.index((4, 0, 0, 0)), 0, 0] == pytest.approx(12 * 1.5**2)
    assert h[MONOMIALS.index((1, 0, 1, 0)), 0, 2] == 1.0  # ṡ s⁽³⁾
    # a monomial table of another size (the drive models': products of more monomials)
    more = np.array([[5, 0, 0, 0], [2, 2, 0, 0]])
    assert monomial_hessian(x, more)[:, 0, 0] == pytest.approx([20 * 1.5**3, 2 * (-0.5) ** 2])
    assert monomial_values(x).shape == (12,)


@pytest.fixture(scope="module")
def nlp_case():
    # Case I's robot with rows of four kinds (torque, motor velocity, velocity, jerk): the
    # Hessian carries every monomial and the σ terms of path-dependent coefficients.
    case = paper_case("I")
    lims = (case.limits, MotorVelocity(8.0), Velocity(6.0), Jerk(400.0))
    table = row_table(case.robot, case.trajectory, lims, "elastic", 801, 0.0)
    return case, NormalizedRows(table)


def _point(intervals: int, degree: int, seed: int):
    """A monotone law near σ(τ) = τ and random constraint points."""
    rng = np.random.default_rng(seed)
    knots = uniform_knots(intervals, degree)
    coef = np.clip(greville(knots, degree) + rng.normal(0, 0.01, knots.size - degree - 1), 0, 1)
    coef = np.maximum.accumulate(coef)
    coef[0], coef[-1] = 0.0, 1.0
    slots = Slots(intervals)
    slots.add(rng.uniform(0.0, 1.0, 5 * intervals))
    return SplineTiming(knots, coef, degree, 0.4), slots


@pytest.fixture(scope="module")
def spring_rows():
    # A 2R arm with a cubic spring: its rows hold the 50 monomials of monomial_table(3).
    import dynscale as ds

    arm = ds.planar_2r(gravity=True)
    robot = ds.ElasticRobot.from_model(arm.model, rotor_inertia=0.05, compliance=[0.01, 5e-5, 0])
    path = ds.RestToRest([0.0, 0.0], [1.0, 1.5], 1.0)
    table = row_table(robot, path, (MotorTorque(40.0), Jerk(300.0)), "elastic", 801, 0.0)
    assert len(table.monomials) == 50
    return NormalizedRows(table)


@pytest.mark.parametrize(
    ("degree", "fixed", "spring"),
    [(5, (1, 1), False), (5, (5, 5), False), (7, (1, 5), False), (5, (1, 1), True)],
)
def test_nlp_hessian_equals_finite_differences_of_the_jacobian(
    nlp_case, spring_rows, degree, fixed, spring
):
    # The NLP's Lagrangian Hessian (upper triangle, symmetrized) against central
    # differences of Jᵀ λ_g, J the constraint Jacobian (itself checked against differences
    # of the values in test_optimize.py), at random multipliers; the twelve monomials and
    # the 50 of a cubic spring.
    rows = spring_rows if spring else nlp_case[1]
    intervals = 12
    law, slots = _point(intervals, degree, 11)
    nlp = SlotNlp(rows, intervals, degree, fixed, slots.caps, {}, "exact")
    par = nlp.params(law.knots, degree, slots.layout())
    z = np.r_[law.coefficients[fixed[0] : law.coefficients.size - fixed[1]], 1.0 / law.duration]
    lam_g = np.random.default_rng(5).normal(size=nlp.constraints.size1_out(0))
    jac = nlp.constraints.factory("dg", ["i0", "i1"], ["jac:o0:i0"])

    def grad(v):
        return np.asarray(jac(v, par)).reshape(-1, z.size).T @ lam_g

    step = 1e-6
    fd = np.column_stack([(grad(z + e) - grad(z - e)) / (2 * step) for e in step * np.eye(z.size)])
    upper = np.asarray(nlp.hess(z, par, 1.0, lam_g).full())
    exact = upper + np.triu(upper, 1).T
    assert not np.tril(upper, -1).any()  # IPOPT's convention: the upper triangle
    assert np.abs(exact - fd).max() < 1e-6 * np.abs(fd).max()
    assert np.abs(exact[-1, -1]) > 1.0 and np.abs(exact[:-1, :-1]).max() > 1.0
    # banded: control points further apart than the degree share no slot
    i, j = np.nonzero(exact[:-1, :-1])
    assert np.abs(i - j).max() == degree


def test_exact_and_quasi_newton_hessians_reach_the_same_optimum():
    # The same level solved with either Hessian: the same certified T (the NLP's optimum,
    # to IPOPT's tolerance), each with its certificate.
    case = paper_case("I")
    kw = dict(levels=1, initial_intervals=8, simulate=False)
    runs = {
        h: optimize_timing(case.robot, case.trajectory, case.limits, hessian=h, **kw)
        for h in ("exact", "limited-memory")
    }
    exact, lbfgs = runs["exact"], runs["limited-memory"]
    assert exact.certified and lbfgs.certified and exact.continuous
    assert exact.T == pytest.approx(lbfgs.T, rel=1e-6)
    assert exact.T < 0.30  # 27 % below the uniform 0.3943 s (test_optimize.py)
