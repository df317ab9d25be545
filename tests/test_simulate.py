"""Forward simulation: the feed-forward torque of a scaled trajectory, applied open loop to
Pinocchio's dynamics, reproduces the link motion and the motor motion of the inverse dynamics.

The motor reference θ(t), θ̇(t) is computed here from the sympy Lagrange oracle of the 2R arm,
not from dynscale, so the simulated motor state is checked against an independent value.
"""

from __future__ import annotations

import re
import warnings

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import dynscale
from dynscale.simulation import pd_gains, simulate
from oracles.planar2r import inverse_dynamics_jets

LINK_TOL = 1e-8  # rad


@pytest.fixture(scope="module")
def sim_i(case_i):
    case, result = case_i
    return simulate(case.robot, case.trajectory, result.lambda_max)


def _oracle_motor(robot, trajectory, lam: float, taus: np.ndarray, gravity: bool):
    """θ and θ̇ of the trajectory scaled by λ at the scaled times, from the Lagrange oracle."""
    d = trajectory.derivatives(np.clip(lam * taus, 0.0, trajectory.duration))
    d = d * lam ** np.arange(5)[:, None, None]
    tau, grav = inverse_dynamics_jets(d, gravity=gravity)
    fq, k = robot.link_friction, robot.stiffness
    tl = tau[0] + fq * d[1] + grav[0]
    dtl = tau[1] + fq * d[2] + grav[1]
    return d[0] + tl / k, d[1] + dtl / k


def test_case_i_lambda_max_tracks(case_i, sim_i) -> None:
    _, result = case_i
    sim = sim_i
    assert result.lambda_max == pytest.approx(2.5365, abs=1e-4)
    assert sim.success, sim.message
    assert sim.tracking_error <= LINK_TOL
    assert sim.motor_error <= LINK_TOL
    assert np.max(np.abs(sim.dq - sim.dq_desired)) <= 1e-7
    assert np.max(np.abs(sim.dtheta - sim.dtheta_desired)) <= 1e-7
    # The motion ends where the path ends, at T/λ.
    assert sim.times[-1] == pytest.approx(1.0 / result.lambda_max, rel=1e-14)
    assert np.allclose(sim.q[-1], np.radians([30.0, 60.0]), atol=LINK_TOL)
    # The quintic spline is many orders of magnitude below the 1e-8 target: at the round-off
    # of the torque itself (≈ 1e-13 relative).
    assert sim.interpolation_error <= 1e-10 * np.max(np.abs(sim.torque))


def test_case_i_motor_state_equals_oracle(case_i, sim_i) -> None:
    case, result = case_i
    theta, dtheta = _oracle_motor(
        case.robot, case.trajectory, result.lambda_max, sim_i.times, gravity=False
    )
    assert np.max(np.abs(sim_i.theta - theta)) <= LINK_TOL
    assert np.max(np.abs(sim_i.dtheta - dtheta)) <= 1e-7
    # The elastic motion is not the rigid one: the motors lead the links by the deflection.
    assert np.max(np.abs(theta - sim_i.q)) > 0.05


def test_case_i_feedforward_equals_scaled_polynomials(case_i, sim_i) -> None:
    """At the 51 samples, u(τ) of the simulation is the ScalingResult's scaled torque."""
    _, result = case_i
    lam = result.lambda_max
    every = (sim_i.times.size - 1) // (result.times.size - 1)
    assert np.allclose(sim_i.original_times[::every], result.times, rtol=0, atol=1e-15)
    diff = np.max(np.abs(sim_i.torque[::every] - result.scaled_torque(lam)))
    assert diff <= 1e-12 * np.max(np.abs(sim_i.torque))  # round-off only


@pytest.mark.parametrize("end", ["lambda_min", "lambda_max"])
def test_case_ii_tracks_with_gravity(case_ii, end: str) -> None:
    case, result = case_ii
    lam = getattr(result, end)
    sim = simulate(case.robot, case.trajectory, lam, samples=5001)
    assert sim.success
    assert sim.tracking_error <= LINK_TOL
    theta, dtheta = _oracle_motor(case.robot, case.trajectory, lam, sim.times, gravity=True)
    assert np.max(np.abs(sim.theta - theta)) <= LINK_TOL
    assert np.max(np.abs(sim.dtheta - dtheta)) <= 1e-7
    # At rest at both ends the motors hold the arm against gravity: θ − q = K⁻¹ g(q) ≠ 0.
    assert np.max(np.abs(sim.theta[-1] - sim.q[-1])) > 1e-3


def test_case_iii_friction_constant_velocity_tracks() -> None:
    case = dynscale.paper_case("III")
    sim = simulate(case.robot, case.trajectory, 8.9, samples=2001)
    assert sim.tracking_error <= LINK_TOL
    theta, dtheta = _oracle_motor(case.robot, case.trajectory, 8.9, sim.times, gravity=False)
    assert np.max(np.abs(sim.theta - theta)) <= LINK_TOL
    assert np.max(np.abs(sim.dtheta - dtheta)) <= 1e-7


def test_rigid_model_tracks(case_i) -> None:
    case, _ = case_i
    rigid = dynscale.scale(case.robot, case.trajectory, case.limits, model="rigid")
    sim = simulate(case.robot, case.trajectory, rigid.lambda_max, model="rigid", samples=2001)
    assert sim.model == "rigid"
    assert sim.tracking_error <= LINK_TOL
    assert np.array_equal(sim.theta, sim.q) and np.array_equal(sim.dtheta, sim.dq)


def test_rigid_feedforward_is_not_the_elastic_one(case_i, sim_i) -> None:
    """The two models need different torques for the same motion (so the check discriminates)."""
    case, result = case_i
    rigid = simulate(case.robot, case.trajectory, result.lambda_max, model="rigid", samples=2001)
    every = (sim_i.times.size - 1) // (rigid.times.size - 1)
    assert np.max(np.abs(rigid.torque - sim_i.torque[::every])) > 5.0


def test_plant_mismatch_is_detected(case_i) -> None:
    """5 % stiffness error in the plant: the links leave the path by millimetres of radian."""
    case, result = case_i
    plant = dynscale.planar_2r(stiffness=105.0)
    sim = simulate(case.robot, case.trajectory, result.lambda_max, plant=plant, samples=2001)
    assert sim.success
    assert sim.tracking_error > 1e-3


def test_radau_agrees(case_i, sim_i) -> None:
    case, result = case_i
    sim = simulate(
        case.robot,
        case.trajectory,
        result.lambda_max,
        method="Radau",
        rtol=1e-10,
        atol=1e-10,
        samples=2001,
    )
    assert sim.tracking_error <= 1e-8
    every = (sim_i.times.size - 1) // (sim.times.size - 1)
    assert np.max(np.abs(sim.theta - sim_i.theta[::every])) <= 1e-8


@pytest.fixture(scope="module")
def pinocchio_models() -> dict[str, object]:
    erd = pytest.importorskip("example_robot_data")
    from test_jets import _branching_model

    panda = erd.load("panda").model
    fingers = [panda.getJointId(n) for n in ("panda_finger_joint1", "panda_finger_joint2")]
    return {
        "ur5": erd.load("ur5").model,
        "panda": pin.buildReducedModel(panda, fingers, pin.neutral(panda)),
        "branching": _branching_model(),  # prismatic and unaligned joints, a tree
    }


def _spatial_problem(models, name: str, seed: int):
    robot = dynscale.ElasticRobot.from_model(
        models[name],
        stiffness=3000.0,
        rotor_inertia=0.2,
        link_friction=0.05,
        motor_friction=0.1,
        name=name,
    )
    rng = np.random.default_rng(seed)
    q0 = rng.uniform(-1.0, 1.0, robot.dof)
    return robot, dynscale.RestToRest(q0, q0 + rng.uniform(-1.0, 1.0, robot.dof), 1.0)


@pytest.mark.parametrize("model", ["elastic", "rigid"])
@pytest.mark.parametrize("name", ["ur5", "panda", "branching"])
def test_spatial_robots_track(pinocchio_models, name: str, model: str) -> None:
    """Gravity, friction, 6-7 joints: the feed-forward reproduces the motion in Pinocchio."""
    robot, traj = _spatial_problem(pinocchio_models, name, seed=7)
    sim = simulate(robot, traj, 1.5, model=model, samples=2001)
    assert sim.success
    assert sim.tracking_error <= LINK_TOL
    assert sim.motor_error <= LINK_TOL
    assert np.max(np.abs(sim.dtheta - sim.dtheta_desired)) <= 1e-7


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ur5", "panda", "branching"])
@pytest.mark.parametrize("seed", range(4))
def test_spatial_robots_track_dense(pinocchio_models, name: str, seed: int) -> None:
    """The same at the default 20001-point grid, several trajectories and speeds."""
    robot, traj = _spatial_problem(pinocchio_models, name, seed)
    for lam in (0.5, 1.0, 2.5):
        for model in ("elastic", "rigid"):
            sim = simulate(robot, traj, lam, model=model)
            assert sim.success and sim.tracking_error <= LINK_TOL, (lam, model)
            assert sim.motor_error <= LINK_TOL


def test_spline_converges_at_sixth_order(case_i) -> None:
    """The feed-forward spline error falls like h⁶ until the round-off of u (≈ 1e-13 of |u|),
    reached near 800 points: the default 20001 is far inside that floor."""
    case, result = case_i
    lam = result.lambda_max
    err = [
        simulate(case.robot, case.trajectory, lam, samples=s).interpolation_error
        for s in (101, 201, 401)
    ]
    assert 40.0 < err[0] / err[1] < 120.0 and 40.0 < err[1] / err[2] < 120.0  # 2⁶ = 64
    floor = simulate(case.robot, case.trajectory, lam, samples=2001).interpolation_error
    assert floor <= 1e-12 * 100.0  # |u| ≤ 100 N·m


def test_slow_motion_tracks_and_deflection_tends_to_static(case_ii) -> None:
    """λ = 0.15 (6.7 s): still tracked; θ − q is K⁻¹ g(q) up to the λ² dynamic part."""
    case, _ = case_ii
    lam = 0.15
    sim = simulate(case.robot, case.trajectory, lam, samples=1001)
    assert sim.tracking_error <= LINK_TOL
    theta, _ = _oracle_motor(case.robot, case.trajectory, lam, sim.times, gravity=True)
    assert np.max(np.abs(sim.theta - theta)) <= LINK_TOL
    zeros = np.zeros((4, *sim.q.shape))
    _, grav = inverse_dynamics_jets(np.concatenate([sim.q_desired[None], zeros]), gravity=True)
    static = grav[0] / case.robot.stiffness
    assert np.max(np.abs((sim.theta - sim.q) - static)) <= 0.05 * np.max(np.abs(static))


def test_open_loop_long_motion_tracks_until_the_instability(case_ii) -> None:
    """The arm under gravity is open-loop unstable above the horizontal: over 20 s (λ = 0.05)
    round-off is amplified exponentially (to ~1e-13 rad at 10 s, ~1 rad at 18 s here). How large
    it gets depends on the round-off, so only the first half is checked: there the links follow
    the path, the feed-forward is right."""
    case, _ = case_ii
    sim = simulate(case.robot, case.trajectory, 0.05, samples=501)
    assert sim.success and sim.reached_time == sim.duration == pytest.approx(20.0)
    first_half = sim.times <= 10.0
    assert np.max(np.abs(sim.link_error[first_half])) <= LINK_TOL
    theta, _ = _oracle_motor(case.robot, case.trajectory, 0.05, sim.times, gravity=True)
    assert np.max(np.abs(sim.theta[first_half] - theta[first_half])) <= LINK_TOL


#: What the failing integrators below say (ODEPACK's message for mxstep exceeded, and
#: solve_ivp's for a step below the spacing of floats).
LSODA_FAILURE = "Excess work done on this call (perhaps wrong Dfun type)."
IVP_FAILURE = "Required step size is less than spacing between numbers."


def _failing_solve_ivp(monkeypatch, stop: float):
    """Integrators that integrate to ``stop`` × the end, then report a failure, as a real
    integrator that cannot keep its tolerance does: solve_ivp (DOP853, Radau) with status -1
    and the grid points reached; odeint (LSODA) with the layout of ODEPACK's output after a
    failure (measured on scipy 1.17): the rows and the ``tcur`` and ``nfe`` entries past the
    failure are garbage, and ``tcur`` at the failure is the time reached."""
    from dynscale import simulation as module

    real, real_odeint = module.solve_ivp, module.odeint

    def give_up(fun, t_span, y0, *, t_eval, **kwargs):
        end = stop * t_span[1]
        if end <= t_span[0]:
            sol = real(fun, t_span, y0, t_eval=t_eval[:1], **kwargs)
            sol.t, sol.y = sol.t[:0], sol.y[:, :0]
        else:
            sol = real(fun, (t_span[0], end), y0, t_eval=t_eval[t_eval <= end], **kwargs)
        sol.success, sol.status = False, -1
        sol.message = IVP_FAILURE
        return sol

    def give_up_lsoda(fun, y0, t, **kwargs):
        end = stop * t[-1]
        reached = int(np.sum(t <= end))  # ≥ 1: t[0] = 0 is the initial state
        y = np.full((t.size, y0.size), 1e300)
        tcur, nfe = np.full(t.size - 1, 1e300), np.full(t.size - 1, -7, dtype=np.int32)
        y[0] = y0
        if reached > 1:
            part, info = real_odeint(fun, y0, t[:reached], **{**kwargs, "tcrit": [end]})
            y[:reached], tcur[: reached - 1] = part, info["tcur"]
            nfe[: reached - 1] = info["nfe"]
        tcur[reached - 1], nfe[reached - 1] = end, nfe[max(reached - 2, 0)] + 1
        return y, {"tcur": tcur, "nfe": nfe, "message": LSODA_FAILURE}

    monkeypatch.setattr(module, "solve_ivp", give_up)
    monkeypatch.setattr(module, "odeint", give_up_lsoda)


@pytest.mark.parametrize("method", ["LSODA", "DOP853"])
@pytest.mark.parametrize("model", ["elastic", "rigid"])
def test_failed_integration_returns_the_part_reached(case_i, monkeypatch, model, method) -> None:
    case, result = case_i
    lam = result.lambda_max
    full = simulate(case.robot, case.trajectory, lam, model=model, samples=201, method=method)
    _failing_solve_ivp(monkeypatch, 0.4)
    sim = simulate(case.robot, case.trajectory, lam, model=model, samples=201, method=method)
    assert not sim.success and sim.message in (LSODA_FAILURE, IVP_FAILURE)
    reached = int(np.sum(sim.times <= 0.4 * sim.times[-1]))  # grid points up to 0.4 T/λ
    assert reached == 81
    for x in (sim.q, sim.theta, sim.dq, sim.dtheta, sim.link_error):
        assert x.shape == (reached, 2) and np.isfinite(x).all()
    assert sim.reached_time == sim.times[reached - 1] == pytest.approx(0.4 / lam)
    np.testing.assert_array_equal(sim.reached_times, sim.times[:reached])
    # The grid, the desired motion and the torque still cover [0, T/λ].
    assert sim.times.size == sim.q_desired.shape[0] == sim.torque.shape[0] == 201
    assert sim.duration == pytest.approx(1.0 / lam)
    # What was reached is the motion of the successful run (same steps up to there).
    np.testing.assert_allclose(sim.q, full.q[:reached], rtol=0, atol=1e-12)
    np.testing.assert_allclose(sim.dtheta, full.dtheta[:reached], rtol=0, atol=1e-10)
    assert sim.tracking_error == sim.motor_error == np.inf  # not tracked to the end
    assert f"stopped at τ = {sim.reached_time:.6g} s" in str(sim)


@pytest.mark.parametrize(("method", "rows"), [("DOP853", 0), ("LSODA", 1)])
def test_failed_first_step_returns_no_state(case_i, monkeypatch, method, rows) -> None:
    # solve_ivp gives no sample when it fails in its first step; odeint's first row is the
    # initial state, the only one reached.
    case, result = case_i
    _failing_solve_ivp(monkeypatch, 0.0)
    sim = simulate(case.robot, case.trajectory, result.lambda_max, samples=101, method=method)
    assert not sim.success and sim.reached_time == 0.0 and sim.method == method
    assert sim.q.shape == sim.dtheta.shape == sim.link_error.shape == (rows, 2)
    assert sim.tracking_error == np.inf


def test_verify_of_a_failed_integration_does_not_track(case_i, monkeypatch) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from dynscale.plots import plot_tracking

    case, result = case_i
    _failing_solve_ivp(monkeypatch, 0.5)
    check = dynscale.verify(
        case.robot, case.trajectory, case.limits, result.lambda_max, samples=101
    )
    assert not check.tracks and not check.ok and check.within_limits
    assert f"simulation failed: {check.simulation.message}" in str(check)
    assert check.simulation.message in (LSODA_FAILURE, IVP_FAILURE)
    drawn = plot_tracking(check)
    assert all(line.get_xdata().size == check.simulation.q.shape[0] == 51 for line in drawn.errors)


def test_progress_on_stderr(case_i, capsys) -> None:
    case, result = case_i
    simulate(case.robot, case.trajectory, result.lambda_max, samples=101, progress=True)
    err = capsys.readouterr().err
    assert "simulate: τ = " in err and "simulate: done" in err
    simulate(case.robot, case.trajectory, result.lambda_max, samples=101)
    assert capsys.readouterr().err == ""


def test_simulation_summary(sim_i) -> None:
    text = str(sim_i)
    assert "elastic simulation at λ = 2.5365" in text
    assert sim_i.nfev > 100
    assert sim_i.link_error.shape == sim_i.q.shape == (20001, 2)


def test_the_robot_keeps_its_model_when_the_caller_changes_it() -> None:
    """ElasticRobot copies the pin.Model: jets and simulation keep the values of construction."""
    model = dynscale.planar_2r().model
    robot = dynscale.ElasticRobot.from_model(
        model, stiffness=100.0, rotor_inertia=0.05, gravity=[0.0, -9.81, 0.0]
    )
    before = robot.tree.mass.copy()
    model.inertias[2] = pin.Inertia(5.0, np.array([0.25, 0.0, 0.0]), np.eye(3) * 0.1)
    model.gravity.linear = np.array([0.0, 0.0, -9.81])
    assert robot.model.inertias[2].mass == pytest.approx(1.0)
    assert robot.tree.mass.tolist() == before.tolist()
    traj = dynscale.RestToRest([-1.0, 0.2], [0.5, 1.0], 1.0)
    # Oracle: Pinocchio's RNEA on the robot's model equals the jets' torque at a sample.
    d = traj.derivatives([0.4])
    jets = dynscale.dynamics_jets(robot, d)
    oracle = pin.Model(robot.model)
    oracle.gravity.linear = robot.gravity
    rigid = pin.rnea(oracle, oracle.createData(), d[0, 0], d[1, 0], d[2, 0])
    assert jets.inertial[0, 0] + jets.gravity[0, 0] == pytest.approx(rigid, rel=1e-12)
    # The simulation (Pinocchio's ABA on robot.model) follows the jets' feed-forward.
    sim = simulate(robot, traj, 1.0, samples=201)
    assert sim.success and sim.tracking_error < 1e-8


# -- closed loop, divergence, the range of λ (issue 8, item 6) ---------------------------------


def test_pd_gains_are_below_the_elastic_frequency() -> None:
    robot = dynscale.planar_2r(stiffness=[100.0, 400.0], rotor_inertia=[0.05, 0.01])
    kp, kd = pd_gains(robot)
    omega_e = np.sqrt(robot.stiffness / robot.rotor_inertia)
    omega_c = np.sqrt(kp / robot.rotor_inertia)  # the motor loop's natural frequency
    assert omega_c == pytest.approx(omega_e / 2.0, rel=1e-15)
    assert kd / (2.0 * robot.rotor_inertia * omega_c) == pytest.approx(1.0, rel=1e-15)  # ζ = 1


def test_long_motion_under_gravity_diverges_open_loop_and_tracks_closed_loop(case_ii) -> None:
    """Case II at λ = 0.05 (20 s): open loop the arm falls; closed loop it follows the path,
    and the feedback torque stays at round-off, since the feed-forward is right."""
    case, _ = case_ii
    open_ = simulate(case.robot, case.trajectory, 0.05, samples=501)
    assert open_.success and open_.tracking_error > 1e-3
    assert open_.diverged and "open-loop motion is unstable" in open_.divergence
    assert open_.feedback == "open" and open_.feedback_ratio == 0.0
    closed = simulate(case.robot, case.trajectory, 0.05, samples=501, feedback="closed")
    assert closed.success and not closed.diverged and closed.divergence == ""
    assert closed.tracking_error <= LINK_TOL
    theta, _ = _oracle_motor(case.robot, case.trajectory, 0.05, closed.times, gravity=True)
    assert np.max(np.abs(closed.theta - theta)) <= LINK_TOL
    assert 0.0 < closed.feedback_ratio < 1e-9
    # The feedback torque is the PD of the simulated state against the desired one.
    kp, kd = pd_gains(case.robot)
    fb = kp * (closed.theta_desired - closed.theta) + kd * (closed.dtheta_desired - closed.dtheta)
    np.testing.assert_allclose(closed.feedback_torque, fb, rtol=0, atol=1e-15)
    ratio = np.max(np.abs(fb)) / np.max(np.abs(closed.torque))
    assert closed.feedback_ratio == pytest.approx(ratio, rel=1e-12)
    assert "closed loop: feedback" in str(closed)


@pytest.mark.parametrize("model", ["elastic", "rigid"])
def test_closed_loop_feedback_measures_a_wrong_feedforward(case_i, model) -> None:
    """With a plant 20 % heavier in link 2, the PD supplies the missing torque: the feedback
    is then a sizeable fraction of the feed-forward, against ~1e-12 for the right plant."""
    case, result = case_i
    model_2r = dynscale.planar_2r().model
    heavy = pin.Model(model_2r)
    y = heavy.inertias[2]
    heavy.inertias[2] = pin.Inertia(1.2 * y.mass, y.lever, 1.2 * y.inertia)
    plant = dynscale.ElasticRobot.from_model(heavy, stiffness=100.0, rotor_inertia=0.05)
    lam = result.lambda_max
    right = simulate(case.robot, case.trajectory, lam, model=model, feedback="closed")
    wrong = simulate(case.robot, case.trajectory, lam, model=model, feedback="closed", plant=plant)
    assert right.feedback_ratio < 1e-9 and right.tracking_error <= LINK_TOL
    assert 0.01 < wrong.feedback_ratio < 1.0
    assert wrong.tracking_error > 1e-4 and not wrong.diverged


def test_step_estimate_bounds_the_integrator(case_i) -> None:
    """The refusal rests on an estimate of DOP853's steps, ρ T / (3 λ): at λ = 0.01 (100 s)
    the step count is set by the elastic mode; the estimate is within a factor 2 above it."""
    from dynscale.simulation import linear_modes

    case, _ = case_i
    sim = simulate(case.robot, case.trajectory, 0.01, samples=101)
    steps = sim.nfev / 12  # DOP853: 12 evaluations per step
    q = sim.q_desired[::25]
    rho, sigma = linear_modes(case.robot, q, "elastic", None)
    # No gravity, no friction: neutral modes, σ = 0 up to round-off. The arm and motors
    # turning freely together are a double (defective) zero eigenvalue, which a backward
    # error E of eig splits into ±√‖E‖: LAPACK's ‖E‖ ≤ p(N) ε ‖A‖, here with p(N) = N² for
    # the N = 8 states and ‖A‖ ≈ ρ² (M⁻¹S, whose largest eigenvalue is ρ²). So |σ| is about
    # √ε ρ (1.1 √ε ρ measured) and at most N √ε ρ, on any LAPACK kernel.
    dim = 4 * case.robot.dof
    assert abs(sigma) <= dim * np.sqrt(np.finfo(float).eps) * rho
    # ρ against the frequencies of the two one-joint systems it bounds: motor on the spring.
    assert rho > np.sqrt(100.0 / 0.05)
    estimate = rho * 100.0 / 3.0
    assert steps <= estimate <= 2.0 * steps


@pytest.mark.parametrize(
    ("lam", "message"),
    [
        (1e-8, "lam: expected λ ≥ 2.8"),
        (1e300, "lam: expected a λ at which the scaled motion is finite, got 1e+300"),
    ],
)
def test_extreme_lambda_is_refused_with_the_reason(case_i, lam, message) -> None:
    case, _ = case_i
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no overflow warning on the way
        with pytest.raises(dynscale.InputError, match=re.escape(message)):
            simulate(case.robot, case.trajectory, lam, samples=101)


def test_tiny_lambda_message_says_why(case_i) -> None:
    case, _ = case_i
    with pytest.raises(dynscale.InputError) as info:
        simulate(case.robot, case.trajectory, 1e-8, samples=101)
    text = str(info.value)
    assert "T/λ = 1e+08 s" in text and "steps" in text and "rad/s" in text
    # Closed loop the PD adds a faster mode: the bound is higher.
    with pytest.raises(dynscale.InputError, match="closed-loop system"):
        simulate(case.robot, case.trajectory, 1e-8, samples=101, feedback="closed")


def test_old_integrator_tolerance_keywords_still_work(case_i) -> None:
    case, result = case_i
    lam = result.lambda_max
    new = simulate(case.robot, case.trajectory, lam, samples=201, ode_rtol=1e-8, ode_atol=1e-8)
    with pytest.warns(DeprecationWarning, match="'rtol' is deprecated, use 'ode_rtol'"):
        old = simulate(case.robot, case.trajectory, lam, samples=201, rtol=1e-8, atol=1e-8)
    np.testing.assert_array_equal(old.q, new.q)
    assert new.nfev < simulate(case.robot, case.trajectory, lam, samples=201).nfev


# --- a feed-forward with kinks, interpolated piece by piece ---------------------------------


@pytest.fixture(scope="module")
def kinked():
    # An optimized timing law: a quintic B-spline on 8 knot intervals, whose fourth
    # derivative (in the motor torque) is piecewise linear, so the torque has kinks there.
    from dynscale.timing import optimize_timing

    case = dynscale.paper_case("I")
    res = optimize_timing(
        case.robot, case.trajectory, case.limits, levels=1, initial_intervals=8, simulate=False
    )
    return case.robot, res.motion


def test_pieces_interpolate_a_kinked_feedforward_far_better(kinked) -> None:
    robot, motion = kinked
    whole = simulate(robot, motion, 1.0, samples=641)
    pieces = simulate(robot, motion, 1.0, samples=641, pieces=8)
    # The oracle is the feed-forward itself at the midpoints (interpolation_error): across
    # the kinks one quintic spline is first-order, on each piece it is of order six.
    assert pieces.interpolation_error < 0.01 * whole.interpolation_error
    assert pieces.interpolation_error < 1e-3
    assert pieces.tracking_error < 1e-7 and pieces.tracking_error < whole.tracking_error
    np.testing.assert_array_equal(pieces.times, whole.times)  # the same grid
    # No step straddles a kink: LSODA stops at each piece's end and goes on (measured:
    # 2,114 against 7,072 evaluations of the dynamics; 1,862 when it restarted on each).
    assert pieces.nfev < 0.5 * whole.nfev


def test_one_piece_is_the_default(kinked) -> None:
    robot, motion = kinked
    a = simulate(robot, motion, 1.0, samples=201)
    b = simulate(robot, motion, 1.0, samples=201, pieces=1)
    np.testing.assert_array_equal(a.q, b.q)
    assert a.interpolation_error == b.interpolation_error


@pytest.mark.parametrize(
    ("pieces", "match"),
    [(0, "expected an int >= 1, got 0"), (3, "a divisor of samples - 1 = 200"), (50, "at least 5")],
)
def test_bad_pieces_are_refused(kinked, pieces, match) -> None:
    robot, motion = kinked
    with pytest.raises(ValueError, match=re.escape(match) if "=" in match else match):
        simulate(robot, motion, 1.0, samples=201, pieces=pieces)


def test_integration_in_pieces_chains_them_and_stops_where_one_fails() -> None:
    # The oracle is the closed form: x' = cos t, x(0) = 0 gives sin t on the whole grid,
    # the pieces chained; x' = 1/(0.55 - t)² blows up in the second of three pieces, and
    # the run stops there with the samples reached, not success.
    from dynscale.simulation import _integrate

    times = np.linspace(0.0, 1.0, 31)
    opts = dict(method="DOP853", rtol=1e-12, atol=1e-12)
    ok = _integrate(lambda t, x: np.array([np.cos(t)]), times, np.zeros(1), 3, **opts)
    assert ok.success and ok.t.size == 31
    assert np.abs(ok.y[0] - np.sin(times)).max() < 1e-12
    np.testing.assert_array_equal(ok.t, times)
    loose = dict(method="DOP853", rtol=1e-6, atol=1e-6)  # fails in thousands of steps
    bad = _integrate(lambda t, x: np.array([(0.55 - t) ** -2.0]), times, np.zeros(1), 3, **loose)
    assert not bad.success and 11 <= bad.t.size < 31 and bad.t[-1] < 0.55
    assert bad.y.shape == (1, bad.t.size) and bad.nfev > 0


@settings(max_examples=80, deadline=None)
@given(
    t=st.one_of(st.floats(-0.1, 1.1), st.sampled_from([0.0, 0.2, 0.4, 0.5, 0.6, 0.8, 1.0])),
    pieces=st.sampled_from([1, 2, 5]),
)
def test_piecewise_call_at_one_time_is_the_array_call_and_the_piece_spline(t, pieces) -> None:
    # The integrator's scalar call takes a shortcut past numpy; the oracle is the spline of
    # the piece the time falls in, by the grid's arithmetic (outside: the end pieces), and
    # the array call, to the bit. Columns stacked into one spline are each the spline of
    # that column alone (the simulation interpolates torque and reference together).
    from scipy.interpolate import make_interp_spline

    from dynscale.simulation import _Piecewise

    times = np.linspace(0.0, 1.0, 51)
    values = np.column_stack([np.sin(3.0 * times), times**3, np.exp(times)])
    spline = _Piecewise(times, values, pieces)
    piece = min(max(int(np.floor(t / (1.0 / pieces))), 0), pieces - 1)  # width 1 / pieces
    part = slice(piece * 50 // pieces, (piece + 1) * 50 // pieces + 1)
    expected = make_interp_spline(times[part], values[part], k=5)(t)
    np.testing.assert_array_equal(spline(t), expected)
    np.testing.assert_array_equal(spline(np.array([t]))[0], expected)
    alone = _Piecewise(times, values[:, :1], pieces)
    np.testing.assert_array_equal(alone(t), expected[:1])
