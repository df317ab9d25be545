"""The spline space of timing laws: s(t) = σ(t/T), σ a clamped B-spline on uniform knots.

A level of :func:`~dynscale.timing.optimize_timing` has ``intervals`` knot intervals; doubling
them nests the spaces, so :func:`refine` (knot insertion) carries a law exactly to the next
level. The free control points are those between the fixed ones at each end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from scipy.interpolate import BSpline, make_lsq_spline

from .._checks import finite_array, positive_scalar
from ..errors import InputError
from ..trajectory import ORDER, Trajectory, check_times
from .polynomials import chain_rule, path_derivatives

__all__ = [
    "FIXED_POINTS",
    "SplineTiming",
    "TimedPath",
    "free_points",
    "full_points",
    "graded_ends",
    "greville",
    "monotone_points",
    "refine",
    "spline_law",
    "split_knots",
    "uniform_knots",
    "uniform_law",
]

FIXED_POINTS = 5  # control points fixed at each end: σ and its first four derivatives


@dataclass(frozen=True, eq=False)
class SplineTiming:
    """A timing law s(t) = σ(t / T) with σ a B-spline on normalized time τ ∈ [0, 1].

    Parameters
    ----------
    knots : array_like
        Clamped knot vector of σ on [0, 1].
    coefficients : array_like
        Control points of σ (σ(0) = 0, σ(1) = 1 for a law that runs the whole path).
    degree : int
    duration : float
        T, seconds.

    Examples
    --------
    >>> law = SplineTiming([0, 0, 1, 1], [0.0, 1.0], 1, 2.0)
    >>> law.derivatives([1.0])[:2, 0].tolist()
    [0.5, 0.5]
    """

    knots: np.ndarray
    coefficients: np.ndarray
    degree: int
    duration: float
    spline: BSpline = field(init=False, repr=False)

    def __post_init__(self) -> None:
        knots = finite_array("knots", self.knots, (None,))
        coef = finite_array("coefficients", self.coefficients, (None,))
        if knots.size != coef.size + self.degree + 1:
            raise InputError(
                f"coefficients: expected {knots.size - self.degree - 1} values for "
                f"{knots.size} knots of degree {self.degree}, got {coef.size}"
            )
        object.__setattr__(self, "knots", knots)
        object.__setattr__(self, "coefficients", coef)
        object.__setattr__(self, "duration", positive_scalar("duration", self.duration))
        object.__setattr__(self, "spline", BSpline(knots, coef, self.degree, extrapolate=False))

    def normalized(self, tau: object) -> np.ndarray:
        """σ and its derivatives d^k σ/dτ^k, k = 0..4, at normalized times, shape (5, S).

        Each point's polynomial piece (:attr:`pieces`) is looked up once and every
        derivative evaluated from it by Horner's rule (measured: 3-7 times faster than five
        B-spline evaluations on the exchange scans' grids), in plain products and sums, which
        round alike on every CPU.
        """
        x = np.clip(np.atleast_1d(np.asarray(tau, dtype=float)), 0.0, 1.0).ravel()
        breaks, coef = self.pieces
        i = np.clip(np.searchsorted(breaks, x, side="right") - 1, 0, coef.shape[1] - 1)
        dx = x - breaks[i]
        local = coef[:, i]  # (degree + 1, S), the highest power first
        k = self.degree
        out = np.zeros((ORDER + 1, x.size))
        for nu in range(min(ORDER, k) + 1):
            acc = np.zeros(x.size)
            for j in range(k - nu + 1):  # the ν-th derivative of τ^p is p!/(p-ν)! τ^(p-ν)
                acc = acc * dx + local[j] * float(math.perm(k - j, nu))
            out[nu] = acc
        return out

    @cached_property
    def pieces(self) -> tuple[np.ndarray, np.ndarray]:
        """σ as polynomial pieces: their breaks (P + 1,) and coefficients in powers of
        τ − break, the highest first, (degree + 1, P)
        (:meth:`scipy.interpolate.PPoly.from_spline`)."""
        from scipy.interpolate import PPoly

        pp = PPoly.from_spline(self.spline)
        return np.asarray(pp.x, dtype=float), np.asarray(pp.c, dtype=float)

    def derivatives(self, t: object) -> np.ndarray:
        """s, ṡ, s̈, s⁽³⁾, s⁽⁴⁾ at times t ∈ [0, T], shape (5, S)."""
        t = check_times(t, self.duration)
        scale = self.duration ** -np.arange(ORDER + 1.0)
        return self.normalized(t / self.duration) * scale[:, None]

    def with_duration(self, duration: float) -> SplineTiming:
        """The same law run in another total time (a uniform scaling of the timing)."""
        return SplineTiming(self.knots, self.coefficients, self.degree, duration)


@dataclass(frozen=True, eq=False)
class TimedPath:
    """A path run by a timing law: q(t) = path(s(t)), itself a :class:`Trajectory`.

    Parameters
    ----------
    path : Trajectory
        The geometric path, read over s ∈ [0, 1] (see :func:`path_derivatives`).
    timing : SplineTiming or any object with ``duration`` and ``derivatives(t) -> (5, S)``
    """

    path: Trajectory
    timing: SplineTiming

    @property
    def duration(self) -> float:
        return float(self.timing.duration)

    @property
    def dof(self) -> int:
        return self.path.dof

    @property
    def knot_times(self) -> np.ndarray:
        """Times of the timing law's inner knots, s: where s⁽ᵈ⁺¹⁾ (d its degree) and so
        q⁽⁵⁾ may step; an export samples them (:func:`dynscale.motion.scaled_motion`)."""
        law = self.timing
        knots = np.unique(np.asarray(getattr(law, "knots", ()), dtype=float))
        return knots[(knots > 0.0) & (knots < 1.0)] * self.duration

    def derivatives(self, t: object) -> np.ndarray:
        sd = self.timing.derivatives(t)
        s = np.clip(sd[0], 0.0, 1.0)
        return chain_rule(path_derivatives(self.path, s), sd[1:])


def uniform_law(duration: float) -> SplineTiming:
    """The uniform timing s = t / T as a :class:`SplineTiming` (degree 1)."""
    return SplineTiming(np.array([0.0, 0.0, 1.0, 1.0]), np.array([0.0, 1.0]), 1, duration)


def uniform_knots(intervals: int, degree: int) -> np.ndarray:
    """Clamped uniform knot vector of [0, 1] with ``intervals`` intervals."""
    inner = np.linspace(0.0, 1.0, intervals + 1)
    return np.concatenate([np.zeros(degree), inner, np.ones(degree)])


def greville(knots: np.ndarray, degree: int) -> np.ndarray:
    """Greville abscissae: control points that reproduce σ(τ) = τ."""
    nc = knots.size - degree - 1
    return np.array([knots[i + 1 : i + degree + 1].mean() for i in range(nc)])


def refine(
    knots: np.ndarray, coef: np.ndarray, degree: int, new: np.ndarray, fixed: tuple[int, int]
) -> np.ndarray:
    """Control points of the same spline on the finer knot vector ``new`` (which holds every
    knot of ``knots``): exact, by least squares on a few points per interval."""
    old = BSpline(knots, coef, degree)
    ends = np.unique(new)
    x = np.unique(np.linspace(ends[:-1], ends[1:], degree + 3).ravel())
    fine = make_lsq_spline(x, old(x), new, degree)
    c = fine.c.copy()
    c[: fixed[0]], c[c.size - fixed[1] :] = 0.0, 1.0
    return monotone_points(c)


def split_knots(knots: np.ndarray, degree: int, split: np.ndarray) -> np.ndarray:
    """The clamped knot vector of [0, 1] with the knot intervals ``split`` (indices) halved.

    Examples
    --------
    >>> split_knots(uniform_knots(2, 1), 1, np.array([1])).tolist()
    [0.0, 0.0, 0.5, 0.75, 1.0, 1.0]
    """
    ends = np.unique(knots)
    mids = 0.5 * (ends[split] + ends[np.asarray(split) + 1])
    inner = np.unique(np.r_[ends, mids])
    return np.concatenate([np.zeros(degree), inner, np.ones(degree)])


def graded_ends(
    knots: np.ndarray, degree: int, depth: int, ends: tuple[bool, bool] = (True, True)
) -> np.ndarray:
    """The clamped knot vector with its first and last knot intervals (those of ``ends``)
    halved ``depth`` times, each time the one at the end: from the end, widths h/2ᵈ, h/2ᵈ,
    h/2ᵈ⁻¹, …, h/2 where there was one interval of width h.

    Examples
    --------
    >>> graded_ends(uniform_knots(2, 1), 1, 2).tolist()
    [0.0, 0.0, 0.125, 0.25, 0.5, 0.75, 0.875, 1.0, 1.0]
    >>> graded_ends(uniform_knots(2, 1), 1, 1, (False, True)).tolist()
    [0.0, 0.0, 0.5, 0.75, 1.0, 1.0]
    """
    for _ in range(depth):
        last = np.unique(knots).size - 2
        split = [i for i, end in zip((0, last), ends, strict=True) if end]
        knots = split_knots(knots, degree, np.array(split, dtype=int))
    return knots


def monotone_points(coef: np.ndarray) -> np.ndarray:
    """Control points clipped to [0, 1] and made non-decreasing: those of a monotone σ
    (an NLP's or a fit's points, which may leave either by a rounding or a fit's error).

    Examples
    --------
    >>> monotone_points(np.array([-1e-9, 0.4, 0.39, 1.0 + 1e-9])).tolist()
    [0.0, 0.4, 0.4, 1.0]
    """
    return np.maximum.accumulate(np.clip(coef, 0.0, 1.0))


def free_points(coef: np.ndarray, fixed: tuple[int, int]) -> np.ndarray:
    """The control points between the ``fixed`` ones at each end."""
    return coef[fixed[0] : coef.size - fixed[1]]


def full_points(free: np.ndarray, fixed: tuple[int, int]) -> np.ndarray:
    """All control points: ``fixed[0]`` zeros, the free ones, ``fixed[1]`` ones."""
    return np.r_[np.zeros(fixed[0]), free, np.ones(fixed[1])]


def spline_law(
    knots: np.ndarray, free: np.ndarray, degree: int, T: float, fixed: tuple[int, int]
) -> SplineTiming:
    """The law of total time T with the given free control points."""
    return SplineTiming(knots, full_points(free, fixed), degree, T)
