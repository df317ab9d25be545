"""Joint-space trajectories q(t) with time derivatives up to order 4.

Every trajectory is a frozen dataclass with a ``duration`` T, a ``dof`` and a method
``derivatives(t)`` returning an array of shape (5, samples, dof): q, q̇, q̈, q⁽³⁾, q⁽⁴⁾.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
from scipy.interpolate import BSpline, make_interp_spline

from ._checks import as_float_array, finite_array, positive_scalar
from .errors import InputError

__all__ = [
    "ConstantVelocity",
    "RestToRest",
    "SampledTrajectory",
    "SplineTrajectory",
    "Trajectory",
    "rest_to_rest_profile",
]

ORDER = 4  # highest derivative the elastic inverse dynamics needs


@runtime_checkable
class Trajectory(Protocol):
    """What dynscale needs of a trajectory."""

    duration: float

    @property
    def dof(self) -> int: ...

    def derivatives(self, t: np.ndarray) -> np.ndarray:
        """Array (5, samples, dof) of q and its first four time derivatives at times t."""
        ...


def check_times(t: object, duration: float, *, name: str = "t") -> np.ndarray:
    """Times as a 1-D array within [0, duration] (round-off outside is clipped)."""
    arr = as_float_array(name, t)
    arr = np.atleast_1d(arr)
    if arr.ndim != 1 or not np.isfinite(arr).all():
        raise InputError(f"{name}: expected a 1-D array of finite times, got shape {arr.shape}")
    span = 1e-12 * max(duration, 1.0)
    if arr.size and (arr.min() < -span or arr.max() > duration + span):
        raise InputError(
            f"{name}: expected times in [0, {duration:g}] s, got [{arr.min():g}, {arr.max():g}]"
        )
    return np.clip(arr, 0.0, duration)


# The degree-9 polynomial s(x), x in [0, 1], with s(0)=0, s(1)=1 and derivatives 1..4 zero at
# both ends: s = 126 x^5 - 420 x^6 + 540 x^7 - 315 x^8 + 70 x^9 (ascending coefficients).
_S9 = np.array([0, 0, 0, 0, 0, 126, -420, 540, -315, 70], dtype=float)


def _poly_derivatives(coef: np.ndarray, x: np.ndarray, order: int) -> np.ndarray:
    """Values of a polynomial (ascending coefficients) and its derivatives, (order+1, len(x))."""
    out = np.empty((order + 1, x.size))
    c = coef
    for k in range(order + 1):
        out[k] = np.polynomial.polynomial.polyval(x, c)
        c = np.polynomial.polynomial.polyder(c)
    return out


def rest_to_rest_profile(x: np.ndarray) -> np.ndarray:
    """The timing law s(x) and its derivatives d^k s/dx^k, k = 0..4, shape (5, len(x)).

    Examples
    --------
    >>> rest_to_rest_profile(np.array([0.0, 0.5, 1.0]))[0].tolist()
    [0.0, 0.5, 1.0]
    """
    return _poly_derivatives(_S9, np.asarray(x, dtype=float), ORDER)


def _endpoints(q0: object, qf: object) -> tuple[np.ndarray, np.ndarray]:
    a = finite_array("q0", q0, (None,))
    b = finite_array("qf", qf, (None,))
    if a.shape != b.shape:
        raise InputError(f"qf: expected {a.size} values like q0, got {b.size}")
    return a, b


@dataclass(frozen=True, eq=False)
class _Segment:
    """A motion from q0 to qf in time T (shared fields and checks)."""

    q0: np.ndarray
    qf: np.ndarray
    duration: float

    def __post_init__(self) -> None:
        q0, qf = _endpoints(self.q0, self.qf)
        object.__setattr__(self, "q0", q0)
        object.__setattr__(self, "qf", qf)
        object.__setattr__(self, "duration", positive_scalar("duration", self.duration))

    @property
    def dof(self) -> int:
        return self.q0.size


@dataclass(frozen=True, eq=False)
class RestToRest(_Segment):
    """q(t) = q0 + (qf − q0) s(t/T) with the degree-9 law that zeroes derivatives 1-4 at t = 0, T.

    Parameters
    ----------
    q0, qf : array_like, shape (dof,)
        Start and end configurations, rad (m for prismatic joints).
    duration : float
        T, seconds.

    Examples
    --------
    >>> traj = RestToRest([0.0, 0.0], [1.0, 2.0], 1.0)
    >>> traj.derivatives([0.5])[0].tolist()
    [[0.5, 1.0]]
    """

    def derivatives(self, t: object) -> np.ndarray:
        t = check_times(t, self.duration)
        s = rest_to_rest_profile(t / self.duration)
        scale = self.duration ** -np.arange(ORDER + 1)
        ds = s * scale[:, None]
        out = ds[:, :, None] * (self.qf - self.q0)
        out[0] += self.q0
        return out


@dataclass(frozen=True, eq=False)
class ConstantVelocity(_Segment):
    """q(t) = q0 + (qf − q0) t/T: constant link velocity (velocity jumps at the ends).

    Examples
    --------
    >>> ConstantVelocity([0.0], [2.0], 1.0).derivatives([0.25])[:2, 0, 0].tolist()
    [0.5, 2.0]
    """

    def derivatives(self, t: object) -> np.ndarray:
        t = check_times(t, self.duration)
        out = np.zeros((ORDER + 1, t.size, self.dof))
        rate = (self.qf - self.q0) / self.duration
        out[0] = self.q0 + t[:, None] * rate
        out[1] = rate
        return out


class _Spline:
    """Shared by the spline trajectories: a B-spline ``spline`` of q over [0, duration].

    Subclasses hold ``times`` (the knots' time span starts at ``times[0]``, shifted to 0),
    ``spline``, a vector-valued :class:`scipy.interpolate.BSpline` of degree ≥ 5, and call
    :meth:`_split` with the points it goes through.

    The derivatives come from the spline of the motion ``q − q_ref`` (``q_ref`` the first
    point), in which the coefficients of a joint whose points are all equal are exactly 0:
    such a joint does not move, and its derivatives are exactly 0. (A B-spline with equal
    coefficients has derivatives of the order of round-off, ~1e-14 rad/s⁴, not 0: enough
    to give a motionless trajectory a finite λ_max.)
    """

    times: np.ndarray
    spline: BSpline
    _origin: np.ndarray
    _motion: BSpline

    def _split(self, points: np.ndarray, motion: BSpline | None = None) -> None:
        """Set the motion spline from the points (or take ``motion``, fitted to them)."""
        origin = np.array(points[0], dtype=float)
        if motion is None:
            coef = self.spline.c - origin
            coef[:, np.all(points == origin, axis=0)] = 0.0
            sp = self.spline
            motion = BSpline(sp.t, coef, sp.k, extrapolate=sp.extrapolate)
        object.__setattr__(self, "_origin", origin)
        object.__setattr__(self, "_motion", motion)

    @property
    def duration(self) -> float:
        return float(self.times[-1] - self.times[0])

    @property
    def dof(self) -> int:
        return int(self.spline.c.shape[1])

    def derivatives(self, t: object) -> np.ndarray:
        t = check_times(t, self.duration)
        out = np.stack([self._motion(t, nu=k) for k in range(ORDER + 1)])
        out[0] += self._origin
        return out


@dataclass(frozen=True, eq=False)
class SplineTrajectory(_Spline):
    """An interpolating B-spline through waypoints, C⁴ for degree ≥ 5 (scipy).

    Parameters
    ----------
    times : array_like, shape (m,)
        Strictly increasing; the trajectory runs over [0, times[-1] - times[0]].
    waypoints : array_like, shape (m, dof)
    degree : int
        Odd, 5, 7 or 9.
    rest : bool
        Start and end at rest: the first (degree − 1)/2 derivatives are zero at both ends
        (degree 9 zeroes derivatives 1-4, as the paper's timing law does). Otherwise the
        spline uses not-a-knot ends.

    Examples
    --------
    >>> traj = SplineTrajectory([0, 1, 2], [[0.0], [1.0], [0.0]])
    >>> round(float(traj.derivatives([1.0])[0, 0, 0]), 12)
    1.0
    """

    times: np.ndarray
    waypoints: np.ndarray
    degree: int = 5
    rest: bool = True
    spline: BSpline = field(init=False, repr=False)

    def __post_init__(self) -> None:
        times = finite_array("times", self.times, (None,))
        pts = finite_array("waypoints", self.waypoints, (times.size, None))
        if self.degree not in (5, 7, 9):
            raise InputError(f"degree: expected 5, 7 or 9, got {self.degree!r}")
        if times.size < 2 or np.any(np.diff(times) <= 0):
            raise InputError("times: expected at least 2 strictly increasing values")
        k = self.degree
        ends = (k - 1) // 2
        if self.rest:
            zeros = [(d, np.zeros(pts.shape[1])) for d in range(1, ends + 1)]
            bc: object = (zeros, zeros)
        else:
            bc = None
            if times.size <= k:
                raise InputError(
                    f"waypoints: expected more than {k} points for a degree-{k} spline "
                    f"without rest ends, got {times.size}"
                )
        # Fitted to the motion from the first waypoint: a joint that stays put gets
        # coefficients of exactly 0 (a zero right-hand side), not round-off around q.
        motion = make_interp_spline(times - times[0], pts - pts[0], k=k, bc_type=bc)
        spline = BSpline(motion.t, motion.c + pts[0], k, extrapolate=motion.extrapolate)
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "waypoints", pts)
        object.__setattr__(self, "spline", spline)
        self._split(pts, motion)


@dataclass(frozen=True, eq=False)
class SampledTrajectory(_Spline):
    """A C⁴ quintic spline fitted to sampled positions, with its estimated fit error.

    Build one with :func:`dynscale.jobfile.fit_samples`, which checks the samples and
    estimates the error of the fit.

    Attributes
    ----------
    times : ndarray, shape (m,)
        Sample times, s; the trajectory runs over [0, times[-1] - times[0]].
    positions : ndarray, shape (m, dof)
    spline : scipy.interpolate.BSpline
        The fit, degree 5, over [0, times[-1] - times[0]].
    fit_error : ndarray, shape (5,)
        Estimated relative error of q, q̇, q̈, q⁽³⁾, q⁽⁴⁾: the largest difference between this
        fit and one at half the resolution, over the largest magnitude of that derivative.
    """

    times: np.ndarray
    positions: np.ndarray
    spline: BSpline = field(repr=False)
    fit_error: np.ndarray = field(repr=False)

    def __post_init__(self) -> None:
        self._split(np.asarray(self.positions, dtype=float))


def scale_derivatives(derivs: np.ndarray, lam: float) -> np.ndarray:
    """Derivatives of the uniformly scaled trajectory q̃(τ) = q(λτ): q̃⁽ʰ⁾ = λʰ q⁽ʰ⁾."""
    powers = lam ** np.arange(derivs.shape[0])
    return derivs * powers.reshape((-1,) + (1,) * (derivs.ndim - 1))
