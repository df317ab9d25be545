"""The first level's knots placed from a rigid time-optimal profile (TOPP-RA's).

A rigid optimum's s̈ jumps where the binding limit switches; a smooth spline follows a jump
to within its knot spacing there, so the gap of a level to the converged optimum is set by
the intervals at the switches. Adaptive levels find them one halving at a time, each level
a cold solve and its exchange rounds. TOPP-RA's profile shows them before the first solve:
:func:`profile_knots` halves, in rounds without any solve, the intervals where the spline's
least-squares fit of the profile's σ' is worst, until the fit is within a tolerance.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import BSpline

from .spline import full_points, monotone_points, split_knots, uniform_knots

__all__ = ["fit_profile", "profile_knots"]

#: A round halves the intervals that hold this share of the fit's error, worst first.
FIT_SHARE = 0.9


def fit_profile(
    knots: np.ndarray, degree: int, fixed: tuple[int, int], tau: np.ndarray, sigma: np.ndarray
) -> np.ndarray:
    """The free control points of the least-squares fit of σ(τ) samples, the ``fixed``
    ones at each end held (0 at the start, 1 at the end), made monotone."""
    basis = BSpline.design_matrix(tau, knots, degree).toarray()
    lo, hi = fixed
    size = basis.shape[1]
    held = full_points(np.zeros(size - lo - hi), fixed)
    free = np.linalg.lstsq(basis[:, lo : size - hi], sigma - basis @ held, rcond=None)[0]
    return monotone_points(free)


def profile_knots(
    tau: np.ndarray,
    sigma: np.ndarray,
    dsigma: np.ndarray,
    degree: int,
    fixed: tuple[int, int],
    intervals: int,
    *,
    tol: float,
    max_intervals: int,
    depth: int,
) -> np.ndarray:
    """Knots whose spline fits the profile σ(τ), σ'(τ) to within ``tol``.

    From ``intervals`` uniform intervals, each round fits σ (:func:`fit_profile`) and
    halves the intervals holding :data:`FIT_SHARE` of the fit's error, the integral of
    |σ'_fit − σ'| over the interval (σ' is 1 on average, so the error is a fraction of
    the mean speed: about what the fit loses in T where it is too slow). It stops when the
    error is below ``tol``, or a round would pass ``max_intervals``; no interval is halved
    more than ``depth`` times (the simulation's pieces are the finest interval's).

    Parameters
    ----------
    tau, sigma, dsigma : ndarray (G,)
        The profile's normalized times (increasing, 0 to 1), σ and dσ/dτ there.
    degree : int
    fixed : tuple of int
        Control points held at each end.
    intervals : int
        Uniform intervals to start from.
    tol, max_intervals, depth
        The stopping rules above.

    Returns
    -------
    ndarray
        The clamped knot vector.

    Examples
    --------
    >>> tau = np.linspace(0.0, 1.0, 401)
    >>> knots = profile_knots(tau, tau, np.ones_like(tau), 5, (1, 1), 4, tol=1e-6,
    ...                       max_intervals=64, depth=4)
    >>> np.unique(knots).size - 1  # σ = τ is in every spline space: nothing to halve
    4
    """
    knots = uniform_knots(intervals, degree)
    weight = np.gradient(tau)
    smallest = 1.0 / (intervals * 2**depth) * (1.0 + 1e-9)
    while True:
        free = fit_profile(knots, degree, fixed, tau, sigma)
        fit = BSpline(knots, full_points(free, fixed), degree)
        err = np.abs(fit(tau, nu=1) - dsigma) * weight
        ends = np.unique(knots)
        cell = np.clip(np.searchsorted(ends, tau, "right") - 1, 0, ends.size - 2)
        per = np.bincount(cell, err, minlength=ends.size - 1)
        per[np.diff(ends) <= smallest] = 0.0  # as fine as allowed
        total = float(per.sum())
        if total <= tol:
            return knots
        order = np.argsort(-per)
        count = int(np.searchsorted(np.cumsum(per[order]), FIT_SHARE * total)) + 1
        if ends.size - 1 + count > max_intervals:
            return knots
        knots = split_knots(knots, degree, np.sort(order[:count]))
