"""Exact feasible sets of banded polynomial inequalities in the time-scaling factor.

Row ``r`` asks for every ``lam > 0`` with ``lower[r] <= p_r(lam) <= upper[r]``,
where ``p_r`` has degree at most 12. :func:`solve_rows` returns each row's set as
a fixed number of padded intervals, for many rows at once, and
:func:`intersect_rows` intersects the row sets of each group and tells which
row defines each end of the result.

Method
------
Roots come from a derivative cascade (:mod:`dynscale._roots`) instead of
companion-matrix eigenvalues (which are slow in batches, and lose near-double
roots to complex pairs): the real roots of ``p''`` (closed form) cut ``(0, B)``
into pieces on which ``p'`` is monotone, every sign change of ``p'`` on a piece
is found by a bracketed Halley iteration (safeguarded), and the resulting critical points
cut ``(0, B)`` into pieces on which ``p`` is monotone, where the roots of
``p - lower`` and ``p - upper`` are found the same way. ``B`` bounds the
positive roots. So no sign change is missed, roots are accurate to a few ulps,
and a bound touched tangentially shows up as a critical point where ``p`` meets
the bound. Each gap between consecutive candidates is then feasible or not as a
whole, which one evaluation decides.

Rows of degree above 4 (the motor torque of a nonlinear spring has degree 8 or 12) run
the cascade recursively: ``p^(k)`` is monotone between the roots of ``p^(k+1)``, and it
goes only as deep as Descartes' rule needs (a level whose coefficients change sign at
most once has at most one positive root, bracketed on ``(0, B)`` directly). The rules
on round-off, touches and the unit of λ are the same.

Each row is solved start to end by one compiled kernel (:func:`dynscale._roots.row_sets`),
which reads the coefficients plane by plane and writes the sets straight into the result;
the compact solve writes two columns and solves the rare rows with more intervals again,
wider.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dynscale.intervals import IntervalSet

from ._checks import as_float_array, is_int, is_real
from ._memory import RECYCLED_BYTES, mapped_zeros
from ._numba import njit, run_chunks
from ._roots import MAX_DEGREE, row_sets, row_sets_high
from .errors import InputError, InputTypeError

__all__ = ["LOWER", "NO_BOUND", "UPPER", "Bound", "RowSets", "intersect_rows", "solve_rows"]

#: Side codes in :class:`RowSets` and :class:`Bound`.
LOWER: int = 0
UPPER: int = 1
NO_BOUND: int = -1

_COMPACT = 2  # columns that solve_compact solves every row into
#: Rows of one task on a thread of its own (see _numba.run_chunks).
CHUNK_ROWS = 1 << 16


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

    @classmethod
    def empty(cls, rows: int, width: int) -> RowSets:
        """``rows`` rows of ``width`` columns, none holding an interval (to be filled).

        Examples
        --------
        >>> RowSets.empty(2, 3).row(1).is_empty
        True
        """
        return cls(
            np.full((rows, width), np.nan),
            np.full((rows, width), np.nan),
            np.zeros((rows, width), dtype=bool),
            np.full((rows, width), NO_BOUND, dtype=np.int8),
            np.full((rows, width), NO_BOUND, dtype=np.int8),
        )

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
        ``lam**h``), ``0 <= D <= 12``. Leading coefficients that are zero or below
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
    sets, _ = _solve(c, lo_b, hi_b, touch_rtol, max(1, 3 * (c.shape[1] - 1) - 1), lam_unit)
    return sets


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
    if not is_int(n_groups) or n_groups < 0:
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
    return _sweep(rows, g, int(n_groups))


# -- package-internal solving (shared with scaling and _rows) ---------------


def solve_compact(
    coeffs, lower, upper, *, touch_rtol: float = 1e-12, lam_unit: float = 1.0
) -> RowSets:
    """:func:`solve_rows` with only as many columns as the most intervals of any row.

    Package-internal (not in ``__all__``).
    The same row sets, for callers that keep them to intersect
    (not to index by column): most rows have one or two intervals out of the
    ``3 * D - 1`` columns, so this takes a fraction of the memory, and it never
    holds the padded width.
    """
    c, lo_b, hi_b = _check_solve(coeffs, lower, upper, touch_rtol, lam_unit)
    # Solved into two columns (most rows need one or two); the rows with more intervals are
    # solved again into as many columns as the most of them: the sets exist once, and
    # never at the padded width.
    sets, count = _solve(c, lo_b, hi_b, touch_rtol, _COMPACT, lam_unit)
    need = max(1, int(count.max(initial=0)))
    if need < _COMPACT:
        return RowSets(*(getattr(sets, f)[:, :need].copy() for f in _FIELDS))
    if need == _COMPACT:
        return sets
    more = np.flatnonzero(count > _COMPACT)
    extra, _ = _solve(c[more], lo_b[more], hi_b[more], touch_rtol, need, lam_unit)
    wide = RowSets.empty(c.shape[0], need)
    for name in _FIELDS:
        column = getattr(wide, name)
        column[:, :_COMPACT] = getattr(sets, name)
        column[more] = getattr(extra, name)
    return wide


# -- input checks and preprocessing ------------------------------------------


def _check_rows(coeffs, lower, upper) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Validated ``coeffs`` (R, D + 1) and ``lower``, ``upper`` (R,) as float arrays."""
    c = as_float_array("coeffs", coeffs)
    if c.ndim != 2 or not 1 <= c.shape[1] <= MAX_DEGREE + 1:
        raise InputError(
            f"coeffs: expected a 2-D array with 1 to {MAX_DEGREE + 1} columns, got shape {c.shape}"
        )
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
        if not is_real(value):
            raise InputTypeError(f"{name}: expected a number {low}, got {value!r}")
    if not touch_rtol >= 0.0:
        raise InputError(f"touch_rtol: expected a number >= 0, got {touch_rtol}")
    if not 0.0 < lam_unit < np.inf:
        raise InputError(f"lam_unit: expected a finite number > 0, got {lam_unit}")
    return c, lo, hi


def _solve(
    c: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    rtol: float,
    width: int,
    lam_unit: float = 1.0,
) -> tuple[RowSets, np.ndarray]:
    """Row sets in ``width`` columns (a row's first ``width`` intervals) and the number of
    intervals of each row, on checked inputs (the compiled row kernel).

    The kernel reads the coefficients plane by plane, ``(D + 1, R)``: coefficients stored
    that way (the λ-polynomials) are not copied.
    """
    n, k = c.shape
    # Every entry is written by the kernel. Past what the C library recycles, small-page
    # maps (see dynscale._memory), not numpy's huge pages: at 10⁶ Panda samples 224 MB
    # taken fresh on every call.
    big = RECYCLED_BYTES
    out = RowSets(
        mapped_zeros((n, width), least=big),
        mapped_zeros((n, width), least=big),
        mapped_zeros((n, width), bool, big),
        mapped_zeros((n, width), np.int8, big),
        mapped_zeros((n, width), np.int8, big),
    )
    count = mapped_zeros((n,), np.int8, big)  # at most 3 * 12 - 1 intervals
    planes = np.ascontiguousarray(c.T, dtype=float)
    lower, upper = np.ascontiguousarray(lower), np.ascontiguousarray(upper)
    unit_pow = float(lam_unit) ** np.arange(k)
    # Quartics (every linear-spring problem) by the kernel that holds a row in registers;
    # higher degrees (nonlinear compliance) by the cascade of any depth.
    args = (planes, lower, upper, float(rtol), unit_pow, *_arrays(out), count)
    if k <= 5:  # rows solved alone: chunks of them on threads (the same sets)
        run_chunks(row_sets, args, n, CHUNK_ROWS)
    else:
        row_sets_high(*args)
    return out, count


def _arrays(
    sets: RowSets,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The arrays of a RowSets, in the order of ``_FIELDS``."""
    return sets.lo, sets.hi, sets.valid, sets.lo_side, sets.hi_side


# -- intersection ----------------------------------------------------------------


def _sweep(rows: RowSets, group: np.ndarray, n_groups: int) -> list[Bound]:
    """Per-group intersection: each group's row sets intersected in row order (compiled).

    The lowest row on ties comes for free: a row only takes over an end that it moves.
    Groups do not interact, so the memory beyond the result is one group's running set.
    """
    # C-contiguous inputs of fixed types: the kernel is compiled once, for these (groups as
    # int32: the rows' sample and joint indices are, and are then not copied).
    g = np.ascontiguousarray(group, dtype=np.int32 if n_groups < 2**31 else np.intp)
    arrays = [
        np.ascontiguousarray(getattr(rows, f), dtype=t)
        for f, t in zip(_FIELDS, (float, float, bool, np.int8, np.int8), strict=True)
    ]
    lo_in, hi_in, valid, lo_side_in, hi_side_in = arrays
    # The rows in group order: int32 where they fit (2.8 MB less at the peak of a 10⁵-sample
    # Panda scale(), where every result array is held).
    n_rows = g.shape[0]
    order = np.empty(n_rows, dtype=np.int32 if n_rows < 2**31 else np.intp)
    lo, hi, lo_row, hi_row, lo_side, hi_side, cuts, start = _intersect_groups(
        lo_in, hi_in, valid, lo_side_in, hi_side_in, g, int(n_groups), order
    )
    lo_row = np.where(lo == 0.0, -1, lo_row)
    hi_row = np.where(hi == np.inf, -1, hi_row)
    lo_side = np.where(lo == 0.0, NO_BOUND, lo_side).astype(np.int8)
    hi_side = np.where(hi == np.inf, NO_BOUND, hi_side).astype(np.int8)
    empty = start[1:] == start[:-1]  # groups without rows
    return _group_bounds(empty, cuts.tolist(), lo, hi, lo_row, hi_row, lo_side, hi_side)


@njit(cache=True)
def _grow(x, size):
    """``x`` copied into an array twice as long (at least ``size``)."""
    out = np.empty(max(2 * x.size, size), dtype=x.dtype)
    # Loops, here and below, not slice assignments: numba compiles the shape-mismatch error
    # path of a slice assignment, with its string formatting (seconds of a cold compile).
    for i in range(x.size):
        out[i] = x[i]
    return out


@njit(cache=True)
def _intersect_groups(lo, hi, valid, lo_side, hi_side, group, n_groups, order):
    """Intersection of the row sets of each group, with the row and side of every end
    (``order``: scratch of one index per row).

    Rows of a group are taken in increasing order (a stable counting sort by group); the
    running intersection meets each row's intervals in one merge, and an end moves to
    the row only where that row's end is strictly inside: on ties the lower row keeps
    it. Returns flat arrays of the groups' intervals, ``cuts`` (n_groups + 1,) where each
    group's intervals start, and ``start`` (n_groups + 1,) where each group's rows do (in
    the order by group).
    """
    n_rows = lo.shape[0]
    start = np.zeros(n_groups + 1, dtype=np.intp)
    for r in range(n_rows):
        start[group[r] + 1] += 1
    for k in range(n_groups):
        start[k + 1] += start[k]
    fill = start[:-1].copy()
    for r in range(n_rows):
        order[fill[group[r]]] = r
        fill[group[r]] += 1
    cur = np.empty((2, 4, 16))  # [running, next] x [lo, hi, lo_row, hi_row]
    cur_side = np.empty((2, 2, 16), dtype=np.int8)
    res = np.empty(max(16, n_groups))
    res_hi, res_lo_row, res_hi_row = np.empty_like(res), np.empty_like(res), np.empty_like(res)
    res_lo_side = np.empty(res.size, dtype=np.int8)
    res_hi_side = np.empty(res.size, dtype=np.int8)
    cuts = np.zeros(n_groups + 1, dtype=np.intp)
    n_out = 0
    for k in range(n_groups):
        a, n_cur = _merge_group(
            lo, hi, valid, lo_side, hi_side, order[start[k] : start[k + 1]], cur, cur_side
        )
        while a < 0:  # the running set outgrew the buffers (rare): again, in larger ones
            cur = np.empty((2, 4, n_cur))
            cur_side = np.empty((2, 2, n_cur), dtype=np.int8)
            a, n_cur = _merge_group(
                lo, hi, valid, lo_side, hi_side, order[start[k] : start[k + 1]], cur, cur_side
            )
        if n_out + n_cur > res.size:
            size = n_out + n_cur
            res, res_hi = _grow(res, size), _grow(res_hi, size)
            res_lo_row, res_hi_row = _grow(res_lo_row, size), _grow(res_hi_row, size)
            res_lo_side, res_hi_side = _grow(res_lo_side, size), _grow(res_hi_side, size)
        for j in range(n_cur):
            res[n_out], res_hi[n_out] = cur[a, 0, j], cur[a, 1, j]
            res_lo_row[n_out], res_hi_row[n_out] = cur[a, 2, j], cur[a, 3, j]
            res_lo_side[n_out], res_hi_side[n_out] = cur_side[a, 0, j], cur_side[a, 1, j]
            n_out += 1
        cuts[k + 1] = n_out
    return (
        res[:n_out],
        res_hi[:n_out],
        res_lo_row[:n_out].astype(np.intp),
        res_hi_row[:n_out].astype(np.intp),
        res_lo_side[:n_out],
        res_hi_side[:n_out],
        cuts,
        start,
    )


@njit(cache=True)
def _merge_group(lo, hi, valid, lo_side, hi_side, rows, cur, cur_side):
    """The intersection of the sets of ``rows``, taken in order, in ``cur`` and ``cur_side``
    (see :func:`_intersect_groups`): ``(a, n)``, the buffer ``a`` that holds it and its
    number of intervals; ``(-1, size)`` when the buffers need ``size`` columns.

    A function of its own so that the buffers are never reassigned in the loop over rows
    (which would make numba count references on every row).
    """
    width = lo.shape[1]
    cap = cur.shape[2]
    n_cur = -1  # no row yet
    a = 0
    for r in rows:
        n_row = 0
        while n_row < width and valid[r, n_row]:
            n_row += 1
        if n_cur == -1:
            if n_row > cap:
                return -1, 2 * n_row
            for j in range(n_row):
                cur[a, 0, j], cur[a, 1, j] = lo[r, j], hi[r, j]
                cur[a, 2, j], cur[a, 3, j] = r, r
                cur_side[a, 0, j], cur_side[a, 1, j] = lo_side[r, j], hi_side[r, j]
            n_cur = n_row
            continue
        if n_cur + n_row > cap:
            return -1, 2 * (n_cur + n_row)
        b = 1 - a
        i = j = n = 0
        while i < n_cur and j < n_row:
            a_lo, a_hi, b_lo, b_hi = cur[a, 0, i], cur[a, 1, i], lo[r, j], hi[r, j]
            if b_lo > a_lo:
                cur[b, 0, n], cur[b, 2, n], cur_side[b, 0, n] = b_lo, r, lo_side[r, j]
            else:
                cur[b, 0, n], cur[b, 2, n] = a_lo, cur[a, 2, i]
                cur_side[b, 0, n] = cur_side[a, 0, i]
            if b_hi < a_hi:
                cur[b, 1, n], cur[b, 3, n], cur_side[b, 1, n] = b_hi, r, hi_side[r, j]
            else:
                cur[b, 1, n], cur[b, 3, n] = a_hi, cur[a, 3, i]
                cur_side[b, 1, n] = cur_side[a, 1, i]
            if cur[b, 0, n] <= cur[b, 1, n]:
                n += 1
            if a_hi < b_hi:
                i += 1
            elif b_hi < a_hi:
                j += 1
            else:
                i += 1
                j += 1
        a, n_cur = b, n
    return a, max(n_cur, 0)


def intersect_bounds(bounds: list[Bound]) -> Bound:
    """Intersection of the sets of several bounds, with the provenance of its ends.

    Package-internal (not in ``__all__``).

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
    return _group_bounds(need == 0, cuts, lo, hi, lo_row, hi_row, lo_side, hi_side)


def _group_bounds(
    empty: np.ndarray,
    cuts: list[int],
    lo: np.ndarray,
    hi: np.ndarray,
    lo_row: np.ndarray,
    hi_row: np.ndarray,
    lo_side: np.ndarray,
    hi_side: np.ndarray,
) -> list[Bound]:
    """One Bound per group from the flat pieces ``cuts[k]:cuts[k + 1]``; a group without
    rows is unbounded, (0, ∞) with no row setting it. The pieces of a group are sorted and
    disjoint, so the sets are built without re-validation."""
    out = []
    for k in range(len(empty)):
        if empty[k]:
            none = np.full(1, -1)
            no_side = np.full(1, NO_BOUND, dtype=np.int8)
            full = IntervalSet.from_valid(np.zeros(1), np.full(1, np.inf))
            out.append(Bound(full, none, none.copy(), no_side, no_side.copy()))
            continue
        a, b = cuts[k], cuts[k + 1]
        piece = IntervalSet.from_valid(lo[a:b].copy(), hi[a:b].copy())
        out.append(Bound(piece, lo_row[a:b], hi_row[a:b], lo_side[a:b], hi_side[a:b]))
    return out
