"""solve_rows and intersect_rows against a dense brute-force grid of lam."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dynscale.feasible import (
    LOWER,
    NO_BOUND,
    UPPER,
    Bound,
    RowSets,
    intersect_rows,
    solve_compact,
    solve_rows,
)
from dynscale.intervals import IntervalSet

INF = math.inf
GRID = np.geomspace(1e-3, 1e3, 200001)
RTOL = 1e-9  # residual tolerance of the oracle, relative to sum_h |c_h| lam^h


# -- oracle ------------------------------------------------------------------------


def _pval(c: np.ndarray, x: np.ndarray) -> np.ndarray:
    """p(x) by Horner, coefficients ascending."""
    p = np.zeros_like(x)
    for h in range(len(c) - 1, -1, -1):
        p = p * x + c[h]
    return p


def _scale(c: np.ndarray, x: np.ndarray) -> np.ndarray:
    return _pval(np.abs(c), x)


def _ends(s: IntervalSet) -> np.ndarray:
    e = np.concatenate([s.lo, s.hi])
    return e[(e > 0) & (e < INF)]


def _member(s: IntervalSet, x: np.ndarray) -> np.ndarray:
    """Membership from the definition: some lo <= x and fewer hi < x (sets are sorted)."""
    below = np.searchsorted(s.lo, x, side="right") - np.searchsorted(s.hi, x, side="left")
    return (below == 1) & (x > 0) & (x < INF)


def _check_structure(rows: RowSets, n_rows: int) -> None:
    """Padded layout: valid entries first, sorted, disjoint, sides consistent."""
    assert rows.lo.shape == rows.hi.shape == rows.valid.shape == rows.lo_side.shape
    assert rows.lo.shape[0] == n_rows
    assert rows.lo_side.dtype == rows.hi_side.dtype == np.int8
    v = rows.valid
    assert np.all(v[:, 1:] <= v[:, :-1])  # valid entries come first
    assert np.all(np.isnan(rows.lo[~v])) and np.all(np.isnan(rows.hi[~v]))
    assert np.all(rows.lo_side[~v] == NO_BOUND) and np.all(rows.hi_side[~v] == NO_BOUND)
    lo, hi = rows.lo[v], rows.hi[v]
    assert np.all(lo >= 0) and np.all(lo <= hi) and np.all(hi > 0) and np.all(np.isfinite(lo))
    np.testing.assert_array_equal(rows.lo_side[v] == NO_BOUND, lo == 0)
    np.testing.assert_array_equal(rows.hi_side[v] == NO_BOUND, hi == INF)
    assert set(np.unique(rows.lo_side)) <= {NO_BOUND, LOWER, UPPER}
    for r in range(n_rows):
        k = int(v[r].sum())
        assert k == 0 or np.all(rows.hi[r, : k - 1] < rows.lo[r, 1:k])


def _check_row(c, lower, upper, rows: RowSets, r: int) -> IntervalSet:
    """Grid oracle for row r; returns its set."""
    s = rows.row(r)
    x = np.concatenate([GRID, _ends(s)])
    p, tol = _pval(c, x), RTOL * _scale(c, x)
    inside = _member(s, x)
    bad_in = inside & ~((p >= lower - tol) & (p <= upper + tol))
    assert not bad_in.any(), f"in the set but infeasible at {x[bad_in][:3]}: {s}"
    bad_out = ~inside & (p >= lower + tol) & (p <= upper - tol)
    assert not bad_out.any(), f"feasible but outside the set at {x[bad_out][:3]}: {s}"
    # Every finite end is a root of p - lower or p - upper, on the side reported.
    v = rows.valid[r]
    for ends, sides in ((rows.lo[r, v], rows.lo_side[r, v]), (rows.hi[r, v], rows.hi_side[r, v])):
        for e, side in zip(ends, sides, strict=True):
            if 0 < e < INF:
                bound = lower if side == LOWER else upper
                assert side in (LOWER, UPPER) and np.isfinite(bound)
                res = abs(_pval(c, np.array([e]))[0] - bound)
                assert res <= RTOL * _scale(c, np.array([e]))[0], (e, side, res)
    return s


def _trimmed(c: np.ndarray) -> np.ndarray:
    """The documented semantics: leading coefficients below 1e-14 max |c_h| are dropped."""
    c = np.array(c, dtype=float)
    big = np.flatnonzero(np.abs(c) > 1e-14 * np.abs(c).max(initial=0.0))
    c[(big[-1] if big.size else 0) + 1 :] = 0.0
    return c


def _check_all(coeffs, lower, upper) -> RowSets:
    coeffs = np.asarray(coeffs, dtype=float)
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    rows = solve_rows(coeffs, lower, upper)
    _check_structure(rows, len(coeffs))
    for r in range(len(coeffs)):
        _check_row(_trimmed(coeffs[r]), lower[r], upper[r], rows, r)
    return rows


# -- strategies --------------------------------------------------------------------

mantissa = st.floats(-10, 10, allow_nan=False, allow_subnormal=False)
coef = st.one_of(st.just(0.0), st.builds(lambda m, e: m * 10.0**e, mantissa, st.integers(-2, 2)))
positive = st.floats(1e-2, 100, allow_nan=False)
level = st.floats(-100, 100, allow_nan=False, allow_subnormal=False)


@st.composite
def bounds(draw, centre=0.0):
    """(lower, upper) with lower < upper, either side possibly infinite."""
    kind = draw(st.sampled_from(["both", "lower", "upper"]))
    a = centre + draw(level)
    if kind == "lower":
        return a, INF
    if kind == "upper":
        return -INF, a
    return a, a + draw(st.floats(1e-3, 200, allow_nan=False))


@st.composite
def random_row(draw):
    degree = draw(st.integers(0, 4))
    c = [draw(coef) for _ in range(degree + 1)] + [0.0] * (4 - degree)
    return c, *draw(bounds())


@st.composite
def touching_row(draw):
    """p = a (lam - r)^2 q(lam) + b with q > 0 on lam > 0: touches b at r from one side."""
    a = draw(st.sampled_from([-1.0, 1.0])) * draw(positive)
    r, b = draw(positive), draw(level)
    q = draw(st.sampled_from([[1.0], [1.0, 1.0], [2.0, 0.0, 1.0], [0.0, 1.0]]))
    p = np.polynomial.polynomial.polymul(a * np.array([r * r, -2 * r, 1.0]), q)
    c = np.zeros(5)
    c[: len(p)] = p
    c[0] += b
    # The bound on the far side keeps only the touching point; the near side keeps all.
    lower, upper = (-INF, b) if a > 0 else (b, INF)
    if draw(st.booleans()):
        lower, upper = (b, INF) if a > 0 else (-INF, b)
    return c.tolist(), lower, upper


@st.composite
def rooted_row(draw):
    """p = a prod(lam - r_i) + b with the bound at b: roots exactly where chosen, 0 allowed."""
    root = st.one_of(st.just(0.0), positive, positive.map(lambda v: -v))
    roots = draw(st.lists(root, min_size=1, max_size=4))
    a = draw(st.sampled_from([-1.0, 1.0])) * draw(positive)
    b = draw(level)
    c = np.zeros(5)
    p = a * np.polynomial.polynomial.polyfromroots(roots)
    c[: len(p)] = p
    c[0] += b
    width = draw(st.one_of(st.just(INF), st.floats(1e-2, 100)))
    lower, upper = draw(st.sampled_from([(b, b + width), (b - width, b)]))
    return c.tolist(), lower, upper


@st.composite
def constant_row(draw):
    """Constant or identically zero polynomials, possibly padded with zero columns."""
    k = draw(st.one_of(st.just(0.0), level))
    lower, upper = draw(bounds())
    return [k, 0.0, 0.0, 0.0, 0.0], lower, upper


any_row = st.one_of(random_row(), touching_row(), rooted_row(), constant_row())


def _unzip(rows):
    c, lo, hi = zip(*rows, strict=True)
    return np.array(c, dtype=float), np.array(lo), np.array(hi)


# -- solve_rows: properties against the oracle -------------------------------------------


@settings(max_examples=200, deadline=None)
@given(st.lists(random_row(), min_size=1, max_size=4))
def test_random_rows_match_grid(rows):
    _check_all(*_unzip(rows))


@settings(max_examples=200, deadline=None)
@given(st.lists(any_row, min_size=1, max_size=4))
def test_degenerate_rows_match_grid(rows):
    _check_all(*_unzip(rows))


@settings(max_examples=200, deadline=None)
@given(touching_row())
def test_tangential_touch_is_kept(row):
    c, lower, upper = row
    rows = _check_all([c], [lower], [upper])
    s = rows.row(0)
    a, b = np.array(c), lower if np.isfinite(lower) else upper
    # The touching point r is the vertex: recover it from p - b = a (lam - r)^2 q(lam).
    x = np.geomspace(1e-2, 100, 20001)
    r = x[np.argmin(np.abs(_pval(a, x) - b))]
    assert any(lo <= r * (1 + 1e-3) and r * (1 - 1e-3) <= hi for lo, hi in s), (s, r)


@settings(max_examples=200, deadline=None)
@given(constant_row())
def test_constant_rows_exact(row):
    c, lower, upper = row
    rows = solve_rows([c], [lower], [upper])
    want = IntervalSet.positive() if lower <= c[0] <= upper else IntervalSet.empty()
    assert rows.row(0) == want


def test_examples_exact():
    rows = solve_rows(
        [[2, -3, 1], [1, -2, 1], [0, 1, 0], [0, 0, 0], [3, 0, 0], [0, 0, 1]],
        [0, -INF, 0, -1, 4, 1],
        [2, 0, INF, 1, 5, 4],
    )
    assert rows.row(0) == IntervalSet.from_pairs([(0, 1), (2, 3)])
    np.testing.assert_array_equal(rows.lo_side[0, :2], [NO_BOUND, LOWER])
    np.testing.assert_array_equal(rows.hi_side[0, :2], [LOWER, UPPER])
    assert rows.row(1).isclose(IntervalSet.from_pairs([(1, 1)]))  # (lam - 1)^2 <= 0
    assert rows.row(2) == IntervalSet.positive()  # lam >= 0: root on lam = 0
    assert rows.row(3) == IntervalSet.positive()  # identically zero within bounds
    assert rows.row(4).is_empty  # constant 3 outside [4, 5]
    assert rows.row(5) == IntervalSet.from_pairs([(1, 2)])  # 1 <= lam^2 <= 4


def test_quartic_with_four_pieces_and_a_touch():
    # p = (lam-1)(lam-2)(lam-3)(lam-4) crosses the band [-0.5, 0.5] on each monotone piece.
    c = np.polynomial.polynomial.polyfromroots([1, 2, 3, 4])
    rows = _check_all([c], [-0.5], [0.5])
    assert rows.valid.shape[1] == 11
    assert len(rows.row(0)) == 4
    # Its local maximum p(2.5) = 9/16 touches the lower bound of [9/16, 1] from below.
    rows = _check_all([c], [9 / 16], [1.0])
    s = rows.row(0)
    assert len(s) == 3 and s.lo[1] == s.hi[1] == pytest.approx(2.5, rel=1e-12)
    assert rows.lo_side[0, 1] == rows.hi_side[0, 1] == LOWER


def test_compact_sets_are_the_padded_sets():
    """solve_compact solves into two columns and solves the rows with more intervals again,
    wider; strided coefficients are taken a chunk at a time: the same sets as solve_rows in
    as many columns as the most intervals of a row."""
    rng = np.random.default_rng(7)
    n = 40_000  # more than two chunks
    planes = rng.normal(size=(5, n))  # (n, 5) coefficients seen through strides
    planes[:, ::997] = np.polynomial.polynomial.polyfromroots([1, 2, 3, 4])[:, None]
    coeffs = planes.T
    full = solve_rows(coeffs, -0.5, 0.5)
    compact = solve_compact(coeffs, -0.5, 0.5)
    assert compact.lo.shape == (n, 4)  # four intervals in the rows of roots 1, 2, 3, 4
    for name in ("lo", "hi", "valid", "lo_side", "hi_side"):
        np.testing.assert_array_equal(getattr(compact, name), getattr(full, name)[:, :4])
    _check_structure(compact, n)
    _check_row(coeffs[997], -0.5, 0.5, compact, 997)
    # Rows of one interval at most: one column.
    one = solve_compact([[0.0, 1.0], [2.0, 1.0], [5.0, 0.0]], 1.0, 3.0)
    assert one.lo.shape == (3, 1)
    assert [str(one.row(r)) for r in range(3)] == ["[1, 3]", "(0, 1]", "∅"]


def test_zero_leading_coefficients_are_trimmed():
    c = np.array([[-2.0, 1.0, 0.5, 0.0, 0.0], [-2.0, 1.0, 0.5, 1e-18, -1e-19]])
    rows = solve_rows(c, [-1.0, -1.0], [1.0, 1.0])
    assert rows.row(0) == rows.row(1)
    _check_all(c[:1], [-1.0], [1.0])


def test_extreme_roots():
    rows = solve_rows(
        [[-1e-200, 1.0, 0, 0, 0], [-1e10, 1.0, 0, 0, 0], [-1.0, 0, 0, 0, 1.0]], 0.0, INF
    )
    assert rows.lo[0, 0] == pytest.approx(1e-200, rel=1e-14)
    assert rows.lo[1, 0] == pytest.approx(1e10, rel=1e-14)
    assert rows.lo[2, 0] == pytest.approx(1.0, rel=1e-14)
    assert rows.hi[:, 0].tolist() == [INF, INF, INF]


def test_shapes_and_degrees():
    empty = solve_rows(np.zeros((0, 5)), np.zeros(0), np.ones(0))
    assert empty.lo.shape == (0, 11) and empty.n_rows == 0
    const = solve_rows([[1.0], [3.0]], 0.0, 2.0)  # D = 0, scalar bounds
    assert const.lo.shape == (2, 1)
    assert const.row(0) == IntervalSet.positive() and const.row(1).is_empty
    lin = solve_rows([[-1.0, 1.0]], 0.0, 1.0)
    assert lin.lo.shape == (1, 2) and lin.row(0) == IntervalSet.from_pairs([(1, 2)])


@pytest.mark.parametrize(
    ("args", "error", "message"),
    [
        (([1.0, 2.0], 0, 1), ValueError, r"coeffs: expected a 2-D array with 1 to 13 columns"),
        ((np.zeros((3, 14)), 0, 1), ValueError, r"got shape \(3, 14\)"),
        (([[1.0, np.nan]], 0, 1), ValueError, r"coeffs: expected finite values"),
        (([[1.0, np.inf]], 0, 1), ValueError, r"coeffs: expected finite values"),
        (([[1.0]], [0, 0], 1), ValueError, r"lower: expected shape \(1,\) or a scalar"),
        (([[1.0]], 0, np.nan), ValueError, r"upper: expected no NaN, got NaN in row 0"),
        (([[1.0]], 1, 1), ValueError, r"lower, upper: expected lower < upper, got \(1.0, 1.0\)"),
        (([["a"]], 0, 1), TypeError, r"coeffs: expected numbers"),
    ],
)
def test_solve_rows_errors(args, error, message):
    with pytest.raises(error, match=message):
        solve_rows(*args)


def test_touch_rtol_checked():
    with pytest.raises(ValueError, match="touch_rtol: expected a number >= 0"):
        solve_rows([[1.0]], 0.0, 2.0, touch_rtol=-1.0)


# -- intersect_rows -----------------------------------------------------------------


def _check_bound(rows: RowSets, group: np.ndarray, g: int, b: Bound) -> None:
    members = np.flatnonzero(group == g)
    sets = [rows.row(r) for r in members]
    probe = [GRID[::10], [1e-9, 1e9]]
    probe += [_ends(s) for s in sets] + [_ends(b.set)]
    ends = np.unique(np.concatenate(probe))
    x = np.concatenate([ends, 0.5 * (ends[1:] + ends[:-1])])
    want = np.ones(x.shape, dtype=bool)
    for s in sets:
        want &= _member(s, x)
    np.testing.assert_array_equal(_member(b.set, x), want)
    assert b.lo_row.shape == b.hi_row.shape == b.lo_side.shape == b.hi_side.shape == (len(b.set),)
    # Provenance: the row named at an end has its own interval end there, on the same
    # side, and is the first such row of the group.
    for ends_, rows_, sides, which in (
        (b.set.lo, b.lo_row, b.lo_side, "lo"),
        (b.set.hi, b.hi_row, b.hi_side, "hi"),
    ):
        for e, r, side in zip(ends_, rows_, sides, strict=True):
            if e == 0 or e == INF:
                assert r == -1 and side == NO_BOUND
                continue
            assert group[r] == g
            own = getattr(rows, which)[r] == e
            assert own.any()
            assert getattr(rows, f"{which}_side")[r][own][0] == side
            having = [m for m in members if np.any(getattr(rows, which)[m] == e)]
            assert r == min(having)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.tuples(any_row, st.integers(0, 3)), min_size=0, max_size=8),
    st.integers(1, 5),
)
def test_intersect_matches_brute_force(items, n_groups):
    if items:
        coeffs, lower, upper = _unzip([row for row, _ in items])
    else:
        coeffs, lower, upper = np.zeros((0, 5)), np.zeros(0), np.ones(0)
    group = np.array([g % n_groups for _, g in items], dtype=int)
    rows = solve_rows(coeffs, lower, upper)
    bounds_ = intersect_rows(rows, group, n_groups)
    assert len(bounds_) == n_groups
    for g, b in enumerate(bounds_):
        _check_bound(rows, group, g, b)
        if not np.any(group == g):
            assert b.set == IntervalSet.positive()


@settings(max_examples=200, deadline=None)
@given(st.lists(any_row, min_size=1, max_size=6))
def test_intersect_overall_matches_interval_algebra(items):
    rows = solve_rows(*_unzip(items))
    (b,) = intersect_rows(rows, np.zeros(len(items), dtype=int), 1)
    want = IntervalSet.positive()
    for r in range(len(items)):
        want = want & rows.row(r)
    assert b.set == want


def test_intersect_grows_past_its_buffers():
    """Two combs of 11 teeth at periods 1 and 1.05 meet in 17 pieces: more than the running
    intersection's first buffers hold, so the group is intersected again in larger ones."""
    starts = np.array([np.arange(11.0), 1.05 * np.arange(11.0), [0.5] + [np.nan] * 10])
    lo = starts
    hi = starts + 0.8
    hi[2, 0] = 100.0
    valid = ~np.isnan(lo)
    side = np.where(valid, LOWER, NO_BOUND).astype(np.int8)
    rows = RowSets(lo, hi, valid, side, np.where(valid, UPPER, NO_BOUND).astype(np.int8))
    group = np.array([0, 0, 1])
    comb, one = intersect_rows(rows, group, 2)
    assert len(comb.set) == 17
    _check_bound(rows, group, 0, comb)
    assert one.set == IntervalSet.from_pairs([(0.5, 100.0)])


def test_intersect_ties_pick_first_row():
    lo = np.array([[1.0, 5.0], [1.0, 5.0], [0.0, np.nan]])
    hi = np.array([[2.0, INF], [2.0, INF], [3.0, np.nan]])
    valid = np.array([[True, True], [True, True], [True, False]])
    lo_side = np.array([[0, 1], [1, 0], [-1, -1]], dtype=np.int8)
    hi_side = np.array([[1, -1], [0, -1], [1, -1]], dtype=np.int8)
    rows = RowSets(lo, hi, valid, lo_side, hi_side)
    b0, b1 = intersect_rows(rows, np.array([1, 1, 0]), 2)
    assert list(b1.set) == [(1.0, 2.0), (5.0, INF)]
    np.testing.assert_array_equal(b1.lo_row, [0, 0])
    np.testing.assert_array_equal(b1.hi_row, [0, -1])
    np.testing.assert_array_equal(b1.lo_side, [0, 1])
    np.testing.assert_array_equal(b1.hi_side, [1, -1])
    assert list(b0.set) == [(0.0, 3.0)]
    np.testing.assert_array_equal(b0.lo_row, [-1])
    np.testing.assert_array_equal(b0.hi_row, [2])
    (b,) = intersect_rows(rows, np.zeros(3, dtype=int), 1)
    assert list(b.set) == [(1.0, 2.0)]
    np.testing.assert_array_equal(b.lo_row, [0])
    np.testing.assert_array_equal(b.hi_row, [0])


def test_intersect_touching_and_empty():
    # [1, 2] and [2, 3] meet in the single point 2; an empty row empties its group.
    rows = solve_rows([[0, 1], [0, 1], [5, 0]], [1, 2, 0], [2, 3, 1])
    b, e = intersect_rows(rows, np.array([0, 0, 1]), 2)
    assert list(b.set) == [(2.0, 2.0)]
    np.testing.assert_array_equal(b.lo_row, [1])
    np.testing.assert_array_equal(b.hi_row, [0])
    np.testing.assert_array_equal(b.lo_side, [LOWER])
    np.testing.assert_array_equal(b.hi_side, [UPPER])
    assert e.set.is_empty and e.lo_row.shape == (0,)


def test_intersect_no_rows():
    rows = solve_rows(np.zeros((0, 5)), np.zeros(0), np.ones(0))
    assert intersect_rows(rows, np.zeros(0, dtype=int), 0) == []
    (b,) = intersect_rows(rows, np.zeros(0, dtype=int), 1)
    assert b.set == IntervalSet.positive()
    np.testing.assert_array_equal(b.lo_row, [-1])


@pytest.mark.parametrize(
    ("group", "n_groups", "message"),
    [
        (np.zeros(3, dtype=int), 1, r"group: expected shape \(2,\), got \(3,\)"),
        (np.zeros(2), 1, r"group: expected integers, got dtype float64"),
        (np.array([0, 2]), 2, r"group: expected values in \[0, 2\), got range \[0, 2\]"),
        (np.array([-1, 0]), 2, r"group: expected values in \[0, 2\)"),
        (np.zeros(2, dtype=int), -1, r"n_groups: expected an int >= 0, got -1"),
        (np.zeros(2, dtype=int), 1.0, r"n_groups: expected an int >= 0, got 1.0"),
    ],
)
def test_intersect_errors(group, n_groups, message):
    rows = solve_rows([[1.0], [1.0]], 0.0, 2.0)
    with pytest.raises(ValueError, match=message):
        intersect_rows(rows, group, n_groups)


def test_intersect_rejects_non_rowsets():
    with pytest.raises(ValueError, match="rows: expected a RowSets, got dict"):
        intersect_rows({}, np.zeros(0, dtype=int), 1)  # type: ignore[arg-type]


def test_tiny_steps_do_not_fake_convergence():
    """Found by fuzzing: near a root of 9e-168 the convergence test squared a step of
    ~1e-166, which underflows to 0, and stopped 7e-12 (relative) short of the root."""
    c = [-4.673849751115522e-228, 8.743791125145822e-255, -8.778048215162934e104]
    c += [9.62813914995179e271, -5.543953129737407e108]
    rows = solve_rows([c], [c[0]], [INF], touch_rtol=0.0, lam_unit=0.0375558472885148)
    root = 8.778048215162934e104 / 9.62813914995179e271  # p - lower = lam^2 (c2 + c3 lam) + ...
    assert rows.hi[0, 1] == INF and rows.lo[0, 1] == pytest.approx(root, rel=1e-13)


def test_far_start_does_not_stall_laguerre():
    """A start point far below the root made Laguerre's denominator overflow to a zero step:
    the iteration stalled and returned the bracket's midpoint as a root (found by the laws:
    a motor friction of 2e-308 gives a critical point at 6e-310)."""
    c = [[0.0, 1.6235548673577e-310, -0.13506432229474163, 7.6017395e-317, -6.3672906e-09]]
    rows = _check_all(c, [-1.75109485], [1.75109485])
    assert rows.row(0).isclose(IntervalSet.from_pairs([(0.0, 3.600678790)]), rtol=1e-9)


# -- rows whose iteration starts from a closed form (dynscale._roots) ----------------------


@st.composite
def even_row(draw):
    """p = a (lam² - r1²)(lam² - r2²) + b, or a touch a (lam² - r²)² + b: the even rows
    (a motor torque without friction) whose roots the kernel starts from in closed form;
    the bound at b, the other bound anywhere."""
    a = draw(st.sampled_from([-1.0, 1.0])) * draw(positive)
    r1 = draw(positive)
    r2 = r1 if draw(st.booleans()) else draw(positive)
    b = draw(level)
    c = np.zeros(5)
    c[0], c[2], c[4] = a * r1 * r1 * r2 * r2 + b, -a * (r1 * r1 + r2 * r2), a
    width = draw(st.one_of(st.just(INF), st.floats(1e-2, 100)))
    lower, upper = draw(st.sampled_from([(b, b + width), (b - width, b)]))
    return c.tolist(), lower, upper


@st.composite
def two_term_row(draw):
    """p = k + a lam^i + c lam^j (0 < i < j <= 4) with a and c of opposite signs: p' has
    one positive root, which the kernel takes in closed form."""
    i = draw(st.integers(1, 3))
    j = draw(st.integers(i + 1, 4))
    a = draw(st.sampled_from([-1.0, 1.0])) * draw(positive)
    c = np.zeros(5)
    c[0], c[i], c[j] = draw(level), a, -np.sign(a) * draw(positive)
    return c.tolist(), *draw(bounds())


@settings(max_examples=300, deadline=None)
@given(st.lists(st.one_of(even_row(), two_term_row()), min_size=1, max_size=4))
def test_closed_form_starts_match_grid(rows):
    """The rows whose roots or critical point the kernel starts from closed forms: their
    sets against the dense grid (no feasible λ left out, none let in)."""
    _check_all(*_unzip(rows))


def test_even_rows_have_their_chosen_roots():
    """p - b = (lam² - r1²)(lam² - r2²): the ends are r1 and r2 (to 1e-11: the coefficients
    are rounded), also where the closed form of the start loses digits (r2 close to r1),
    and a double root r1 = r2 is an isolated point."""
    for r1, r2 in ((0.5, 3.0), (1.0, 1.0 + 1e-4), (2e-3, 7e2)):
        c = [r1 * r1 * r2 * r2 - 1.0, 0.0, -(r1 * r1 + r2 * r2), 0.0, 1.0]
        s = _check_all([c], [-1.0], [INF]).row(0)  # p >= -1 outside (r1, r2)
        assert s.hi[0] == pytest.approx(r1, rel=1e-11) and s.lo[1] == pytest.approx(r2, rel=1e-11)
    c = [4.0 - 1.0, 0.0, -4.0, 0.0, 1.0]  # (lam² - 2)² - 1 <= -1: only lam = sqrt 2
    s = solve_rows([c], [-INF], [-1.0]).row(0)
    assert len(s) == 1 and s.lo[0] == s.hi[0] == pytest.approx(np.sqrt(2.0), rel=1e-7)


def test_binomial_critical_point_is_exact():
    """A touch at the critical point of p = lam³ - 3 lam (p' = 3 lam² - 3, root 1):
    p(1) = -2 touches the upper bound -2: an isolated point at exactly 1."""
    s = solve_rows([[0.0, -3.0, 0.0, 1.0, 0.0]], [-INF], [-2.0]).row(0)
    assert len(s) == 1 and s.lo[0] == s.hi[0] == 1.0
