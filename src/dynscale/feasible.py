"""Exact feasible sets of banded polynomial inequalities in the time-scaling factor.

Row ``r`` asks for every ``lam > 0`` with ``lower[r] <= p_r(lam) <= upper[r]``,
where ``p_r`` has degree at most 4. :func:`solve_rows` returns each row's set as
a fixed number of padded intervals, for many rows at once, and
:func:`intersect_rows` intersects the row sets of each group and tells which
row defines each end of the result.

Method
------
Roots come from a derivative cascade instead of companion-matrix eigenvalues
(which are slow in batches, and lose near-double roots to complex pairs): the
real roots of ``p''`` (closed form) cut ``(0, B)`` into pieces on which ``p'`` is
monotone, every sign change of ``p'`` on a piece is found by a bracketed
Laguerre iteration, and the resulting critical points cut ``(0, B)`` into pieces
on which ``p`` is monotone, where the roots of ``p - lower`` and ``p - upper`` are
found the same way. ``B`` bounds the positive roots. So no sign change is
missed, roots are accurate to a few ulps, and a bound touched tangentially
shows up as a critical point where ``p`` meets the bound. Each gap between
consecutive candidates is then feasible or not as a whole, which one
evaluation decides.

Internally, coefficients and per-row arrays are stored with rows along the last
axis, shape ``(K, R)``, so that every operation runs over contiguous memory, and
rows are solved in chunks of ``_CHUNK``: long enough to amortize the per-call
cost of numpy, short enough that the temporaries stay in cache, so the time per
row does not grow with the number of rows and the memory beyond the result is
bounded.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dynscale.intervals import IntervalSet

from ._checks import as_float_array
from .errors import InputError, InputTypeError

__all__ = ["LOWER", "NO_BOUND", "UPPER", "Bound", "RowSets", "intersect_rows", "solve_rows"]

#: Side codes in :class:`RowSets` and :class:`Bound`.
LOWER: int = 0
UPPER: int = 1
NO_BOUND: int = -1

_EPS = float(np.finfo(float).eps)
_TINY = float(np.finfo(float).tiny)
_TRIM_RTOL = 1e-14  # leading coefficients below this times the row's largest are round-off
_MAX_BOUND = 1e300  # cap on the root bound, so that p stays finite or +-inf without NaN
_MAX_ITER = 100  # safeguarded iteration: worst case (bisection over 1e-300..1e300) is ~70
_LAGUERRE_STEPS = 6  # plain Laguerre steps tried first
_GAP_RTOL = 8 * _EPS  # gaps narrower than this (relative) are round-off and are closed
_CHUNK = 16384  # rows solved at once (see the module docstring)
# Vectorized iterations gather their unconverged entries into shorter arrays once this
# fraction of the entries (and at least this many) have converged: gathering every few
# converged entries would cost more than computing them on.
_COMPACT_FRACTION = 0.4
_COMPACT_MIN = 256
_SWEEP_ROWS = 1 << 17  # rows intersected at once (when groups allow), to bound memory


@dataclass(frozen=True, eq=False)
class RowSets:
    """Feasible sets of many rows as padded interval arrays.

    Row ``r``'s set is the union of ``[lo[r, m], hi[r, m]]`` over the ``m`` with
    ``valid[r, m]``; these are sorted and disjoint. ``lo == 0`` means open at 0,
    ``hi == inf`` unbounded. Entries that are not valid hold NaN and side -1.

    Attributes
    ----------
    lo, hi : ndarray of float, shape (R, M)
        Interval ends. ``M = max(1, 3 * D - 1)`` for ``coeffs`` with ``D + 1``
        columns (11 for quartics): the number of candidate end points, which the
        number of intervals of a row cannot exceed.
    valid : ndarray of bool, shape (R, M)
        Which entries are intervals; valid entries come first in each row.
    lo_side, hi_side : ndarray of int8, shape (R, M)
        Bound active at that end: ``LOWER`` (0), ``UPPER`` (1), or ``NO_BOUND``
        (-1) for an end at 0 or inf.
    """

    lo: np.ndarray
    hi: np.ndarray
    valid: np.ndarray
    lo_side: np.ndarray
    hi_side: np.ndarray

    @property
    def n_rows(self) -> int:
        """Number of rows ``R``."""
        return int(self.lo.shape[0])

    def row(self, r: int) -> IntervalSet:
        """Row ``r``'s feasible set.

        Examples
        --------
        >>> rows = solve_rows([[0.0, 0.0, 1.0]], [1.0], [4.0])  # 1 <= lam^2 <= 4
        >>> print(rows.row(0))
        [1, 2]
        """
        v = self.valid[r]
        return IntervalSet(self.lo[r, v], self.hi[r, v])


@dataclass(frozen=True, eq=False)
class Bound:
    """Intersection of the row sets of one group, with provenance of its ends.

    Attributes
    ----------
    set : IntervalSet
        The intersection, with ``k`` intervals.
    lo_row, hi_row : ndarray of int, shape (k,)
        Row whose own interval end defines that end of the intersection (the
        lowest such row on ties); -1 where the end is 0 or inf.
    lo_side, hi_side : ndarray of int8, shape (k,)
        Bound of that row active there: ``LOWER`` (0), ``UPPER`` (1), or
        ``NO_BOUND`` (-1).
    """

    set: IntervalSet
    lo_row: np.ndarray
    hi_row: np.ndarray
    lo_side: np.ndarray
    hi_side: np.ndarray


_FIELDS = ("lo", "hi", "valid", "lo_side", "hi_side")  # the arrays of a RowSets


# -- public functions --------------------------------------------------------


def solve_rows(
    coeffs, lower, upper, *, touch_rtol: float = 1e-12, lam_unit: float = 1.0
) -> RowSets:
    """Exact set of ``lam > 0`` with ``lower <= p(lam) <= upper``, row by row.

    Parameters
    ----------
    coeffs : array_like, shape (R, D + 1)
        Polynomial coefficients in ascending powers (``coeffs[:, h]`` multiplies
        ``lam**h``), ``0 <= D <= 4``. Leading coefficients that are zero or below
        ``1e-14`` times the row's largest coefficient magnitude are dropped, with
        ``lam`` measured in units of ``lam_unit`` (see there).
    lower, upper : array_like, shape (R,) or scalar
        Bounds with ``lower < upper``; ``lower`` may be ``-inf``, ``upper`` ``+inf``.
    touch_rtol : float, optional
        A candidate end point where ``p`` misses a bound by at most
        ``touch_rtol * sum_h |c_h| lam**h`` counts as touching it; this keeps
        tangential touches (isolated feasible points) despite round-off.
    lam_unit : float, optional
        The unit of ``lam`` in which coefficients are judged negligible: the rule
        above applies to ``c_h * lam_unit**h``, the coefficients in ``mu = lam /
        lam_unit``. The sets do not depend on it otherwise. Coefficients of a
        motion of duration ``T`` scale like ``T**-h``: with ``lam_unit``
        proportional to ``T``, the sets of the same path in another time unit (or
        run ``k`` times slower) are exactly ``k`` times as large, which no rule on
        the raw magnitudes gives.

    Returns
    -------
    RowSets
        Padded intervals of shape (R, M) per row.

    Raises
    ------
    TypeError
        If an input is not numeric.
    ValueError
        If an input has the wrong shape, is not finite (coefficients) or NaN
        (bounds), or ``lower >= upper`` somewhere.

    Examples
    --------
    ``0 <= lam^2 - 3 lam + 2 <= 2`` holds on ``(0, 1] ∪ [2, 3]``; the ends 1 and 2
    are set by the lower bound, 3 by the upper one:

    >>> rows = solve_rows([[2.0, -3.0, 1.0]], [0.0], [2.0])
    >>> print(rows.row(0))
    (0, 1] ∪ [2, 3]
    >>> rows.lo_side[0, :2], rows.hi_side[0, :2]
    (array([-1,  0], dtype=int8), array([0, 1], dtype=int8))

    A tangential touch gives an isolated point, and one-sided rows are fine:

    >>> print(solve_rows([[1.0, -2.0, 1.0]], [-np.inf], [0.0]).row(0))  # (lam-1)^2 <= 0
    [1, 1]
    >>> print(solve_rows([[0.0, 1.0]], [0.0], [np.inf]).row(0))  # lam >= 0
    (0, ∞)
    """
    c, lo_b, hi_b = _check_solve(coeffs, lower, upper, touch_rtol, lam_unit)
    n_max = max(1, 3 * (c.shape[1] - 1) - 1)
    if c.shape[0] <= _CHUNK:
        return _solve_chunk(c, lo_b, hi_b, touch_rtol, n_max, lam_unit)
    out = _padded(c.shape[0], n_max)
    for part, sets in _solve_chunks(c, lo_b, hi_b, touch_rtol, n_max, lam_unit):
        _fill(out, part, sets)
    return out


def intersect_rows(rows: RowSets, group, n_groups: int) -> list[Bound]:
    """Intersect the row sets of each group.

    Parameters
    ----------
    rows : RowSets
        Row sets from :func:`solve_rows` (or a row subset of them), ``R`` rows;
        each row's valid intervals must be sorted and disjoint.
    group : array_like of int, shape (R,)
        Group of each row, in ``[0, n_groups)``. All rows of a group must hold.
    n_groups : int
        Number of groups; a group without rows is all of ``(0, inf)``.

    Returns
    -------
    list of Bound
        One per group, in group order.

    Raises
    ------
    ValueError
        If ``group`` has the wrong shape or type or a value outside
        ``[0, n_groups)``.

    Examples
    --------
    Rows ``lam >= 1`` and ``lam^2 <= 9`` in group 0, ``0 <= 5 <= 1`` in group 1:

    >>> rows = solve_rows([[0, 1, 0], [0, 0, 1], [5, 0, 0]], [1, -np.inf, 0], [np.inf, 9, 1])
    >>> b0, b1 = intersect_rows(rows, [0, 0, 1], 2)
    >>> print(b0.set)
    [1, 3]
    >>> b0.lo_row, b0.hi_row, b0.hi_side
    (array([0]), array([1]), array([1], dtype=int8))
    >>> print(b1.set)
    ∅
    """
    if not isinstance(rows, RowSets):
        raise InputError(f"rows: expected a RowSets, got {type(rows).__name__}")
    n_rows = rows.n_rows
    if isinstance(n_groups, bool) or not isinstance(n_groups, int | np.integer) or n_groups < 0:
        raise InputError(f"n_groups: expected an int >= 0, got {n_groups!r}")
    g = np.asarray(group)
    if g.shape != (n_rows,):
        raise InputError(f"group: expected shape ({n_rows},), got {g.shape}")
    if n_rows and not np.issubdtype(g.dtype, np.integer):
        raise InputError(f"group: expected integers, got dtype {g.dtype}")
    if n_rows and (g.min() < 0 or g.max() >= n_groups):
        raise InputError(
            f"group: expected values in [0, {n_groups}), got range [{g.min()}, {g.max()}]"
        )
    return _sweep(rows, g.astype(np.intp), int(n_groups))


# -- package-internal solving ------------------------------------------------


def _solve_compact(
    coeffs, lower, upper, *, touch_rtol: float = 1e-12, lam_unit: float = 1.0
) -> RowSets:
    """:func:`solve_rows` with only as many columns as the most intervals of any row.

    The same row sets, for package-internal callers that keep them to intersect
    (not to index by column): most rows have one or two intervals out of the
    ``3 * D - 1`` columns, so this takes a fraction of the memory, and it never
    holds the padded width for more than one chunk of rows.
    """
    c, lo_b, hi_b = _check_solve(coeffs, lower, upper, touch_rtol, lam_unit)
    parts = []
    for _, sets in _solve_chunks(c, lo_b, hi_b, touch_rtol, None, lam_unit):
        width = max(1, int(np.max(np.sum(sets.valid, axis=1), initial=0)))
        parts.append(RowSets(*(getattr(sets, name)[:, :width].copy() for name in _FIELDS)))
    out = _padded(c.shape[0], max((p.lo.shape[1] for p in parts), default=1))
    start = 0
    for p in parts:
        _fill(out, slice(start, start + p.n_rows), p)
        start += p.n_rows
    return out


# -- input checks and preprocessing ------------------------------------------


def _check_rows(coeffs, lower, upper) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Validated ``coeffs`` (R, D + 1) and ``lower``, ``upper`` (R,) as float arrays."""
    c = as_float_array("coeffs", coeffs)
    if c.ndim != 2 or not 1 <= c.shape[1] <= 5:
        raise InputError(f"coeffs: expected a 2-D array with 1 to 5 columns, got shape {c.shape}")
    n = c.shape[0]
    if not np.all(np.isfinite(c)):
        r = int(np.flatnonzero(~np.all(np.isfinite(c), axis=1))[0])
        raise InputError(f"coeffs: expected finite values, got {c[r].tolist()} in row {r}")
    bounds = []
    for name, b in (("lower", lower), ("upper", upper)):
        b = as_float_array(name, b)
        if b.ndim == 0:
            b = np.full(n, float(b))
        if b.shape != (n,):
            raise InputError(f"{name}: expected shape ({n},) or a scalar, got shape {b.shape}")
        if np.any(np.isnan(b)):
            r = int(np.flatnonzero(np.isnan(b))[0])
            raise InputError(f"{name}: expected no NaN, got NaN in row {r}")
        bounds.append(b)
    lo, hi = bounds
    if np.any(lo >= hi):
        r = int(np.flatnonzero(lo >= hi)[0])
        raise InputError(f"lower, upper: expected lower < upper, got ({lo[r]}, {hi[r]}) in row {r}")
    return c, lo, hi


def _check_solve(
    coeffs, lower, upper, touch_rtol, lam_unit=1.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Checked inputs of :func:`solve_rows`: ``coeffs`` (R, D + 1), ``lower``, ``upper`` (R,)."""
    c, lo, hi = _check_rows(coeffs, lower, upper)
    for name, value, low in (("touch_rtol", touch_rtol, ">= 0"), ("lam_unit", lam_unit, "> 0")):
        if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
            raise InputTypeError(f"{name}: expected a number {low}, got {value!r}")
    if not touch_rtol >= 0.0:
        raise InputError(f"touch_rtol: expected a number >= 0, got {touch_rtol}")
    if not 0.0 < lam_unit < np.inf:
        raise InputError(f"lam_unit: expected a finite number > 0, got {lam_unit}")
    return c, lo, hi


def _solve_chunks(
    c: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    rtol: float,
    n_max: int | None,
    lam_unit: float = 1.0,
):
    """Row sets of consecutive chunks of ``_CHUNK`` rows: yields ``(slice, RowSets)``."""
    for start in range(0, c.shape[0], _CHUNK):
        part = slice(start, start + _CHUNK)
        yield part, _solve_chunk(c[part], lower[part], upper[part], rtol, n_max, lam_unit)


def _solve_chunk(
    c: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    rtol: float,
    n_max: int | None,
    lam_unit: float = 1.0,
) -> RowSets:
    """:func:`solve_rows` on checked inputs, all rows at once.

    ``n_max`` columns in the result, or None for as many as the candidates allow.
    """
    with np.errstate(all="ignore"):
        ct, deg = _trim(np.ascontiguousarray(c.T), lam_unit)
        crit = _critical_points(ct, deg)
        touch = _touches(ct, crit, lower, upper, rtol)
        roots = _bracket_roots(ct, deg, crit, [lower, upper])
        cand = np.concatenate([touch, *roots])
        cand = cand[~np.all(np.isnan(cand), axis=1)]  # drop slots unused in every row
        return _pieces(ct, _sort_nan_last(cand), lower, upper, rtol, n_max)


def _padded(n: int, width: int) -> RowSets:
    """RowSets of ``n`` rows and ``width`` columns without any interval."""
    return RowSets(
        np.full((n, width), np.nan),
        np.full((n, width), np.nan),
        np.zeros((n, width), dtype=bool),
        np.full((n, width), NO_BOUND, dtype=np.int8),
        np.full((n, width), NO_BOUND, dtype=np.int8),
    )


def _fill(out: RowSets, rows: slice, sets: RowSets) -> None:
    """Copy ``sets`` into rows ``rows`` (and its first columns) of ``out``."""
    cols = slice(0, sets.lo.shape[1])
    for name in _FIELDS:
        getattr(out, name)[rows, cols] = getattr(sets, name)


def _trim(ct: np.ndarray, lam_unit: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Zero negligible leading coefficients, judged in the unit ``lam_unit`` of λ.

    Only the decision is made in that unit; the roots are found from the
    coefficients as given (binary floating point is itself scale-free: scaling
    by a power of two changes no rounding).

    Parameters
    ----------
    ct : ndarray, shape (K, R)
        Coefficients, one column per row (the internal layout: row-wise
        operations then run over contiguous memory).

    Returns
    -------
    ct : ndarray, shape (K, R)
        Coefficients with the entries above each row's degree set to 0.
    deg : ndarray of int, shape (R,)
        Effective degree (0 for constant or identically zero rows).
    """
    mag = np.abs(ct)
    if lam_unit != 1.0:
        mag = mag * (float(lam_unit) ** np.arange(ct.shape[0]))[:, None]
    big = mag > _TRIM_RTOL * np.maximum.reduce(mag)
    h = np.arange(ct.shape[0])[:, None]
    deg = np.maximum.reduce(big * h)
    return ct * (h <= deg), deg


# -- polynomial helpers (coefficients as (K, R) columns) -------------------------


def _polyval(ct: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Evaluate polynomial ``ct[:, r]`` (ascending) at ``x[:, r]``, shape (J, R)."""
    p = np.empty_like(x)
    p[...] = ct[-1]
    for h in range(ct.shape[0] - 2, -1, -1):
        p *= x
        p += ct[h]
    return p


def _polyval_d2(
    ct: np.ndarray, x: np.ndarray, top_nonzero: bool = False
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Value, first and second derivative of polynomial ``ct[:, i]`` at ``x[i]``, shape (m,).

    ``top_nonzero`` says that no entry of ``ct[-1]`` is 0: then the first Horner
    steps, which only shift that coefficient into the derivatives, are skipped
    (with the same rounding; where ``x`` is not finite both give a NaN step).
    """
    if top_nonzero and ct.shape[0] >= 3:
        return _polyval_d2_top(ct, x)
    p = ct[-1].copy()
    dp = np.zeros_like(x)
    half_d2 = np.zeros_like(x)
    for h in range(ct.shape[0] - 2, -1, -1):
        half_d2 *= x
        half_d2 += dp
        dp *= x
        dp += p
        p *= x
        p += ct[h]
    return p, dp, half_d2 + half_d2


def _polyval_d2_top(ct: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_polyval_d2` for ``K >= 3`` rows with a nonzero top one.

    Started from ``dp = half_d2 = 0``, Horner's first step leaves ``dp = c`` (the
    top coefficient) and the second ``half_d2 = c``, so ``c * x`` is all the
    next updates of ``dp`` and ``half_d2`` need: it is computed once.
    """
    cx = ct[-1] * x
    p = cx + ct[-2]
    dp = cx + p
    p *= x
    p += ct[-3]
    half_d2 = ct[-1]
    for h in range(ct.shape[0] - 4, -1, -1):
        half_d2 = cx + dp if h == ct.shape[0] - 4 else half_d2 * x + dp
        dp *= x
        dp += p
        p *= x
        p += ct[h]
    return p, dp, half_d2 + half_d2


def _derivative(ct: np.ndarray) -> np.ndarray:
    """Coefficients of the derivative, shape (max(1, K - 1), R)."""
    if ct.shape[0] == 1:
        return np.zeros_like(ct)
    return ct[1:] * np.arange(1, ct.shape[0])[:, None]


def _sort_nan_last(x: np.ndarray) -> np.ndarray:
    """Sort each column of a (J, R) array, NaN last, with a sorting network.

    ``fmin``/``maximum`` is a compare-exchange that orders NaN above numbers, and
    odd-even transposition sorting J rows takes J rounds; for the few rows here
    this beats ``np.sort`` along the short axis.
    """
    x = x.copy()
    n_rows = x.shape[0]
    for r in range(n_rows):
        for i in range(r % 2, n_rows - 1, 2):
            a, b = x[i].copy(), x[i + 1]
            x[i] = np.fmin(a, b)
            x[i + 1] = np.maximum(a, b)
    return x


def _small_roots(q: np.ndarray, deg: np.ndarray) -> np.ndarray:
    """Positive real roots of polynomials of degree <= 2 in closed form.

    Parameters
    ----------
    q : ndarray, shape (3, R)
        Ascending coefficients.
    deg : ndarray of int, shape (R,)
        Degree of each column (0, 1 or 2), with nonzero leading coefficient.

    Returns
    -------
    ndarray, shape (2, R)
        Sorted roots, NaN-padded (a double root appears twice).
    """
    c0, c1, c2 = q
    disc = c1 * c1 - 4.0 * c2 * c0
    quad = (deg == 2) & (disc >= 0.0)
    # Cancellation-free form: t = -(b + sign(b) sqrt(disc)) / 2, roots t / a and c / t.
    # Computed in every column (selecting is cheaper than gathering the quadratic ones).
    t = -0.5 * (c1 + np.copysign(np.sqrt(disc), c1))
    r1 = np.where(quad, t / c2, np.where(deg == 1, -c0 / c1, np.nan))
    nonzero = t != 0.0
    r2 = np.where(quad, np.where(nonzero, c0 / np.where(nonzero, t, 1.0), 0.0), np.nan)
    r1 = np.where(r1 > 0.0, r1, np.nan)
    r2 = np.where(r2 > 0.0, r2, np.nan)
    return np.stack([np.fmin(r1, r2), np.maximum(r1, r2)])


def _root_bound(
    ct: np.ndarray, deg: np.ndarray, rhs: list[np.ndarray], live: list[np.ndarray]
) -> np.ndarray:
    """Bound above the positive roots of ``p - rhs[j]`` for every live ``j``, shape (R,).

    Kioustelidis' bound ``2 max |q_h / q_d|^(1 / (d - h))`` over the coefficients
    ``q_h`` of sign opposite to the leading one ``q_d``: ``p - rhs`` has the
    sign of ``q_d`` strictly at and beyond it. 0 when there is no positive root
    or the degree is 0.

    Parameters
    ----------
    ct : ndarray, shape (K, R)
        Trimmed coefficients.
    deg : ndarray of int, shape (R,)
        Effective degree.
    rhs, live : list of ndarray, shape (R,)
        Right-hand sides (finite) and whether each one is to be solved.
    """
    n = deg.size
    top = int(deg.max(initial=0))
    if np.all((deg == top) | (deg == 0)):
        return _root_bound_uniform(ct, deg, top, rhs, live)
    lead = ct[deg, np.arange(n)]
    lead = np.where(deg >= 1, lead, 1.0)
    opposite = np.maximum(-ct / lead, 0.0)  # 0 at and above the degree
    opposite[0] = 0.0
    for r, ok in zip(rhs, live, strict=True):
        opposite[0] = np.maximum(opposite[0], ok * np.maximum((r - ct[0]) / lead, 0.0))
    bound = np.zeros(n)
    for h in range(ct.shape[0] - 1):
        v, order = opposite[h], deg - h  # the term's root of order deg - h (v = 0 if h >= deg)
        root = np.where(order <= 1, v, np.where(order == 2, np.sqrt(v), np.cbrt(v)))
        bound = np.maximum(bound, np.where(order == 4, np.sqrt(np.sqrt(v)), root))
    return np.minimum(2.0 * bound, _MAX_BOUND)


def _root_bound_uniform(
    ct: np.ndarray, deg: np.ndarray, top: int, rhs: list[np.ndarray], live: list[np.ndarray]
) -> np.ndarray:
    """:func:`_root_bound` when every row has degree ``top`` or 0: one root order per term.

    The same arithmetic without the selects between root orders and without the
    terms at and above the degree (zero); rows of degree 0 get 0.
    """
    bound = np.zeros(ct.shape[1])
    if top == 0:
        return bound
    lead = ct[top] if deg.all() else np.where(deg >= 1, ct[top], 1.0)
    for h in range(top):
        if h == 0:
            v = np.zeros_like(bound)
            for r, ok in zip(rhs, live, strict=True):
                v = np.maximum(v, ok * np.maximum((r - ct[0]) / lead, 0.0))
        else:
            v = np.maximum(-ct[h] / lead, 0.0)
        order = top - h
        if order == 4:
            v = np.sqrt(np.sqrt(v))
        elif order == 3:
            v = np.cbrt(v)
        elif order == 2:
            v = np.sqrt(v)
        bound = np.maximum(bound, v)
    return np.minimum(2.0 * bound, _MAX_BOUND)


# -- root finding ------------------------------------------------------------


def _critical_points(ct: np.ndarray, deg: np.ndarray) -> np.ndarray:
    """Positive points where ``p'`` changes sign, shape (<= max(0, D - 1), R), sorted, NaN-padded.

    Slots that are NaN in every row are dropped: later passes need not visit them.
    """
    width, n = ct.shape
    if width <= 2:
        return np.empty((0, n))
    d1 = _derivative(ct)
    q = np.zeros((3, n))
    q[: width - 2] = _derivative(d1)
    # Roots of p'' split (0, inf) into pieces where p' is monotone.
    breaks = _drop_nan_rows(_small_roots(q, np.maximum(deg - 2, 0))[: width - 3])
    (crit,) = _bracket_roots(d1, np.maximum(deg - 1, 0), breaks, [np.zeros(n)])
    return _drop_nan_rows(_sort_nan_last(crit))  # pieces without a root leave NaN holes


def _drop_nan_rows(x: np.ndarray) -> np.ndarray:
    """The rows of a (J, R) array that are not NaN in every column.

    For points sorted NaN-last per column these are the leading rows; a break
    that is NaN everywhere only adds empty pieces, a candidate no interval end.
    """
    return x[~np.all(np.isnan(x), axis=1)]


def _bracket_roots(
    ct: np.ndarray, deg: np.ndarray, breaks: np.ndarray, rhs: list[np.ndarray]
) -> list[np.ndarray]:
    """Roots of ``p - rhs[j]`` on pieces where ``p`` is monotone.

    Parameters
    ----------
    ct : ndarray, shape (K, R)
        Ascending coefficients of ``p`` (trimmed to degree ``deg``).
    deg : ndarray of int, shape (R,)
        Effective degree.
    breaks : ndarray, shape (J, R)
        Sorted positive points, NaN-padded, between which ``p`` is monotone.
    rhs : list of ndarray, shape (R,)
        Right-hand sides; infinite entries have no roots.

    Returns
    -------
    list of ndarray, shape (J + 1, R)
        One per right-hand side. Entry ``[k, r]`` is the root inside piece
        ``k`` (between break ``k - 1``, or 0, and break ``k``, or the root
        bound) when ``p - rhs`` changes sign there, or break ``k - 1`` itself
        when ``p - rhs`` is exactly 0 there; NaN otherwise.
    """
    n_breaks, n = breaks.shape
    live = [np.isfinite(r) & (deg >= 1) for r in rhs]
    rhs = [np.where(ok, r, 0.0) for r, ok in zip(rhs, live, strict=True)]
    bound = _root_bound(ct, deg, rhs, live)
    inner = np.fmin(breaks, bound)  # NaN padding becomes empty pieces at the bound
    ends = np.concatenate([np.zeros((1, n)), inner, bound[None]])
    p_ends = _polyval(ct, ends)
    interior = inner < bound
    outs, found = [], []
    for r, ok in zip(rhs, live, strict=True):
        out = np.full((n_breaks + 1, n), np.nan)
        f = p_ends - r
        neg, pos = f < 0.0, f > 0.0
        change = ((neg[:-1] & pos[1:]) | (pos[:-1] & neg[1:])) & ok
        exact = (f[1:-1] == 0.0) & interior & ok
        np.copyto(out[1:], inner, where=exact)
        # Flat indices: entry [k, i] of change is [k, i] of ends and [k + 1, i] is n further.
        flat = np.flatnonzero(change)
        i = _column(flat, n)
        found.append((flat, i, pos.reshape(-1)[flat + n], r.take(i)))
        outs.append(out)
    flat, i, inc, r = (np.concatenate(v) for v in zip(*found, strict=True))
    if flat.size == 0:
        return outs
    # take() gathers much faster than fancy indexing along the second axis.
    ct, deg, a, b = ct.take(i, axis=1), deg.take(i), ends.take(flat), ends.take(flat + n)
    roots = _laguerre(ct, deg, r, a, b)
    # Plain Laguerre converges inside the bracket almost always; the rest get the
    # safeguarded iteration.
    redo = np.flatnonzero(~((roots >= a) & (roots <= b) & (roots > 0.0)))
    if redo.size:
        roots[redo] = _solve_brackets(
            ct.take(redo, axis=1), deg[redo], r[redo], a[redo], b[redo], inc[redo]
        )
    start = 0
    for out, (flat, *_) in zip(outs, found, strict=True):
        out.reshape(-1)[flat] = roots[start : start + flat.size]
        start += flat.size
    return outs


def _laguerre_step(
    ct: np.ndarray, n: np.ndarray | float, rhs: np.ndarray, x: np.ndarray, top_nonzero: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Laguerre's step at ``x`` for ``p - rhs`` of degree ``n``, shape (m,).

    Laguerre's step ``n / (G + sqrt((n-1)(n H - G^2)))``, ``G = p'/p``,
    ``H = G^2 - p''/p``, is written with the Newton step ``u = p / p'`` so that it
    stays finite when ``p`` is tiny; where it overflows anyway, the (then huge)
    Newton step is used.

    Returns
    -------
    step : ndarray
        The step, to be subtracted from ``x``.
    u : ndarray
        The Newton step (near a simple root, Laguerre's step is close to it).
    f : ndarray
        ``p(x) - rhs``.
    """
    f, df, d2f = _polyval_d2(ct, x, top_nonzero)
    f -= rhs
    u = f / df
    t = u * (d2f / df)
    step = n * u / (1.0 + np.sqrt(np.maximum((n - 1.0) * ((n - 1.0) - n * t), 0.0)))
    return np.where(np.isfinite(t), step, u), u, f


def _converged(
    u: np.ndarray,
    dx: np.ndarray,
    dxold: np.ndarray,
    xnew: np.ndarray,
    chained: np.ndarray | None,
) -> np.ndarray:
    """Whether a Laguerre step of size ``dx`` to ``xnew`` has converged.

    Either the Newton step ``u`` or ``dx`` is at rounding level, or, when the
    step before (of size ``dxold``) was a Laguerre step too (``chained``; None
    when none was), two steps shrank fast enough that the error left, at most
    ``dx^2 / dxold`` (the quadratic model; Laguerre is cubic), is. A step much
    shorter than the Newton step is not trusted (it comes from large curvature,
    not from a nearby root).
    """
    tol = 4.0 * _EPS * xnew
    small = dx <= tol
    if chained is not None:
        small |= chained & (dx <= 0.01 * dxold) & (dx * dx <= _EPS * xnew * dxold)
    au = np.abs(u)
    return (au <= tol) | (small & (au <= 4.0 * dx))


def _laguerre(
    ct: np.ndarray, deg: np.ndarray, rhs: np.ndarray, a: np.ndarray, b: np.ndarray
) -> np.ndarray:
    """Plain Laguerre iteration from the middle of ``(a, b)``, a few steps at most.

    Parameters
    ----------
    ct : ndarray, shape (K, m)
        Ascending coefficients, one column per bracket.
    deg : ndarray of int, shape (m,)
        Degree of each polynomial (>= 1).
    rhs, a, b : ndarray, shape (m,)
        Right-hand side and bracket ``0 <= a < b``.

    Returns
    -------
    ndarray, shape (m,)
        Converged roots (possibly of another root outside the bracket: the
        caller checks), NaN where it did not converge.
    """
    root = np.full_like(a, np.nan)
    idx = np.arange(a.size)
    n = _degree(deg)
    top_nonzero = bool(np.all(ct[-1] != 0.0))
    x = _start(a, b)
    dxold = np.zeros_like(a)  # no previous step yet
    active = _Active(a.size)
    for it in range(_LAGUERRE_STEPS):
        step, u, f = _laguerre_step(ct, n, rhs, x, top_nonzero)
        xnew = x - step
        dx = np.abs(step)
        done = (f == 0.0) | _converged(u, dx, dxold, xnew, dxold > 0.0 if it else None)
        d = active.finish(done)
        if d is not None:
            root[idx[d]] = np.where(f[d] == 0.0, x[d], xnew[d])
            if active.count == 0:
                break
            keep = active.compaction()
            if keep is not None:
                idx, xnew, dx, rhs, n = (_take(v, keep) for v in (idx, xnew, dx, rhs, n))
                ct = ct.take(keep, axis=1)
        x, dxold = xnew, dx
    return root


def _degree(deg: np.ndarray) -> np.ndarray | float:
    """Degrees as floats: one number when all are equal (cheaper in the arithmetic)."""
    if deg.size and deg.min() == deg.max():
        return float(deg[0])
    return deg.astype(float)


def _take(v: np.ndarray | float, keep: np.ndarray) -> np.ndarray | float:
    """``v[keep]``, or ``v`` itself for a number shared by all entries."""
    return v if isinstance(v, float) else v[keep]


class _Active:
    """Which entries of a vectorized iteration still run, and when to compact them.

    Converged entries keep being computed (their results are recorded once, when
    they converge) until enough of them have converged that gathering the rest
    into shorter arrays costs less than the arithmetic it saves. Entries are
    independent, so this does not change any result.
    """

    def __init__(self, size: int) -> None:
        self.pending = np.ones(size, dtype=bool)
        self.count = size

    def finish(self, done: np.ndarray) -> np.ndarray | None:
        """Indices of pending entries that are ``done`` now (they stop pending); None if none."""
        if not done.any():
            return None
        d = np.flatnonzero(done & self.pending)
        if d.size == 0:
            return None
        self.pending[d] = False
        self.count -= d.size
        return d

    def compaction(self) -> np.ndarray | None:
        """Indices to keep when compacting is worth it now (and it is done), else None."""
        size = self.pending.size
        if size - self.count < max(_COMPACT_FRACTION * size, _COMPACT_MIN):
            return None
        keep = np.flatnonzero(self.pending)
        self.pending = np.ones(keep.size, dtype=bool)
        return keep


def _solve_brackets(
    ct: np.ndarray,
    deg: np.ndarray,
    rhs: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    inc: np.ndarray,
) -> np.ndarray:
    """Root of ``p_i - rhs_i`` in ``(a_i, b_i)``, where it changes sign once.

    Safeguarded Laguerre iteration, vectorized: Laguerre's step (cubically
    convergent, and unlike Newton's not slowed down far from the roots of a
    polynomial) is taken when it stays in the bracket and at least halves the
    step before last (as in Numerical Recipes' ``rtsafe``) and is not the second
    step in a row to move ``x`` by more than half its value; otherwise the
    bracket is bisected, geometrically when it spans a large ratio. Converged
    entries leave the active set.

    Parameters
    ----------
    ct : ndarray, shape (K, m)
        Ascending coefficients, one column per bracket.
    deg : ndarray of int, shape (m,)
        Degree of each polynomial (>= 1).
    rhs, a, b : ndarray, shape (m,)
        Right-hand side and bracket ``0 <= a < b``.
    inc : ndarray of bool, shape (m,)
        Whether ``p`` increases over the bracket.

    Returns
    -------
    ndarray, shape (m,)
    """
    root = np.empty_like(a)
    idx = np.arange(a.size)
    n = _degree(deg)
    top_nonzero = bool(np.all(ct[-1] != 0.0))
    lo, hi = a, b
    shrink = np.full_like(a, 0.5)
    x = _start(lo, hi)
    dx = hi - lo
    dxold = dx
    was_big = np.zeros(a.shape, dtype=bool)
    was_ok = was_big.copy()
    active = _Active(a.size)
    for _ in range(_MAX_ITER):
        step, u, f = _laguerre_step(ct, n, rhs, x, top_nonzero)
        above = (f < 0.0) == inc  # where the root is above x
        # Move one end to x (lo <= x <= hi always holds).
        lo = np.where(above, x, lo)
        hi = np.where(above, hi, x)
        xnew = x - step
        # NaN or inf steps (f == 0, overflow) fail these tests and bisect. Two large
        # relative steps in a row mean a root far away (e.g. 1e-100 seen from 1):
        # bisection reaches it in far fewer, geometric, steps.
        size = np.abs(step)
        big = size > 0.5 * x
        ok = (xnew >= lo) & (xnew <= hi) & (xnew > 0.0) & (2.0 * size <= dxold)
        ok &= ~(big & was_big)
        was_big = big & ok
        bis = np.flatnonzero(~ok)
        if bis.size:
            xnew[bis] = _midpoint(lo[bis], hi[bis], shrink[bis])
            # Each bisection from 0 shrinks harder, so that tiny roots take few steps.
            z = bis[lo[bis] == 0.0]
            shrink[z] = np.maximum(shrink[z] ** 2, 1e-100)
        dxold, dx = dx, np.abs(xnew - x)
        hit = f == 0.0
        # A bisection step at rounding level means a bracket that small.
        converged = _converged(u, dx, dxold, xnew, was_ok)
        done = hit | np.where(ok, converged, dx <= 4.0 * _EPS * xnew)
        was_ok = ok
        d = active.finish(done)
        if d is not None:
            root[idx[d]] = np.where(hit[d], x[d], xnew[d])
            if active.count == 0:
                return root
            keep = active.compaction()
            if keep is not None:
                state = (idx, xnew, lo, hi, dx, dxold, shrink, rhs, inc, n, was_big, was_ok)
                idx, xnew, lo, hi, dx, dxold, shrink, rhs, inc, n, was_big, was_ok = (
                    _take(v, keep) for v in state
                )
                ct = ct.take(keep, axis=1)
        x = xnew
    # Not reached in practice; the bracket holds the root.
    rest = np.flatnonzero(active.pending)
    root[idx[rest]] = 0.5 * (lo[rest] + hi[rest])
    return root


def _midpoint(lo: np.ndarray, hi: np.ndarray, shrink: np.ndarray) -> np.ndarray:
    """Bisection point of ``[lo, hi]``, ``0 <= lo < hi``.

    Geometric mean for brackets spanning a large ratio, ``hi * shrink`` when
    ``lo == 0``, arithmetic mean otherwise.
    """
    geometric = np.sqrt(lo) * np.sqrt(hi)
    mid = np.where(hi > 4.0 * lo, geometric, 0.5 * (lo + hi))
    # Never 0 (underflow): roots below the smallest normal float are out of reach.
    from_zero = np.minimum(np.maximum(hi * shrink, _TINY), 0.5 * hi)
    return np.where(lo == 0.0, from_zero, mid)


def _start(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``_midpoint(lo, hi, 0.5)``, the first iterate, in fewer operations.

    With ``shrink = 0.5``, ``min(max(0.5 hi, tiny), 0.5 hi)`` is ``0.5 hi``.
    """
    mid = np.where(hi > 4.0 * lo, np.sqrt(lo) * np.sqrt(hi), 0.5 * (lo + hi))
    return np.where(lo == 0.0, 0.5 * hi, mid)


# -- feasible pieces -----------------------------------------------------------


def _touches(
    ct: np.ndarray, crit: np.ndarray, lower: np.ndarray, upper: np.ndarray, rtol: float
) -> np.ndarray:
    """Critical points where ``p`` meets a bound within tolerance, else NaN, shape (J, R)."""
    p = _polyval(ct, crit)
    tol = rtol * _polyval(np.abs(ct), crit)
    near = (np.abs(p - lower) <= tol) | (np.abs(p - upper) <= tol)
    return np.where(near, crit, np.nan)


def _pieces(
    ct: np.ndarray,
    cand: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    rtol: float,
    n_max: int | None,
) -> RowSets:
    """Feasible intervals from sorted candidate end points.

    Every candidate is feasible: it is a root of ``p - lower`` or ``p - upper``,
    or touches a bound. Between consecutive candidates ``p - lower`` and
    ``p - upper`` keep their signs, so one evaluation per gap decides it (with
    the touch tolerance). An
    interval starts at each candidate after an infeasible gap (or at 0 before a
    feasible first gap) and ends at each candidate before an infeasible gap
    (or at inf after a feasible last gap). The side of an end is the nearer
    bound there.

    Parameters
    ----------
    ct : ndarray, shape (K, R)
        Trimmed coefficients.
    cand : ndarray, shape (N, R)
        Sorted positive candidates per column, NaN-padded.
    lower, upper : ndarray, shape (R,)
        Bounds.
    rtol : float
        Touch tolerance, relative to ``sum_h |c_h| lam**h``.
    n_max : int or None
        Number of columns ``M`` of the output; None for one more than the most
        candidates of a column (enough: every interval starts at 0 or at one).

    Returns
    -------
    RowSets
    """
    n = cand.shape[1]
    valid = ~np.isnan(cand)
    count = np.sum(valid, axis=0)
    # Rows past the most candidates of any column are NaN everywhere (NaN sorts last).
    depth = int(count.max(initial=0))
    cand, valid = cand[:depth], valid[:depth]
    left = np.concatenate([np.zeros((1, n)), cand])  # gap j is (left[j], right[j])
    right = np.concatenate([cand, np.full((1, n), np.nan)])
    last = count * n + np.arange(n)  # flat index of the gap beyond each column's last candidate
    probe = 0.5 * (left + right)
    probe.reshape(-1)[last] = 2.0 * left.reshape(-1)[last] + 1.0
    pv = _polyval(ct, probe)
    # A gap where p is within round-off of a bound (between the close roots
    # around a near-tangential touch) cannot be resolved: it counts as feasible.
    # A row without candidates never meets a bound: its one gap is decided exactly.
    tol = np.where(count > 0, rtol, 0.0) * _polyval(np.abs(ct), probe)
    gap_ok = (pv >= lower - tol) & (pv <= upper + tol)
    gap_ok |= right - left <= _GAP_RTOL * right  # gaps of a few ulps (duplicate roots)
    starts = np.concatenate([gap_ok[:1], valid & ~gap_ok[:-1]])
    ends = np.concatenate([valid & ~gap_ok[1:], gap_ok.reshape(-1)[last][None]])

    # The side of every candidate at once, in the (J, R) layout (no gathers); the
    # start at 0 and the end at inf have none.
    pc = _polyval(ct, cand)
    side = (np.abs(pc - upper) < np.abs(pc - lower)).astype(np.int8)
    none = np.full((1, n), NO_BOUND, dtype=np.int8)
    width = depth + 1 if n_max is None else n_max
    out = _padded(n, width)
    flat, pos = _events(starts, width)
    _scatter(out.lo, pos, left, flat)
    _scatter(out.lo_side, pos, np.concatenate([none, side]), flat)
    out.valid.reshape(-1)[pos] = True
    flat, pos = _events(ends, width)
    _scatter(out.hi, pos, np.concatenate([cand, np.full((1, n), np.inf)]), flat)
    _scatter(out.hi_side, pos, np.concatenate([side, none]), flat)
    return out


def _events(mask: np.ndarray, width: int) -> tuple[np.ndarray, np.ndarray]:
    """True entries of a (J, R) mask: flat indices, and flat indices into (R, width).

    The k-th true entry of column ``r`` goes to entry ``[r, k]`` of the output.
    """
    rank = np.empty(mask.shape, dtype=np.int8)  # a loop over the few rows beats np.cumsum
    running = np.zeros(mask.shape[1], dtype=np.int8)
    for j in range(mask.shape[0]):
        running += mask[j]
        rank[j] = running
    flat = np.flatnonzero(mask)
    return flat, _column(flat, mask.shape[1]) * width + (rank.reshape(-1)[flat] - 1)


def _column(flat: np.ndarray, n: int) -> np.ndarray:
    """Column of flat indices into an array of ``n`` columns (faster than ``flat % n``)."""
    return flat - flat // n * n


def _scatter(out: np.ndarray, pos: np.ndarray, values: np.ndarray, flat: np.ndarray) -> None:
    """``out.flat[pos] = values.flat[flat]`` for C-contiguous arrays."""
    out.reshape(-1)[pos] = values.reshape(-1)[flat]


# -- intersection ----------------------------------------------------------------


def _sweep(rows: RowSets, group: np.ndarray, n_groups: int) -> list[Bound]:
    """Per-group intersection, sweeping batches of whole groups of at most ~_SWEEP_ROWS rows.

    Groups do not interact, so sweeping them in batches gives the same bounds
    while the temporaries (some 100 bytes per interval) stay bounded.
    """
    if rows.n_rows <= _SWEEP_ROWS or n_groups <= 1:
        return _sweep_all(rows, group, n_groups)
    order = np.argsort(group, kind="stable")  # rows by group, in row order within each
    cuts = np.searchsorted(group[order], np.arange(n_groups + 1))
    out: list[Bound] = []
    start = 0
    while start < n_groups:
        stop = int(np.searchsorted(cuts, cuts[start] + _SWEEP_ROWS, side="right")) - 1
        stop = min(max(stop, start + 1), n_groups)
        sel = order[cuts[start] : cuts[stop]]  # increasing within each group: ties keep
        sub = RowSets(*(getattr(rows, name).take(sel, axis=0) for name in _FIELDS))  # lowest row
        for b in _sweep_all(sub, group[sel] - start, stop - start):
            lo_row = np.where(b.lo_row >= 0, sel[b.lo_row], -1)
            hi_row = np.where(b.hi_row >= 0, sel[b.hi_row], -1)
            out.append(Bound(b.set, lo_row, hi_row, b.lo_side, b.hi_side))
        start = stop
    return out


def _sweep_all(rows: RowSets, group: np.ndarray, n_groups: int) -> list[Bound]:
    """Per-group intersection by a sweep over interval start and end events."""
    r, m = np.nonzero(rows.valid)
    row = np.concatenate([r, r])
    pos = np.concatenate([rows.lo[r, m], rows.hi[r, m]])
    side = np.concatenate([rows.lo_side[r, m], rows.hi_side[r, m]]).astype(np.intp)
    is_end = np.repeat([False, True], r.size)
    need = np.bincount(group, minlength=n_groups)
    return _intersect_events(pos, is_end, 4 * row + side + 1, group[row], need)


def _intersect_bounds(bounds: list[Bound]) -> Bound:
    """Intersection of the sets of several bounds, with the provenance of its ends.

    The same as intersecting all their rows as one group: an end of the result
    is an end of every set it meets there, and each set reports the lowest of
    its rows ending there, so the lowest over those sets is the lowest row.
    This avoids a second sweep over all rows.
    """
    lo = np.concatenate([b.set.lo for b in bounds] or [np.zeros(0)])
    hi = np.concatenate([b.set.hi for b in bounds] or [np.zeros(0)])
    code = np.concatenate(
        [4 * b.lo_row + b.lo_side + 1 for b in bounds]
        + [4 * b.hi_row + b.hi_side + 1 for b in bounds]
        + [np.zeros(0, dtype=np.intp)]
    )
    is_end = np.repeat([False, True], lo.size)
    group = np.zeros(2 * lo.size, dtype=np.intp)
    (out,) = _intersect_events(
        np.concatenate([lo, hi]), is_end, code, group, np.array([len(bounds)])
    )
    return out


def _intersect_events(
    pos: np.ndarray, is_end: np.ndarray, code: np.ndarray, group: np.ndarray, need: np.ndarray
) -> list[Bound]:
    """Per-group intersection of members' disjoint closed intervals, as a sweep.

    Parameters
    ----------
    pos, is_end : ndarray, shape (E,)
        Position and kind (start or end) of every interval end.
    code : ndarray of int, shape (E,)
        ``4 * row + side + 1`` of the row and bound defining that end.
    group : ndarray of int, shape (E,)
        Group of each event.
    need : ndarray of int, shape (G,)
        Number of members of each group (each with disjoint intervals).
    """
    n_groups = need.size
    # Sort by (group, position, start before end): closed sets that touch share a
    # point. Positions are >= 0, so their bits sort like them; (bits << 1) | is_end
    # is one integer key (and maps -0.0 to 0).
    key = (pos.view(np.uint64) << np.uint64(1)) | is_end.astype(np.uint64)
    order = np.argsort(key)
    if n_groups > 1:
        g_dtype = np.int16 if n_groups <= np.iinfo(np.int16).max else np.intp
        order = order[np.argsort(group[order].astype(g_dtype), kind="stable")]
    pos, is_end, code, g = pos[order], is_end[order], code[order], group[order]
    # Each member's intervals are disjoint, so the count reaches the group size only
    # when every member is in, and the very next event is an end.
    count = np.cumsum(1 - 2 * is_end.astype(np.intp))
    i = np.flatnonzero(~is_end & (count == need[g]))
    # Runs of tied events (same group, position and kind): the end of the result is
    # defined by each of their rows; report the lowest one.
    new = np.ones(pos.size, dtype=bool)
    new[1:] = (g[1:] != g[:-1]) | (pos[1:] != pos[:-1]) | (is_end[1:] != is_end[:-1])
    run = np.cumsum(new) - 1
    best = np.minimum.reduceat(code, np.flatnonzero(new)) if pos.size else code
    lo_code, hi_code = best[run[i]], best[run[i + 1]]
    lo, hi = pos[i], pos[i + 1]
    lo_row = np.where(lo == 0.0, -1, lo_code // 4)
    hi_row = np.where(hi == np.inf, -1, hi_code // 4)
    lo_side = np.where(lo == 0.0, NO_BOUND, lo_code % 4 - 1).astype(np.int8)
    hi_side = np.where(hi == np.inf, NO_BOUND, hi_code % 4 - 1).astype(np.int8)

    # The pieces of a group are sorted and disjoint (starts sort before ends), so
    # the sets are built without re-validation: this loop runs once per group.
    cuts = np.searchsorted(g[i], np.arange(n_groups + 1)).tolist()
    empty = need == 0
    out = []
    for k in range(n_groups):
        if empty[k]:
            none = np.full(1, -1)
            no_side = np.full(1, NO_BOUND, dtype=np.int8)
            full = IntervalSet._unchecked(np.zeros(1), np.full(1, np.inf))
            out.append(Bound(full, none, none.copy(), no_side, no_side.copy()))
            continue
        a, b = cuts[k], cuts[k + 1]
        piece = IntervalSet._unchecked(lo[a:b].copy(), hi[a:b].copy())
        out.append(Bound(piece, lo_row[a:b], hi_row[a:b], lo_side[a:b], hi_side[a:b]))
    return out
