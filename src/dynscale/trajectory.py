"""Joint-space trajectories q(t) with time derivatives up to order 4.

Every trajectory is a frozen dataclass with a ``duration`` T, a ``dof`` and a method
``derivatives(t)`` returning an array of shape (5, samples, dof): q, q̇, q̈, q⁽³⁾, q⁽⁴⁾.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

if TYPE_CHECKING:  # scipy.interpolate loads with the first spline (0.3 s of start-up)
    from scipy.interpolate import BSpline

from ._checks import as_float_array, finite_array, positive_scalar
from .errors import InputError

__all__ = [
    "ConstantVelocity",
    "GivenSamples",
    "PathBreak",
    "PathChain",
    "PathRestToRest",
    "PathSpline",
    "RestToRest",
    "SampledPieces",
    "SampledTrajectory",
    "SplineTrajectory",
    "Trajectory",
    "chain_rule",
    "check_duration",
    "derivative_deviation",
    "fit_path",
    "fit_samples",
    "given_samples",
    "path_stops",
    "rate_deviation",
    "rest_to_rest_profile",
]

ORDER = 4  # highest derivative the elastic inverse dynamics needs

#: The durations accepted, s. The derivatives scale like T⁻ʰ (h ≤ 4) and the ends of Λ like
#: T, so the λ-polynomials' terms take T⁴ and T⁻⁴ (times the robot's parameters and
#: limits, and squared where roots are found): beyond about 1e±76 s these leave the range of
#: a double (T⁻⁴ underflows to 0 at 1e100 s: the rigid answer, marked certified; λ⁴ overflows
#: at 1e80 s: Λ = (0, ∞)). A microsecond to 30 years keeps T⁴ and T⁻⁴ within 1e±36, far from
#: the range's 1e±308, and is beyond any robot's motion either way.
DURATIONS = (1e-6, 1e9)


@runtime_checkable
class Trajectory(Protocol):
    """What dynscale needs of a trajectory."""

    @property
    def duration(self) -> float: ...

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


def check_duration(value: object, name: str = "duration") -> float:
    """A duration T in seconds, within :data:`DURATIONS`.

    Examples
    --------
    >>> check_duration(2.5)
    2.5
    >>> check_duration(1e100)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    dynscale.errors.InputError: duration: expected a duration in [1e-06, 1e+09] s (...), got 1e+100
    """
    duration = positive_scalar(name, value)
    low, high = DURATIONS
    if not low <= duration <= high:
        raise InputError(
            f"{name}: expected a duration in [{low:g}, {high:g}] s (which keeps its derivatives, "
            f"like T⁻⁴, and the λ-polynomials well within floating point), got {duration:g}",
            field=name,
        )
    return duration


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
        object.__setattr__(self, "duration", check_duration(self.duration))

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
        T, seconds, within :data:`DURATIONS` (1e-6 to 1e9 s).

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
            from scipy.interpolate import BSpline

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
        from scipy.interpolate import BSpline, make_interp_spline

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

    Build one with :func:`fit_samples`, which checks the samples and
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


@dataclass(frozen=True, eq=False)
class _Samples:
    """Shared by the sampled trajectories: ``times`` from 0 and ``positions`` (m, dof)."""

    times: np.ndarray
    positions: np.ndarray

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    @property
    def dof(self) -> int:
        return int(self.positions.shape[1])


@dataclass(frozen=True, eq=False)
class GivenSamples(_Samples):
    """Samples that give q and its first r time derivatives (r = 2: q̇, q̈; r = 4: up to
    q⁽⁴⁾), interpolated between each two samples from the data alone.

    Between two samples, q, q̇ and q̈ are those of the polynomial of degree 2r + 1 that
    matches q ... q⁽ʳ⁾ at both; q⁽ᵏ⁾ for k > 2 is the second derivative of the one of degree
    2 (r − k) + 5 that matches q⁽ᵏ⁻²⁾ ... q⁽ʳ⁾. Each derivative is thus the data at every
    sample (no fit replaces it), and differentiates no data more than twice: the rounding of
    q (1e-16 rad) differentiated four times over a 1 ms step would be 1e-4 rad/s⁴ and more
    in q⁽⁴⁾. r = 2 serves the rigid model, r = 4 the elastic one (its q⁽⁴⁾ may step at a
    sample, as the motor torque may). Build one with :func:`given_samples`.

    Attributes
    ----------
    times : ndarray, shape (m,)
        Sample times from 0, s, strictly increasing.
    positions : ndarray, shape (m, dof)
    rates : tuple of r ndarrays, shape (m, dof)
        q̇, q̈, ... at the times.
    sample_times : ndarray
        The same times: :func:`dynscale.scale_certified` includes up to 5,000 of them in its
        grids, so the limits hold at every sample at the printed λ (beyond, within its rtol).
    """

    rates: tuple[np.ndarray, ...]
    _coef: tuple[np.ndarray, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        values = (self.positions, *self.rates)
        coef = tuple(_hermite(self.times, values[k:]) for k in range(len(values)))
        object.__setattr__(self, "_coef", coef)

    @property
    def sample_times(self) -> np.ndarray:
        return self.times

    def derivatives(self, t: object) -> np.ndarray:
        t = check_times(t, self.duration)
        x = self.times
        i = np.clip(np.searchsorted(x, t, side="right") - 1, 0, x.size - 2)
        h = (x[i + 1] - x[i])[:, None]
        s = (t - x[i])[:, None] / h  # from 0 to 1 across the step
        out = np.zeros((ORDER + 1, t.size, self.dof))
        for k in range(ORDER + 1):
            base = min(max(0, k - 2), len(self._coef) - 1)  # differentiated at most twice
            out[k] = _horner(self._coef[base][:, i], s, k - base) / h ** (k - base)
        return out


def _horner(coef: np.ndarray, s: np.ndarray, k: int) -> np.ndarray:
    """The k-th derivative in s of sum_p coef[p] s^p (coef (degree + 1, S, dof))."""
    acc = np.zeros_like(coef[0])
    for p in range(coef.shape[0] - 1, k - 1, -1):
        acc = acc * s + _falling(p, k) * coef[p]
    return acc


def _falling(p: int, k: int) -> float:
    """p (p − 1) ... (p − k + 1): the factor of s^(p−k) in the k-th derivative of s^p."""
    return float(np.prod(np.arange(p - k + 1, p + 1))) if k <= p else 0.0


def _hermite(x: np.ndarray, values: tuple[np.ndarray, ...]) -> np.ndarray:
    """Coefficients (2r + 2, m − 1, dof) in s = (t − x_i) / h_i of the polynomials of degree
    2r + 1 that match q and its r derivatives ``values`` at both ends of each step."""
    r = len(values) - 1
    h = np.diff(x)[:, None]
    # in s, the k-th derivative is h^k times the one in t
    start = np.stack([v[:-1] * h**k for k, v in enumerate(values)])
    end = np.stack([v[1:] * h**k for k, v in enumerate(values)])
    low = start / np.array([_falling(k, k) for k in range(r + 1)])[:, None, None]
    ps = range(r + 1, 2 * r + 2)
    # at s = 1: sum_p falling(p, k) c_p = end_k, the low coefficients known
    rest = end - np.einsum("kp,p...->k...", _table(range(r + 1), r), low)
    high = np.linalg.solve(_table(ps, r), rest.reshape(r + 1, -1)).reshape(rest.shape)
    return np.concatenate([low, high])


def _table(ps: range, r: int) -> np.ndarray:
    """(r + 1, len(ps)): falling(p, k) for k = 0..r (rows) and the powers p (columns)."""
    return np.array([[_falling(p, k) for p in ps] for k in range(r + 1)])


#: Largest deviation of a fit's q̇ and q̈ from the ones a file gives, relative to their peak.
DERIVATIVE_TOLERANCE = 1e-3


def given_samples(
    times: object,
    positions: object,
    *rates: object,
    name: str = "samples",
) -> GivenSamples:
    """The trajectory of samples that give q, q̇, q̈ (and q⁽³⁾, q⁽⁴⁾): see
    :class:`GivenSamples`.

    Raises
    ------
    InputError
        As :func:`fit_samples` for the times and positions, for other than 2 or 4 ``rates``,
        and for rates not shaped like the positions or not finite.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 1.0, 12)[:, None]
    >>> traj = given_samples(t[:, 0], t**3, 3 * t**2, 6 * t)
    >>> [round(float(x), 12) for x in traj.derivatives([0.5])[:4, 0, 0]]
    [0.125, 0.75, 3.0, 6.0]
    """
    t, q = _check_samples(times, positions, name)
    if len(rates) not in (2, 4):
        raise InputError(
            f"rates: expected 2 or 4 derivatives (q̇, q̈[, q⁽³⁾, q⁽⁴⁾]), got {len(rates)}"
        )
    given = tuple(finite_array(name, d, q.shape) for d in rates)
    dev, where = rate_deviation(t, (q, *given))
    if dev.size and dev.max() > RATE_TOLERANCE:
        k = int(np.argmax(dev))
        joint, at = where[k]
        names = ("positions", "velocities", "accelerations", "jerks")
        raise InputError(
            f"{name}: expected {names[k + 1]} that integrate to the steps of the {names[k]} "
            f"between samples (a least-squares factor within {RATE_TOLERANCE:g} of 1), got "
            f"them off by {dev[k]:.3g} for joint {joint + 1} (most near t = "
            f"{t[at] - t[0]:.6g} s): another unit, or another trajectory's data"
        )
    return GivenSamples(t - t[0], q, given)


#: How far the given rates may be from the steps of the derivative below them
#: (:func:`rate_deviation`): for rates in another unit (deg/s beside rad: 56; per ms: 999),
#: left at 0 (1) or of other data. Fitted over every sample, the factor is not moved by what
#: misses the rule locally: steps of q̈ between the samples of planner output (5 ms ramps at
#: 1 kHz missed the rule by 1.7e-2 of the largest step), a jerk-limited S-curve's steps of
#: q⁽³⁾ (0.4), positions rounded to 6 decimals (5e-3), coarse grids.
RATE_TOLERANCE = 0.05


def rate_deviation(times: np.ndarray, values: tuple[np.ndarray, ...]) -> tuple:
    """How far each given derivative's steps between samples are from what the next ones
    integrate to, as one factor per joint.

    The rule for f = q⁽ᵏ⁺¹⁾ is Euler-Maclaurin's, h (f₀ + f₁)/2 − h² (f₁′ − f₀′)/12
    [+ h⁴ (f₁‴ − f₀‴)/720 where f‴ is given]; the factor c fits the steps of q⁽ᵏ⁾ to it in
    least squares over all samples. A joint's deviation is max(c, 1/c) − 1 (1 − c for
    c ≤ 0), or 1 − the correlation of steps and rule if larger (1 where the rates are 0 and
    the joint moves, 0 where neither moves). Corners of the next derivative between
    samples (planner output), rounded positions and coarse grids miss the rule locally and
    leave c near 1; rates in another unit or of other data do not.

    Parameters
    ----------
    times : ndarray, shape (m,)
        Strictly increasing, s.
    values : tuple of ndarray, shape (m, dof)
        q, q̇, q̈ and optionally q⁽³⁾, q⁽⁴⁾ at the times.

    Returns
    -------
    dev : ndarray, shape (len(values) - 2,)
        The largest deviation over the joints, per k; invariant under a change of time unit.
    where : list of (int, int)
        The joint of each and the sample where its steps miss the rule most.

    Examples
    --------
    >>> t = np.linspace(0.0, 1.0, 11)[:, None]
    >>> dev, _ = rate_deviation(t[:, 0], (t**4, 4 * t**3, 12 * t**2))
    >>> bool(dev[0] < 1e-12)
    True
    >>> fast = (t**4, 57.3 * 4 * t**3, 57.3 * 12 * t**2)  # rates in deg/s, positions in rad
    >>> round(float(rate_deviation(t[:, 0], fast)[0][0]), 6)
    56.3
    """
    h = np.diff(times)[:, None]
    dev, where = [], []
    for k in range(len(values) - 2):
        d, f, g = values[k], values[k + 1], values[k + 2]
        step = np.diff(d, axis=0)
        rule = 0.5 * h * (f[1:] + f[:-1]) - h**2 / 12.0 * (g[1:] - g[:-1])
        if k + 4 < len(values):
            rule += h**4 / 720.0 * (values[k + 4][1:] - values[k + 4][:-1])
        # one scale per joint for both: the factor and the correlation are unchanged, and
        # their sums of squares neither underflow (a move of 1e-150 rad) nor overflow
        scale = np.maximum(np.abs(step).max(0), np.abs(rule).max(0))
        scale = np.where(scale > 0, scale, 1.0)
        step, rule = step / scale, rule / scale
        sxy, sxx, syy = (step * rule).sum(0), (rule * rule).sum(0), (step * step).sum(0)
        moves = (sxx > 0) | (syy > 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            factor = np.where(sxx > 0, sxy / np.where(sxx > 0, sxx, 1.0), 0.0)
            corr = np.where(sxx * syy > 0, sxy / np.sqrt(sxx * syy), 0.0)
            # a factor c and 1 / c are as far off (steps 57 times the rule, or 1/57)
            off = np.where(factor > 0, np.maximum(factor, 1.0 / factor) - 1.0, 1.0 - factor)
        joint = np.where(moves, np.maximum(off, 1.0 - corr), 0.0)
        # the first joint of those off alike (to round-off: rates of one wrong unit)
        j = int(np.flatnonzero(joint >= joint.max() * (1.0 - 1e-9))[0])
        dev.append(float(joint[j]))
        where.append((j, int(np.argmax(np.abs(step[:, j] - rule[:, j])))))
    return np.array(dev), where


def derivative_deviation(traj: Trajectory, times: np.ndarray, given: np.ndarray) -> np.ndarray:
    """How far the trajectory's q̇ and q̈ at the sample ``times`` are from the ``given`` ones
    (2, m, dof): the largest difference over the largest given magnitude, one per order."""
    fitted = traj.derivatives(times)[1:3]
    peak = np.abs(given).max(axis=(1, 2))
    diff = np.abs(fitted - given).max(axis=(1, 2))
    return np.where(peak > 0, diff / np.where(peak > 0, peak, 1.0), diff)


def scale_derivatives(derivs: np.ndarray, lam: float) -> np.ndarray:
    """Derivatives of the uniformly scaled trajectory q̃(τ) = q(λτ): q̃⁽ʰ⁾ = λʰ q⁽ʰ⁾."""
    powers = lam ** np.arange(derivs.shape[0])
    return derivs * powers.reshape((-1,) + (1,) * (derivs.ndim - 1))


# -- sampled positions ---------------------------------------------------------------------

#: Largest estimated relative error of q⁽⁴⁾ accepted from a fit of sampled positions.
FIT_TOLERANCE = 0.1


def _refuse(name: str, expected: str, got: str) -> InputError:
    return InputError(f"{name}: expected {expected}, got {got}")


_DEGREE = 5
_MAX_KNOTS = 400


def _fit(t: np.ndarray, q: np.ndarray, stride: int) -> BSpline:
    """Interpolating quintic spline (stride 1) or least-squares one with a knot every stride."""
    from scipy.interpolate import make_interp_spline, make_lsq_spline

    if stride == 1:
        return make_interp_spline(t, q, k=_DEGREE)
    inner = t[stride:-1:stride]
    if inner.size and t[-1] - inner[-1] < 0.5 * (t[stride] - t[0]):
        inner = inner[:-1]
    knots = np.r_[[t[0]] * (_DEGREE + 1), inner, [t[-1]] * (_DEGREE + 1)]
    return make_lsq_spline(t, q, knots, k=_DEGREE)


def _check_samples(times: object, positions: object, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Times (m,) and positions (m, dof): enough, finite, strictly increasing times."""
    t = np.asarray(times, dtype=float)
    q = np.asarray(positions, dtype=float)
    if q.ndim == 1:
        q = q[:, None]
    if t.ndim != 1 or q.ndim != 2 or q.shape[0] != t.size:
        raise _refuse(
            name,
            "a time column and one column per joint",
            f"times of shape {t.shape} and positions of shape {q.shape}",
        )
    need = 2 * (_DEGREE + 1)
    if t.size < need:
        raise _refuse(
            name, f"at least {need} samples for a C⁴ (quintic) spline fit", f"{t.size} samples"
        )
    if not (np.isfinite(t).all() and np.isfinite(q).all()):
        row = int(np.argmax(~(np.isfinite(t) & np.isfinite(q).all(axis=1))))
        raise _refuse(name, "finite times and positions", f"a non-finite value in sample {row + 1}")
    steps = np.diff(t)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0))
        raise _refuse(
            name,
            "strictly increasing times",
            f"t = {t[i]:g} s then {t[i + 1]:g} s at samples {i + 1} and {i + 2}",
        )
    return t, q


_ORDINAL = {2: "2nd", 3: "3rd", 4: "4th"}
_SUPER = {2: "²", 3: "³", 4: "⁴"}


def fit_samples(
    times: object,
    positions: object,
    *,
    tolerance: float = FIT_TOLERANCE,
    name: str = "samples",
    order: int = ORDER,
) -> SampledTrajectory | SampledPieces:
    """Fit a C⁴ quintic spline to sampled positions, refusing samples that cannot give q⁽⁴⁾.

    Up to 400 samples are interpolated; more are fitted by least squares with a knot every
    few samples. The fit is compared with one at half the resolution (every other sample, or
    every other knot): where the fourth derivatives differ by more than ``tolerance`` of their
    largest magnitude, the samples are too coarse, too noisy or not smooth enough (e.g. a
    trapezoidal velocity profile, whose q⁽³⁾ jumps) and are refused, unless they are C³ (q⁽³⁾
    within the tolerance) with steps in q⁽⁴⁾ between some samples: then each piece between
    the steps is fitted on its own (:class:`SampledPieces`), where each resolves q⁽⁴⁾.

    Parameters
    ----------
    times : array_like, shape (m,)
        Strictly increasing sample times, s.
    positions : array_like, shape (m, dof)
        Joint positions at the times, rad (m for prismatic joints).
    tolerance : float
        Largest accepted estimated relative error of q⁽ᵒʳᵈᵉʳ⁾.
    name : str
        Name used in error messages.
    order : {4, 3, 2}
        Highest derivative the samples must resolve: 4 for the elastic model, 2 for the
        rigid one (3 with a jerk limit). Samples refused for jumps in acceleration or jerk
        (a time-optimal planner's output) can be timed anew with :func:`fit_path`.

    Returns
    -------
    SampledTrajectory or SampledPieces

    Raises
    ------
    InputError
        For fewer than 12 samples, times that do not increase, non-finite values, or samples
        that do not resolve the fourth derivative (in pieces of at least 12 samples).

    Examples
    --------
    >>> import numpy as np
    >>> from dynscale import RestToRest
    >>> t = np.linspace(0.0, 2.0, 201)
    >>> q = RestToRest([0.0, -0.5], [1.2, 0.7], 2.0).derivatives(t)[0]
    >>> traj = fit_samples(t, q)
    >>> traj.dof, traj.duration, bool(traj.fit_error[4] < 0.1)
    (2, 2.0, True)
    """
    if order not in _ORDINAL:
        raise InputError(f"order: expected 2, 3 or 4, got {order!r}")
    t, q = _check_samples(times, positions, name)
    m = t.size
    t = t - t[0]
    traj, worst = _checked_fit(t, q)
    err = traj.fit_error
    if err[order] <= tolerance:
        return traj
    if order == ORDER and err[ORDER - 1] <= tolerance:  # C³: q⁽⁴⁾ may step between pieces
        pieces = _pieces(t, q, tolerance, _MAX_DEPTH)
        if pieces is not None and len(pieces) > 1:
            return SampledPieces(t, q, tuple(pieces))
    joint, at = worst[order]
    jumps = _jumps(t, q)
    why = "the samples are too coarse, noisy or not smooth (C⁴)"
    if jumps:
        why += (
            f"; {jumps}: this looks like a time-optimal planner's output, whose timing an "
            "elastic joint cannot follow"
        )
    raise InputError(
        f"{name}: expected samples that resolve the {_ORDINAL[order]} derivative, got a fit "
        f"whose q⁽{_SUPER[order]}⁾ changes by {100 * err[order]:.3g} % of its peak (joint "
        f"{joint + 1} near t = {at:.4g} s) between all {m} samples and half of them (at "
        f"most {100 * tolerance:g} % accepted): {why}; give the samples as a path "
        '(type = "path" in a job file, fit_path in Python) to time them anew, or finer '
        "samples of a smooth motion"
    )


def _checked_fit(t: np.ndarray, q: np.ndarray) -> tuple[SampledTrajectory, list]:
    """The fit of samples (times from 0) with its estimated error per derivative, and where
    (joint, time) each is largest: the fit against one at half the resolution.

    Both fit the motion q − q₀, not q: a joint at rest at 0.1 rad had round-off
    derivatives that were their own peak (a constant path refused, "q⁽⁴⁾ changes by 101 %"),
    and a small move was judged by where the joint sits."""
    m = t.size
    stride = max(1, int(np.ceil(m / _MAX_KNOTS)))
    origin = q[0].copy()
    motion = q - origin  # exactly 0 for a joint at rest
    if stride == 1:
        fine = _fit(t, motion, 1)
        idx = np.arange(0, m, 2)
        if idx[-1] != m - 1:
            idx = np.append(idx, m - 1)
        coarse = _fit(t[idx], motion[idx], 1)
    else:
        fine, coarse = _fit(t, motion, stride), _fit(t, motion, 2 * stride)
    x = np.linspace(0.0, t[-1], max(2001, 4 * min(m, 5000)))
    err = np.empty(5)
    worst = []
    for d in range(5):
        a, b = fine(x, nu=d), coarse(x, nu=d)
        scale_d = float(np.max(np.abs(a)))
        diff = np.abs(a - b)
        err[d] = float(diff.max()) / scale_d if scale_d > 0 else 0.0
        j = int(np.argmax(diff.max(axis=0)))
        worst.append((j, float(x[int(np.argmax(diff[:, j]))])))
    from scipy.interpolate import BSpline

    spline = BSpline(fine.t, fine.c + origin, fine.k, extrapolate=fine.extrapolate)
    return SampledTrajectory(t, q, spline, err), worst


_MAX_DEPTH = 4  # halvings of the samples into pieces: at most 16 pieces
_PIECE = 2 * (_DEGREE + 1)  # fewest samples of a piece, as of a fit


def _pieces(
    t: np.ndarray, q: np.ndarray, tolerance: float, depth: int
) -> list[SampledTrajectory] | None:
    """Fits of the samples in pieces, each resolving q⁽⁴⁾ within ``tolerance``, cut where
    the fit of the whole misses q⁽⁴⁾ most (a step of q⁽⁴⁾ between two samples: the sample
    before or after it ends the left piece); None if no such pieces are found."""
    traj, worst = _checked_fit(t - t[0], q)
    if traj.fit_error[ORDER] <= tolerance:
        return [traj]
    if depth == 0 or t.size < 2 * _PIECE:
        return None
    k = _step_near(q, int(np.argmin(np.abs(t - t[0] - worst[ORDER][1]))))
    for cut in (k, k - 1, k + 1):  # the left piece ends at sample cut
        if cut + 1 < _PIECE or t.size - cut - 1 < _PIECE:
            continue
        left = _pieces(t[: cut + 1], q[: cut + 1], tolerance, depth - 1)
        right = _pieces(t[cut + 1 :], q[cut + 1 :], tolerance, depth - 1) if left else None
        if left and right:
            return left + right
    return None


def _step_near(q: np.ndarray, k: int, reach: int = 12) -> int:
    """The sample that ends the left piece at a step of q⁽⁴⁾ near sample ``k``: where the
    fifth differences of the positions peak (the fit's worst place lies a few samples off;
    a difference over samples i ... i + 5 peaks with the step between i + 2 and i + 3)."""
    lo = max(0, k - reach)
    d5 = np.abs(np.diff(q[lo : k + reach + 6], 5, axis=0))
    if d5.shape[0] == 0:
        return k
    peak = d5.max(axis=0)
    score = (d5 / np.where(peak > 0, peak, 1.0)).sum(axis=1)
    return lo + int(np.argmax(score)) + 2


@dataclass(frozen=True, eq=False)
class SampledPieces(_Samples):
    """Sampled positions that are C³ with steps in q⁽⁴⁾ between some samples: a quintic
    spline fitted to each piece between the steps (:func:`fit_samples` finds them), each
    piece exact on its own samples; between the last sample of a piece and the first of the
    next, the step is put at the midpoint (the motor torque steps there, as it may).

    Attributes
    ----------
    times : ndarray, shape (m,)
        Sample times from 0, s.
    positions : ndarray, shape (m, dof)
    pieces : tuple of SampledTrajectory
        The fits, each over its own samples (its times from 0).
    fit_error : ndarray, shape (5,)
        The largest estimated relative error of each derivative over the pieces.
    """

    pieces: tuple[SampledTrajectory, ...]
    fit_error: np.ndarray = field(init=False, repr=False)
    _starts: np.ndarray = field(init=False, repr=False)
    _cuts: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        counts = np.cumsum([p.times.size for p in self.pieces])
        starts = self.times[np.r_[0, counts[:-1]]]
        cuts = 0.5 * (self.times[counts[:-1] - 1] + self.times[counts[:-1]])
        object.__setattr__(self, "_starts", starts)
        object.__setattr__(self, "_cuts", cuts)
        errors = np.max([p.fit_error for p in self.pieces], axis=0)
        object.__setattr__(self, "fit_error", errors)

    @property
    def steps(self) -> np.ndarray:
        """Times where q⁽⁴⁾ steps (between the pieces), s."""
        return self._cuts

    def derivatives(self, t: object) -> np.ndarray:
        t = check_times(t, self.duration)
        which = np.searchsorted(self._cuts, t, side="right")
        out = np.empty((ORDER + 1, t.size, self.dof))
        for i, piece in enumerate(self.pieces):
            here = which == i
            if here.any():  # half a step beyond its last sample: the spline extrapolates
                x = t[here] - self._starts[i]
                out[:, here] = [piece.spline(x, nu=k) for k in range(ORDER + 1)]
        return out


def _jumps(t: np.ndarray, q: np.ndarray) -> str:
    """Where the samples' acceleration (else jerk) jumps, in words; "" when it does not."""
    if t.size < 8:
        return ""
    v = np.diff(q, axis=0) / np.diff(t)[:, None]
    tv = 0.5 * (t[1:] + t[:-1])
    a = np.diff(v, axis=0) / np.diff(tv)[:, None]
    ta = 0.5 * (tv[1:] + tv[:-1])
    jerk = np.diff(a, axis=0) / np.diff(ta)[:, None]
    tj = 0.5 * (ta[1:] + ta[:-1])
    for what, d, td in (("acceleration", a, ta), ("jerk", jerk, tj)):
        peak = np.abs(d).max(axis=0)
        step = np.abs(np.diff(d, axis=0))
        big = (step > 0.25 * np.where(peak > 0, peak, np.inf)).any(axis=1)
        rows = np.flatnonzero(big)
        rows = rows[np.r_[True, np.diff(rows) > 2]] if rows.size else rows  # one per jump
        if 0 < rows.size <= max(3, d.shape[0] // 50):
            at = 0.5 * (td[rows] + td[rows + 1])
            shown = ", ".join(f"{x:.4g}" for x in at[:4]) + (", ..." if rows.size > 4 else "")
            return f"jumps in {what} at t = {shown} s"
    return ""


# -- sampled paths -------------------------------------------------------------------------

#: Default largest position deviation of a path fit from its samples, rad (m).
PATH_TOLERANCE = 1e-4


def chain_rule(path: np.ndarray, timing: np.ndarray) -> np.ndarray:
    """Time derivatives of q(s(t)) from path derivatives (5, S, n) and ṡ..s⁽⁴⁾ (4, S).

    Faà di Bruno: q̇ = q' ṡ, q̈ = q'' ṡ² + q' s̈, q⁽³⁾ = q''' ṡ³ + 3 q'' ṡ s̈ + q' s⁽³⁾,
    q⁽⁴⁾ = q'''' ṡ⁴ + 6 q''' ṡ² s̈ + q'' (3 s̈² + 4 ṡ s⁽³⁾) + q' s⁽⁴⁾.

    Examples
    --------
    >>> path = np.zeros((5, 1, 1)); path[1] = 2.0
    >>> chain_rule(path, np.array([[3.0], [0.5], [0.0], [0.0]]))[:3, 0, 0].tolist()
    [0.0, 6.0, 1.0]
    """
    p = np.asarray(path, dtype=float)
    d1, d2, d3, d4 = (np.asarray(x, dtype=float)[:, None] for x in timing)
    out = np.empty_like(p)
    out[0] = p[0]
    out[1] = p[1] * d1
    out[2] = p[2] * d1**2 + p[1] * d2
    out[3] = p[3] * d1**3 + 3.0 * p[2] * d1 * d2 + p[1] * d3
    out[4] = (
        p[4] * d1**4 + 6.0 * p[3] * d1**2 * d2 + p[2] * (3.0 * d2**2 + 4.0 * d1 * d3) + p[1] * d4
    )
    return out


@dataclass(frozen=True, eq=False)
class PathSpline(_Spline):
    """A geometric path q(s), s ∈ [0, 1] the normalized arc length, fitted to sampled positions.

    A :class:`Trajectory` of duration 1 in the path parameter (so it is its own path for the
    timing optimizer). Build one with :func:`fit_path`.

    Attributes
    ----------
    times : ndarray, shape (m,)
        Normalized arc length of the samples used, from 0 to 1.
    positions : ndarray, shape (m, dof)
        The samples, rad (m for prismatic joints).
    spline : scipy.interpolate.BSpline
        Degree 5 (C⁴) least-squares fit over [0, 1].
    deviation : float
        Largest deviation over the joints from the samples, |q(sᵢ) − qᵢ|, and from their
        polyline between them beyond the bow a smooth curve has, rad.
    length : float
        Arc length of the sampled path in joint space, rad.
    tolerance : float
        The fit's tolerance, rad.
    blend : float or None
        The deviation allowed around each break, rad; None when breaks are refused.
    order : int
        Highest derivative the path was fitted for (4: elastic, 2: rigid).
    breaks : tuple of PathBreak
        The breaks that were blended.
    roughness : float
        Length of the polyline through all samples over the arc length used (1 for
        smooth samples; noise makes it larger, and is then kept out of the arc length).
    checked : int
        Highest derivative of the geometry checked for jumps (``order`` − 1 when the
        samples are many and smooth enough to tell; less, down to 0, when they are not).
    """

    times: np.ndarray
    positions: np.ndarray
    spline: BSpline = field(repr=False)
    deviation: float
    length: float
    tolerance: float = PATH_TOLERANCE
    blend: float | None = None
    order: int = ORDER
    breaks: tuple[PathBreak, ...] = ()
    roughness: float = 1.0
    checked: int = ORDER - 1

    def __post_init__(self) -> None:
        self._split(np.asarray(self.positions, dtype=float))


@dataclass(frozen=True, eq=False)
class PathRestToRest:
    """A path run rest to rest by the paper's degree-9 law: q(t) = path(s(t/T)).

    Parameters
    ----------
    path : PathSpline or Trajectory
        The path, read over s ∈ [0, 1] as q(s) = path(s · path.duration).
    duration : float
        T, seconds, within :data:`DURATIONS` (1e-6 to 1e9 s).
    """

    path: Trajectory
    duration: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "duration", check_duration(self.duration))

    @property
    def dof(self) -> int:
        return self.path.dof

    def derivatives(self, t: object) -> np.ndarray:
        t = check_times(t, self.duration)
        law = rest_to_rest_profile(t / self.duration)
        law *= (self.duration ** -np.arange(ORDER + 1.0))[:, None]
        d0 = float(self.path.duration)
        s = np.clip(law[0], 0.0, 1.0)
        geo = np.asarray(self.path.derivatives(s * d0), dtype=float)
        geo = geo * (d0 ** np.arange(ORDER + 1.0))[:, None, None]
        return chain_rule(geo, law[1:])


# -- fitting a path ------------------------------------------------------------------------

#: Change of a path's derivatives 1 to order − 1 between resolutions that marks a break
#: (relative to their largest magnitude): above the 10 % of sampled positions, as a path's
#: samples are often uneven in arc length, and a milder break moves λ by less than 1 %.
BREAK_TOLERANCE = 0.25

_PER_INTERVAL = 4  # fewest samples in a knot interval: the least-squares fit stays determined
_BETWEEN = 8  # points checked between two neighbouring samples


@dataclass(frozen=True)
class PathBreak:
    """A place where a sampled path's geometry is not smooth enough (a corner, a reversal,
    a jump in curvature or in its rate of change).

    Attributes
    ----------
    s : float
        Normalized arc length of the break, in [0, 1].
    sample : int
        The sample nearest to it, counted from 1 in the positions given.
    joint : int
        The joint whose derivative changes most there, counted from 0.
    change : float
        Change of the path's derivative q⁽ᵒʳᵈᵉʳ⁻¹⁾(s) between fits at two resolutions,
        relative to that derivative's largest magnitude.
    time : float or None
        Time of that sample, s, when the samples' times were given.
    """

    s: float
    sample: int
    joint: int
    change: float
    time: float | None = None

    def where(self) -> str:
        """The place in words: ``sample 245 (t = 0.49 s, s = 0.41)``."""
        at = f"t = {self.time:.4g} s, " if self.time is not None else ""
        return f"sample {self.sample} ({at}s = {self.s:.3g})"


@dataclass(frozen=True, eq=False)
class _Fit:
    """A least-squares fit and how far it is from the samples (``ok``: within the allowance)."""

    spline: BSpline | None
    knots: np.ndarray  # inner knots
    deviation: float  # largest over the samples and between them
    at: float  # s of the largest deviation beyond the allowance
    ok: bool


def _moving(q: np.ndarray, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Rows of the samples that move (a repeated sample, anywhere, is dropped) and their points."""
    step = np.linalg.norm(np.diff(q, axis=0), axis=1)
    total = float(step.sum())
    if not total > 0:
        raise _refuse(name, "samples of a path that moves", "all samples at the same position")
    rows = np.r_[0, 1 + np.flatnonzero(step > 1e-12 * total)]
    return rows, q[rows]


def _polyline(q: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, float]:
    """Cumulative chord length at the vertices ``rows`` of the samples, and the total."""
    cum = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(q[rows], axis=0), axis=1))]
    return cum, float(cum[-1])


def _arc_length(q: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Normalized arc length of each sample, robust to noise.

    The chord length of all samples grows with their noise (a 1e-5 rad noise on 1e-5 rad
    steps doubles it, and the path's speed then follows the noise). The arc length is taken
    instead along a polyline through samples about 1/200 of the path apart (more when noise
    lengthens the chords), which noise hardly lengthens, and each sample is placed at its
    projection on that polyline. Samples sparser than that are all its vertices: their
    chord length.

    Returns
    -------
    s : ndarray
        Normalized arc length, sorted, from 0.0 to 1.0 exactly.
    order : ndarray
        The samples' indices in the order of s.
    length : float
        Length of the decimated polyline, rad.
    roughness : float
        Length of the polyline through all samples over that of the decimated one (1 for
        smooth samples, larger when noise lengthens the chords).
    """
    m = q.shape[0]
    raw_cum, raw = _polyline(q, np.arange(m))
    gap = raw / 200.0
    for _ in range(3):  # the raw chord overstates distances by the roughness: widen the gap
        marks = np.searchsorted(raw_cum, np.arange(0.0, raw, gap))
        vertices = np.unique(np.r_[marks, m - 1])
        cum, length = _polyline(q, vertices)
        if raw / length < 1.01 or gap * raw / length > length / 200.0:
            break
        gap *= raw / length
    vertices, _ = _turns(q, raw_cum, vertices)
    cum, length = _polyline(q, vertices)
    seg = np.clip(np.searchsorted(vertices, np.arange(m), side="right") - 1, 0, vertices.size - 2)
    a, b = q[vertices[seg]], q[vertices[seg + 1]]
    d = b - a
    dd = np.einsum("ij,ij->i", d, d)
    frac = np.clip(np.einsum("ij,ij->i", q - a, d) / dd, 0.0, 1.0)
    s = (cum[seg] + frac * np.sqrt(dd)) / length
    s[vertices] = cum / length  # the vertices exactly, the last at 1.0 (x / x)
    order = np.argsort(s, kind="stable")
    return s[order], order, length, raw / length


def _turns(
    q: np.ndarray, raw_cum: np.ndarray, vertices: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The vertices with, where the samples turn back between two of them (a reversal),
    the sample farthest from the first (else the way out and the way back share one
    chord); and those turning samples. A turn within noise (its excursion below a quarter
    of the typical chord) is none."""
    chord = np.linalg.norm(np.diff(q[vertices], axis=0), axis=1)
    walked = np.diff(raw_cum[vertices])
    ratio = walked / np.maximum(chord, 1e-300)
    typical = float(np.median(chord))
    extra = []
    for k in np.flatnonzero(ratio > max(1.5, 2.0 * float(np.median(ratio)))):
        span = q[vertices[k] : vertices[k + 1] + 1]
        out = np.linalg.norm(span - span[0], axis=1)
        i = int(np.argmax(out))
        if min(out[i], float(np.linalg.norm(span[-1] - span[i]))) > 0.25 * typical:
            extra.append(int(vertices[k]) + i)
    turns = np.array(extra, dtype=int)
    return np.unique(np.r_[vertices, turns]), turns


def _counts(s: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Samples in each interval [edges[i], edges[i + 1]) (the last one closed)."""
    idx = np.searchsorted(s, edges, side="left")
    idx[-1] = s.size
    return np.diff(idx)


def _thin(s: np.ndarray, inner: np.ndarray) -> np.ndarray:
    """The inner knots kept so that every knot interval holds enough samples."""
    kept: list[float] = []
    last = 0.0
    for knot in inner:
        left, right = _counts(s, np.array([last, knot, 1.0]))
        if left >= _PER_INTERVAL and right >= _PER_INTERVAL:
            kept.append(float(knot))
            last = knot
    return np.array(kept)


def _lsq(s: np.ndarray, q: np.ndarray, inner: np.ndarray) -> BSpline | None:
    """Quintic least-squares fit over [0, 1] with the inner knots; None if it breaks down."""
    from scipy.interpolate import make_lsq_spline

    knots = np.r_[[0.0] * (_DEGREE + 1), inner, [1.0] * (_DEGREE + 1)]
    try:
        spline = make_lsq_spline(s, q, knots, k=_DEGREE)
    except (ValueError, np.linalg.LinAlgError):  # knots without samples (Schoenberg-Whitney)
        return None
    return spline if np.isfinite(spline.c).all() else None


def _between(s: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Points between neighbouring samples, the polyline there and the bow a smooth curve may
    have from it: (s, polyline, bow, interval), bow per joint.

    A smooth curve q(s) leaves the chord of an interval h by its sagitta h² |q''| / 8; four times
    that, with q'' the samples' second divided difference on either side, is allowed on
    top of the tolerance, so a fit may bow as the path does but not swing off it.
    """
    h = np.diff(s)
    inner = np.flatnonzero(h > 0)
    frac = np.arange(1, _BETWEEN + 1) / (_BETWEEN + 1)
    lo = inner.repeat(_BETWEEN)
    f = np.tile(frac, inner.size)
    x = s[lo] + f * h[lo]
    line = q[lo] + f[:, None] * (q[lo + 1] - q[lo])
    slope = np.zeros_like(q[1:])
    slope[inner] = (q[inner + 1] - q[inner]) / h[inner, None]
    curve = np.zeros_like(q)
    span = (s[2:] - s[:-2])[:, None]
    curve[1:-1] = np.abs(
        np.divide(2 * (slope[1:] - slope[:-1]), span, out=curve[1:-1], where=span > 0)
    )
    bow = 0.5 * h[:, None] ** 2 * np.maximum(curve[:-1], curve[1:])
    return x, line, bow[lo], lo


def _deviation(
    spline: BSpline, s: np.ndarray, q: np.ndarray, allow: np.ndarray, grid: tuple
) -> tuple[float, np.ndarray, np.ndarray]:
    """Largest deviation at and between the samples, and the s where it exceeds the allowance."""
    x, line, bow, lo = grid
    at = np.abs(spline(s) - q).max(axis=1)
    off = np.clip(np.abs(spline(x) - line) - bow, 0.0, None).max(axis=1)
    room = np.minimum(allow[lo], allow[lo + 1])
    bad = np.r_[s[at > allow], x[off > room]]
    worst = np.r_[at / allow, off / room]
    peak = float(max(at.max(), off.max() if off.size else 0.0))
    return peak, bad, np.r_[s, x][np.argmax(worst)]


def _refine(
    s: np.ndarray, q: np.ndarray, allow: np.ndarray, inner: np.ndarray, grid: tuple
) -> _Fit:
    """Split the knot intervals where the fit leaves its allowance until it does nowhere."""
    best = _Fit(None, inner, np.inf, 0.0, False)
    for _ in range(64):
        spline = _lsq(s, q, inner)
        if spline is None:
            return best
        dev, bad, at = _deviation(spline, s, q, allow, grid)
        best = _Fit(spline, inner, dev, float(at), not bad.size)
        if not bad.size:
            return best
        edges = np.r_[0.0, inner, 1.0]
        hit = np.unique(np.clip(np.searchsorted(edges, bad, side="right") - 1, 0, inner.size))
        mids = _splits(s, edges, hit)
        if not mids.size:
            return best  # no interval can be split: as fine as the samples allow
        inner = np.sort(np.r_[inner, mids])
    return best


def _splits(s: np.ndarray, edges: np.ndarray, hit: np.ndarray) -> np.ndarray:
    """Midpoints of the knot intervals ``hit`` whose halves both keep enough samples."""
    lo = np.searchsorted(s, edges[hit], side="left")
    hi = np.searchsorted(s, edges[hit + 1], side="left")
    mids = 0.5 * (edges[hit] + edges[hit + 1])
    # where the middle has too few samples on one side, split between the middle samples
    k = np.clip((lo + hi) // 2, 1, s.size - 1)
    even = 0.5 * (s[k - 1] + s[k])
    at = np.searchsorted(s, mids, side="left")
    lean = np.minimum(at - lo, hi - at) < _PER_INTERVAL
    mids = np.where(lean & (even > edges[hit]) & (even < edges[hit + 1]), even, mids)
    at = np.searchsorted(s, mids, side="left")
    left = at - np.searchsorted(s, edges[hit], side="left")
    right = np.searchsorted(s, edges[hit + 1], side="left") - at
    right[hit == edges.size - 2] += np.count_nonzero(s == 1.0)  # the last interval is closed
    return mids[(left >= _PER_INTERVAL) & (right >= _PER_INTERVAL)]


#: Growth of the path's q⁽ᵒʳᵈᵉʳ⁾(s) peak when the fit's resolution doubles, at two
#: doublings, that marks a jump in q⁽ᵒʳᵈᵉʳ⁻¹⁾ (about 2 at a jump, 1.1 on smooth paths).
STEEPENING = 1.3
#: The same for q'' of few or noisy samples at 4, 8 and 16 knot intervals (about 1.6 at
#: a corner, up to 1.3 on smooth paths sampled unevenly).
SPARSE_STEEPENING = 1.45


def _breaks(
    fit: _Fit,
    s: np.ndarray,
    q: np.ndarray,
    rows: np.ndarray,
    order: int,
    times: np.ndarray | None,
    rough: bool,
) -> tuple[tuple[PathBreak, ...], int]:
    """The breaks of the path's derivatives 1 to order − 1, and the highest one judged.

    As for sampled positions (:func:`fit_samples`), fits at several resolutions are
    compared, here with 16, 32 and 64 knot intervals: a smooth path gives the same
    derivatives at each, a break (a corner, a jump in curvature or in its rate) ones
    that change by more than a quarter of their peak (:data:`BREAK_TOLERANCE`) at both
    doublings, or a q⁽ᵒʳᵈᵉʳ⁾ peak that grows by :data:`STEEPENING` at both. Samples too
    few for that (fewer than about 256) or noisy are judged at a quarter of the resolution
    and for corners only (a q'' peak that grows): their noise or their own bending would
    look like a mild break. The two coarse knot intervals at each end, where a
    least-squares fit's derivatives are least determined, are not judged.
    """
    if fit.spline is None:
        return (), 0
    fine = _thin(s, np.linspace(0.0, 1.0, 65)[1:-1])
    full = fine.size >= 63 and not rough
    if not full:
        fine = _thin(s, np.linspace(0.0, 1.0, 17)[1:-1])
    coarse, coarser = fine[1::2], fine[3::4]
    tried = [_lsq(s, q, k) for k in (coarser, coarse, fine)]
    fits = [f for f in tried if f is not None]
    if coarser.size + 1 < 4 or len(fits) < 3:
        return (), 0  # too few samples to tell a break from the path's own bending
    # full: jumps up to q⁽ᵒʳᵈᵉʳ⁻¹⁾; otherwise corners only (jumps in q'), seen in q''
    top, nu = (order - 1, order) if full else (1, 2)
    margin = 2.0 / (coarse.size + 1)
    x = np.linspace(margin, 1.0 - margin, max(4001, 16 * fine.size))
    width = int(np.ceil(x.size / (coarser.size + 1)))  # a coarsest knot interval
    from scipy.ndimage import maximum_filter1d

    def spread(v: np.ndarray) -> np.ndarray:  # a break moves by up to a knot interval
        return maximum_filter1d(v, size=2 * width + 1, axis=0)

    # What the samples' noise (or rounding) alone makes of each derivative at each fit's
    # resolution: a change or a growth below it is no break (a straight line rounded to
    # 1e-8 rad read as a jump in q⁽³⁾ at 64 intervals).
    noise = _noise(s, q, fits[2])
    res = [k.size + 1 for k in (coarser, coarse, fine)]
    near = [_changes(fits[i], fits[i + 1], x, top, noise, res[i + 1]) for i in range(2)]
    found = np.minimum(*(spread(c) for c in near)).max(axis=1) > BREAK_TOLERANCE
    length = float(np.linalg.norm(fits[2](x, nu=1), axis=1).max())  # |q'(s)|
    peaks = [spread(np.abs(f(x, nu=nu)).max(axis=1)) for f in fits]
    floor = max(1e-2 * max(float(p.max()) for p in peaks), 1e-2 * length)
    # a peak that grows is a break if it outgrows what the noise makes at the finer fit
    low = [max(floor, _noise_floor(noise, res[i + 1], nu, NOISE_GROWTH)) for i in range(2)]
    grow = [peaks[i + 1] / np.maximum(peaks[i], low[i]) for i in range(2)]
    found |= np.minimum(*grow) > (STEEPENING if full else SPARSE_STEEPENING)
    hot = np.flatnonzero(found)
    out = []
    for run in np.split(hot, np.flatnonzero(np.diff(hot) > width) + 1) if hot.size else []:
        wide = x[max(run[0] - width, 0) : run[-1] + width + 1]  # a knot interval each side
        x0 = _locate(wide, s, q, fits[2], top + 1)
        i = int(np.argmin(np.abs(s - x0)))
        j = int(np.argmin(np.abs(x - x0)))
        row = int(rows[i])
        at = None if times is None else float(times[row])
        worst = near[1][j]
        out.append(PathBreak(float(x0), row + 1, int(np.argmax(worst)), float(worst.max()), at))
    return tuple(out), top


def _locate(x: np.ndarray, s: np.ndarray, q: np.ndarray, fine: BSpline, order: int) -> float:
    """The s of a break found over ``x``: where the samples' own divided differences of
    order 1 to order − 1 step most against their usual steps there (a corner steps in the
    first, a jump in q⁽³⁾ in the third), else where the finest fit's q⁽ᵒʳᵈᵉʳ⁾ peaks."""
    lo = max(int(np.searchsorted(s, x[0])) - order, 0)
    hi = min(int(np.searchsorted(s, x[-1])) + order, s.size)
    keep = np.r_[True, np.diff(s[lo:hi]) > 0]
    xs, d = s[lo:hi][keep], q[lo:hi][keep]
    best, at = 10.0, float(x[np.argmax(np.abs(fine(x, nu=order)).max(axis=1))])
    for k in range(1, order):
        if xs.size < k + 3:
            break
        d = np.diff(d, axis=0) / (xs[k:] - xs[:-k])[:, None]
        steps = np.linalg.norm(np.diff(d, axis=0), axis=1)
        ratio = float(steps.max() / max(float(np.median(steps)), 1e-300))
        if ratio > best:  # a step 10 times the usual one, the clearest order wins
            i = int(np.argmax(steps))
            best, at = ratio, float(xs[i : i + k + 2].mean())
    return at


#: Noise of amplitude ε in the samples makes a least-squares quintic's ν-th derivative at
#: knot spacing 1/m up to about (3.1 m)^ν ε (measured on straight lines of 260-2,000
#: samples, noise or rounding of 1e-9 to 1e-7; the most at 4 samples per knot interval).
#: A change between two fits is judged against (NOISE_GAIN m)^ν ε: noise changes them by
#: less than a quarter of it (:data:`BREAK_TOLERANCE`).
NOISE_GAIN = 5.0
#: A peak's growth is judged against (NOISE_GROWTH m)^ν ε at the finer fit: noise alone
#: grows it to at most 0.65 of that, below :data:`STEEPENING` by 2×, while a jump in
#: q⁽³⁾ of 6 on a path of unit length still shows under noise of 1e-7 (not at 1e-6).
NOISE_GROWTH = 3.5


def _noise(s: np.ndarray, q: np.ndarray, fit: BSpline) -> float:
    """The samples' noise amplitude, rad: the median of the finest fit's residual (a
    corner's residual is local, so the median is the noise's), the worst joint's."""
    return float(np.median(np.abs(fit(s) - q), axis=0).max()) / 0.6745


def _noise_floor(noise: float, intervals: int, nu: int, gain: float = NOISE_GAIN) -> float:
    """A bound on the ν-th derivative that noise of amplitude ``noise`` alone makes at
    ``intervals`` knot intervals (see :data:`NOISE_GAIN`)."""
    return noise * (gain * intervals) ** nu


def _changes(
    one: BSpline, other: BSpline, x: np.ndarray, top: int, noise: float, intervals: int
) -> np.ndarray:
    """Relative change of derivatives 1 to ``top`` between two fits, (x, joint), the finer
    at ``intervals`` knot intervals; a derivative below what the noise makes of it at
    that resolution (:func:`_noise_floor`) is no geometry either."""
    rel = np.zeros((x.size, one.c.shape[1]))
    floor = 0.0  # |q'(s)| is about the length: a derivative below 1 % of it is no geometry
    for nu in range(1, top + 1):
        a, b = one(x, nu=nu), other(x, nu=nu)
        peak = max(float(np.abs(a).max()), float(np.abs(b).max()), floor)
        peak = max(peak, _noise_floor(noise, intervals, nu))
        floor = floor or 1e-2 * peak
        if peak > 0:
            rel = np.maximum(rel, np.abs(a - b) / peak)
    return rel


def _blend(
    s: np.ndarray,
    q: np.ndarray,
    breaks: tuple[PathBreak, ...],
    tol: float,
    blend: float,
    grid: tuple,
    start: np.ndarray,
) -> _Fit:
    """A fit within ``blend`` around each break and ``tol`` elsewhere.

    The knots a fit within ``blend`` everywhere has set the width of each break's window
    (two knot intervals each side): there the allowed deviation falls from ``blend`` at
    the break to ``tol`` at the window's edges, and the fit is refined until it is within
    that, so each break is rounded by a local C⁴ transition within the stated deviation.
    """
    coarse = _refine(s, q, np.full(s.size, blend), start, grid)
    if coarse.spline is None:
        return coarse
    edges = np.r_[0.0, coarse.knots, 1.0]
    allow = np.full(s.size, tol)
    for b in breaks:
        i = int(np.clip(np.searchsorted(edges, b.s, side="right") - 1, 0, edges.size - 2))
        reach = 2.0 * (edges[i + 1] - edges[i])
        taper = np.clip(1.0 - np.abs(s - b.s) / reach, 0.0, 1.0)
        allow = np.maximum(allow, tol + (blend - tol) * taper)
    return _refine(s, q, allow, coarse.knots, grid)


def fit_path(
    positions: object,
    *,
    tolerance: float = PATH_TOLERANCE,
    blend: float | None = None,
    order: int = ORDER,
    times: object = None,
    name: str = "path",
) -> PathSpline:
    """Fit a C⁴ path through sampled positions, parameterized by normalized arc length.

    Timing is not used: samples that do not move (rest, repeated points) are dropped, the
    rest are placed at their normalized arc length s ∈ [0, 1] in joint space (measured
    along a polyline through samples about 1/200 of the path apart, so that noise does not
    lengthen it), and a quintic least-squares spline is refined,
    splitting its knot intervals where it is off, until it is within ``tolerance`` of
    every sample and of the samples' polyline between them (beyond the bow a smooth curve
    through them has). Time it with :class:`PathRestToRest` or the timing optimizer.

    A path whose geometry is not smooth enough for the model (a corner, a reversal, a jump
    in curvature or, for ``order`` 4, in its rate of change) would get an answer set by
    the tolerance: it is refused, saying where, unless ``blend`` is given, the deviation
    allowed around each such break, which is then rounded by a local C⁴ transition.

    Parameters
    ----------
    positions : array_like, shape (m, dof)
        Joint positions along the path, rad (m for prismatic joints).
    tolerance : float
        Largest accepted position deviation from the samples, rad (m).
    blend : float, optional
        Largest deviation from the samples around a break, rad; None refuses breaks.
    order : {4, 3, 2}
        Highest derivative the model needs: the geometry must be C³ for 4 (elastic), C² for
        3 (rigid with a jerk limit), C¹ for 2 (rigid).
    times : array_like, shape (m,), optional
        The samples' times, s, used only to say where a break is.
    name : str
        Name used in error messages.

    Returns
    -------
    PathSpline

    Raises
    ------
    InputError
        For too few moving samples, a path no spline fits within the tolerance, or a break
        without ``blend``.

    Examples
    --------
    >>> s = np.linspace(0.0, 1.0, 200)
    >>> q = np.column_stack([np.sin(2 * s), s**2])
    >>> path = fit_path(q)
    >>> bool(path.deviation <= 1e-4), round(float(path.derivatives([1.0])[0, 0, 1]), 4)
    (True, 1.0)
    """
    tol = positive_scalar("tolerance", tolerance)
    wide = None if blend is None else positive_scalar("blend", blend)
    if order not in _ORDINAL:
        raise InputError(f"order: expected 2, 3 or 4, got {order!r}")
    q = np.asarray(positions, dtype=float)
    if q.ndim == 1:
        q = q[:, None]
    _check_samples(np.arange(q.shape[0], dtype=float), q, name)
    t = None if times is None else _check_samples(times, q, name)[0]
    rows, q = _moving(q, name)
    s, idx, length, roughness = _arc_length(q)
    q, rows = q[idx], rows[idx]
    need = 2 * (_DEGREE + 1)
    if s.size < need:
        raise _refuse(name, f"at least {need} distinct path points", f"{s.size}")
    grid = _between(s, q)
    start = _thin(s, np.linspace(0.0, 1.0, 5)[1:-1])
    fit = _refine(s, q, np.full(s.size, tol), start, grid)
    breaks, checked = _breaks(fit, s, q, rows, order, t, roughness > 1.01)
    noisy = roughness > 1.01
    if breaks and wide is None and (fit.ok or not noisy):  # noise above tol: no breaks
        raise _break_error(name, breaks, order)
    if breaks and wide is not None:
        fit = _blend(s, q, breaks, tol, wide, grid, start)
    if not fit.ok:
        within = f"{tol:g} ({wide:g} at breaks)" if breaks and wide is not None else tol
        raise _fit_error(name, fit, within, roughness)
    return PathSpline(
        s, q, fit.spline, fit.deviation, length, tol, wide, order, breaks, roughness, checked
    )


def _break_error(name: str, breaks: tuple[PathBreak, ...], order: int) -> InputError:
    smooth = {4: "C³", 3: "C²", 2: "C¹"}[order]
    first = breaks[0]
    more = f" and {len(breaks) - 1} more" if len(breaks) > 1 else ""
    nu = "⁽" + {4: "³", 3: "²", 2: "¹"}[order] + "⁾"
    return _refuse(
        name,
        f"a path whose geometry is {smooth} (the model needs it smooth to that order)",
        f"a corner, reversal or jump in curvature{' or its rate' if order == 4 else ''} at "
        f"{first.where()}{more} (joint {first.joint + 1}): there the fit's derivatives up "
        f"to q{nu}(s) steepen with its resolution, so the answer would be set by the fit's "
        "tolerance; give a blend (the deviation allowed around each break, rad) to round "
        "each break within it, or samples of a smooth path",
    )


def _fit_error(name: str, fit: _Fit, within: object, roughness: float) -> InputError:
    if fit.spline is None:
        got = "no determined fit (too few samples between the knots)"
    else:
        why = (
            f"noisy (their polyline is {100 * (roughness - 1):.3g} % longer than their arc length)"
            if roughness > 1.01
            else "too sparse or noisy for the tolerance"
        )
        got = (
            f"a largest deviation of {fit.deviation:.3g} rad near s = {fit.at:.3g} with "
            f"{fit.knots.size + 1} knot intervals, as fine as the samples allow: the samples "
            f"are {why}; raise the tolerance, or give finer samples"
        )
    return _refuse(name, f"a path a C⁴ spline fits within {within} at and between samples", got)


# -- stops and reversals -------------------------------------------------------------------

#: Speed, relative to the samples' peak, below which a planner's path is at rest.
REST_SPEED = 1e-3


def path_stops(positions: object, times: object = None) -> np.ndarray:
    """Where sampled positions stop inside the path (a rest, from the times) or reverse.

    A path that stops or turns back is not one smooth geometry: it is split there into
    segments, each timed rest to rest (:class:`PathChain`), which is what its motion does.

    Parameters
    ----------
    positions : array_like, shape (m, dof)
    times : array_like, shape (m,), optional
        Sample times, s: where the speed (a central difference over m / 1000 steps, so
        that noise does not look like a rest) is below :data:`REST_SPEED` of its peak,
        the path rests; a rest inside it splits it at its slowest sample. Without times
        only reversals are found.

    Returns
    -------
    ndarray of int
        Indices of the samples to split at, increasing, neither the first nor the last.

    Examples
    --------
    >>> u = np.linspace(0.0, 1.0, 101)
    >>> q = np.r_[u, 1.0 - u[1:]][:, None] * [1.0, 2.0]
    >>> path_stops(q).tolist()
    [100]
    """
    q = np.asarray(positions, dtype=float)
    if q.ndim == 1:
        q = q[:, None]
    m = q.shape[0]
    step = np.linalg.norm(np.diff(q, axis=0), axis=1)
    stops: list[int] = []
    if times is not None:
        t = np.asarray(times, dtype=float)
        dt = np.diff(t)
        h = max(1, m // 2000)  # speed over 2h steps: noise does not look like a rest
        # m <= 2h: no speed over 2h steps, so no rest to find (and no peak to compare with)
        if t.size == m > 2 * h and np.all(dt > 0) and np.isfinite(t).all():
            speed = np.linalg.norm(q[2 * h :] - q[: -2 * h], axis=1) / (t[2 * h :] - t[: -2 * h])
            slow = np.flatnonzero(speed < REST_SPEED * speed.max())  # speed[i]: sample i + h
            for run in np.split(slow, np.flatnonzero(np.diff(slow) > 1) + 1):
                if run.size and run[0] > 0 and run[-1] < speed.size - 1:
                    stops.append(int(run[np.argmin(speed[run])]) + h)
    total = float(step.sum())
    if total > 0:
        rows = np.r_[0, 1 + np.flatnonzero(step > 1e-12 * total)]
        if rows.size > 2:
            raw_cum, raw = _polyline(q[rows], np.arange(rows.size))
            marks = np.searchsorted(raw_cum, np.arange(0.0, raw, raw / 200.0))
            vertices, turns = _turns(q[rows], raw_cum, np.unique(np.r_[marks, rows.size - 1]))
            d = np.diff(q[rows][vertices], axis=0)
            n = np.linalg.norm(d, axis=1)
            cos = np.einsum("ij,ij->i", d[:-1], d[1:]) / np.maximum(n[:-1] * n[1:], 1e-300)
            real = np.minimum(n[:-1], n[1:]) > 0.25 * float(np.median(n))  # not noise
            sharp = vertices[1:-1][(cos < -0.5) & real]
            close = 2 * (_DEGREE + 1)  # a turn at a rest found from the times is that rest
            turned = sorted(int(rows[k]) for k in np.r_[turns, sharp])
            stops += [i for i in turned if all(abs(i - r) > close for r in stops)]
    near = sorted(i for i in set(stops) if 0 < i < m - 1)
    near = [i for j, i in enumerate(near) if j == 0 or i - near[j - 1] > 2 * (_DEGREE + 1)]
    return _apart(q, near)


def _apart(q: np.ndarray, stops: list[int]) -> np.ndarray:
    """The stops with enough motion between them: at least 12 samples (a fit needs them)
    and 1 % of the path's extent each side (a noisy near-rest at an end is none)."""
    extent = float(np.linalg.norm(q - q[0], axis=1).max())
    kept: list[int] = []
    for k, i in enumerate(stops):
        lo = kept[-1] if kept else 0
        hi = stops[k + 1] if k + 1 < len(stops) else q.shape[0] - 1
        moves = [
            float(np.linalg.norm(q[a : b + 1] - q[i], axis=1).max()) for a, b in ((lo, i), (i, hi))
        ]
        if (
            i - lo >= 2 * (_DEGREE + 1)
            and hi - i >= 2 * (_DEGREE + 1)
            and min(moves) > 1e-2 * extent
        ):
            kept.append(i)
    return np.array(kept, dtype=int)


@dataclass(frozen=True, eq=False)
class PathChain:
    """Trajectories run one after the other: the segments of a path that stops or reverses.

    Each segment starts and ends at rest (e.g. a :class:`PathRestToRest`), so the chain is
    as smooth as its segments; its uniform scalings are the intersection of theirs.

    Parameters
    ----------
    segments : sequence of Trajectory
        At least one, all with the same number of joints.

    Examples
    --------
    >>> a = RestToRest([0.0], [1.0], 1.0)
    >>> b = RestToRest([1.0], [0.0], 2.0)
    >>> chain = PathChain((a, b))
    >>> chain.duration, chain.derivatives([0.5, 1.0, 2.0])[0, :, 0].tolist()
    (3.0, [0.5, 1.0, 0.5])
    """

    segments: tuple[Trajectory, ...]

    def __post_init__(self) -> None:
        segs = tuple(self.segments)
        if not segs or any(not isinstance(x, Trajectory) for x in segs):
            raise InputError("segments: expected at least one trajectory")
        if len({x.dof for x in segs}) != 1:
            raise InputError(
                f"segments: expected trajectories of one dof, got {[x.dof for x in segs]}"
            )
        object.__setattr__(self, "segments", segs)

    @property
    def starts(self) -> np.ndarray:
        """Start time of each segment, s."""
        return np.r_[0.0, np.cumsum([x.duration for x in self.segments])[:-1]]

    @property
    def duration(self) -> float:
        return float(sum(x.duration for x in self.segments))

    @property
    def dof(self) -> int:
        return self.segments[0].dof

    def derivatives(self, t: object) -> np.ndarray:
        t = check_times(t, self.duration)
        starts = self.starts
        which = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(self.segments) - 1)
        out = np.empty((ORDER + 1, t.size, self.dof))
        for k, seg in enumerate(self.segments):
            here = which == k
            if here.any():
                local = np.clip(t[here] - starts[k], 0.0, seg.duration)
                out[:, here] = seg.derivatives(local)
        return out
