"""The default integrator on a stiff joint, the plant's Jacobian and the per-cell drive.

The oracles: DOP853 at 1e-12 (the integrator that was the default, an explicit method of
order 8 whose error is far below its tolerance) for LSODA's motion; central differences of
the right-hand side for the analytic Jacobian; scipy's B-spline for the polynomials per cell.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import make_interp_spline

import dynscale
from dynscale.plant import GridPolynomials, PlantDynamics
from dynscale.simulation import LSODA_GROWTH, pd_gains, simulate


def _stiff_problem():
    """The 2R arm with a stiff second joint: K = 1e4 N·m/rad on J = 0.01 kg·m² (the motor
    alone at 1,000 rad/s), the first as in the paper; 0.5 s rest to rest, no gravity."""
    robot = dynscale.planar_2r(stiffness=[100.0, 1e4], rotor_inertia=[0.05, 0.01])
    return robot, dynscale.RestToRest([0.0, 0.0], [0.8, -0.6], 0.5)


@pytest.fixture(scope="module")
def stiff():
    robot, trajectory = _stiff_problem()
    return {
        loop: {
            method: simulate(robot, trajectory, 1.0, samples=2001, feedback=loop, method=method)
            for method in ("auto", "DOP853")
        }
        for loop in ("open", "closed")
    }


@pytest.mark.parametrize("loop", ["open", "closed"])
def test_default_agrees_with_dop853_on_a_stiff_joint(stiff, loop) -> None:
    fast, ref = stiff[loop]["auto"], stiff[loop]["DOP853"]
    assert fast.method == "LSODA" and ref.method == "DOP853"  # no gravity: nothing amplifies
    assert fast.success and ref.success
    # LSODA's error stays near its tolerance (1e-12 on states of order 1): measured 2.2e-11
    # rad open loop, 7e-12 closed, against DOP853 (itself within 3e-13 of the path);
    # 1e-10 is four orders below the 1e-6 rad that verify judges tracking by.
    assert np.max(np.abs(fast.q - ref.q)) <= 1e-10
    assert np.max(np.abs(fast.theta - ref.theta)) <= 1e-10
    assert np.max(np.abs(fast.dtheta - ref.dtheta)) <= 1e-8
    assert abs(fast.tracking_error - ref.tracking_error) <= 1e-10
    assert fast.tracking_error <= 1e-9
    # the stiff joint sets DOP853's step; LSODA's implicit steps need fewer evaluations
    # (measured 1,542 against 8,369 open loop, 1,619 against 33,533 closed)
    assert fast.nfev < ref.nfev / (2 if loop == "open" else 10)


def test_closed_loop_feedback_agrees(stiff) -> None:
    fast, ref = stiff["closed"]["auto"], stiff["closed"]["DOP853"]
    assert fast.feedback_ratio < 1e-9 and ref.feedback_ratio < 1e-9
    # measured 5e-10 N·m apart, against a feed-forward of tens of N·m
    np.testing.assert_allclose(fast.feedback_torque, ref.feedback_torque, rtol=0, atol=2e-8)


def test_auto_runs_dop853_where_the_plant_amplifies_errors(case_ii) -> None:
    # Case II open loop under gravity at λ = 0.2 (5 s): σ T/λ above ln 10, DOP853 runs;
    # closed loop the PD makes the plant stable and LSODA runs.
    case, _ = case_ii
    open_ = simulate(case.robot, case.trajectory, 0.2, samples=501)
    assert open_.instability * open_.duration > np.log(LSODA_GROWTH)
    assert open_.method == "DOP853"
    closed = simulate(case.robot, case.trajectory, 0.2, samples=501, feedback="closed")
    assert closed.instability < 0 and closed.method == "LSODA"
    assert closed.tracking_error <= 1e-8


def test_lsoda_that_gives_up_returns_the_part_reached(stiff, monkeypatch) -> None:
    """A real ODEPACK failure (mxstep exceeded): its output past the failure is garbage; the
    simulation keeps the grid points before it, which are the successful run's."""
    from dynscale import simulation as module

    robot, trajectory = _stiff_problem()
    full = stiff["open"]["auto"]
    monkeypatch.setattr(module, "_LSODA_STEPS", 3)  # fewer steps than one grid interval needs
    sim = simulate(robot, trajectory, 1.0, samples=2001, method="LSODA")
    assert not sim.success and sim.message.startswith("Excess work done")
    rows = sim.q.shape[0]
    assert 1 <= rows < 2001 and np.isfinite(sim.q).all() and np.isfinite(sim.dtheta).all()
    assert sim.tracking_error == np.inf and sim.diverged
    np.testing.assert_allclose(sim.q, full.q[:rows], rtol=0, atol=1e-12)


def test_auto_integrates_again_by_radau_where_lsoda_gives_up(stiff, monkeypatch) -> None:
    """method="auto" does not stop where LSODA gives up (seen on an optimized Panda timing
    with Coulomb friction): that piece runs again by Radau, and the motion is DOP853's."""
    from dynscale import simulation as module

    robot, trajectory = _stiff_problem()
    ref = stiff["open"]["DOP853"]
    monkeypatch.setattr(module, "_AUTO_LSODA_STEPS", 3)  # LSODA gives up at once
    sim = simulate(robot, trajectory, 1.0, samples=2001)
    assert sim.success and sim.method == "LSODA, then Radau"
    assert sim.q.shape == ref.q.shape
    np.testing.assert_allclose(sim.q, ref.q, rtol=0, atol=1e-9)
    assert abs(sim.tracking_error - ref.tracking_error) <= 1e-9


def _robots():
    """Plants with every term of the dynamics: viscous and Coulomb friction, a damper, a
    nonlinear spring (the Coulomb width is 0.5 rad/s below, so differences resolve tanh)."""
    base = dynscale.planar_2r(gravity=True).model
    common = {"rotor_inertia": [0.05, 0.02], "link_friction": [0.1, 0.2]}
    return {
        "coulomb": dynscale.ElasticRobot.from_model(
            base,
            stiffness=[100.0, 300.0],
            motor_friction=[0.3, 0.1],
            link_coulomb=[0.5, 0.2],
            motor_coulomb=[0.4, 0.6],
            **common,
        ),
        "damper": dynscale.ElasticRobot.from_model(
            base, stiffness=[100.0, 300.0], damping=[0.5, 1.5], **common
        ),
        "spring": dynscale.ElasticRobot.from_model(
            base, compliance=[[0.01, 0.002, 1e-4], [1 / 300.0, -1e-4, 1e-5]], **common
        ),
    }


ROBOTS = _robots()


@settings(max_examples=15, deadline=None)
@given(
    name=st.sampled_from(sorted(ROBOTS)),
    model=st.sampled_from(["elastic", "rigid"]),
    closed=st.booleans(),
    seed=st.integers(0, 2**32 - 1),
)
def test_jacobian_is_the_derivative_of_the_dynamics(name, model, closed, seed) -> None:
    robot = ROBOTS[name]
    if model == "rigid" and name == "spring":
        robot = ROBOTS["coulomb"]
    rng = np.random.default_rng(seed)
    gains = pd_gains(robot) if closed else np.zeros((2, robot.dof))
    drive = rng.uniform(-5.0, 5.0, robot.dof)
    friction = rng.uniform(-1.0, 1.0, robot.dof)
    plant = PlantDynamics(robot, model, gains, 0.5, lambda t: drive, friction=lambda t: friction)
    x = rng.uniform(-1.0, 1.0, plant.dim)
    h = 1e-6
    numeric = np.empty((plant.dim, plant.dim))
    for i in range(plant.dim):
        e = np.zeros(plant.dim)
        e[i] = h
        numeric[:, i] = (plant.rhs(0.3, x + e) - plant.rhs(0.3, x - e)) / (2 * h)
    analytic = plant.jac(0.3, x)
    scale = np.max(np.abs(numeric))
    np.testing.assert_allclose(analytic, numeric, rtol=0, atol=1e-6 * scale)


@settings(max_examples=60, deadline=None)
@given(
    t=st.one_of(st.floats(-0.05, 1.05), st.sampled_from([0.0, 0.25, 0.5, 0.6, 1.0])),
    pieces=st.sampled_from([1, 2, 5]),
)
def test_grid_polynomials_are_the_splines(t, pieces) -> None:
    # Each cell's Taylor polynomial is the spline of its piece (outside the grid, of the
    # end cells, as the spline extends): equal up to round-off of the values (~1e-16).
    times = np.linspace(0.0, 1.0, 51)
    values = np.column_stack([np.sin(7 * times), np.exp(times), times**6])
    step = (times.size - 1) // pieces
    splines = [
        make_interp_spline(
            times[i * step : (i + 1) * step + 1], values[i * step : (i + 1) * step + 1], k=5
        )
        for i in range(pieces)
    ]
    poly = GridPolynomials(times, splines)
    cell = min(max(int(np.floor(t * 50)), 0), 49)
    oracle = splines[min(cell // step, pieces - 1)](t)
    np.testing.assert_allclose(poly(t), oracle, rtol=1e-13, atol=1e-13)


@settings(max_examples=20, deadline=None)
@given(
    name=st.sampled_from(sorted(ROBOTS)),
    model=st.sampled_from(["elastic", "rigid"]),
    closed=st.booleans(),
    t=st.floats(-0.05, 1.05),
    seed=st.integers(0, 2**32 - 1),
)
def test_compiled_drive_is_the_spline_drive(name, model, closed, t, seed) -> None:
    # The dynamics read a GridPolynomials drive in one compiled call (the linear terms and
    # the cell's polynomial); the oracle is the same plant driven by scipy's spline itself,
    # through numpy: f and ∂f/∂x equal up to round-off.
    robot = ROBOTS[name]
    if model == "rigid" and name == "spring":
        robot = ROBOTS["coulomb"]
    rng = np.random.default_rng(seed)
    times = np.linspace(0.0, 1.0, 41)
    spline = make_interp_spline(times, rng.uniform(-5.0, 5.0, (times.size, robot.dof)), k=5)
    gains = pd_gains(robot) if closed else np.zeros((2, robot.dof))
    compiled = PlantDynamics(robot, model, gains, 0.5, GridPolynomials(times, [spline]))
    oracle = PlantDynamics(robot, model, gains, 0.5, lambda s: spline(s))
    x = rng.uniform(-1.0, 1.0, compiled.dim)
    f = oracle.rhs(t, x)
    np.testing.assert_allclose(compiled.rhs(t, x), f, rtol=0, atol=1e-11 * np.max(np.abs(f)))
    j = oracle.jac(t, x)
    np.testing.assert_allclose(compiled.jac(t, x), j, rtol=0, atol=1e-11 * np.max(np.abs(j)))


@pytest.mark.parametrize("pieces", [1, 4, 25])
def test_grid_polynomials_hold_the_spline_derivatives_of_every_cell(pieces) -> None:
    # Every cell's Taylor coefficients against scipy's evaluation of the spline's
    # derivatives at its midpoint: the interior cells come from the uniform-knot map of six
    # B-spline coefficients, those near the ends of each piece (and all cells of pieces of
    # 8 cells) from the evaluation itself. The grid is not [0, 1]: its knots are uniform
    # only to the round-off of linspace, which the map ignores (~1e-13 of a term).
    times = np.linspace(2.0, 7.0, 201)
    values = np.column_stack([np.sin(3 * times), np.exp(times / 7), np.cos(times) ** 5])
    step = (times.size - 1) // pieces
    parts = [slice(i * step, (i + 1) * step + 1) for i in range(pieces)]
    splines = [make_interp_spline(times[p], values[p], k=5) for p in parts]
    poly = GridPolynomials(times, splines)
    h = times[1] - times[0]
    for k in range(6):
        want = np.concatenate(
            [s(poly.mid[i * step : (i + 1) * step], nu=k) for i, s in enumerate(splines)]
        )
        term = (poly.coeffs[:, :, k] - want / math.factorial(k)) * (h / 2) ** k
        np.testing.assert_allclose(term, 0.0, rtol=0, atol=1e-13 * np.max(np.abs(values)))


@pytest.mark.parametrize("name", [*sorted(ROBOTS), "linear"])
@pytest.mark.parametrize("model", ["elastic", "rigid"])
def test_integrators_call_the_same_dynamics(name, model) -> None:
    # PlantDynamics.fun and fun_jac are what the integrators call: for a linear plant under
    # a grid drive closures of the same compiled calls and ABA (f equal to rhs to the bit,
    # ∂f/∂x to jac up to round-off: the same products summed in another order); else the
    # methods themselves.
    robot = ROBOTS.get(name) or dynscale.planar_2r(gravity=True)
    if model == "rigid" and name == "spring":
        robot = dynscale.planar_2r(gravity=True)
    times = np.linspace(0.0, 1.0, 41)
    spline = make_interp_spline(times, np.cos(np.outer(times, [1.0, 2.0])), k=5)
    drive = GridPolynomials(times, [spline])
    plant = PlantDynamics(robot, model, pd_gains(robot), 0.5, drive)
    x = np.random.default_rng(3).uniform(-1.0, 1.0, plant.dim)
    assert (plant.fun == plant.rhs) == (plant.fun_jac == plant.jac) == plant.nonlinear
    for t in (-0.1, 0.0, 0.37, 1.0, 1.2):
        assert np.array_equal(plant.fun(t, x), plant.rhs(t, x))
        j = plant.jac(t, x)
        np.testing.assert_allclose(plant.fun_jac(t, x), j, rtol=0, atol=1e-14 * np.max(np.abs(j)))


def _spy_odeint(monkeypatch):
    """Record each odeint call's critical times and LSODA's method per output point."""
    from dynscale import simulation as module

    real, calls = module.odeint, []

    def spy(fun, y0, t, **kwargs):
        y, info = real(fun, y0, t, **kwargs)
        calls.append((np.asarray(kwargs["tcrit"]), info["mused"]))
        return y, info

    monkeypatch.setattr(module, "odeint", spy)
    return calls


def test_lsoda_keeps_its_stiff_mode_from_piece_to_piece(monkeypatch) -> None:
    """Joint 2 rests with Coulomb friction on its link: the smoothed friction makes the plant
    stiff (∂q̈/∂q̇ ~ Fc / (w M) ~ 1e9 /s), where LSODA's non-stiff mode, in which each new
    call starts, can stall. The pieces are one call that stops at each piece's end (the
    kinks) and goes on in BDF (method 2); the links follow the path, as one piece's do (the
    trajectory is smooth: pieces change only the interpolation; Radau, 12 s here, agrees
    with both to 2.3e-11 rad)."""
    robot = dynscale.planar_2r(link_coulomb=[0.0, 0.5])
    trajectory = dynscale.RestToRest([0.0, 0.0], [0.6, 0.0], 0.5)
    calls = _spy_odeint(monkeypatch)
    sim = simulate(robot, trajectory, 1.0, samples=401, pieces=4)
    assert sim.success and sim.method == "LSODA"
    [(tcrit, mused)] = calls
    np.testing.assert_array_equal(tcrit, sim.times[[100, 200, 300, 400]])
    assert np.all(mused[100:] == 2)
    assert sim.tracking_error < 1e-9
    whole = simulate(robot, trajectory, 1.0, samples=401)
    np.testing.assert_allclose(sim.q, whole.q, rtol=0, atol=1e-10)


def test_auto_falls_back_to_radau_from_the_piece_lsoda_gave_up_in(stiff, monkeypatch) -> None:
    """LSODA gives up in the third of four pieces: the grid points of the first two are its
    own, the last two pieces are Radau's, from the state at the end of the second; the
    motion is DOP853's."""
    from dynscale import simulation as module

    robot, trajectory = _stiff_problem()
    real_odeint, real_ivp, starts = module.odeint, module.solve_ivp, []

    def give_up(fun, y0, t, **kwargs):  # a failure reported at grid point 1201 of 2001
        y, info = real_odeint(fun, y0, t, **kwargs)
        info["tcur"][1200:], info["message"] = t[1200], "Excess work done on this call."
        y[1201:] = 1e300
        return y, info

    def ivp(fun, t_span, y0, **kwargs):
        starts.append(t_span[0])
        return real_ivp(fun, t_span, y0, **kwargs)

    monkeypatch.setattr(module, "odeint", give_up)
    monkeypatch.setattr(module, "solve_ivp", ivp)
    sim = simulate(robot, trajectory, 1.0, samples=2001, pieces=4)
    assert sim.success and sim.method == "LSODA, then Radau"
    assert starts == [sim.times[1000], sim.times[1500]]
    ref = stiff["open"]["DOP853"]
    np.testing.assert_allclose(sim.q, ref.q, rtol=0, atol=1e-9)
