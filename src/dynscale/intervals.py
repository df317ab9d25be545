"""Finite unions of closed intervals of the time-scaling factor ``lam > 0``.

An :class:`IntervalSet` is the exact feasible set of ``lam`` for one constraint
or for an intersection of constraints. ``lam = 0`` is never a member: an
interval whose lower end is ``0`` is open there, ``(0, hi]``.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from decimal import ROUND_CEILING, ROUND_FLOOR, Decimal

import numpy as np

from ._checks import as_float_array, is_int
from .errors import InputError, InputTypeError

__all__ = ["IntervalSet", "format_inward"]


def _fmt(x: float, exact: bool) -> str:
    if x == np.inf:
        return "∞"
    if x == 0.0:
        return "0"
    return repr(float(x)) if exact else f"{x:.6g}"


def _rounded(x: float, end: str, digits: int) -> float:
    """``x`` rounded to ``digits`` significant digits toward the inside of its interval."""
    nearest = float(f"{x:.{digits}g}")
    if (nearest >= x) if end == "lower" else (nearest <= x):
        return nearest  # reads back as a member already (3.1 is the float 3.1)
    d = Decimal(float(x))  # exact
    step = Decimal(1).scaleb(d.adjusted() - digits + 1)
    r = d.quantize(step, rounding=ROUND_CEILING if end == "lower" else ROUND_FLOOR)
    # The float nearest to r is on the same side of x as r (x is a float itself).
    return float(r)


def format_inward(x: float, end: str, digits: int = 6, *, other: float | None = None) -> str:
    """A λ end in ``digits`` significant digits, rounded toward the inside of its interval.

    A lower end is rounded up and an upper end down, so that the printed number, read
    back, is still a member of the set (``verify`` at a printed λ_max meets the limits).
    0 and ∞ print as they are.

    Parameters
    ----------
    x : float
        The end, ``0 <= x <= inf``.
    end : {"lower", "upper"}
        Which end of its interval ``x`` is.
    digits : int
        Significant digits, 1 to 17.
    other : float, optional
        The other end of ``x``'s interval. Rounding inward by ``digits`` digits can
        step over it (an interval narrower than the rounding step, such as an island
        ``[2939.0272, 2939.0274]`` whose upper end would print as 2939.02): then as many
        more digits are used as it takes for the printed number to stay in the interval.

    Examples
    --------
    >>> format_inward(1.9749668, "upper"), format_inward(1.9749668, "lower")
    ('1.97496', '1.97497')
    >>> format_inward(float("inf"), "upper"), format_inward(2.5, "upper")
    ('∞', '2.5')
    >>> format_inward(2939.0274, "upper", other=2939.0272)
    '2939.0274'
    """
    if end not in ("lower", "upper"):
        raise InputError(f"end: expected 'lower' or 'upper', got {end!r}")
    if not is_int(digits):
        raise InputTypeError(f"digits: expected an int, got {digits!r}")
    if not 1 <= digits <= 17:
        raise InputError(f"digits: expected 1 to 17, got {digits}")
    x = float(x)
    if x == np.inf or x == 0.0:
        return _fmt(x, exact=False)
    for d in range(digits, 17):
        r = _rounded(x, end, d)
        if other is None or (r <= other if end == "lower" else r >= other):
            return f"{r:.{d}g}"
    return _fmt(x, exact=True)


def _merge(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sort closed intervals and merge those that overlap or touch.

    Parameters
    ----------
    lo, hi : ndarray, shape (k,)
        Valid intervals (``0 <= lo <= hi``, ``hi > 0``), in any order.

    Returns
    -------
    lo, hi : ndarray, shape (j,)
        Disjoint sorted intervals with the same union.
    """
    if lo.size == 0:
        return lo, hi
    order = np.argsort(lo, kind="stable")
    lo, hi = lo[order], hi[order]
    reach = np.maximum.accumulate(hi)
    # A new interval starts where it begins strictly after all previous ones end.
    starts = np.ones(lo.size, dtype=bool)
    starts[1:] = lo[1:] > reach[:-1]
    first = np.flatnonzero(starts)
    last = np.append(first[1:] - 1, lo.size - 1)
    return lo[first], reach[last]


@dataclass(frozen=True, eq=False)
class IntervalSet:
    """Disjoint, sorted, closed intervals within ``(0, inf)``.

    Parameters
    ----------
    lo, hi : array_like, shape (k,)
        Interval ends with ``0 <= lo[i] <= hi[i]``, ``hi[i] > 0`` and
        ``hi[i] < lo[i + 1]``. ``lo[i] == 0`` means the interval is open at 0;
        ``hi[i] == inf`` means it is unbounded above. ``lo == hi`` is an
        isolated point. Use :meth:`from_pairs` for unsorted or overlapping input.

    Examples
    --------
    >>> s = IntervalSet.from_pairs([(3.1, 4.2), (0.0, 2.5365)])
    >>> print(s)
    (0, 2.5365] ∪ [3.1, 4.2]
    >>> 2.0 in s, 3.0 in s, 0.0 in s
    (True, False, False)
    >>> print(s & IntervalSet.from_pairs([(2.0, None)]))
    [2, 2.5365] ∪ [3.1, 4.2]
    """

    lo: np.ndarray
    hi: np.ndarray

    def __post_init__(self) -> None:
        lo = np.array(self.lo, dtype=float) + 0.0  # copies, and makes -0.0 into 0.0
        hi = np.array(self.hi, dtype=float) + 0.0
        if lo.ndim != 1 or hi.shape != lo.shape:
            raise InputError(
                f"intervals: expected lo and hi of equal 1-D shape, got {lo.shape} and {hi.shape}"
            )
        _check_pairs(lo, hi)
        if np.any(hi[:-1] >= lo[1:]):
            i = int(np.flatnonzero(hi[:-1] >= lo[1:])[0])
            raise InputError(
                "intervals: expected sorted disjoint intervals, got "
                f"({lo[i]}, {hi[i]}) before ({lo[i + 1]}, {hi[i + 1]})"
            )
        lo.flags.writeable = False
        hi.flags.writeable = False
        object.__setattr__(self, "lo", lo)
        object.__setattr__(self, "hi", hi)

    # -- constructors -------------------------------------------------------

    @classmethod
    def empty(cls) -> IntervalSet:
        """The empty set.

        Examples
        --------
        >>> print(IntervalSet.empty())
        ∅
        """
        return cls(np.empty(0), np.empty(0))

    @classmethod
    def positive(cls) -> IntervalSet:
        """All of ``(0, inf)``.

        Examples
        --------
        >>> print(IntervalSet.positive())
        (0, ∞)
        """
        return cls(np.zeros(1), np.full(1, np.inf))

    @classmethod
    def from_pairs(cls, pairs: Iterable[tuple[float, float | None]]) -> IntervalSet:
        """Build a set from ``(lo, hi)`` pairs, merging overlapping or touching ones.

        Parameters
        ----------
        pairs : iterable of (float, float or None)
            Closed intervals ``[lo, hi]`` with ``0 <= lo <= hi``; ``hi`` may be
            ``inf`` or ``None`` (unbounded). ``lo == 0`` means open at 0, so
            ``(0, 0)`` is empty and dropped.

        Returns
        -------
        IntervalSet

        Raises
        ------
        ValueError
            If a pair is malformed, contains NaN, has ``lo > hi``, ``lo < 0``
            or ``lo == inf``.

        Examples
        --------
        >>> print(IntervalSet.from_pairs([(1, 2), (2, 3), (5, None), (0, 0)]))
        [1, 3] ∪ [5, ∞)
        >>> IntervalSet.from_pairs([(2.0, 1.0)])
        Traceback (most recent call last):
        ...
        dynscale.errors.InputError: intervals: expected lo <= hi, got (2.0, 1.0)
        """
        los, his = [], []
        for pair in pairs:
            try:
                a, b = pair
            except (TypeError, ValueError):
                raise InputError(f"intervals: expected (lo, hi) pairs, got {pair!r}") from None
            los.append(float(a))
            his.append(np.inf if b is None else float(b))
        lo, hi = np.array(los, dtype=float), np.array(his, dtype=float)
        _check_pairs(lo, hi, allow_empty_at_zero=True)
        keep = hi > 0.0
        return cls(*_merge(lo[keep], hi[keep]))

    @classmethod
    def from_valid(cls, lo: np.ndarray, hi: np.ndarray) -> IntervalSet:
        """Wrap float arrays already known to be valid: sorted, disjoint, within (0, inf).

        No checks and no copies (the fast path of the solvers, which build valid sets):
        the arrays are made read-only in place; the caller must not keep writable
        references to them.

        Examples
        --------
        >>> print(IntervalSet.from_valid(np.array([1.0]), np.array([2.0])))
        [1, 2]
        """
        obj = object.__new__(cls)
        lo.flags.writeable = False
        hi.flags.writeable = False
        object.__setattr__(obj, "lo", lo)
        object.__setattr__(obj, "hi", hi)
        return obj

    _unchecked = from_valid  # the former private name

    # -- properties ---------------------------------------------------------

    @property
    def is_empty(self) -> bool:
        """True when the set has no element."""
        return self.lo.size == 0

    @property
    def finite_ends(self) -> np.ndarray:
        """The ends other than 0 and ∞, in order (the λ a limit pins down).

        Examples
        --------
        >>> IntervalSet.from_pairs([(0, 2), (4, None)]).finite_ends.tolist()
        [2.0, 4.0]
        """
        ends = np.column_stack([self.lo, self.hi]).ravel()
        return ends[(ends > 0) & np.isfinite(ends)]

    @property
    def inf(self) -> float:
        """Greatest lower bound (``0.0`` when open at 0).

        Raises
        ------
        ValueError
            If the set is empty.
        """
        if self.is_empty:
            raise InputError("empty set has no inf")
        return float(self.lo[0])

    @property
    def sup(self) -> float:
        """Least upper bound (``inf`` when unbounded).

        Raises
        ------
        ValueError
            If the set is empty.

        Examples
        --------
        >>> IntervalSet.from_pairs([(1, 2), (4, 5)]).sup
        5.0
        """
        if self.is_empty:
            raise InputError("empty set has no sup")
        return float(self.hi[-1])

    # -- algebra ------------------------------------------------------------

    def __and__(self, other: IntervalSet) -> IntervalSet:
        """Intersection.

        Examples
        --------
        >>> a = IntervalSet.from_pairs([(0, 2), (3, 4)])
        >>> print(a & IntervalSet.from_pairs([(2, 3.5)]))
        [2, 2] ∪ [3, 3.5]
        """
        if not isinstance(other, IntervalSet):
            return NotImplemented
        n1, n2 = len(self), len(other)
        pos = np.concatenate([self.lo, other.lo, self.hi, other.hi])
        is_end = np.repeat([False, True], n1 + n2)
        # Starts before ends at equal positions: closed intervals that touch share a point.
        order = np.lexsort((is_end, pos))
        pos, is_end = pos[order], is_end[order]
        count = np.cumsum(np.where(is_end, -1, 1))
        first = np.flatnonzero(~is_end & (count == 2))
        return IntervalSet(pos[first], pos[first + 1])

    def __or__(self, other: IntervalSet) -> IntervalSet:
        """Union.

        Examples
        --------
        >>> a = IntervalSet.from_pairs([(0, 2), (3, 4)])
        >>> print(a | IntervalSet.from_pairs([(2, 3)]))
        (0, 4]
        """
        if not isinstance(other, IntervalSet):
            return NotImplemented
        lo = np.concatenate([self.lo, other.lo])
        hi = np.concatenate([self.hi, other.hi])
        return IntervalSet(*_merge(lo, hi))

    def __contains__(self, lam: object) -> bool:
        arr = as_float_array("lam", lam)
        if arr.ndim != 0:
            raise InputError(f"lam: expected one number (contains() tests arrays), got {arr.shape}")
        x = float(arr)
        if not 0.0 < x < np.inf:
            return False
        i = int(np.searchsorted(self.lo, x, side="right")) - 1
        return i >= 0 and x <= self.hi[i]

    def contains(self, lam: np.ndarray) -> np.ndarray:
        """Vectorized membership test.

        Parameters
        ----------
        lam : float or array_like, any shape
            Values to test (0, inf and NaN are never members).

        Returns
        -------
        ndarray of bool, the shape of ``lam`` (0-d for a number)

        Examples
        --------
        >>> IntervalSet.from_pairs([(0, 1), (2, 2)]).contains([0.0, 0.5, 1.5, 2.0])
        array([False,  True, False,  True])
        >>> bool(IntervalSet.from_pairs([(0, 1)]).contains(1.0))
        True
        """
        x = as_float_array("lam", lam)
        flat = x.reshape(-1)
        i = np.searchsorted(self.lo, flat, side="right") - 1
        inside = (i >= 0) & (flat > 0.0) & (flat < np.inf)
        inside[inside] = flat[inside] <= self.hi[i[inside]]
        return inside.reshape(x.shape)

    # -- container protocol and output --------------------------------------

    def __len__(self) -> int:
        return int(self.lo.size)

    def __iter__(self) -> Iterator[tuple[float, float]]:
        return iter(zip(self.lo.tolist(), self.hi.tolist(), strict=True))

    def to_list(self) -> list[list[float | None]]:
        """JSON-ready list of ``[lo, hi]`` pairs, ``hi`` ``None`` when unbounded.

        Examples
        --------
        >>> IntervalSet.from_pairs([(0, 1), (2, None)]).to_list()
        [[0.0, 1.0], [2.0, None]]
        """
        return [[a, None if b == np.inf else b] for a, b in self]

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, IntervalSet):
            return NotImplemented
        return np.array_equal(self.lo, other.lo) and np.array_equal(self.hi, other.hi)

    def __hash__(self) -> int:
        return hash((self.lo.tobytes(), self.hi.tobytes()))

    def isclose(self, other: IntervalSet, *, rtol: float = 1e-9, atol: float = 0.0) -> bool:
        """Same number of intervals with ends equal up to ``rtol``/``atol``.

        An end at 0 (open) only matches ends within ``atol`` of 0, and ``inf``
        only matches ``inf``.

        Examples
        --------
        >>> a = IntervalSet.from_pairs([(1.0, 2.0)])
        >>> a.isclose(IntervalSet.from_pairs([(1.0 + 1e-12, 2.0)]))
        True
        """
        if len(self) != len(other):
            return False
        return bool(
            np.all(np.isclose(self.lo, other.lo, rtol=rtol, atol=atol))
            and np.all(np.isclose(self.hi, other.hi, rtol=rtol, atol=atol))
        )

    def _format(self, exact: bool) -> str:
        if self.is_empty:
            return "∅"
        parts = []
        for a, b in self:
            left = "(" if a == 0.0 else "["
            right = ")" if b == np.inf else "]"
            parts.append(f"{left}{_fmt(a, exact)}, {_fmt(b, exact)}{right}")
        return " ∪ ".join(parts)

    def format(self, digits: int = 6) -> str:
        """The set as text, each end rounded inward to ``digits`` significant digits.

        Lower ends are rounded up and upper ends down, so every number shown is a
        member of the set. An interval too narrow for that at ``digits`` (an
        isolated point, say) gets as many more digits as it needs, up to the exact
        ends. The exact ends stay in :attr:`lo` and :attr:`hi`; ``repr`` shows them.

        Examples
        --------
        >>> s = IntervalSet.from_pairs([(0.3463837, 1.9749668), (3.0, None)])
        >>> print(s.format()), print(s.format(3))
        [0.346384, 1.97496] ∪ [3, ∞)
        [0.347, 1.97] ∪ [3, ∞)
        (None, None)
        >>> print(IntervalSet.from_pairs([(1.2345678, 1.2345678)]))
        [1.2345678, 1.2345678]
        """
        if self.is_empty:
            return "∅"
        parts = []
        for a, b in self:
            lo = format_inward(a, "lower", digits, other=b)
            hi = format_inward(b, "upper", digits, other=a)
            left = "(" if a == 0.0 else "["
            right = ")" if b == np.inf else "]"
            parts.append(f"{left}{lo}, {hi}{right}")
        return " ∪ ".join(parts)

    def __str__(self) -> str:
        return self.format()

    def __repr__(self) -> str:
        return f"IntervalSet({self._format(exact=True)})"


def _check_pairs(lo: np.ndarray, hi: np.ndarray, allow_empty_at_zero: bool = False) -> None:
    """Raise ValueError naming the first malformed interval."""
    bad_checks = (
        (np.isnan(lo) | np.isnan(hi), "expected no NaN"),
        (lo < 0.0, "expected lo >= 0"),
        (lo == np.inf, "expected a finite lo"),
        (lo > hi, "expected lo <= hi"),
    )
    for bad, what in bad_checks:
        if np.any(bad):
            i = int(np.flatnonzero(bad)[0])
            raise InputError(f"intervals: {what}, got ({lo[i]}, {hi[i]})")
    if not allow_empty_at_zero and np.any(hi == 0.0):
        raise InputError("intervals: expected hi > 0 (lam = 0 is never in a set), got (0.0, 0.0)")
