"""The motion as it will run: time-stamped link and motor trajectories and feed-forward torque.

Scaling by λ runs q̃(τ) = q(λτ) in the new time τ = t/λ, so the h-th derivative in τ is
λʰ q⁽ʰ⁾(λτ). From the derivatives of the motion that runs (scaled, or timed by an optimizer),
Spong's reduced model gives, with the link-side torque τ_L = M(q) q̈ + c(q, q̇) + Fq q̇ + g(q),

    θ = q + K⁻¹ τ_L,   θ̇ = q̇ + K⁻¹ τ̇_L,   u = J θ̈ + Fθ θ̇ + K (θ − q)

(for the rigid model, K → ∞: θ = q and u = J q̈ + Fθ q̇ + τ_L). The quantities are those of
:func:`dynscale.lambda_polynomials` at λ = 1 of these derivatives: one formula for both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._checks import choice, fits_in_memory, positive_scalar
from .errors import InputError
from .jets import dynamics_jets
from .model import ElasticRobot
from .polynomials import MODELS, lambda_polynomials, motor_coulomb_torque, polyval
from .trajectory import ORDER, GivenSamples, Trajectory, check_times, scale_derivatives

__all__ = [
    "DEFAULT_RATE",
    "MOTION_BYTES",
    "READ_BACK_TOLERANCE",
    "Motion",
    "check_motion_size",
    "motion_from_derivatives",
    "motion_times",
    "scaled_motion",
    "with_knots",
]

DEFAULT_RATE = 1000.0  # Hz: a common rate of joint-level controllers

#: Memory of computing a motion, bytes per sample and joint (measured: 216 for the 2R arm,
#: the derivatives, dynamics and λ-polynomials it is computed from included).
MOTION_BYTES = 300

#: The per-joint arrays of a :class:`Motion`, in the order of the export formats.
MOTION_ARRAYS = ("q", "dq", "ddq", "d3q", "d4q", "theta", "dtheta", "u", "spring_torque")


@dataclass(frozen=True, eq=False)
class Motion:
    """Time-stamped samples of a motion as it will run on the robot.

    Attributes
    ----------
    time : ndarray, shape (S,)
        Time of the motion that runs (the scaled time τ = t/λ for a uniform scaling), s,
        from 0; steps of 1 / rate, the last one possibly shorter so that the motion's end is
        a sample. With a ``tolerance`` (:func:`scaled_motion`; every export of the command
        line), rounded to whole nanoseconds (the end down; as a ROS time holds them), and a sample
        at each knot of a trajectory that names them (an optimized timing's, where q⁽⁵⁾
        steps) and halved steps where the motion changes faster than its step resolves,
        at whole nanoseconds: so that the file, read back (one polynomial between each two
        samples, :class:`dynscale.trajectory.GivenSamples`), is the motion, in every
        format.
    q, dq, ddq : ndarray, shape (S, n)
        Link position, velocity and acceleration, rad, rad/s, rad/s².
    d3q, d4q : ndarray, shape (S, n)
        Link jerk q⁽³⁾ and snap q⁽⁴⁾, rad/s³, rad/s⁴: what the elastic model's motor torque
        is computed from, so that a file of the motion, read back, gives it exactly.
    theta, dtheta : ndarray, shape (S, n)
        Motor position θ = q + K⁻¹ τ_L and velocity θ̇ (reflected through the gear), rad,
        rad/s; θ = q for the rigid model.
    u : ndarray, shape (S, n)
        Feed-forward motor torque, N·m.
    spring_torque : ndarray, shape (S, n)
        Torque through the joint, K (θ − q) = τ_L, N·m (for the rigid model τ_L, the limit
        of K (θ − q) as K → ∞).
    joint_names : tuple of str
        The model's joint names, one per column.
    lam : float
        The uniform scaling λ of the original trajectory (1 for a motion as timed).
    rate : float
        Sample rate, Hz.
    model : {"elastic", "rigid"}
    """

    time: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    d3q: np.ndarray
    d4q: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    u: np.ndarray
    spring_torque: np.ndarray
    joint_names: tuple[str, ...]
    lam: float
    rate: float
    model: str

    @property
    def duration(self) -> float:
        """Length of the motion, s."""
        return float(self.time[-1])

    @property
    def dof(self) -> int:
        return self.q.shape[1]


def motion_times(duration: float, rate: float = DEFAULT_RATE) -> np.ndarray:
    """Sample times k / rate on [0, duration], with ``duration`` itself as the last one.

    Examples
    --------
    >>> motion_times(0.0125, 200.0).tolist()
    [0.0, 0.005, 0.01, 0.0125]
    """
    duration = positive_scalar("duration", duration)
    rate = positive_scalar("rate", rate)
    steps = duration * rate
    fits_in_memory(
        "duration, rate", steps + 2, 8.0, "times", f" times ({duration:g} s at {rate:g} Hz)"
    )
    # k / rate with k = 0, 1, ...; a last grid point within 1e-9 of a step of the end is the end.
    count = int(np.floor(steps + 1e-9))
    times = np.arange(count + 1) / rate
    if count >= 1 and abs(duration - times[-1]) <= 1e-9 / rate:
        times[-1] = duration
    else:
        times = np.append(times, duration)
    return times


def with_knots(times: np.ndarray, knots: object) -> np.ndarray:
    """``times`` with a sample at each of the ``knots`` inside them, rounded to the
    nanosecond (a ROS ``time_from_start`` holds it exactly); a time within a quarter of the
    first step of a knot moves onto it (a short step would amplify the rounding of the
    samples in their reading).

    Examples
    --------
    >>> with_knots(np.array([0.0, 0.1, 0.2, 0.3]), [0.15, 0.21, 0.4]).tolist()
    [0.0, 0.1, 0.15, 0.21, 0.3]
    """
    at = np.round(np.asarray(knots, dtype=float) * 1e9) / 1e9
    at = np.unique(at[(at > times[0]) & (at < times[-1])])
    if at.size == 0 or times.size < 2:
        return times
    i = np.clip(np.searchsorted(at, times), 1, at.size) - 1
    near = np.minimum(np.abs(times - at[i]), np.abs(times - at[np.minimum(i + 1, at.size - 1)]))
    keep = near >= 0.25 * (times[1] - times[0])
    keep[[0, -1]] = True
    return np.union1d(times[keep], at)


#: Largest error of the reading of an export between its samples, relative to the peak of
#: each derivative q ... q⁽⁴⁾ per joint: λ_max of the file read back is the motion's within
#: about this (the command line's exports).
READ_BACK_TOLERANCE = 1e-7
_HALVINGS = 20  # most halvings of a step: 1 ms down to 1 ns, a timestamp's resolution
_CHECKS = np.array([0.5])  # where in a step the reading is compared: its error peaks there


def _resolved(derive, times: np.ndarray, tolerance: float) -> tuple[np.ndarray, np.ndarray]:
    """Times, and the derivatives ``derive(times)`` (5, S, n) there, with steps halved until
    the reading of samples (:class:`GivenSamples`, from q ... q⁽⁴⁾ at both ends) is within
    ``tolerance`` of the derivatives inside every step (relative to their peaks).

    A step whose halves miss no less than it did is not halved again: there the reading has
    reached the rounding of the derivatives, which it amplifies as the steps shrink. (Halves
    that miss by more than half as much are no such floor: a step still coarser than the
    motion's fastest change, as at 100 Hz the optimized q⁽⁴⁾ of the last milliseconds.)"""
    derivs = derive(times)
    peak = np.abs(derivs).max(axis=1, keepdims=True)
    peak = np.where(peak > 0, peak, 1.0)
    steps = np.arange(times.size - 1)
    before = np.full(steps.size, np.inf)  # the error of each checked step's parent
    for _ in range(_HALVINGS):
        err = _misses(derive, times, derivs, steps, peak)
        split = (err > tolerance) & (err < before)
        bad, err = steps[split], err[split]
        mids = np.round(0.5e9 * (times[bad] + times[bad + 1])) / 1e9
        inside = (mids > times[bad]) & (mids < times[bad + 1])
        mids, err = mids[inside], err[inside]
        if mids.size == 0:
            break
        at = np.searchsorted(times, mids)
        times = np.insert(times, at, mids)
        derivs = np.insert(derivs, at, derive(mids), axis=1)
        new = at + np.arange(mids.size)  # the inserted samples' indices
        steps = np.concatenate([new - 1, new])
        before = np.concatenate([err, err])
        order = np.argsort(steps)
        steps, before = steps[order], before[order]
    return times, derivs


_CHUNK = 20_000  # steps checked at a time: the memory of a check stays that of a short motion


def _misses(derive, times: np.ndarray, derivs: np.ndarray, steps: np.ndarray, peak) -> np.ndarray:
    """How far the reading of the samples misses ``derive`` inside each of the ``steps``
    (relative to ``peak``), the reading built from the samples at both ends of each."""
    out = np.empty(steps.size)
    for lo in range(0, steps.size, _CHUNK):
        part = steps[lo : lo + _CHUNK]
        ends = np.unique(np.concatenate([part, part + 1]))
        d = derivs[:, ends]
        reading = GivenSamples(times[ends], d[0], tuple(d[1:]))
        a, b = times[part], times[part + 1]
        x = (a[:, None] + (b - a)[:, None] * _CHECKS).ravel()
        miss = np.abs(reading.derivatives(x) - derive(x)) / peak
        out[lo : lo + part.size] = miss.max(axis=(0, 2)).reshape(-1, _CHECKS.size).max(axis=1)
    return out


def check_motion_size(
    duration: float,
    lam: float,
    rate: float,
    dof: int,
    *,
    each: float = MOTION_BYTES,
    name: str = "lam, rate",
) -> None:
    """Refuse a motion of ``duration`` s scaled by λ and sampled at ``rate`` Hz that would not
    fit in this machine's memory, at ``each`` bytes per sample and joint.

    Examples
    --------
    >>> check_motion_size(1.0, 2.0, 1000.0, 7)
    >>> check_motion_size(1.0, 1e-300, 1.0, 7)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    dynscale.errors.InputError: lam, rate: expected at most about ... got 1e+300 samples ...
    """
    run = float(duration) / float(lam)  # inf for a λ that small: refused below
    count = run * float(rate) + 2  # the samples of motion_times
    fits_in_memory(
        name,
        count,
        each * max(dof, 1),
        f"samples of a {dof}-joint motion",
        f" samples (T/λ = {run:.3g} s at {float(rate):.3g} Hz)",
    )


def motion_from_derivatives(
    robot: ElasticRobot,
    times: object,
    derivs: object,
    *,
    model: str = "elastic",
    lam: float = 1.0,
    rate: float = DEFAULT_RATE,
) -> Motion:
    """The arrays of a motion from the time derivatives of the link trajectory that runs.

    Parameters
    ----------
    robot : ElasticRobot
    times : array_like, shape (S,)
        Times of the samples, s, in the time of the motion that runs.
    derivs : array_like, shape (5, S, n)
        q and its first four derivatives in that time (the elastic model needs q⁽⁴⁾ for
        the motor torque).
    model : {"elastic", "rigid"}
    lam, rate : float
        Recorded in the result (λ of a uniform scaling; sample rate, Hz).

    Returns
    -------
    Motion
    """
    model = choice("model", model, MODELS)
    t = np.asarray(times, dtype=float)
    d = np.asarray(derivs, dtype=float)
    if d.ndim != 3 or d.shape[0] != ORDER + 1 or d.shape[1:] != (t.size, robot.dof):
        raise InputError(
            f"derivs: expected shape ({ORDER + 1}, {t.size}, {robot.dof}) for {t.size} times, "
            f"got {d.shape}"
        )
    if not np.isfinite(d).all():
        order, sample, joint = np.argwhere(~np.isfinite(d))[0]
        raise InputError(
            f"derivs: expected finite values, got {d[order, sample, joint]} in derivative "
            f"{order} of joint {joint + 1} at t = {t[sample]:g} s"
        )
    poly = lambda_polynomials(robot, d, dynamics_jets(robot, d), model)
    deflection = polyval(poly.deflection, 1.0)
    return Motion(
        time=t,
        q=d[0],
        dq=d[1],
        ddq=d[2],
        d3q=d[3],
        d4q=d[4],
        theta=d[0] + deflection,
        dtheta=polyval(poly.motor_velocity, 1.0),
        u=polyval(poly.torque, 1.0) + motor_coulomb_torque(poly, robot, 1.0),
        spring_torque=polyval(poly.transmission_torque, 1.0),
        joint_names=robot.joint_names,
        lam=float(lam),
        rate=float(rate),
        model=model,
    )


def _nanoseconds(times: np.ndarray) -> np.ndarray:
    """``times`` rounded to whole nanoseconds, the resolution of a ROS time: the YAML and bag
    exports write them so, and a motion computed at the unrounded times would read back
    from them as another (k / 300 s is none: λ_max 1.3e-5 off), unlike its CSV. The end is
    rounded down, so that every time is one of the trajectory's."""
    ns = np.round(times * 1e9)
    ns[-1] = np.floor(np.round(times[-1] * 1e9, 3))  # a whole ns but for round-off stays
    out = np.unique(np.minimum(ns, ns[-1])) / 1e9  # a last step below 1 ns: one sample
    return out if out.size > 1 else times  # a motion shorter than 1 ns: as it is


def scaled_motion(
    robot: ElasticRobot,
    trajectory: Trajectory,
    lam: float = 1.0,
    *,
    model: str = "elastic",
    rate: float = DEFAULT_RATE,
    tolerance: float | None = None,
) -> Motion:
    """The trajectory uniformly scaled by λ (λ > 1 is faster), sampled at ``rate`` Hz.

    Parameters
    ----------
    robot : ElasticRobot
    trajectory : Trajectory
        q(t) on [0, T].
    lam : float
        λ > 0: the scaled motion q(λτ) runs over τ ∈ [0, T/λ].
    model : {"elastic", "rigid"}
    rate : float
        Samples per second of the scaled time, Hz.
    tolerance : float, optional
        Largest error of the file's reading between samples, relative to the peak of each
        derivative (e.g. :data:`READ_BACK_TOLERANCE`): samples are added at the
        trajectory's ``knot_times`` (if it has them) and steps halved where the reading
        misses it (see :attr:`Motion.time`), and every time is rounded to the nanosecond
        before the motion is computed there, so that a ROS export (which holds whole
        nanoseconds) is the motion as its CSV is. None: the steps of 1 / rate alone.

    Returns
    -------
    Motion

    Examples
    --------
    >>> import numpy as np
    >>> from dynscale import RestToRest, planar_2r
    >>> traj = RestToRest(np.radians([-90, 0]), np.radians([30, 60]), duration=1.0)
    >>> m = scaled_motion(planar_2r(), traj, 2.0, rate=100.0)
    >>> m.time.size, m.duration, m.q.shape
    (51, 0.5, (51, 2))
    """
    lam = positive_scalar("lam", lam)
    rate = positive_scalar("rate", rate)
    if model == "elastic" and np.any(robot.damping):
        # its θ, θ̇ and u would be the undamped spring's: refused rather than written wrong
        raise InputError(
            "motion: expected a robot without dampers (damping all 0) for the elastic "
            "model's motion file: the damped motor motion is not exported yet (scale, "
            "certify and verify model it; the rigid model's motion is exported)",
            field="damping",
        )
    check_motion_size(trajectory.duration, lam, rate, robot.dof)
    scaled_times = motion_times(trajectory.duration / lam, rate)
    if tolerance is not None:  # the motion of a file: at the times its formats hold
        scaled_times = _nanoseconds(scaled_times)
    t = check_times(scaled_times * lam, trajectory.duration, name="times")
    raw = np.asarray(trajectory.derivatives(t), dtype=float)
    with np.errstate(over="ignore", invalid="ignore"):  # refused below, naming λ
        derivs = scale_derivatives(raw, lam)
    if np.isfinite(raw).all() and not np.isfinite(derivs).all():
        raise InputError(
            f"lam: expected a scaling whose derivatives λʰ q⁽ʰ⁾ (h ≤ {ORDER}) stay finite, "
            f"got {lam:g}"
        )
    if tolerance is not None and np.isfinite(derivs).all():
        tolerance = positive_scalar("tolerance", tolerance)

        def derive(times: np.ndarray) -> np.ndarray:
            at = check_times(times * lam, trajectory.duration, name="times")
            return scale_derivatives(np.asarray(trajectory.derivatives(at), dtype=float), lam)

        knots = getattr(trajectory, "knot_times", None)  # where q⁽⁵⁾ may step: a sample each
        if knots is not None:
            scaled_times = with_knots(scaled_times, np.asarray(knots, dtype=float) / lam)
        scaled_times, derivs = _resolved(derive, scaled_times, tolerance)
    return motion_from_derivatives(robot, scaled_times, derivs, model=model, lam=lam, rate=rate)
