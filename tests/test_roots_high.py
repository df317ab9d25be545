"""Rows of degree above 4 (nonlinear springs): exact real-root isolation against sympy.

The oracle isolates every real root of ``p - lower`` and ``p - upper`` exactly (sympy's
rational root isolation on the rows' exact float coefficients) and evaluates ``p`` exactly;
the sets must have the same ends (to 1e-9) and the same membership at probes away from the
ends. Bounds are at least 1e-3 of the size of the terms, where double precision resolves
them. Polynomials are built from roots
(spread, clustered within 1e-4, double), so that the hard cases are drawn on purpose.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dynscale.feasible import solve_rows

_X = sp.Symbol("x")
_from_roots = np.polynomial.polynomial.polyfromroots


def _real_positive_roots(c: np.ndarray) -> list[float]:
    """The positive real roots of the ascending float coefficients ``c``, isolated exactly
    (sympy, rational arithmetic on the floats' exact values; multiple roots once)."""
    c = np.trim_zeros(np.asarray(c, dtype=float), "b")
    if c.size <= 1:
        return []
    poly = sp.Poly([sp.Rational(float(x)) for x in c[::-1]], _X)
    top = 1.0 + float(np.max(np.abs(c[:-1] / c[-1])))  # Cauchy's bound on the roots
    found = poly.intervals(eps=sp.Rational(top) * sp.Rational(1, 10**14))
    return [float((a + b) / 2) for (a, b), _ in found if b > 0]


def _exact(c: np.ndarray, lam: float) -> tuple[sp.Rational, sp.Rational]:
    """p(lam) and the size of its terms, sum |c_h| lam^h, exactly."""
    x = sp.Rational(float(lam))
    value = sum(sp.Rational(float(v)) * x**h for h, v in enumerate(c))
    terms = sum(abs(sp.Rational(float(v))) * x**h for h, v in enumerate(c))
    return value, terms


def _resolved(c: np.ndarray, lower: float, upper: float, lam: float) -> bool | None:
    """Whether ``lower <= p(lam) <= upper`` exactly; None where ``p`` is within 1e-10 of its
    terms' size of a bound (double precision cannot tell there)."""
    value, terms = _exact(c, lam)
    margin = sp.Rational(1, 10**10) * terms
    for b in (lower, upper):
        if np.isfinite(b) and abs(value - sp.Rational(b)) <= margin:
            return None
    return bool(lower <= value <= upper)


def _check_row(c: np.ndarray, lower: float, upper: float, rng: np.random.Generator) -> None:
    got = solve_rows(c[None, :], lower, upper, touch_rtol=0.0).row(0)
    ends = [x for x in (*got.lo, *got.hi) if 0 < x < np.inf]
    roots = []
    for b in (lower, upper):
        if np.isfinite(b):
            shifted = c.copy()
            shifted[0] -= b
            roots += _real_positive_roots(shifted)
    # every end is a root of p - lower or p - upper: within 1e-9 of the exact one, or (a
    # multiple root, which double precision cannot place closer) a root of coefficients
    # within 1e-12 of the row's (backward error)
    for x in ends:
        near = any(abs(r - x) <= 1e-9 * x for r in roots)
        value, terms = _exact(c, x)
        gap = min(abs(value - sp.Rational(b)) for b in (lower, upper) if np.isfinite(b))
        assert near or gap <= sp.Rational(1, 10**12) * terms, (x, roots, got)
    # membership wherever double precision can tell
    marks = np.array(sorted(roots + ends + [1.0]))
    top = 4.0 * float(marks.max())
    probes = np.concatenate([np.exp(rng.uniform(np.log(1e-3), np.log(top), 150)), marks * 1.01])
    for lam in probes:
        want = _resolved(c, lower, upper, float(lam))
        if want is not None:
            assert got.contains(np.array([lam]))[0] == want, (lam, got, c)


@st.composite
def _rows(draw):
    degree = draw(st.integers(5, 12))
    kind = draw(st.sampled_from(["spread", "cluster", "double"]))
    base = [draw(st.floats(0.05, 20.0)) for _ in range(degree)]
    if kind == "cluster":
        centre = draw(st.floats(0.2, 10.0))
        base[: degree // 2] = [centre * (1 + 1e-4 * k) for k in range(degree // 2)]
    elif kind == "double":
        base[1] = base[0]
    signs = [draw(st.sampled_from([1.0, -1.0])) for _ in range(degree)]
    roots = [s * r for s, r in zip(signs, base, strict=True)]
    lead = draw(st.floats(1e-3, 1e3)) * draw(st.sampled_from([1.0, -1.0]))
    c = np.polynomial.polynomial.polyfromroots(roots) * lead
    reach = max(1.0, max(abs(r) for r in roots))
    scale = float(np.max(np.abs(c) * reach ** np.arange(c.size)))  # size of the terms
    width = draw(st.floats(1e-3, 1.0)) * scale
    shift = draw(st.floats(-1.0, 1.0)) * width
    one_sided = draw(st.sampled_from(["both", "lower", "upper"]))
    lower = -np.inf if one_sided == "upper" else shift - width
    upper = np.inf if one_sided == "lower" else shift + width
    return c, float(lower), float(upper), draw(st.integers(0, 2**32 - 1))


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_rows())
def test_high_degree_rows_match_exact_roots(row):
    c, lower, upper, seed = row
    _check_row(c, lower, upper, np.random.default_rng(seed))


def test_double_root_touch_is_an_isolated_point():
    # (lam - 1)^2 (lam - 3)^2 (lam + 1)^4 <= 0 holds at 1 and 3 only (degree 8)
    c = np.polynomial.polynomial.polyfromroots([1, 1, 3, 3, -1, -1, -1, -1])
    got = solve_rows(c[None, :], -np.inf, 0.0).row(0)
    assert got.lo.tolist() == pytest.approx([1.0, 3.0], rel=1e-12)
    assert got.hi.tolist() == pytest.approx([1.0, 3.0], rel=1e-12)


def test_clustered_roots_of_degree_12_are_all_found():
    # six roots within 0.25 (p there ~1e-5, far above its round-off, ~1e-12)
    roots = [1.0 + 0.05 * k for k in range(6)] + [5.0, 6.0, -1.0, -2.0, -3.0, -4.0]
    c = np.polynomial.polynomial.polyfromroots(roots)
    got = solve_rows(c[None, :], 0.0, np.inf).row(0)  # p >= 0
    # p changes sign at each of the 8 positive simple roots
    ends = sorted(x for x in (*got.lo, *got.hi) if 0 < x < np.inf)
    assert ends == pytest.approx(sorted(r for r in roots if r > 0), rel=1e-9)


def test_quartics_through_the_high_kernel_agree_with_the_quartic_kernel():
    rng = np.random.default_rng(7)
    c = rng.normal(size=(400, 5)) * 10.0 ** rng.uniform(-3, 3, size=(400, 5))
    lower, upper = -np.abs(rng.normal(size=400)) * 50, np.abs(rng.normal(size=400)) * 50
    padded = np.concatenate([c, np.zeros((400, 4))], axis=1)  # degree 8 planes, top ones 0
    a = solve_rows(c, lower, upper)
    b = solve_rows(padded, lower, upper)
    for r in range(400):
        x, y = a.row(r), b.row(r)
        assert len(x.lo) == len(y.lo), (r, x, y)
        np.testing.assert_allclose(x.lo, y.lo, rtol=1e-12)
        np.testing.assert_allclose(x.hi, y.hi, rtol=1e-12)


@pytest.mark.parametrize("k", [2.0, 0.125, 3.7])
def test_time_unit_invariance_of_high_degree_rows(k):
    """p(lam / k) in units of k: the set is k times as large, to round-off, also where the
    round-off rule drops leading terms (it judges them in the unit of lam)."""
    rng = np.random.default_rng(3)
    c = np.array([_from_roots(rng.uniform(-3, 3, 8)) for _ in range(50)])
    c[:, 7:] *= 1e-13  # leading terms near the round-off rule: judged in the unit of lam
    scaled = c / k ** np.arange(9)
    a = solve_rows(c, -2.0, 2.0)
    b = solve_rows(scaled, -2.0, 2.0, lam_unit=k)
    for r in range(50):
        x, y = a.row(r), b.row(r)
        assert len(x.lo) == len(y.lo)
        np.testing.assert_allclose(k * x.lo, y.lo, rtol=1e-12)
        np.testing.assert_allclose(k * x.hi, y.hi, rtol=1e-12)


def test_row_order_does_not_change_the_sets():
    rng = np.random.default_rng(11)
    c = np.array([_from_roots(rng.uniform(-4, 4, 10)) for _ in range(30)])
    perm = rng.permutation(30)
    a, b = solve_rows(c, -1.0, 1.0), solve_rows(c[perm], -1.0, 1.0)
    for i, r in enumerate(perm):
        assert np.array_equal(a.row(r).lo, b.row(i).lo)
        assert np.array_equal(a.row(r).hi, b.row(i).hi)
