"""Forward simulation of a scaled trajectory under its feed-forward motor torque.

The check that closes the loop on the inverse dynamics: the motor torque u(τ) that dynscale
computes for the trajectory scaled by λ is fed, open loop, to the forward dynamics of the
full elastic model (4n states x = (q, θ, q̇, θ̇))::

    M(q) q̈ + c(q, q̇) + Fq q̇ + g(q) = K (θ − q)
    J θ̈ + Fθ θ̇ + K (θ − q) = u

or of the rigid model (2n states), (M + J) q̈ + c + (Fq + Fθ) q̇ + g = u, from the initial
state matched to the trajectory (θ(0) = q(0) + K⁻¹ τ_L(0), θ̇(0) = q̇(0) + K⁻¹ τ̇_L(0)). If
the inverse dynamics is right the links follow the scaled path up to the integration error.

The link dynamics of the simulation is Pinocchio's (``pin.aba`` for the elastic model,
``pin.crba`` and ``pin.nonLinearEffects`` for the rigid one), not dynscale's jet Newton-Euler,
so the two are independent. The feed-forward torque is computed with dynscale's vectorized
pipeline on a dense grid of the scaled time and interpolated by a quintic spline; the
interpolation error is measured at the midpoints of the grid and reported. On the paper's
cases it falls like h⁶ (1.6e-6 N·m at 101 points, 4e-10 at 401) down to the round-off of u
itself, about 3e-11 N·m (3e-13 of |u|) from 800 points on. A torque error δu moves the links
by about δu (T/λ)²/J, ~1e-10 rad here: far below a 1e-8 rad tracking target.

The simulation is open loop: where the arm is unstable (e.g. above the horizontal under
gravity) round-off and integration errors grow exponentially with the duration. On the 2R arm
of Case II the link error is ~1e-12 rad for motions of 3 s, 2e-7 rad at 10 s, and the motion is
lost at 20 s. A large error on a long motion is therefore not by itself a wrong feed-forward.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp
from scipy.interpolate import make_interp_spline

from ._checks import choice, positive_scalar
from ._pipeline import check_inputs as _check_inputs
from ._pipeline import sample_derivatives
from .errors import InputError, InputTypeError
from .jets import dynamics_jets
from .model import ElasticRobot
from .polynomials import MODELS, LambdaPolynomials, lambda_polynomials, polyval
from .trajectory import Trajectory

__all__ = ["METHODS", "Simulation", "simulate"]

#: Integrators of :func:`scipy.integrate.solve_ivp` that :func:`simulate` accepts.
METHODS = ("DOP853", "Radau")

_CHUNK = 4096  # samples per vectorized pipeline call (bounds the memory of the jets)
_MIN_SAMPLES = 11  # a quintic spline needs a handful of points; fewer is surely a mistake
_PROGRESS_AFTER = 2.0  # seconds before an automatic progress report starts


@dataclass(frozen=True, eq=False)
class Simulation:
    """A forward simulation of a trajectory scaled by λ under its feed-forward torque.

    All arrays are sampled on the same grid of the scaled time τ = t/λ ∈ [0, T/λ], except
    that the simulated state holds only the grid points the integrator reached: when it
    gives up early (``success`` False, the reason in ``message``) ``q``, ``theta``, ``dq`` and
    ``dtheta`` have R < S rows, at ``reached_times`` = ``times[:R]``; they never hold NaN.

    Attributes
    ----------
    model : {"elastic", "rigid"}
        Model of both the feed-forward torque and the simulated dynamics.
    lam : float
        Scaling factor λ.
    times : ndarray, shape (S,)
        Scaled time τ, s.
    original_times : ndarray, shape (S,)
        The matching times t = λ τ of the unscaled trajectory, s.
    q, theta, dq, dtheta : ndarray, shape (R, n)
        Simulated link position q (rad or m), motor position θ, and their velocities
        (per second of the scaled time), at the first R ≤ S grid points, those the
        integration reached (R = S when ``success``). For the rigid model θ = q and θ̇ = q̇.
    q_desired, theta_desired, dq_desired, dtheta_desired : ndarray, shape (S, n)
        The same quantities of the scaled trajectory from dynscale's inverse dynamics, at
        τ: q(λτ), θ = q + K⁻¹ τ_L, λ q̇(λτ) and θ̇ = λ q̇ + K⁻¹ τ̇_L (τ_L = K (θ − q) and its
        derivative in the scaled time).
    torque : ndarray, shape (S, n)
        Feed-forward motor torque u(τ) at ``times``, N·m (exact there, not interpolated).
    reached_time : float
        The last grid point of the simulated state, s: T/λ when ``success``, else the last
        one before the integrator gave up (0 when it gave up in its first step, R = 0).
    tracking_error : float
        max |q − q_desired| over the grid and joints, rad (m for prismatic joints); ∞ when
        the integration did not reach the end (the motion is then not tracked).
    motor_error : float
        max |θ − θ_desired|, rad; ∞ when the integration did not reach the end.
    interpolation_error : float
        max |spline(τ) − u(τ)| at the midpoints of the grid, N·m: how far the torque the
        integrator saw is from the exact feed-forward.
    success : bool
        ``solve_ivp``'s success flag.
    message : str
        ``solve_ivp``'s message.
    nfev : int
        Number of evaluations of the right-hand side.
    wall_time : float
        Seconds spent integrating (the feed-forward computation excluded).
    """

    model: str
    lam: float
    times: np.ndarray
    original_times: np.ndarray
    q: np.ndarray
    theta: np.ndarray
    dq: np.ndarray
    dtheta: np.ndarray
    q_desired: np.ndarray
    theta_desired: np.ndarray
    dq_desired: np.ndarray
    dtheta_desired: np.ndarray
    torque: np.ndarray
    reached_time: float
    tracking_error: float
    motor_error: float
    interpolation_error: float
    success: bool
    message: str
    nfev: int
    wall_time: float

    @property
    def duration(self) -> float:
        """T/λ, s."""
        return float(self.times[-1])

    @property
    def reached_times(self) -> np.ndarray:
        """The grid points of the simulated state, ``times[:R]``, shape (R,)."""
        return self.times[: self.q.shape[0]]

    @property
    def link_error(self) -> np.ndarray:
        """q − q_desired where simulated, shape (R, n)."""
        return self.q - self.q_desired[: self.q.shape[0]]

    def __str__(self) -> str:
        stopped = "" if self.success else f", stopped at τ = {self.reached_time:.6g} s"
        return (
            f"{self.model} simulation at λ = {self.lam:.6g} (T/λ = {self.duration:.6g} s"
            f"{stopped}): "
            f"link error {self.tracking_error:.3g}, motor error {self.motor_error:.3g}, "
            f"{self.nfev} evaluations in {self.wall_time:.2f} s ({self.message})"
        )


@dataclass(frozen=True, eq=False)
class _FeedForward:
    """The scaled trajectory and its inverse dynamics on a dense grid."""

    lam: float
    t: np.ndarray  # (S,) original times
    derivs: np.ndarray  # (5, S, n) unscaled derivatives
    poly: LambdaPolynomials

    @property
    def torque(self) -> np.ndarray:
        return polyval(self.poly.torque, self.lam)


def _polynomials(
    robot: ElasticRobot, trajectory: Trajectory, t: np.ndarray, model: str
) -> tuple[np.ndarray, LambdaPolynomials]:
    """Derivatives and λ-polynomials at the times t, in vectorized chunks."""
    derivs = sample_derivatives(trajectory, t)
    parts = []
    for start in range(0, t.size, _CHUNK):
        d = derivs[:, start : start + _CHUNK]
        parts.append(lambda_polynomials(robot, d, dynamics_jets(robot, d), model))
    fields = [f for f in LambdaPolynomials.__dataclass_fields__ if f != "model"]
    joined = {f: np.concatenate([getattr(p, f) for p in parts]) for f in fields}
    return derivs, LambdaPolynomials(model=model, **joined)


def feedforward(
    robot: ElasticRobot, trajectory: Trajectory, lam: float, model: str, samples: int
) -> _FeedForward:
    """The inverse dynamics of the trajectory on ``samples`` equally spaced times."""
    t = np.linspace(0.0, trajectory.duration, samples)
    derivs, poly = _polynomials(robot, trajectory, t, model)
    return _FeedForward(lam, t, derivs, poly)


def check_samples(samples: object, minimum: int = _MIN_SAMPLES) -> int:
    """An int ≥ minimum."""
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)):
        raise InputTypeError(f"samples: expected an int, got {type(samples).__name__}")
    if samples < minimum:
        raise InputError(f"samples: expected at least {minimum} samples, got {samples}")
    return int(samples)


def _plant_model(plant: ElasticRobot) -> pin.Model:
    """A copy of the link model with the robot's gravity vector.

    dynscale's Newton-Euler reads only the link inertias, so any armature of the Pinocchio
    model is cleared: the motor inertia is J, given separately.
    """
    model = pin.Model(plant.model)
    model.gravity = pin.Motion(np.asarray(plant.gravity, dtype=float), np.zeros(3))
    model.armature = np.zeros(model.nv)
    return model


class _Progress:
    """Reports the integration time reached on stderr, at most once a second."""

    def __init__(self, end: float, mode: bool | None) -> None:
        self.end, self.mode = end, mode
        self.start = self.last = time.perf_counter()
        self.calls = 0
        self.reported = False

    def __call__(self, tau: float) -> None:
        self.calls += 1
        if self.mode is False or self.calls % 256:
            return
        now = time.perf_counter()
        if self.mode is None and now - self.start < _PROGRESS_AFTER:
            return
        if self.reported and now - self.last < 1.0:
            return
        self.reported, self.last = True, now
        self._say(f"τ = {tau:.4g} of {self.end:.4g} s ({100 * tau / self.end:.0f} %)", now)

    def finish(self) -> None:
        if self.reported:
            self._say("done", time.perf_counter())

    def _say(self, what: str, now: float) -> None:
        print(
            f"simulate: {what}, {self.calls} evaluations, {now - self.start:.1f} s",
            file=sys.stderr,
            flush=True,
        )


def simulate(
    robot: ElasticRobot,
    trajectory: Trajectory,
    lam: float,
    *,
    model: str = "elastic",
    samples: int = 20001,
    plant: ElasticRobot | None = None,
    method: str = "DOP853",
    rtol: float = 1e-12,
    atol: float = 1e-12,
    progress: bool | None = None,
) -> Simulation:
    """Simulate the trajectory scaled by λ, driven open loop by its feed-forward torque.

    Parameters
    ----------
    robot : ElasticRobot
        The robot whose inverse dynamics gives the feed-forward torque.
    trajectory : Trajectory
        q(t) on [0, T]; the simulated motion runs it in T/λ.
    lam : float
        Scaling factor λ > 0 (λ > 1 is faster).
    model : {"elastic", "rigid"}
        Model of the feed-forward torque and of the simulated dynamics.
    samples : int
        Points of the grid of the scaled time on [0, T/λ], ends included (≥ 11). The
        feed-forward torque is computed there and interpolated by a quintic spline, and the
        state is reported there.
    plant : ElasticRobot, optional
        The robot simulated, when it differs from ``robot`` (model-error studies); same
        number of joints. The initial state is still matched to ``robot``.
    method : {"DOP853", "Radau"}
        Integrator of :func:`scipy.integrate.solve_ivp`.
    rtol, atol : float
        Integration tolerances (the state is in rad and rad/s).
    progress : bool, optional
        Report progress on stderr: always (True), never (False), or after 2 s of
        integration (None).

    Returns
    -------
    Simulation

    Examples
    --------
    >>> import numpy as np
    >>> import dynscale
    >>> traj = dynscale.RestToRest([0.0, 0.0], [0.5, 0.5], 1.0)
    >>> sim = dynscale.simulate(dynscale.planar_2r(), traj, 1.0, samples=101)
    >>> bool(sim.tracking_error < 1e-8)
    True
    """
    _check_inputs(robot, trajectory)
    lam = positive_scalar("lam", lam)
    model = choice("model", model, MODELS)
    method = choice("method", method, METHODS)
    samples = check_samples(samples)
    rtol = positive_scalar("rtol", rtol)
    atol = positive_scalar("atol", atol)
    if plant is None:
        plant = robot
    elif not isinstance(plant, ElasticRobot):
        raise InputTypeError(f"plant: expected an ElasticRobot, got {type(plant).__name__}")
    elif plant.dof != robot.dof:
        raise InputError(f"plant: expected {robot.dof} joints like the robot, got {plant.dof}")
    ff = feedforward(robot, trajectory, lam, model, samples)
    return run(
        robot, trajectory, ff, plant=plant, method=method, rtol=rtol, atol=atol, progress=progress
    )


def run(
    robot: ElasticRobot,
    trajectory: Trajectory,
    ff: _FeedForward,
    *,
    plant: ElasticRobot,
    method: str,
    rtol: float,
    atol: float,
    progress: bool | None,
    check_interpolation: bool = True,
) -> Simulation:
    """Integrate the plant under the feed-forward ``ff`` (inputs already checked)."""
    lam, model, n = ff.lam, ff.poly.model, robot.dof
    rigid = model == "rigid"
    taus = ff.t / lam
    u = ff.torque
    spline = make_interp_spline(taus, u, k=5)
    interp_err = 0.0
    if check_interpolation:
        mid = 0.5 * (ff.t[:-1] + ff.t[1:])
        _, mid_poly = _polynomials(robot, trajectory, mid, model)
        interp_err = float(np.max(np.abs(spline(mid / lam) - polyval(mid_poly.torque, lam))))

    q_d = ff.derivs[0]
    dq_d = lam * ff.derivs[1]
    theta_d = q_d + polyval(ff.poly.deflection, lam)
    dtheta_d = polyval(ff.poly.motor_velocity, lam)

    pmodel = _plant_model(plant)
    data = pmodel.createData()
    k, jm = plant.stiffness, plant.rotor_inertia
    fq, ft = plant.link_friction, plant.motor_friction
    end = float(taus[-1])
    report = _Progress(end, progress)

    if rigid:

        def rhs(tau: float, x: np.ndarray) -> np.ndarray:
            report(tau)
            q, v = x[:n], x[n:]
            mass = pin.crba(pmodel, data, q)
            mass = np.triu(mass) + np.triu(mass, 1).T + np.diag(jm)
            nle = pin.nonLinearEffects(pmodel, data, q, v)
            acc = np.linalg.solve(mass, spline(tau) - nle - (fq + ft) * v)
            return np.concatenate([v, acc])

        x0 = np.concatenate([q_d[0], dq_d[0]])
    else:

        def rhs(tau: float, x: np.ndarray) -> np.ndarray:
            report(tau)
            q, th, v, w = x[:n], x[n : 2 * n], x[2 * n : 3 * n], x[3 * n :]
            spring = k * (th - q)
            acc = pin.aba(pmodel, data, q, v, spring - fq * v)
            motor = (spline(tau) - ft * w - spring) / jm
            return np.concatenate([v, w, acc, motor])

        x0 = np.concatenate([q_d[0], theta_d[0], dq_d[0], dtheta_d[0]])

    start = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, end), x0, method=method, t_eval=taus, rtol=rtol, atol=atol)
    wall = time.perf_counter() - start
    report.finish()
    states = sol.y.T  # (R, 4n) or (R, 2n): the grid points reached
    reached = float(sol.t[-1]) if sol.t.size else 0.0
    if rigid:
        q, dq = states[:, :n], states[:, n:]
        theta, dtheta = q, dq
    else:
        q, theta = states[:, :n], states[:, n : 2 * n]
        dq, dtheta = states[:, 2 * n : 3 * n], states[:, 3 * n :]

    rows = states.shape[0]

    def worst(x: np.ndarray) -> float:
        if rows < taus.size or not np.isfinite(x).all():
            return float("inf")
        return float(np.max(np.abs(x)))

    return Simulation(
        model=model,
        lam=lam,
        times=taus,
        original_times=ff.t,
        q=q,
        theta=theta,
        dq=dq,
        dtheta=dtheta,
        q_desired=q_d,
        theta_desired=theta_d,
        dq_desired=dq_d,
        dtheta_desired=dtheta_d,
        torque=u,
        reached_time=reached,
        tracking_error=worst(q - q_d[:rows]),
        motor_error=worst(theta - theta_d[:rows]),
        interpolation_error=interp_err,
        success=bool(sol.success),
        message=str(sol.message),
        nfev=int(sol.nfev),
        wall_time=wall,
    )
