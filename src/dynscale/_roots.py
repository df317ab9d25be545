"""Batched real root finding for polynomials of degree <= 4, one column per polynomial.

The derivative cascade of :mod:`dynscale.feasible`: the real roots of ``p''`` (closed
form) cut ``(0, B)`` into pieces on which ``p'`` is monotone; every sign change of ``p'``
on a piece is found by a bracketed Laguerre iteration; the resulting critical points cut
``(0, B)`` into pieces on which ``p`` is monotone, where the roots of ``p - rhs`` are found
the same way. ``B`` (Kioustelidis' bound) bounds the positive roots. So no sign change is
missed and roots are accurate to a few ulps.

Coefficients are stored with polynomials along the last axis, shape ``(K, R)`` (ascending
powers along the first), so that every operation runs over contiguous memory.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["bracket_roots", "column_of", "critical_points", "polyval_columns", "sort_nan_last"]

_EPS = float(np.finfo(float).eps)
_TINY = float(np.finfo(float).tiny)
_MAX_BOUND = 1e300  # cap on the root bound, so that p stays finite or +-inf without NaN
_MAX_ITER = 100  # safeguarded iteration: worst case (bisection over 1e-300..1e300) is ~70
_LAGUERRE_STEPS = 6  # plain Laguerre steps tried first
# Vectorized iterations gather their unconverged entries into shorter arrays once this
# fraction of the entries (and at least this many) have converged: gathering every few
# converged entries would cost more than computing them on.
_COMPACT_FRACTION = 0.4
_COMPACT_MIN = 256


# -- polynomial helpers (coefficients as (K, R) columns) -------------------------


def polyval_columns(ct: np.ndarray, x: np.ndarray) -> np.ndarray:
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


def sort_nan_last(x: np.ndarray) -> np.ndarray:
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


def critical_points(ct: np.ndarray, deg: np.ndarray) -> np.ndarray:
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
    (crit,) = bracket_roots(d1, np.maximum(deg - 1, 0), breaks, [np.zeros(n)])
    return _drop_nan_rows(sort_nan_last(crit))  # pieces without a root leave NaN holes


def _drop_nan_rows(x: np.ndarray) -> np.ndarray:
    """The rows of a (J, R) array that are not NaN in every column.

    For points sorted NaN-last per column these are the leading rows; a break
    that is NaN everywhere only adds empty pieces, a candidate no interval end.
    """
    return x[~np.all(np.isnan(x), axis=1)]


def bracket_roots(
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
    p_ends = polyval_columns(ct, ends)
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
        i = column_of(flat, n)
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
    den = 1.0 + np.sqrt(np.maximum((n - 1.0) * ((n - 1.0) - n * t), 0.0))
    # An overflowing denominator (|t| near the largest float, far from every root) would
    # give a zero step that stalls the iteration: take the Newton step, which bisects.
    return np.where(np.isfinite(den), n * u / den, u), u, f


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


def _take(v: Any, keep: np.ndarray) -> Any:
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


def column_of(flat: np.ndarray, n: int) -> np.ndarray:
    """Column of flat indices into an array of ``n`` columns (faster than ``flat % n``)."""
    return flat - flat // n * n
