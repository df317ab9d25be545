"""Forward simulation of a scaled trajectory under its feed-forward motor torque.

The check that closes the loop on the inverse dynamics: the motor torque u(τ) that dynscale
computes for the trajectory scaled by λ is fed, open loop, to the forward dynamics of the
full elastic model (4n states x = (q, θ, q̇, θ̇))::

    M(q) q̈ + c(q, q̇) + Fq q̇ + g(q) = K (θ − q)
    J θ̈ + Fθ θ̇ + K (θ − q) = u

(a nonlinear spring, θ − q = φ(τ), carries τ = φ⁻¹(θ − q) instead of K (θ − q); a damper D
beside the spring adds D (θ̇ − q̇) to the joint's torque, and the feed-forward, θ and θ̇ are
then the damped model's of :mod:`dynscale.damping`, from its initial state)
or of the rigid model (2n states), (M + J) q̈ + c + (Fq + Fθ) q̇ + g = u, from the initial
state matched to the trajectory (θ(0) = q(0) + K⁻¹ τ_L(0), θ̇(0) = q̇(0) + K⁻¹ τ̇_L(0)). If
the inverse dynamics is right the links follow the scaled path up to the integration error.

The link dynamics of the simulation is Pinocchio's (``pin.aba``, with the motor inertia as
armature for the rigid model; :mod:`dynscale.plant`), not dynscale's jet Newton-Euler, so
the two are independent. The feed-forward torque is computed with dynscale's vectorized
pipeline on a dense grid of the scaled time and interpolated by a quintic spline; the
interpolation error is measured at the midpoints of the grid and reported. On the paper's
cases it falls like h⁶ (1.6e-6 N·m at 101 points, 4e-10 at 401) down to the round-off of u
itself, about 3e-11 N·m (3e-13 of |u|) from 800 points on. A torque error δu moves the links
by about δu (T/λ)²/J, ~1e-10 rad here: far below a 1e-8 rad tracking target.

Open loop (``feedback="open"``, the default of :func:`simulate`), where the arm is unstable
(e.g. above the horizontal under gravity) round-off and integration errors grow exponentially
with the duration. On the 2R arm of Case II the link error is ~1e-12 rad for motions of 3 s,
2e-7 rad at 10 s, and the motion is lost at 20 s. A large error on a long motion is therefore
not by itself a wrong feed-forward.

Closed loop (``feedback="closed"``), a motor-side PD runs around the feed-forward, as real
drives do: u = u_ff + Kp (θ_d − θ) + Kd (θ̇_d − θ̇) (θ = q for the rigid model), with the gains
of :func:`pd_gains`. When the feed-forward is right the feedback torque stays at the level of
the integration error (its largest value, as a fraction of the largest feed-forward torque, is
``Simulation.feedback_ratio``); when it is wrong the feedback does the work and the ratio says
how much.

Coulomb friction (:mod:`dynscale.coulomb`) is in both. The feed-forward is dynscale's torque
with the exact Fc sign(v) (v = θ̇ on the motor, q̇ on the link; at rest the sign of the
motion that starts or ends there, the static friction's break-away value, which also preloads
the spring of the initial state). Only inside the simulated plant is the sign smoothed, to
Fc tanh(v / :data:`COULOMB_WIDTH`), for the integrator: where |v| is below a few widths the
plant's friction lags the feed-forward's and the plant runs ahead by about that velocity, so
the tracking error grows with the width, linearly (measured on Case I at λ = 2, open loop:
8e-9 rad with Fc,θ = (2, 1) N·m, 5e-8 rad with Fc,q = (1, 0.5) N·m at the width of 1e-8
rad/s; 100 times more at 1e-6). Where a joint with Coulomb friction rests on more than 1 % of
the grid the smoothed friction is too stiff for DOP853, and Radau integrates instead.

The integrator (``method="auto"``, the default, :func:`integrator`) is ODEPACK's LSODA
(:func:`scipy.integrate.odeint`: its steps in Fortran, stiff BDF steps with the analytic
Jacobian of :mod:`dynscale.plant` from ``pin.computeABADerivatives``), or DOP853 where the
plant amplifies errors over the motion (open loop under gravity). The elastic joints make the
system stiff: on the 10 s Panda tour of ``benchmarks/bench_verify.py`` (closed loop, fastest
mode 713 rad/s at a damping ratio of 0.015) DOP853 at 1e-12 needs 159,356 evaluations of the
dynamics, LSODA 16,207 (12,405 steps, 1,106 Jacobians); the two agree to 2.5e-12 rad on q and
1.0e-10 rad/s on q̇ (the count moves by a few % with the round-off of f: 16,400 and 16,658 in
earlier rounds, the motion within 2e-12 rad of theirs). Its step is bounded by that mode, not
by the tolerance (at 1e-9 to 1e-11 it takes 17,700-18,700 evaluations). LSODA's error stays
near its tolerance (1e-12, on states of order 1), DOP853's is smaller: on Case I at λ_max
(open loop, 20,001 points) the links track to 5.1e-11 rad with LSODA and 4.5e-12 with
DOP853, either far below verify's 1e-6 rad. ``method`` chooses one (LSODA, DOP853, Radau)
and ``Simulation.method`` says which ran.

Either way the run is checked for divergence (see :attr:`Simulation.divergence`), and a λ for
which the integrator would need more than :data:`MAX_STEPS` steps (its step is bounded by the
fastest mode of the system, its count grows like T/λ) is refused before integrating.
"""

from __future__ import annotations

import copy
import math
import time
import warnings
from dataclasses import dataclass, field
from typing import cast

import numpy as np
import pinocchio as pin
from scipy.integrate import ODEintWarning, odeint, solve_ivp
from scipy.interpolate import BSpline, make_interp_spline

from ._checks import choice, is_int, positive_scalar, renamed_keyword
from ._problem import check_inputs as _check_inputs
from ._problem import check_sample_count, sample_derivatives, sampled_polynomials
from ._progress import Reporter, Throttle, check_progress, reporter
from .coulomb import breakaway_signs, check_reversals, has_coulomb
from .damping import damped_values, has_damping
from .errors import InputError, InputTypeError
from .model import ElasticRobot
from .plant import GridPolynomials, PlantDynamics, plant_model
from .polynomials import MODELS, LambdaPolynomials, Model, at_rest, link_coulomb_term, polyval
from .trajectory import Trajectory

__all__ = [
    "COULOMB_WIDTH",
    "FEEDBACKS",
    "LSODA_GROWTH",
    "MAX_STEPS",
    "METHODS",
    "Simulation",
    "pd_gains",
    "simulate",
]

#: Width w of the smoothed Coulomb friction of the simulated plant, Fc tanh(v / w), rad/s.
COULOMB_WIDTH = 1e-8

#: Integrators that :func:`simulate` accepts: ``"auto"`` (see :func:`integrator`), ODEPACK's
#: LSODA (:func:`scipy.integrate.odeint`), or DOP853 and Radau of :func:`scipy.integrate.solve_ivp`.
METHODS = ("auto", "LSODA", "DOP853", "Radau")

#: Growth exp(σ T/λ) of small errors over the motion up to which ``method="auto"`` integrates
#: with LSODA: its error stays near its tolerance where the plant does not amplify it, and
#: DOP853's, smaller per step, is needed where it does (see :func:`integrator`).
LSODA_GROWTH = 10.0

#: Feedback of a simulation: the feed-forward alone, or a motor-side PD around it.
FEEDBACKS = ("open", "closed")

#: Largest estimated number of DOP853 steps a simulation may take (about 12 evaluations of
#: the dynamics each; 1e6 steps are ~10 minutes on the 2R arm).
MAX_STEPS = 1_000_000

#: |h ρ| at which DOP853 stays stable for the fastest mode ρ of the linearized system (2.9
#: measured on Case I at λ = 0.001, where the step count is set by stability alone).
_STABLE_STEP = 3.0

#: A link error below this (rad) is never called a divergence.
DIVERGENCE_FLOOR = 1e-6

#: Growth of the link error, from the second quarter of the motion to the last, that marks a
#: divergence (an error from a wrong feed-forward follows the motion instead).
DIVERGENCE_GROWTH = 100.0

#: A link error above this (rad, or m) means the links have left the path.
LOST = 1.0

# Midpoints per pipeline call of the interpolation check: the default grid in one call (5
# calls of 4,096 cost 15 % more), at most 44 MB of Panda coefficients held at a time.
_CHUNK = 32768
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
    feedback : {"open", "closed"}
        Open loop (feed-forward only) or a motor-side PD around the feed-forward.
    gains : ndarray, shape (2, n)
        The PD gains Kp (N·m/rad) and Kd (N·m·s/rad) of the closed loop (zeros open loop).
    feedback_torque : ndarray, shape (R, n)
        Kp (θ_d − θ) + Kd (θ̇_d − θ̇) at the grid points reached, N·m (zeros open loop).
    feedback_ratio : float
        max |feedback torque| / max |feed-forward torque|, over joints and grid: ~0 when the
        feed-forward is right (0 open loop; ∞ when the run did not reach the end).
    divergence : str
        Empty, or in words why the run is taken to diverge: the integration stopped early,
        the state is not finite, the links leave the path (an error above :data:`LOST`), or
        the link error exceeds :data:`DIVERGENCE_FLOOR` and grows more than
        :data:`DIVERGENCE_GROWTH` times from the second quarter of the motion to the last
        (an error from a wrong feed-forward follows the motion instead), or more than
        √:data:`DIVERGENCE_GROWTH` times where ``instability`` predicts a growth of 10 or more
        over that time.
    instability : float
        σ, the largest real part of the eigenvalues of the plant's dynamics linearized at
        rest at 5 configurations of the path (with the PD when closed loop), 1/s: small
        errors grow like exp(σt) where σ > 0.
    method : str
        The integrator that ran: "LSODA", "DOP853" or "Radau" (see :func:`simulate`), or
        "LSODA, then Radau" where ``method="auto"`` ran Radau from the piece (of
        :func:`simulate`'s ``pieces``) in which LSODA gave up.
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
    feedback: str = "open"
    gains: np.ndarray | None = None
    feedback_torque: np.ndarray | None = None
    feedback_ratio: float = 0.0
    divergence: str = ""
    instability: float = 0.0
    method: str = ""

    @property
    def diverged(self) -> bool:
        """The run diverged (see ``divergence``)."""
        return bool(self.divergence)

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
        loop = ""
        if self.feedback == "closed":
            loop = f", closed loop: feedback {self.feedback_ratio:.3g} of the feed-forward"
        diverged = f"; diverged: {self.divergence}" if self.divergence else ""
        return (
            f"{self.model} simulation at λ = {self.lam:.6g} (T/λ = {self.duration:.6g} s"
            f"{stopped}): "
            f"link error {self.tracking_error:.3g}, motor error {self.motor_error:.3g}, "
            f"{self.nfev} evaluations by {self.method} in {self.wall_time:.2f} s ({self.message})"
            f"{loop}{diverged}"
        )


@dataclass(frozen=True, eq=False)
class _FeedForward:
    """The scaled trajectory and its inverse dynamics on a dense grid."""

    lam: float
    t: np.ndarray  # (S,) original times
    derivs: np.ndarray  # (5, S, n) unscaled derivatives
    poly: LambdaPolynomials
    # visco-elastic joints (dynscale.damping): θ − q, θ̇, u at λ on the grid and between its
    # points (computed on the grid with its midpoints: one filter input for both)
    damped: dict[str, np.ndarray] | None = None
    damped_mid: dict[str, np.ndarray] | None = None
    # linear_modes of (plant, feedback) at the path's configurations, once each
    modes: dict = field(default_factory=dict)
    # the torque, deflection and motor velocity at λ (the damped model's in ``damped``)
    values: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def torque(self) -> np.ndarray:
        if self.damped is not None:
            return self.damped["torque"]
        return self.values["torque"]


def feedforward(
    robot: ElasticRobot, trajectory: Trajectory, lam: float, model: str, samples: int
) -> _FeedForward:
    """The inverse dynamics of the trajectory on ``samples`` equally spaced times.

    Raises
    ------
    InputError
        When the motion scaled by λ overflows (λ so large that λ⁴ times the torque
        coefficients is not a float).
    """
    t = np.linspace(0.0, trajectory.duration, samples)
    derivs = sample_derivatives(trajectory, t)
    poly = sampled_polynomials(robot, trajectory, t, cast(Model, model), derivs)
    check_reversals(robot, poly, t)
    ff = _FeedForward(lam, t, derivs, poly)
    if model == "elastic" and has_damping(robot):
        both = np.sort(np.concatenate([t, 0.5 * (t[:-1] + t[1:])]))
        values = damped_values(robot, trajectory, both, lam)
        ff = _FeedForward(
            lam,
            t,
            derivs,
            poly,
            {k: v[::2] for k, v in values.items()},
            {k: v[1::2] for k, v in values.items()},
        )
    with np.errstate(over="ignore", invalid="ignore"):
        for name in ("torque", "deflection", "motor_velocity"):
            ff.values[name] = polyval(getattr(poly, name), lam)
    finite = all(np.isfinite(v).all() for v in ff.values.values())
    if not finite or not np.isfinite(trajectory.duration / lam):
        raise InputError(
            f"lam: expected a λ at which the scaled motion is finite, got {lam:g}: the "
            f"motor torque (a polynomial of degree {poly.torque.shape[-1] - 1} in λ) overflows",
            field="lam",
        )
    return ff


def pd_gains(robot: ElasticRobot) -> np.ndarray:
    """Gains (Kp, Kd) of the motor-side PD of a closed-loop simulation, shape (2, n).

    Per joint, a position loop on the motor of bandwidth ω_c = ω_e / 2, half the joint's
    elastic natural frequency ω_e = √(K/J) (the motor against a locked link), critically
    damped on the motor inertia::

        Kp = J ω_c² = K / 4        Kd = 2 J ω_c = √(K J)

    Below ω_e the loop does not fight the spring, as drives of elastic joints are tuned; the
    link sees K and Kp in series, K Kp / (K + Kp) = K / 5, which holds it against gravity
    where that exceeds the gravity gradient ∂g/∂q (as the spring alone must, for any
    joint-level control). The same gains serve the rigid model (a PD on q).

    Examples
    --------
    >>> from dynscale import planar_2r
    >>> pd_gains(planar_2r()).tolist()  # K = 100 N·m/rad, J = 0.05 kg·m²
    [[25.0, 25.0], [2.23606797749979, 2.23606797749979]]
    """
    k, j = robot.stiffness, robot.rotor_inertia
    return np.array([k / 4.0, np.sqrt(k * j)])


def linear_modes(
    plant: ElasticRobot, q: np.ndarray, model: str, gains: np.ndarray | None
) -> tuple[float, float]:
    """(ρ, σ): the largest |eigenvalue| and the largest real part of the eigenvalues of the
    dynamics linearized at rest at the configurations q, 1/s.

    The linear system M ẍ + D ẋ + (S + ∂g/∂q) x = 0 of the elastic (x = (q, θ)) or rigid
    (x = q) model, with the PD of ``gains`` in S and D when closed loop. Its fastest mode ρ
    bounds the step of an explicit integrator; σ > 0 is the rate at which small errors grow
    where the motion is unstable (an arm above the horizontal under gravity, open loop).
    """
    pmodel = plant_model(plant)
    data = pmodel.createData()
    n = plant.dof
    k, jm = plant.stiffness, plant.rotor_inertia
    kp, kd = (np.zeros(n), np.zeros(n)) if gains is None else gains
    rho, sigma = 0.0, -np.inf
    for qi in np.atleast_2d(q):
        mass = pin.crba(pmodel, data, qi)
        mass = np.triu(mass) + np.triu(mass, 1).T
        grad = pin.computeGeneralizedGravityDerivatives(pmodel, data, qi)
        if model == "rigid":
            m = mass + np.diag(jm)
            stiff = grad + np.diag(kp)
            damp = np.diag(plant.link_friction + plant.motor_friction + kd)
        else:
            z = np.zeros((n, n))
            m = np.block([[mass, z], [z, np.diag(jm)]])
            kk = np.diag(k)
            stiff = np.block([[kk + grad, -kk], [-kk, kk + np.diag(kp)]])
            damp = np.diag(np.concatenate([plant.link_friction, plant.motor_friction + kd]))
        inv = np.linalg.inv(m)
        dim = m.shape[0]
        a = np.block([[np.zeros((dim, dim)), np.eye(dim)], [-inv @ stiff, -inv @ damp]])
        eig = np.linalg.eigvals(a)
        rho = max(rho, float(np.max(np.abs(eig))))
        sigma = max(sigma, float(np.max(eig.real)))
    return rho, sigma


def _path_configurations(ff: _FeedForward, count: int = 5) -> np.ndarray:
    return ff.derivs[0][np.linspace(0, ff.t.size - 1, count).astype(int)]


def _modes(plant: ElasticRobot, ff: _FeedForward, feedback: str) -> tuple[float, float]:
    """:func:`linear_modes` of the plant at the path's configurations, with the PD when
    closed loop (computed once per plant and feedback: the steps' check, the integrator's
    choice and the divergence test all ask)."""
    key = (plant, feedback)
    if key not in ff.modes:
        gains = pd_gains(plant) if feedback == "closed" else None
        ff.modes[key] = linear_modes(plant, _path_configurations(ff), ff.poly.model, gains)
    return ff.modes[key]


def integrator(plant: ElasticRobot, ff: _FeedForward, feedback: str, method: str) -> str:
    """The integrator that runs for ``method``: itself, or for ``"auto"`` LSODA or DOP853.

    LSODA (stiff BDF steps in Fortran, with Pinocchio's analytic Jacobian) is the fast one: on
    the 10 s Panda tour closed loop, 16,207 evaluations of the dynamics against DOP853's
    159,371, agreeing with DOP853 to 2.5e-12 rad. Its error stays near its tolerance, while
    DOP853's (order 8) is far below it; where the plant amplifies errors (open loop under
    gravity, growth exp(σ T/λ) above :data:`LSODA_GROWTH` with σ of :func:`linear_modes`)
    that difference is amplified too (2.9e-8 against 2.1e-11 rad measured on a Panda over 2 s
    open loop, σ = 5.7/s), so DOP853 runs there.
    """
    if method != "auto":
        return method
    _, sigma = _modes(plant, ff, feedback)
    growth = sigma * float(ff.t[-1]) / ff.lam
    return "LSODA" if growth <= math.log(LSODA_GROWTH) else "DOP853"


def check_steps(
    plant: ElasticRobot, ff: _FeedForward, trajectory: Trajectory, feedback: str, method: str
) -> None:
    """Refuse a λ for which the integrator would need more than :data:`MAX_STEPS` steps.

    An explicit integrator's step is bounded by the fastest mode ρ of the system (the
    elastic vibration, the PD, gravity) whatever the motion: over T/λ it needs about
    ρ T / (3 λ) steps, a time that grows like 1/λ. LSODA's BDF steps are bounded alike by
    the lightly damped fastest mode (its orders 3 to 5 are not stable near the imaginary
    axis), so it is checked the same way; Radau (A-stable) is not bounded so and is not.
    """
    method = integrator(plant, ff, feedback, method)
    if method == "Radau":
        return
    rho, _ = _modes(plant, ff, feedback)
    duration = trajectory.duration / ff.lam
    steps = rho * duration / _STABLE_STEP
    if steps > MAX_STEPS:
        lowest = rho * trajectory.duration / (_STABLE_STEP * MAX_STEPS)
        raise InputError(
            f"lam: expected λ ≥ {lowest:.3g} for this robot and trajectory, got {ff.lam:g}: "
            f"the motion would last T/λ = {duration:.3g} s and the integrator ({method}) would "
            f"need about {steps:.2g} steps to follow the fastest mode of the {feedback}-loop "
            f"system, {rho:.3g} rad/s (at most {MAX_STEPS:.0e}); verify at a larger λ",
            field="lam",
        )


def check_samples(samples: object, dof: int, minimum: int = _MIN_SAMPLES) -> int:
    """An int ≥ minimum whose grid for ``dof`` joints fits in this machine's memory.

    Checked like :func:`dynscale.scale`'s count (see
    :func:`dynscale._problem.check_sample_count`), so that an absurd count is bad input and
    not a MemoryError when the grid is allocated.
    """
    if not is_int(samples):
        raise InputTypeError(
            f"samples: expected an int, got {type(samples).__name__}", field="samples"
        )
    if samples < minimum:
        raise InputError(
            f"samples: expected at least {minimum} samples, got {samples}", field="samples"
        )
    check_sample_count(int(samples), dof)
    return int(samples)


class _Progress:
    """Reports the integration time reached, at most once a second.

    ``mode`` as :func:`simulate`'s ``progress``: a callable receives the lines with the
    automatic delay (so the progress of a caller, e.g. ``optimize_timing``'s, decides where
    they go and a dropped line stays dropped), None prints them on stderr after the delay.
    """

    def __init__(self, end: float, mode: bool | Reporter | None) -> None:
        self.end, self.mode, self.calls = end, mode, 0
        self.say = reporter(True if mode is None else mode)
        self.gate = Throttle(every=1.0, after=0.0 if mode is True else _PROGRESS_AFTER)

    def __call__(self, time_reached: float) -> None:
        self.calls += 1
        if self.mode is False or self.calls % 256 or not self.gate.due():
            return
        share = 100 * time_reached / self.end
        self._say(f"τ = {time_reached:.4g} of {self.end:.4g} s ({share:.0f} %)")

    def finish(self) -> None:
        if self.gate.reported:
            self._say("done")

    def _say(self, what: str) -> None:
        seconds = time.perf_counter() - self.gate.start
        self.say(f"simulate: {what}, {self.calls} evaluations, {seconds:.1f} s")


def simulate(
    robot: ElasticRobot,
    trajectory: Trajectory,
    lam: float,
    *,
    model: str = "elastic",
    samples: int = 20001,
    plant: ElasticRobot | None = None,
    method: str = "auto",
    ode_rtol: float = 1e-12,
    ode_atol: float = 1e-12,
    progress: bool | Reporter | None = None,
    feedback: str = "open",
    pieces: int = 1,
    rtol: float | None = None,
    atol: float | None = None,
) -> Simulation:
    """Simulate the trajectory scaled by λ, driven by its feed-forward torque.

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
    method : {"auto", "LSODA", "DOP853", "Radau"}
        Integrator: ODEPACK's LSODA (:func:`scipy.integrate.odeint`, with Pinocchio's
        analytic Jacobian), or DOP853 or Radau of :func:`scipy.integrate.solve_ivp`;
        ``"auto"`` is LSODA unless the plant amplifies errors over the motion (see
        :func:`integrator`), then DOP853; where its LSODA gives up, the rest runs by
        Radau, from the start of the piece LSODA was in. ``Simulation.method`` says
        which ran.
    ode_rtol, ode_atol : float
        Tolerances of the integrator (the state is in rad and rad/s); not limit tolerances.
    progress : bool or callable, optional
        Report progress on stderr: always (True), never (False), or after 2 s of
        integration (None); a callable receives the lines instead, after the same 2 s.
    feedback : {"open", "closed"}
        The feed-forward alone, or with a motor-side PD around it (gains of
        :func:`pd_gains` of the plant).
    pieces : int
        The feed-forward is smooth on each of this many equal parts of the motion and is
        interpolated on each separately (a spline timing law's knot intervals, where the
        torque, which has s⁽⁴⁾ in it, has kinks), and integrated with no step across the
        ends of the parts; ``samples - 1`` must be a multiple of ``pieces``, with at least
        5 sample intervals in each.
    rtol, atol : float, optional
        Deprecated names of ``ode_rtol`` and ``ode_atol``.

    Returns
    -------
    Simulation

    Raises
    ------
    InputError
        For bad arguments, a λ at which the scaled motion overflows, or one that would need
        more than :data:`MAX_STEPS` integrator steps.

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
    samples = check_samples(samples, robot.dof)
    ode_rtol = positive_scalar(*renamed_keyword("simulate", "rtol", rtol, "ode_rtol", ode_rtol))
    ode_atol = positive_scalar(*renamed_keyword("simulate", "atol", atol, "ode_atol", ode_atol))
    if plant is None:
        plant = robot
    elif not isinstance(plant, ElasticRobot):
        raise InputTypeError(f"plant: expected an ElasticRobot, got {type(plant).__name__}")
    elif plant.dof != robot.dof:
        raise InputError(f"plant: expected {robot.dof} joints like the robot, got {plant.dof}")
    feedback = choice("feedback", feedback, FEEDBACKS)
    pieces = check_pieces(pieces, samples)
    check_progress(progress, auto=True)
    ff = feedforward(robot, trajectory, lam, model, samples)
    check_steps(plant, ff, trajectory, feedback, method)
    return run(
        robot,
        trajectory,
        ff,
        plant=plant,
        method=method,
        ode_rtol=ode_rtol,
        ode_atol=ode_atol,
        progress=progress,
        feedback=feedback,
        pieces=pieces,
    )


def check_pieces(pieces: object, samples: int) -> int:
    """``pieces`` checked against the sample grid (see :func:`simulate`)."""
    if not is_int(pieces) or pieces < 1:
        raise InputError(f"pieces: expected an int >= 1, got {pieces!r}")
    if (samples - 1) % pieces or (samples - 1) // pieces < 5:
        raise InputError(
            f"pieces: expected a divisor of samples - 1 = {samples - 1} leaving at least 5 "
            f"sample intervals in each piece, got {pieces}"
        )
    return int(pieces)


def _piece_slices(samples: int, pieces: int) -> list[slice]:
    """The samples of each of ``pieces`` equal pieces of a grid, each with both its ends."""
    step = (samples - 1) // pieces
    return [slice(i * step, (i + 1) * step + 1) for i in range(pieces)]


class _Piecewise:
    """Quintic interpolation of samples on equal pieces of a uniform grid, each separately."""

    def __init__(self, times: np.ndarray, values: np.ndarray, pieces: int) -> None:
        self.start, self.width = float(times[0]), float(times[-1] - times[0]) / pieces
        self.splines = [
            make_interp_spline(times[part], values[part], k=5)
            for part in _piece_slices(times.size, pieces)
        ]

    def columns(self, first: int, count: int, added: int | None = None) -> _Piecewise:
        """The interpolation of ``count`` columns of the values from ``first``, plus as many
        from ``added`` when given (the spline of a sum of values is the sum of their
        splines: one solve serves several). The coefficients are sliced and added, not
        multiplied by a 0/1 matrix: the same numbers without a product that went to
        OpenBLAS's threads (8-14 ms at load 4-7 for the closed loop's two maps)."""
        out = copy.copy(self)
        out.splines = [BSpline(s.t, _summed(s.c, first, count, added), s.k) for s in self.splines]
        return out

    def _piece(self, t):
        last = len(self.splines) - 1
        return np.clip(np.floor((np.asarray(t) - self.start) / self.width), 0, last).astype(int)

    def __call__(self, t):
        if isinstance(t, float):  # the integrator's call: numpy's scalar clip costs 10 µs
            if len(self.splines) == 1:
                return self.splines[0](t)
            piece = min(max(math.floor((t - self.start) / self.width), 0), len(self.splines) - 1)
            return self.splines[piece](t)
        if np.ndim(t) == 0:
            return self.splines[int(self._piece(t))](t)
        t = np.asarray(t, dtype=float)
        idx = self._piece(t)
        out = np.empty((t.size, *self.splines[0].c.shape[1:]))
        for i in np.unique(idx):
            out[idx == i] = self.splines[i](t[idx == i])
        return out


def _summed(coeffs: np.ndarray, first: int, count: int, added: int | None) -> np.ndarray:
    """coeffs[:, first:first + count], plus coeffs[:, added:added + count] when given."""
    part = coeffs[:, first : first + count]
    return part.copy() if added is None else part + coeffs[:, added : added + count]


@dataclass(frozen=True)
class _Solution:
    """What :func:`run` reads of ``solve_ivp``'s result, for a run in pieces."""

    t: np.ndarray
    y: np.ndarray
    success: bool
    message: str
    nfev: int
    fell_back: bool = False


def _integrate(
    rhs,
    times: np.ndarray,
    x0: np.ndarray,
    pieces: int,
    *,
    method: str,
    jac=None,
    fallback: bool = False,
    **options,
) -> _Solution:
    """The integrator over the pieces of the grid, each from where the last one ended.

    The feed-forward is interpolated on each piece separately, so it has kinks at their
    boundaries, which no step may straddle (one DOP853 integration across them shrinks and
    rejects its steps there: measured 43 % of the steps of an optimized Panda timing at 96
    pieces). ``solve_ivp``'s methods integrate one piece after the other. LSODA integrates
    the grid in one call that steps onto each boundary (odeint's critical points) and goes
    on from there with its state: a new call would start again in its non-stiff mode
    (Adams, functional iteration), which where the smoothed Coulomb friction of a joint at
    rest makes the plant stiff (∂q̈/∂q̇ ≈ −5e9 /s on the Panda) can step at 2e-10 s without
    ever switching to BDF (the last of 12 pieces of an optimized Panda timing with Coulomb
    friction: 20,000 steps in 8 s for 4e-6 s of motion; in one call the whole motion took
    3,277 steps, 2.4 s). ``jac`` (the Jacobian of ``rhs``) serves LSODA and Radau.
    ``fallback`` (for ``method="auto"``): where LSODA gives up after
    :data:`_AUTO_LSODA_STEPS` steps between two grid points, the pieces from the one it
    gave up in are integrated by Radau.
    """
    slices = _piece_slices(times.size, pieces)
    if method != "LSODA":
        return _pieces(rhs, jac, times, x0, slices, method, options)
    steps = _AUTO_LSODA_STEPS if fallback else _LSODA_STEPS
    ends = times[[part.stop - 1 for part in slices]]
    sol = _lsoda(rhs, jac, times, x0, ends, mxstep=steps, **options)
    if sol.success or not fallback or sol.t.size == times.size:
        return sol
    done = sum(part.stop <= sol.t.size for part in slices)  # pieces LSODA reached the end of
    first = slices[done].start
    rest = _pieces(rhs, jac, times, sol.y[:, first], slices[done:], "Radau", options)
    t, y = np.concatenate([sol.t[:first], rest.t]), np.hstack([sol.y[:, :first], rest.y])
    return _Solution(t, y, rest.success, rest.message, sol.nfev + rest.nfev, fell_back=True)


def _pieces(rhs, jac, times: np.ndarray, x0: np.ndarray, slices, method, options) -> _Solution:
    """``solve_ivp``'s ``method`` on the pieces ``slices`` of the grid in turn, from ``x0``
    at the start of the first; it stops at the first piece that fails."""
    ts, ys, nfev, x = [], [], 0, x0
    for i, part in enumerate(slices):
        grid = times[part]
        sol = _solve_ivp(rhs, jac, grid, x, method, options)
        first = 1 if i else 0  # a piece starts where the last one's samples ended
        ts.append(sol.t[first:])
        ys.append(sol.y[:, first:])
        nfev += int(sol.nfev)
        if not sol.success or sol.t.size < grid.size:
            break
        x = sol.y[:, -1]
    return _Solution(np.concatenate(ts), np.hstack(ys), bool(sol.success), str(sol.message), nfev)


def _solve_ivp(rhs, jac, grid: np.ndarray, x0: np.ndarray, method: str, options: dict):
    """:func:`scipy.integrate.solve_ivp` on the grid; the implicit Radau gets ``jac``."""
    implicit = {} if method == "DOP853" else {"jac": jac}
    span = (grid[0], grid[-1])
    return solve_ivp(rhs, span, x0, t_eval=grid, method=method, **implicit, **options)


#: Most LSODA steps between two grid points (odeint's ``mxstep``): the λ for which the
#: whole run would take more than :data:`MAX_STEPS` steps are refused before integrating.
_LSODA_STEPS = MAX_STEPS

#: The same for ``method="auto"``, which then integrates the rest by Radau: a healthy run
#: takes about one step per grid point (16,207 evaluations on the 20,001 points of the 10 s
#: Panda tour). LSODA stalled on an optimized Panda timing with Coulomb friction (about 70 s
#: before it gave up at 10⁶ steps) while it restarted on each piece: see :func:`_integrate`.
_AUTO_LSODA_STEPS = 20_000


def _lsoda(
    rhs,
    jac,
    grid: np.ndarray,
    x0: np.ndarray,
    tcrit: np.ndarray,
    *,
    rtol: float,
    atol: float,
    mxstep: int,
) -> _Solution:
    """:func:`scipy.integrate.odeint` (ODEPACK's LSODA, stepping in Fortran) on the grid.

    It never steps past a time of ``tcrit`` before reaching it (the ends of the pieces, the
    last the end of the grid), and goes on from there. When it gives up, its output holds
    the grid points reached and garbage after them: those reached are the ones up to the
    first whose time is beyond the integration time reached (``tcur``).
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ODEintWarning)  # the failure is in the result
        y, info = odeint(
            rhs,
            x0,
            grid,
            Dfun=jac,
            tfirst=True,
            rtol=rtol,
            atol=atol,
            tcrit=tcrit,
            mxstep=mxstep,
            full_output=True,
        )
    message = str(info["message"])
    success = message == _LSODA_SUCCESS
    rows, last = grid.size, -1  # info's entry i is of grid point i + 1
    short = np.flatnonzero(info["tcur"] < grid[1:])
    if not success and short.size:
        last = int(short[0])
        rows = last + 1
    nfev = int(info["nfe"][last])
    return _Solution(grid[:rows], y[:rows].T, success, message, nfev)


_LSODA_SUCCESS = "Integration successful."


def run(
    robot: ElasticRobot,
    trajectory: Trajectory,
    ff: _FeedForward,
    *,
    plant: ElasticRobot,
    method: str,
    ode_rtol: float,
    ode_atol: float,
    progress: bool | Reporter | None,
    check_interpolation: bool = True,
    feedback: str = "open",
    pieces: int = 1,
) -> Simulation:
    """Integrate the plant under the feed-forward ``ff`` (inputs already checked)."""
    lam, model, n = ff.lam, ff.poly.model, robot.dof
    rigid = model == "rigid"
    closed = feedback == "closed"
    times = ff.t / lam
    q_d = ff.derivs[0]
    dq_d = lam * ff.derivs[1]
    if ff.damped is None:
        theta_d = q_d + ff.values["deflection"]
        dtheta_d = ff.values["motor_velocity"]
    else:  # the damped filter's state, from its initial state (dynscale.damping)
        theta_d = q_d + ff.damped["deflection"]
        dtheta_d = ff.damped["motor_velocity"]
    coulomb = _Coulomb(robot, ff, times, dq_d, dtheta_d, pieces) if has_coulomb(robot) else None
    if coulomb is not None and not rigid:  # the spring preloaded at rest, to the break-away
        theta_d = theta_d + coulomb.preload
    # the spline holds the torque without Coulomb friction, whose steps it could not follow
    free = _free_torque(robot, ff.poly, ff.torque) if ff.damped is None else ff.damped["torque"]
    # The PD acts on the motor (on the links for the rigid model). Its desired state enters
    # the dynamics only through Kp x_d + Kd ẋ_d, interpolated with the torque as one drive
    # (closed loop only: 11 MB at 100,001 Panda samples).
    ref_d = np.hstack([q_d, dq_d] if rigid else [theta_d, dtheta_d]) if closed else None
    gains = pd_gains(plant) if closed else np.zeros((2, n))
    kp, kd = gains
    if ref_d is None:
        spline = drive = _Piecewise(times, free, pieces)
    else:  # one banded solve for both: interpolation is linear in the values
        both = _Piecewise(times, np.hstack([free, kp * ref_d[:, :n] + kd * ref_d[:, n:]]), pieces)
        spline, drive = both.columns(0, n), both.columns(0, n, added=n)
    u = ff.torque if coulomb is None else coulomb.torque(spline(times), times)
    interp_err = 0.0
    if check_interpolation and ff.damped_mid is not None:
        mid = 0.5 * (ff.t[:-1] + ff.t[1:])
        err = np.abs(spline(mid / lam) - ff.damped_mid["torque"])
        interp_err = float(np.max(err, initial=0.0))
    elif check_interpolation:
        mid = 0.5 * (ff.t[:-1] + ff.t[1:])
        for first in range(0, mid.size, _CHUNK):  # a chunk at a time: only the error is kept
            t_mid = mid[first : first + _CHUNK]
            mid_poly = sampled_polynomials(robot, trajectory, t_mid, cast(Model, model))
            exact = _free_torque(robot, mid_poly, polyval(mid_poly.torque, lam))
            err = np.max(np.abs(spline(t_mid / lam) - exact))
            interp_err = max(interp_err, float(err))

    zero = np.zeros(n)
    report = _Progress(float(times[-1]), progress)
    dynamics = PlantDynamics(
        plant,
        model,
        gains,
        COULOMB_WIDTH,
        GridPolynomials(times, drive.splines),
        friction=None if coulomb is None else lambda t: coulomb.torque(zero, t),
        report=None if progress is False else report,  # a call saved per evaluation
    )
    x0 = np.concatenate([q_d[0], dq_d[0]] if rigid else [q_d[0], theta_d[0], dq_d[0], dtheta_d[0]])

    auto, method = method == "auto", integrator(plant, ff, feedback, method)
    if method == "DOP853" and _resting_friction(plant, dq_d, dtheta_d):
        method = "Radau"  # the smoothed friction of a joint at rest is too stiff for DOP853
    start = time.perf_counter()
    sol = _integrate(
        dynamics.fun,
        times,
        x0,
        pieces,
        method=method,
        rtol=ode_rtol,
        atol=ode_atol,
        jac=dynamics.fun_jac,
        fallback=auto,
    )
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
        if rows < times.size or not np.isfinite(x).all():
            return float("inf")
        return float(np.max(np.abs(x)))

    pos, vel = (q, dq) if rigid else (theta, dtheta)
    fb, ratio = np.zeros((rows, n)), 0.0
    if ref_d is not None:
        with np.errstate(over="ignore", invalid="ignore"):
            fb = kp * (ref_d[:rows, :n] - pos) + kd * (ref_d[:rows, n:] - vel)
        scale = float(np.max(np.abs(u))) if u.size else 0.0
        top = worst(fb)
        ratio = top / scale if scale > 0 else (0.0 if top == 0 else float("inf"))
    _, sigma = _modes(plant, ff, feedback)
    divergence = _divergence(times, q - q_d[:rows], sol, reached, feedback, sigma)

    return Simulation(
        model=model,
        lam=lam,
        times=times,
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
        feedback=feedback,
        gains=gains,
        feedback_torque=fb,
        feedback_ratio=ratio,
        divergence=divergence,
        instability=sigma,
        method="LSODA, then Radau" if sol.fell_back else method,
    )


#: Fraction of the grid at rest beyond which a joint's smoothed Coulomb friction makes the
#: explicit integrator crawl (its step is bounded by J w / Fc there): Radau is used instead.
_RESTING = 0.01


def _resting_friction(plant: ElasticRobot, dq: np.ndarray, dtheta: np.ndarray) -> bool:
    """Whether a joint with Coulomb friction rests on more than :data:`_RESTING` of the grid."""
    rest = np.concatenate([at_rest(dq), at_rest(dtheta)], axis=1).mean(axis=0) > _RESTING
    friction = np.concatenate([plant.link_coulomb, plant.motor_coulomb]) > 0
    return bool(np.any(rest & friction))


def _free_torque(robot: ElasticRobot, poly: LambdaPolynomials, u: np.ndarray) -> np.ndarray:
    """The feed-forward torque ``u`` at λ (S, n) without its Coulomb friction."""
    return u - link_coulomb_term(poly, robot) if np.any(robot.link_coulomb) else u


class _Coulomb:
    """The Coulomb friction of the feed-forward: Fc sign(v) of the desired velocities (at rest,
    of the grid point nearest, the break-away sign of :func:`dynscale.coulomb.breakaway_signs`)."""

    def __init__(
        self,
        robot: ElasticRobot,
        ff: _FeedForward,
        times: np.ndarray,
        dq: np.ndarray,
        dtheta: np.ndarray,
        pieces: int,
    ) -> None:
        self.times, self.n = times, robot.dof
        self.link, self.motor = robot.link_coulomb, robot.motor_coulomb
        rigid = ff.poly.model == "rigid"
        speeds = np.hstack([dq, dq if rigid else dtheta])
        self.speed = _Piecewise(times, speeds, pieces)
        self.signs = breakaway_signs(speeds)
        self.floor = 1e-9 * np.max(np.abs(speeds), axis=0, initial=0.0)  # below: at rest
        # θ − q = τ_L / K holds the break-away friction where the link is at rest
        rest = at_rest(dq)
        self.preload = np.where(rest, self.link * self.signs[:, : self.n], 0.0) / robot.stiffness

    def torque(self, free: np.ndarray, scaled_time: float | np.ndarray) -> np.ndarray:
        """The feed-forward ``free`` of Coulomb friction plus the friction, at the times."""
        v = self.speed(scaled_time)
        nearest = np.clip(np.searchsorted(self.times, scaled_time), 0, self.times.size - 1)
        sign = np.where(np.abs(v) > self.floor, np.sign(v), self.signs[nearest])
        return free + self.link * sign[..., : self.n] + self.motor * sign[..., self.n :]


def _divergence(
    times: np.ndarray,
    link_error: np.ndarray,
    sol: object,
    reached: float,
    feedback: str,
    sigma: float,
) -> str:
    """Why a run is taken to diverge, in words, or "" (see ``Simulation.divergence``)."""
    end = float(times[-1])
    rows = link_error.shape[0]
    if rows < times.size or not getattr(sol, "success", False):
        return (
            f"the integration stopped at τ = {reached:.4g} of {end:.4g} s "
            f"({getattr(sol, 'message', '')})"
        )
    if not np.isfinite(link_error).all():
        return "the simulated state is not finite"
    err = np.max(np.abs(link_error), axis=1) if link_error.size else np.zeros(rows)
    quarter = max(rows // 4, 1)
    early = float(np.max(err[quarter : 2 * quarter], initial=0.0))
    late = float(np.max(err[-quarter:], initial=0.0))
    cause = " (without feedback, as an arm under gravity is)" if feedback == "open" else ""
    if err.size and err.max() > LOST:
        k = int(np.argmax(err > LOST))
        return (
            f"the links leave the path, by more than {LOST:g} rad from τ = {times[k]:.4g} s "
            f"(at most {err.max():.3g} rad): the {feedback}-loop motion is unstable{cause}"
        )
    # The growth over the last half, against what a wrong feed-forward gives (an error that
    # follows the motion) or what the linearization predicts where it is unstable.
    unstable = sigma * (end - float(times[min(2 * quarter, rows - 1)])) >= np.log(10.0)
    growth = late / early if early > 0 else np.inf
    if late > DIVERGENCE_FLOOR and (
        growth > DIVERGENCE_GROWTH or (unstable and growth > np.sqrt(DIVERGENCE_GROWTH))
    ):
        k = rows - quarter + int(np.argmax(err[-quarter:]))
        rate = f", small errors grow like exp(σt), σ = {sigma:.3g}/s" if sigma > 0 else ""
        return (
            f"the link error grows from {early:.2g} rad in the second quarter of the motion "
            f"to {late:.2g} rad at τ = {times[k]:.4g} s: the {feedback}-loop motion is "
            f"unstable{cause}{rate}"
        )
    return ""
