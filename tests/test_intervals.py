"""IntervalSet: construction, validation, algebra against brute-force membership, output."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dynscale.intervals import IntervalSet

INF = math.inf


def _pairs_from_points(points: list[int], unbounded: bool) -> list[tuple[float, float | None]]:
    """Pairs over small integers (so that touching and shared ends happen often)."""
    pts = [float(p) for p in points]
    pairs: list[tuple[float, float | None]] = []
    for a, b in zip(pts[0::2], pts[1::2], strict=False):
        pairs.append((min(a, b), max(a, b)))
    if unbounded:
        pairs.append((pts[-1] if pts else 0.0, None))
    return pairs


set_strategy = st.builds(
    lambda pts, unb: IntervalSet.from_pairs(_pairs_from_points(pts, unb)),
    st.lists(st.integers(0, 12), max_size=8),
    st.booleans(),
)


def _probe(*sets: IntervalSet) -> np.ndarray:
    """All ends, points between and around them, and 0 and inf themselves."""
    ends = [0.0, 20.0]
    for s in sets:
        ends += [e for e in np.concatenate([s.lo, s.hi]) if np.isfinite(e)]
    ends = np.unique(ends)
    mids = 0.5 * (ends[1:] + ends[:-1])
    return np.concatenate([ends, mids, [1e-9, 1e9, INF]])


def _brute(s: IntervalSet, x: np.ndarray) -> np.ndarray:
    """Membership straight from the definition: lo <= x <= hi, 0 < x < inf."""
    inside = np.zeros(x.shape, dtype=bool)
    for a, b in s:
        inside |= (x >= a) & (x <= b)
    return inside & (x > 0) & (x < INF)


# -- construction and validation ----------------------------------------------------


def test_constructors():
    assert IntervalSet.empty().is_empty
    assert len(IntervalSet.empty()) == 0
    pos = IntervalSet.positive()
    assert list(pos) == [(0.0, INF)]
    assert not pos.is_empty


def test_from_pairs_sorts_and_merges_overlapping_and_touching():
    s = IntervalSet.from_pairs([(5, 6), (1, 2), (2, 3), (2.5, 2.7), (7, 7), (8, None)])
    assert list(s) == [(1.0, 3.0), (5.0, 6.0), (7.0, 7.0), (8.0, INF)]
    assert IntervalSet.from_pairs([(1, 4), (2, 3)]) == IntervalSet.from_pairs([(1, 4)])
    assert IntervalSet.from_pairs([]) == IntervalSet.empty()
    # (0, 0) is empty (lam = 0 is excluded) and is dropped
    assert IntervalSet.from_pairs([(0, 0)]).is_empty
    assert list(IntervalSet.from_pairs([(0, 0), (0, 1)])) == [(0.0, 1.0)]


@pytest.mark.parametrize(
    ("pairs", "message"),
    [
        ([(2.0, 1.0)], r"intervals: expected lo <= hi, got \(2.0, 1.0\)"),
        ([(-1.0, 1.0)], r"intervals: expected lo >= 0, got \(-1.0, 1.0\)"),
        ([(float("nan"), 1.0)], r"intervals: expected no NaN, got \(nan, 1.0\)"),
        ([(INF, INF)], r"intervals: expected a finite lo, got \(inf, inf\)"),
        ([(1.0, 2.0, 3.0)], r"intervals: expected \(lo, hi\) pairs, got \(1.0, 2.0, 3.0\)"),
        ([3.0], r"intervals: expected \(lo, hi\) pairs, got 3.0"),
    ],
)
def test_from_pairs_errors(pairs, message):
    with pytest.raises(ValueError, match=message):
        IntervalSet.from_pairs(pairs)


def test_constructor_validates():
    with pytest.raises(ValueError, match=r"sorted disjoint intervals, got \(1.0, 3.0\) before"):
        IntervalSet(np.array([1.0, 2.0]), np.array([3.0, 4.0]))
    with pytest.raises(ValueError, match="sorted disjoint"):  # touching: must be merged
        IntervalSet(np.array([1.0, 2.0]), np.array([2.0, 4.0]))
    with pytest.raises(ValueError, match=r"expected hi > 0"):
        IntervalSet(np.array([0.0]), np.array([0.0]))
    with pytest.raises(ValueError, match=r"equal 1-D shape, got \(2,\) and \(1,\)"):
        IntervalSet(np.array([1.0, 2.0]), np.array([3.0]))
    with pytest.raises(ValueError, match="expected lo <= hi"):
        IntervalSet(np.array([3.0]), np.array([1.0]))


def test_frozen_and_read_only():
    s = IntervalSet.from_pairs([(1, 2)])
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.lo = np.array([0.0])  # type: ignore[misc]
    with pytest.raises(ValueError):
        s.lo[0] = 0.5
    # The constructor copies: mutating the input does not change the set.
    lo = np.array([1.0])
    t = IntervalSet(lo, np.array([2.0]))
    lo[0] = 1.5
    assert t.inf == 1.0


# -- properties ------------------------------------------------------------------


def test_inf_sup():
    s = IntervalSet.from_pairs([(0, 1), (3, None)])
    assert s.inf == 0.0
    assert s.sup == INF
    t = IntervalSet.from_pairs([(1.5, 2), (3, 4.25)])
    assert (t.inf, t.sup) == (1.5, 4.25)
    with pytest.raises(ValueError, match="empty set has no sup"):
        _ = IntervalSet.empty().sup
    with pytest.raises(ValueError, match="empty set has no inf"):
        _ = IntervalSet.empty().inf


def test_contains():
    s = IntervalSet.from_pairs([(0, 1), (2, 2), (3, None)])
    assert 0.5 in s and 1.0 in s and 2.0 in s and 3.0 in s and 1e300 in s
    assert 0.0 not in s and 1.5 not in s and -1.0 not in s and INF not in s
    assert float("nan") not in s
    x = np.array([0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, INF, -1.0])
    np.testing.assert_array_equal(s.contains(x), _brute(s, x))
    assert not IntervalSet.empty().contains(np.array([1.0])).any()


def test_list_iter_len():
    s = IntervalSet.from_pairs([(0, 1), (2, None)])
    assert s.to_list() == [[0.0, 1.0], [2.0, None]]
    assert IntervalSet.from_pairs(s.to_list()) == s  # round trip
    assert list(s) == [(0.0, 1.0), (2.0, INF)]
    assert all(type(v) is float for pair in s for v in pair)
    assert len(s) == 2


def test_eq_hash_isclose():
    a = IntervalSet.from_pairs([(1, 2), (3, 4)])
    b = IntervalSet(np.array([1.0, 3.0]), np.array([2.0, 4.0]))
    assert a == b and hash(a) == hash(b)
    assert len({a, b}) == 1
    assert a != IntervalSet.from_pairs([(1, 2)])
    assert a != "not a set"
    c = IntervalSet.from_pairs([(1 + 1e-12, 2), (3, 4 - 1e-12)])
    assert a != c and a.isclose(c) and not a.isclose(c, rtol=1e-14)
    assert not a.isclose(IntervalSet.from_pairs([(1, 2)]))
    # open at 0 is not close to a closed end near 0 unless atol allows it
    z = IntervalSet.from_pairs([(0, 1)])
    assert not z.isclose(IntervalSet.from_pairs([(1e-20, 1)]))
    assert z.isclose(IntervalSet.from_pairs([(1e-20, 1)]), atol=1e-15)
    assert IntervalSet.positive().isclose(IntervalSet.positive())


def test_str_repr():
    s = IntervalSet.from_pairs([(3.1, 4.2), (0.0, 2.5365)])
    assert str(s) == "(0, 2.5365] ∪ [3.1, 4.2]"
    assert repr(s) == "IntervalSet((0, 2.5365] ∪ [3.1, 4.2])"
    assert str(IntervalSet.empty()) == "∅"
    assert str(IntervalSet.positive()) == "(0, ∞)"
    assert str(IntervalSet.from_pairs([(5, None)])) == "[5, ∞)"
    assert str(IntervalSet.from_pairs([(1, 1)])) == "[1, 1]"
    assert str(IntervalSet.from_pairs([(1 / 3, 2)])) == "[0.333334, 2]"  # lower ends round up
    assert repr(IntervalSet.from_pairs([(1 / 3, 2)])) == "IntervalSet([0.3333333333333333, 2.0])"


# -- algebra against brute force -----------------------------------------------------


def _assert_valid(s: IntervalSet) -> None:
    assert np.all(s.lo <= s.hi) and np.all(s.lo >= 0) and np.all(s.hi > 0)
    assert np.all(s.hi[:-1] < s.lo[1:])


@settings(max_examples=200, deadline=None)
@given(set_strategy, set_strategy)
def test_and_or_match_brute_force(a, b):
    x = _probe(a, b)
    inter, union = a & b, a | b
    _assert_valid(inter)
    _assert_valid(union)
    np.testing.assert_array_equal(inter.contains(x), _brute(a, x) & _brute(b, x))
    np.testing.assert_array_equal(union.contains(x), _brute(a, x) | _brute(b, x))
    np.testing.assert_array_equal(_brute(inter, x), inter.contains(x))
    # Ends of the results are ends of the operands.
    ends = set(np.concatenate([a.lo, a.hi, b.lo, b.hi]).tolist())
    assert set(np.concatenate([inter.lo, inter.hi]).tolist()) <= ends
    assert set(np.concatenate([union.lo, union.hi]).tolist()) <= ends
    assert a & b == b & a and a | b == b | a
    assert a & a == a and a | a == a
    assert a & IntervalSet.positive() == a and a | IntervalSet.empty() == a
    assert (a & IntervalSet.empty()).is_empty


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 12), st.integers(0, 12)), max_size=8))
def test_from_pairs_matches_brute_force(raw):
    pairs = [(float(min(p)), float(max(p))) for p in raw]
    s = IntervalSet.from_pairs(pairs)
    _assert_valid(s)
    x = _probe(s, IntervalSet.from_pairs([(v, v) for p in pairs for v in p if v > 0]))
    want = np.zeros(x.shape, dtype=bool)
    for lo, hi in pairs:
        want |= (x >= lo) & (x <= hi) & (x > 0)
    np.testing.assert_array_equal(s.contains(x), want)


def test_and_examples():
    a = IntervalSet.from_pairs([(0, 2), (3, 4)])
    assert list(a & IntervalSet.from_pairs([(2, 3.5)])) == [(2.0, 2.0), (3.0, 3.5)]
    assert list(a & IntervalSet.from_pairs([(0, 1)])) == [(0.0, 1.0)]
    assert (a & IntervalSet.from_pairs([(2.5, 2.9)])).is_empty
    assert list(a | IntervalSet.from_pairs([(2, 3)])) == [(0.0, 4.0)]
    assert a.__and__(3) is NotImplemented and a.__or__(3) is NotImplemented


def test_printed_ends_round_inward():
    """Issue 8: 1.9749668 printed as 1.97497 was outside the set; every printed end is inside."""
    from dynscale.intervals import format_inward

    s = IntervalSet.from_pairs([(1 / 3, 1.9749668), (2.12345678, 2.12345679), (3.0, 3.0)])
    assert str(s) == "[0.333334, 1.97496] ∪ [2.12345678, 2.12345679] ∪ [3, 3]"
    printed = str(s).replace("[", "").replace("]", "").replace("∪", ",").split(",")
    assert all(float(x) in s for x in printed)
    assert format_inward(1.9749668, "upper") == "1.97496"
    assert format_inward(1.9749668, "lower") == "1.97497"
    assert format_inward(3.1, "lower") == "3.1"  # the float 3.1 reads back as itself
    with pytest.raises(ValueError, match="end: expected 'lower' or 'upper'"):
        format_inward(1.0, "top")
    assert repr(s).count("1.9749668") == 1  # exact ends stay available


def test_an_end_rounded_inward_stays_in_its_interval():
    """An interval narrower than the rounding step: 6 digits would put the upper end of
    [2939.0272, 2939.0274] at 2939.02, outside it (issue 8: λ_max printed outside an island
    broke the limits). With its other end given, as many more digits as needed are used."""
    from dynscale.intervals import format_inward

    lo, hi = 2939.027204, 2939.027395
    assert format_inward(hi, "upper") == "2939.02"  # alone: inward, but past the other end
    assert format_inward(hi, "upper", other=lo) == "2939.0273"
    assert format_inward(lo, "lower", other=hi) == "2939.0273"
    assert lo <= float(format_inward(hi, "upper", other=lo)) <= hi
    assert format_inward(1.9749668, "upper", other=0.5) == "1.97496"  # wide: as before
    assert format_inward(0.0, "lower", other=1.0) == "0"
    assert format_inward(2.0, "lower", other=np.inf) == "2"
    point = 1235.5289502542932
    assert float(format_inward(point, "upper", other=point)) == point  # exact when it must
    for a, b in [(lo, hi), (1.000011, 1.000019), (5e-7, 5.0000001e-7)]:
        s = IntervalSet.from_pairs([(a, b)])
        printed = str(s)[1:-1].split(", ")
        assert all(float(x) in s for x in printed), str(s)


def test_membership_of_numbers_and_text():
    s = IntervalSet.from_pairs([(0, 1), (2, 3)])
    assert s.contains(1.0).shape == () and bool(s.contains(1.0))
    assert not s.contains(np.nan) and not s.contains(1.5)
    assert s.contains([[0.5, 1.5], [2.5, 4.0]]).tolist() == [[True, False], [True, False]]
    with pytest.raises(TypeError, match=r"lam: expected numbers, got '1\.0'"):
        s.contains("1.0")
    with pytest.raises(TypeError, match="lam: expected numbers"):
        _ = "1.0" in s
