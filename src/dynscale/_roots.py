"""Real roots and feasible pieces of polynomials of degree <= 4, one row at a time (numba).

The derivative cascade of :mod:`dynscale.feasible`: the real roots of ``p''`` (closed
form) cut ``(0, B)`` into pieces on which ``p'`` is monotone; every sign change of ``p'``
on a piece is found by a bracketed iteration (Halley's steps, safeguarded by Laguerre's
steps and bisection); the resulting critical points cut
``(0, B)`` into pieces on which ``p`` is monotone, where the roots of ``p - lower`` and
``p - upper`` are found the same way. ``B`` (Kioustelidis' bound) bounds the positive
roots. So no sign change is missed and roots are accurate to a few ulps.

Closed forms replace the iteration where they are cheap and exact, or serve as its start:
where ``p'`` has two terms (a torque ``c0 + c2 λ² + c4 λ⁴`` without friction, a motor
speed ``c1 λ + c3 λ³``) its positive root is a power of their ratio; on a row of even powers
the roots of ``p - rhs``, a quadratic in ``λ²``, start the iteration, which then converges
in one step (1.0005 Halley steps per root on 100,000 Panda samples, against 4.65 from the
middle of the bracket). The sets are the same; an end moves within the iteration's
tolerance of the root (1.3e-14 relative at most on those rows).

One compiled kernel, :func:`row_sets`, runs the whole cascade, both bounds and the
feasible pieces of each row while its coefficients are in registers (a tuple of 5, so
that every loop over them is unrolled): the two bounds share
the critical points and the values of ``p`` at the piece ends, and no temporaries of the
size of the rows are made. Compiled on first use and cached on disk
(``numba.njit(cache=True)``), like :mod:`dynscale.jets`.
"""

from __future__ import annotations

import numpy as np

from ._numba import njit

__all__ = ["MAX_DEGREE", "row_sets", "row_sets_high"]

_EPS = float(np.finfo(float).eps)
_TINY = float(np.finfo(float).tiny)
_MAX_BOUND = 1e300  # cap on the root bound, so that p stays finite or +-inf without NaN
_MAX_ITER = 100  # safeguarded iteration: worst case (bisection over 1e-300..1e300) is ~70
_PLAIN_STEPS = 6  # plain (Halley) steps tried first
_TRIM_RTOL = 1e-14  # leading coefficients below this times the row's largest are round-off
_GAP_RTOL = 8 * _EPS  # gaps narrower than this (relative) are round-off and are closed
_LOWER, _UPPER, _NO_BOUND = 0, 1, -1

#: The highest degree of a row: the motor torque of a quintic compliance (λ¹²).
MAX_DEGREE = 12
# Every kernel is cached on disk; fastmath "contract" (only) lets a multiply and an add fuse
# into one FMA: one rounding instead of two, so Horner's rule is as accurate or better, and
# twice as fast.


@njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _k_polyval(c, x):
    """Polynomial ``c`` (a tuple, ascending) at ``x``, Horner."""
    p = c[len(c) - 1]
    for h in range(len(c) - 2, -1, -1):
        p = p * x + c[h]
    return p


@njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _k_polyval_abs(c, x):
    """``sum_h |c_h| x**h``: the scale of ``p(x)``'s terms (for the touch tolerance)."""
    p = abs(c[len(c) - 1])
    for h in range(len(c) - 2, -1, -1):
        p = p * x + abs(c[h])
    return p


@njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _k_horner(c, x):
    """p(x), p'(x) and p''(x) / 2 of the coefficients ``c`` (ascending), by Horner's rule."""
    p = c[len(c) - 1]
    dp = 0.0
    half_d2 = 0.0
    for h in range(len(c) - 2, -1, -1):
        half_d2 = half_d2 * x + dp
        dp = dp * x + p
        p = p * x + c[h]
    return p, dp, half_d2


@njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _k_step(c, n, rhs, x):
    """Laguerre's step at ``x`` for ``p - rhs`` (degree ``n``), the Newton step, ``p(x) - rhs``.

    Laguerre's step ``n / (G + sqrt((n-1)(n H - G^2)))``, ``G = p'/p``, ``H = G^2 - p''/p``,
    is written with the Newton step ``u = p / p'`` so that it stays finite when ``p`` is
    tiny; where its denominator overflows anyway (far from every root), the Newton step is
    taken, which the safeguard bisects, instead of a zero step that would stall.
    """
    p, dp, half_d2 = _k_horner(c, x)
    d2 = half_d2 + half_d2
    f = p - rhs
    u = f / dp
    t = u * (d2 / dp)
    den = 1.0 + np.sqrt(max((n - 1.0) * ((n - 1.0) - n * t), 0.0))
    if np.isfinite(den):
        return n * u / den, u, f
    return u, u, f


@njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _k_halley(c, rhs, x):
    """Halley's step at ``x`` for ``p - rhs``, the Newton step, ``p(x) - rhs``.

    Halley's step ``u / (1 - u p'' / (2 p'))`` with the Newton step ``u = p / p'``: cubic
    convergence like Laguerre's, without its square root; where the curvature term is
    large (far from a root, or an inflection), the Newton step is taken.
    """
    p, dp, half_d2 = _k_horner(c, x)
    f = p - rhs
    u = f / dp
    den = 1.0 - u * (half_d2 / dp)
    if den > 0.5:
        return u / den, u, f
    return u, u, f


@njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _k_converged(u, dx, dxold, xnew, chained):
    """Whether a Halley or Laguerre step of size ``dx`` to ``xnew`` has converged.

    Either the Newton step ``u`` or ``dx`` is at rounding level, or, when the step before
    (of size ``dxold``) was such a step too (``chained``), two steps shrank fast enough
    that the error left, at most ``dx^2 / dxold`` (the quadratic model; both are cubic),
    is. A step much shorter than the Newton step is not trusted (it comes from large
    curvature, not from a nearby root).
    """
    tol = 4.0 * _EPS * xnew
    small = dx <= tol
    if chained:
        # dx * (dx / dxold), not dx * dx: a step below 1e-162 squares to 0 (underflow)
        small = small or ((dx <= 0.01 * dxold) and (dx * (dx / dxold) <= _EPS * xnew))
    au = abs(u)
    return (au <= tol) or (small and au <= 4.0 * dx)


@njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _k_start(lo, hi):
    """The first iterate in ``[lo, hi]``: geometric mean over a large ratio, else the middle."""
    if lo == 0.0:
        return 0.5 * hi
    if hi > 4.0 * lo:
        return np.sqrt(lo) * np.sqrt(hi)
    return 0.5 * (lo + hi)


@njit(cache=True, fastmath={"contract"}, error_model="numpy")
def _k_root(c, n, rhs, a, b, inc, guess0, guess1):
    """Root of ``p - rhs`` in ``(a, b)``, where it changes sign once.

    Plain Halley steps from a guess inside the bracket (``guess0`` or ``guess1``; NaN for
    none), else from its middle, first (a few steps: they converge
    inside the bracket almost always); when they leave the bracket or do not converge, a
    safeguarded Laguerre iteration: the step is taken when it stays in the bracket, at
    least halves the step before last (as in Numerical Recipes' ``rtsafe``) and is not the
    second step in a row to move ``x`` by more than half its value; otherwise the bracket
    is bisected, geometrically when it spans a large ratio, and ever harder from 0 so that
    tiny roots take few steps. ``inc``: whether ``p`` increases over the bracket.
    """
    if guess0 > a and guess0 < b:
        x = guess0
    elif guess1 > a and guess1 < b:
        x = guess1
    else:
        x = _k_start(a, b)
    dxold = 0.0
    root = np.nan
    for it in range(_PLAIN_STEPS):
        step, u, f = _k_halley(c, rhs, x)
        xnew = x - step
        dx = abs(step)
        if f == 0.0:
            root = x
            break
        if _k_converged(u, dx, dxold, xnew, it > 0 and dxold > 0.0):
            root = xnew
            break
        x, dxold = xnew, dx
    if root >= a and root <= b and root > 0.0:
        return root
    lo, hi = a, b
    shrink = 0.5
    x = _k_start(lo, hi)
    dx = hi - lo
    dxold = dx
    was_big = False
    was_ok = False
    for _ in range(_MAX_ITER):
        step, u, f = _k_step(c, n, rhs, x)
        if (f < 0.0) == inc:
            lo = x
        else:
            hi = x
        xnew = x - step
        size = abs(step)
        big = size > 0.5 * x
        ok = (xnew >= lo) and (xnew <= hi) and (xnew > 0.0) and (2.0 * size <= dxold)
        ok = ok and not (big and was_big)
        was_big = big and ok
        if not ok:
            if lo == 0.0:
                xnew = min(max(hi * shrink, _TINY), 0.5 * hi)
                shrink = max(shrink * shrink, 1e-100)
            elif hi > 4.0 * lo:
                xnew = np.sqrt(lo) * np.sqrt(hi)
            else:
                xnew = 0.5 * (lo + hi)
        dxold, dx = dx, abs(xnew - x)
        if f == 0.0:
            return x
        if ok:
            done = _k_converged(u, dx, dxold, xnew, was_ok)
        else:
            done = dx <= 4.0 * _EPS * xnew
        was_ok = ok
        if done:
            return xnew
        x = xnew
    return 0.5 * (lo + hi)


@njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _k_bound(c, deg, rhs0, live0, rhs1, live1):
    """Bound above the positive roots of ``p - rhs`` for the live right-hand sides.

    Kioustelidis' bound ``2 max |q_h / q_d|^(1 / (d - h))`` over the coefficients ``q_h``
    of sign opposite to the leading one ``q_d``: ``p - rhs`` has the sign of ``q_d``
    strictly at and beyond it. 0 for degree 0.
    """
    if deg == 0:
        return 0.0
    lead = c[deg]
    bound = 0.0
    for h in range(len(c) - 1):
        if h == 0:
            v = 0.0
            if live0:
                v = max(v, max((rhs0 - c[0]) / lead, 0.0))
            if live1:
                v = max(v, max((rhs1 - c[0]) / lead, 0.0))
        else:
            v = max(-c[h] / lead, 0.0)
        order = deg - h
        if v == 0.0:
            continue  # its root is 0 (an absent term, e.g. the odd powers of a torque)
        if order == 4:
            v = np.sqrt(np.sqrt(v))
        elif order == 3:
            v = np.cbrt(v)
        elif order == 2:
            v = np.sqrt(v)
        elif order > 4:
            v = v ** (1.0 / order)
        bound = max(bound, v)
    return min(2.0 * bound, _MAX_BOUND)


@njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _k_ends(c, breaks, nb, bound):
    """The ends of the pieces between the first ``nb`` of the sorted ``breaks`` (3) on
    ``(0, bound)``, and ``p`` there: two 5-tuples, padded with ``bound``.

    Tuples, not arrays: they stay in registers, and no reference counting runs per row.
    """
    e1 = min(breaks[0], bound) if nb > 0 else bound
    e2 = min(breaks[1], bound) if nb > 1 else bound
    e3 = min(breaks[2], bound) if nb > 2 else bound
    p_bound = _k_polyval(c, bound)
    p1 = _k_polyval(c, e1) if nb > 0 else p_bound
    p2 = _k_polyval(c, e2) if nb > 1 else p_bound
    p3 = _k_polyval(c, e3) if nb > 2 else p_bound
    return (0.0, e1, e2, e3, bound), (c[0], p1, p2, p3, p_bound)


@njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _k_piece(c, n, rhs, bound, ends, p_ends, j, guess):
    """Root of ``p - rhs`` on piece ``j`` of :func:`_k_ends`, where ``p`` is monotone: the
    root, or the piece's left break where ``p - rhs`` is 0 there, else NaN (``guess``: two
    starts of the iteration, see :func:`_k_root`)."""
    f0, f1 = p_ends[j] - rhs, p_ends[j + 1] - rhs
    if (f0 < 0.0 and f1 > 0.0) or (f0 > 0.0 and f1 < 0.0):
        return _k_root(c, n, rhs, ends[j], ends[j + 1], f1 > 0.0, guess[0], guess[1])
    if j > 0 and f0 == 0.0 and ends[j] < bound:
        return ends[j]
    return np.nan


@njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _k_bracket(c, deg, nb, rhs, live, bound, ends, p_ends, guess):
    """Roots of ``p - rhs`` on the ``nb + 1`` pieces of :func:`_k_ends` (see
    :func:`_k_piece`; ``guess``: two starts of the iteration, NaN for none): a 4-tuple, NaN
    past them and where there is none."""
    nan = np.nan
    if not live:
        return (nan, nan, nan, nan)
    n = float(deg)
    return (
        _k_piece(c, n, rhs, bound, ends, p_ends, 0, guess),
        _k_piece(c, n, rhs, bound, ends, p_ends, 1, guess) if nb >= 1 else nan,
        _k_piece(c, n, rhs, bound, ends, p_ends, 2, guess) if nb >= 2 else nan,
        _k_piece(c, n, rhs, bound, ends, p_ends, 3, guess) if nb >= 3 else nan,
    )


@njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _k_small_roots(c0, c1, c2, deg):
    """Positive roots of a polynomial of degree <= 2: their number and a sorted 3-tuple of
    them, padded with inf."""
    r1, r2 = np.nan, np.nan
    if deg == 2:
        disc = c1 * c1 - 4.0 * c2 * c0
        if disc >= 0.0:
            t = -0.5 * (c1 + np.copysign(np.sqrt(disc), c1))
            r1 = t / c2
            r2 = c0 / t if t != 0.0 else 0.0
    elif deg == 1:
        r1 = -c0 / c1
    inf = np.inf
    if r1 > 0.0 and r2 > 0.0:
        return 2, (min(r1, r2), max(r1, r2), inf)
    if r1 > 0.0:
        return 1, (r1, inf, inf)
    if r2 > 0.0:
        return 1, (r2, inf, inf)
    return 0, (inf, inf, inf)


@njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _k_binomial_root(d):
    """The positive root of ``d`` (4, ascending) when it has exactly two nonzero
    coefficients of opposite signs, ``a x**i + b x**k``: ``(-a / b)**(1 / (k - i))``, in
    closed form; else 0 (also where that power under- or overflows).

    Such are p' of the rows of most problems: a motor torque ``c0 + c2 λ² + c4 λ⁴``
    without friction, a motor speed ``c1 λ + c3 λ³``. The closed form is correctly rounded
    to about an ulp, where the bracketed iteration stops within a few (and costs a third
    of a row's time).
    """
    d0, d1, d2, d3 = d
    # the lowest and highest nonzero coefficient (a and b) and the gap of their powers
    if d0 != 0.0:
        a, gap = d0, 0
    elif d1 != 0.0:
        a, gap = d1, 1
    else:
        a, gap = d2, 2
    if d3 != 0.0:
        b, gap = d3, 3 - gap
    elif d2 != 0.0:
        b, gap = d2, 2 - gap
    else:
        b, gap = d1, 1 - gap
    nonzero = (d0 != 0.0) + (d1 != 0.0) + (d2 != 0.0) + (d3 != 0.0)
    ratio = -a / b
    if nonzero != 2 or not ratio > 0.0:  # not two terms, one sign, or an underflow to 0
        return 0.0
    if gap == 1:
        x = ratio
    elif gap == 2:
        x = np.sqrt(ratio)
    else:
        x = np.cbrt(ratio)
    return x if x < np.inf else 0.0


@njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _k_even_guess(c, deg, rhs):
    """For a row of even powers only (``c1 = c3 = 0``: a motor torque without friction),
    the roots of ``p - rhs``, a quadratic in ``λ²``, in closed form: two starts for the
    iteration of :func:`_k_root` (NaN where there is none, and for other rows).

    Only a start: near a double root the closed form loses digits, which the iteration
    (whose result stays within its tolerance of the root, as from any start) restores.
    From it the first Halley step has converged almost always, where the middle of the
    bracket takes four or five.
    """
    nan = np.nan
    if deg < 2 or c[1] != 0.0 or c[3] != 0.0:
        return nan, nan
    a, b, k = c[4], c[2], c[0] - rhs  # a μ² + b μ + k, μ = λ²
    if a == 0.0:
        return np.sqrt(max(-k / b, 0.0)), nan
    disc = b * b - 4.0 * a * k
    if not disc >= 0.0:
        return nan, nan
    t = -0.5 * (b + np.copysign(np.sqrt(disc), b))
    if t == 0.0:
        return nan, nan
    return np.sqrt(max(t / a, 0.0)), np.sqrt(max(k / t, 0.0))


@njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _k_compact(x):
    """The entries of ``x`` (4) that are not NaN, in order: their number and a 3-tuple of
    the first three of them, padded with inf."""
    inf = np.inf
    n, y0, y1, y2 = 0, inf, inf, inf
    for v in x:
        if not np.isnan(v):
            if n == 0:
                y0 = v
            elif n == 1:
                y1 = v
            elif n == 2:
                y2 = v
            n += 1
    return n, (y0, y1, y2)


@njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _k_degree(c, r, unit_pow):
    """Degree of row ``r`` of the planes ``c`` once the leading coefficients that are
    round-off in the unit of lam (``|c_h| unit_pow[h]`` at most 1e-14 of the largest) are
    dropped."""
    top = 0.0
    for h in range(c.shape[0]):
        top = max(top, abs(c[h, r]) * unit_pow[h])
    deg = 0
    for h in range(c.shape[0]):
        if abs(c[h, r]) * unit_pow[h] > _TRIM_RTOL * top:
            deg = h
    return deg


@njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _k_sort(x, m):
    """The first ``m`` entries of ``x`` sorted in place (insertion sort: a few entries)."""
    for i in range(1, m):
        v = x[i]
        j = i - 1
        while j >= 0 and x[j] > v:
            x[j + 1] = x[j]
            j -= 1
        x[j + 1] = v


@njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _k_emit(c, cand, m, low, up, rtol, side, gap_ok, r, lo, hi, valid, lo_side, hi_side, count):
    """Row ``r``'s feasible intervals from its ``m`` sorted candidate ends ``cand``, written
    into the padded outputs (see :func:`row_sets`); ``side`` and ``gap_ok`` are scratch of
    at least ``m`` and ``m + 1`` entries."""
    width = lo.shape[1]
    # Pieces: each gap between consecutive candidates is feasible or not as a whole.
    tol_rel = rtol if m > 0 else 0.0
    for j in range(m + 1):
        left = 0.0 if j == 0 else cand[j - 1]
        probe = 0.5 * (left + cand[j]) if j < m else 2.0 * left + 1.0
        pv = _k_polyval(c, probe)
        tol = tol_rel * _k_polyval_abs(c, probe)
        ok = pv >= low - tol and pv <= up + tol
        if j < m and cand[j] - left <= _GAP_RTOL * cand[j]:
            ok = True  # gaps of a few ulps (duplicate roots)
        gap_ok[j] = ok
    for j in range(m):
        pc = _k_polyval(c, cand[j])
        side[j] = _UPPER if abs(pc - up) < abs(pc - low) else _LOWER
    for j in range(width):
        lo[r, j] = np.nan
        hi[r, j] = np.nan
        valid[r, j] = False
        lo_side[r, j] = _NO_BOUND
        hi_side[r, j] = _NO_BOUND
    # Intervals past the width are counted, not written (the caller widens and solves
    # those rows again).
    ns = 0
    if gap_ok[0]:
        lo[r, 0] = 0.0
        ns = 1
    for j in range(m):
        if not gap_ok[j]:
            if ns < width:
                lo[r, ns] = cand[j]
                lo_side[r, ns] = side[j]
            ns += 1
    ne = 0
    for j in range(m):
        if not gap_ok[j + 1]:
            if ne < width:
                hi[r, ne] = cand[j]
                hi_side[r, ne] = side[j]
            ne += 1
    if gap_ok[m] and ne < width:
        hi[r, ne] = np.inf
    for j in range(min(ns, width)):
        valid[r, j] = True
    count[r] = ns


@njit(cache=True, fastmath={"contract"}, error_model="numpy", nogil=True)
def row_sets(c, lower, upper, rtol, unit_pow, lo, hi, valid, lo_side, hi_side, count, first, last):
    """Feasible intervals of every row, written into the padded arrays (the kernel of
    :func:`dynscale.feasible.solve_rows`; inputs checked there).

    Parameters
    ----------
    c : ndarray, shape (K, R)
        Ascending coefficients, ``K <= 5``, plane by plane (``c[h]`` multiplies
        ``lam**h`` in every row).
    lower, upper : ndarray, shape (R,)
    rtol : float
        Touch tolerance, relative to ``sum_h |c_h| lam**h``.
    unit_pow : ndarray, shape (K,)
        ``lam_unit**h``: leading coefficients with ``|c_h| lam_unit**h`` at most 1e-14
        of the row's largest such magnitude are round-off and are dropped.
    lo, hi, valid, lo_side, hi_side : ndarray, shape (R, M)
        Outputs, as in :class:`dynscale.feasible.RowSets` (every entry is written); ``M``
        may be below the most intervals a row can have, and a row's first ``M`` intervals
        are then written.
    count : ndarray of int, shape (R,)
        Output: the number of intervals of each row (also those past ``M``).
    first, last : int
        The rows solved, ``first:last`` (the others are not touched): each row is solved
        alone, so that chunks of rows may be solved on threads of their own (the GIL is
        released) with the same sets.
    """
    cand = np.empty(12)
    side = np.empty(12, dtype=np.int8)
    gap_ok = np.empty(13, dtype=np.bool_)
    for r in range(first, last):
        # Trim the leading coefficients that are round-off (in the unit of lam). The row is
        # held as a tuple of 5 (zero-padded): in registers, and every loop over it unrolled.
        deg = _k_degree(c, r, unit_pow)
        ct = (
            c[0, r],
            c[1, r] if deg >= 1 else 0.0,
            c[2, r] if deg >= 2 else 0.0,
            c[3, r] if deg >= 3 else 0.0,
            c[4, r] if deg >= 4 else 0.0,
        )
        low, up = lower[r], upper[r]

        # Critical points: the sign changes of p' between the roots of p'' (none below
        # degree 2, nor where the coefficients of p' have one sign: Descartes), in
        # increasing order (piece by piece).
        nc, crit = 0, (np.inf, np.inf, np.inf)
        d1 = (ct[1], ct[2] * 2.0, ct[3] * 3.0, ct[4] * 4.0)
        rising = d1[0] > 0.0 or d1[1] > 0.0 or d1[2] > 0.0 or d1[3] > 0.0
        falling = d1[0] < 0.0 or d1[1] < 0.0 or d1[2] < 0.0 or d1[3] < 0.0
        if deg >= 2 and rising and falling:
            x = _k_binomial_root(d1)
            if x > 0.0:
                nc, crit = 1, (x, np.inf, np.inf)
            else:
                nb, brk = _k_small_roots(d1[1], d1[2] * 2.0, d1[3] * 3.0, deg - 2)
                bound = _k_bound(d1, deg - 1, 0.0, True, 0.0, False)
                ends, p_ends = _k_ends(d1, brk, nb, bound)
                none = (np.nan, np.nan)
                tips = _k_bracket(d1, deg - 1, nb, 0.0, True, bound, ends, p_ends, none)
                nc, crit = _k_compact(tips)

        # Candidates: touches of a bound at critical points, roots of p - lower, p - upper.
        live0 = np.isfinite(low) and deg >= 1
        live1 = np.isfinite(up) and deg >= 1
        bound = _k_bound(ct, deg, low, live0, up, live1)
        ends, p_ends = _k_ends(ct, crit, nc, bound)
        m = 0
        for j in range(nc):
            x = crit[j]
            p = _k_polyval(ct, x)
            tol = rtol * _k_polyval_abs(ct, x)
            if abs(p - low) <= tol or abs(p - up) <= tol:
                cand[m] = x
                m += 1
        g0 = _k_even_guess(ct, deg, low) if live0 else (np.nan, np.nan)
        g1 = _k_even_guess(ct, deg, up) if live1 else (np.nan, np.nan)
        r0 = _k_bracket(ct, deg, nc, low, live0, bound, ends, p_ends, g0)
        r1 = _k_bracket(ct, deg, nc, up, live1, bound, ends, p_ends, g1)
        for j in range(4):
            if not np.isnan(r0[j]):
                cand[m] = r0[j]
                m += 1
            if not np.isnan(r1[j]):
                cand[m] = r1[j]
                m += 1
        _k_sort(cand, m)

        _k_emit(ct, cand, m, low, up, rtol, side, gap_ok, r, lo, hi, valid, lo_side, hi_side, count)


# -- rows of degree above 4 -----------------------------------------------------------------


@njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _k_variations(c, deg, rhs):
    """Sign variations of the coefficients of ``p - rhs`` (degree ``deg``), zeros skipped:
    Descartes' bound on its positive roots counted with multiplicity (same parity)."""
    n = 0
    last = 0.0
    for h in range(deg + 1):
        v = c[h] - rhs if h == 0 else c[h]
        if v != 0.0:
            if last != 0.0 and (v > 0.0) != (last > 0.0):
                n += 1
            last = v
    return n


@njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _k_near_zero(c, deg, rhs):
    """A value of the sign of ``p - rhs`` just right of 0: its lowest nonzero coefficient."""
    for h in range(deg + 1):
        v = c[h] - rhs if h == 0 else c[h]
        if v != 0.0:
            return v
    return 0.0


@njit(cache=True, fastmath={"contract"}, error_model="numpy")
def _k_roots_between(c, deg, rhs, bound, breaks, nb, out, m):
    """Roots of ``p - rhs`` on ``(0, bound)`` where ``p`` (``c``, degree ``deg``) is monotone
    between the sorted ``breaks[:nb]`` (or has one sign change at most when ``nb`` is 0):
    written into ``out`` from ``m`` on; returns the new count.

    A piece's root is found by :func:`_k_root`; a break where ``p - rhs`` is exactly 0 is a
    root itself (the next piece starts at 0 there and has none). Just right of 0 ``p - rhs``
    has the sign of its lowest nonzero coefficient, which decides the first piece where
    ``p(0) = rhs``.
    """
    n = float(deg)
    a = 0.0
    fa = _k_near_zero(c, deg, rhs)
    for j in range(nb + 1):
        b = min(breaks[j], bound) if j < nb else bound
        fb = _k_polyval(c, b) - rhs
        if (fa < 0.0 and fb > 0.0) or (fa > 0.0 and fb < 0.0):
            out[m] = _k_root(c, n, rhs, a, b, fb > 0.0, np.nan, np.nan)
            m += 1
        elif fb == 0.0 and j < nb and b < bound:
            out[m] = b
            m += 1
        a, fa = b, fb
    return m


@njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _k_derive(chain, j, deg):
    """``chain[j + 1]`` = the derivative of ``chain[j]`` (degree ``deg``)."""
    for h in range(deg):
        chain[j + 1, h] = (h + 1) * chain[j, h + 1]


@njit(cache=True, fastmath={"contract"}, error_model="numpy")
def _k_critical(chain, deg, roots, nroots):
    """The sign changes of ``p'`` (``chain[0]`` holds ``p``, of degree ``deg`` >= 2): the
    derivative cascade, only as deep as Descartes' rule needs.

    Derivatives are taken while the next one's coefficients have two sign variations or
    more (it may have two positive roots or more) and its degree is above 2. The deepest
    has closed-form roots (degree <= 2) or at most one sign change; each level above is
    monotone between the roots of the one below, so its roots are found piece by piece.
    Returns the number of critical points, held in ``roots[1]``.
    """
    _k_derive(chain, 0, deg)
    top = 1
    while deg - top > 2 and _k_variations(chain[top], deg - top, 0.0) >= 2:
        _k_derive(chain, top, deg - top)
        top += 1
    d = deg - top
    if d <= 2:
        nb, small = _k_small_roots(chain[top, 0], chain[top, 1], chain[top, 2], d)
        for i in range(nb):
            roots[top, i] = small[i]
        nroots[top] = nb
    elif _k_variations(chain[top], d, 0.0) == 0:
        nroots[top] = 0
    else:
        c = chain[top, : d + 1]
        bound = _k_bound(c, d, 0.0, True, 0.0, False)
        nroots[top] = _k_roots_between(c, d, 0.0, bound, roots[top], 0, roots[top], 0)
    for j in range(top - 1, 0, -1):
        d = deg - j
        c = chain[j, : d + 1]
        bound = _k_bound(c, d, 0.0, True, 0.0, False)
        nroots[j] = _k_roots_between(c, d, 0.0, bound, roots[j + 1], nroots[j + 1], roots[j], 0)
    return nroots[1]


@njit(cache=True, fastmath={"contract"}, error_model="numpy")
def row_sets_high(c, lower, upper, rtol, unit_pow, lo, hi, valid, lo_side, hi_side, count):
    """:func:`row_sets` for rows of degree up to :data:`MAX_DEGREE` (``K <= 13`` planes).

    The same candidates (touches at critical points, roots of ``p - lower`` and ``p -
    upper`` on the pieces where ``p`` is monotone) and the same intervals, round-off and
    touch rules; the critical points come from a derivative cascade of any depth
    (:func:`_k_critical`), run only where Descartes' rule allows ``p - lower`` or ``p -
    upper`` two positive roots or more: with at most one sign change each, ``(0, B)`` is
    one piece and no touch is possible.
    """
    n_rows = c.shape[1]
    size = 3 * MAX_DEGREE
    cand = np.empty(size)
    side = np.empty(size, dtype=np.int8)
    gap_ok = np.empty(size + 1, dtype=np.bool_)
    chain = np.zeros((MAX_DEGREE + 1, MAX_DEGREE + 1))
    roots = np.empty((MAX_DEGREE + 1, MAX_DEGREE + 1))
    nroots = np.zeros(MAX_DEGREE + 1, dtype=np.intp)
    for r in range(n_rows):
        deg = _k_degree(c, r, unit_pow)
        for h in range(deg + 1):
            chain[0, h] = c[h, r]
        p = chain[0, : deg + 1]
        low, up = lower[r], upper[r]
        live0 = np.isfinite(low) and deg >= 1
        live1 = np.isfinite(up) and deg >= 1
        many0 = live0 and _k_variations(p, deg, low) >= 2
        many1 = live1 and _k_variations(p, deg, up) >= 2
        nc = _k_critical(chain, deg, roots, nroots) if deg >= 2 and (many0 or many1) else 0
        crit = roots[1]
        bound = _k_bound(p, deg, low, live0, up, live1)
        m = 0
        for j in range(nc):
            x = crit[j]
            tol = rtol * _k_polyval_abs(p, x)
            v = _k_polyval(p, x)
            if abs(v - low) <= tol or abs(v - up) <= tol:
                cand[m] = x
                m += 1
        if live0:
            m = _k_roots_between(p, deg, low, bound, crit, nc, cand, m)
        if live1:
            m = _k_roots_between(p, deg, up, bound, crit, nc, cand, m)
        _k_sort(cand, m)
        _k_emit(p, cand, m, low, up, rtol, side, gap_ok, r, lo, hi, valid, lo_side, hi_side, count)
