"""Tests of the NLP's rows near their bounds (the others left out, slot by slot)."""

from itertools import pairwise

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import dynscale.timing.driver as driver
from dynscale.paper import paper_case
from dynscale.timing import optimize_timing
from dynscale.timing.nlp import NEAR_RATIO, monotone_rows, near_slot_rows

pytest.importorskip("casadi")


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 6), st.integers(1, 5), st.data())
def test_near_slot_rows_keeps_the_near_the_worst_of_each_kind_and_free_slots(slots, rows, data):
    # The oracle: a loop over the slots with the rule written out.
    ratio = np.array(
        data.draw(st.lists(st.floats(-0.5, 1.5), min_size=slots * rows, max_size=slots * rows))
    ).reshape(slots, rows)
    kinds = tuple(data.draw(st.lists(st.sampled_from("ab"), min_size=rows, max_size=rows)))
    want = []
    for p in range(slots):
        near = {r for r in range(rows) if ratio[p, r] >= NEAR_RATIO}
        if not near:
            near = set(range(rows))
        for kind in set(kinds):
            cols = [r for r in range(rows) if kinds[r] == kind]
            near.add(cols[int(np.argmax(ratio[p, cols]))])
        want += sorted(p * rows + r for r in near)
    assert near_slot_rows(ratio, kinds).tolist() == want


#: Case I, elastic, two levels: the second level's NLPs leave rows out.
KW = dict(levels=2, initial_intervals=6, simulate=False)


@pytest.fixture(scope="module")
def every_row():
    """Case I's result with every row in every NLP (the oracle of the tests below)."""
    case = paper_case("I")
    patch = pytest.MonkeyPatch()
    patch.setattr(driver, "near_slot_rows", _every_row)
    try:
        yield optimize_timing(case.robot, case.trajectory, case.limits, **KW)
    finally:
        patch.undo()


def _every_row(ratio, kinds=None):
    return np.arange(np.asarray(ratio).size)


def _every_other_slot(ratio, kinds=None):
    # No row at the odd slots but those above 1 (exceeded by a try, which the driver's
    # ratios hold): the NLP's law is free to bulge there, and exceeds them.
    ratio = np.asarray(ratio)
    keep = ratio > 1.0
    keep[::2] = True
    return np.flatnonzero(keep.ravel())


def test_rows_near_their_bounds_give_the_optimum_of_every_row(every_row):
    case = paper_case("I")
    lines: list[str] = []
    near = optimize_timing(case.robot, case.trajectory, case.limits, progress=lines.append, **KW)
    assert near.certified and every_row.certified
    assert near.T == pytest.approx(every_row.T, rel=2e-6)
    assert any(" rows, scan excess" in line for line in lines)  # solves with rows left out


@pytest.mark.slow
def test_rows_near_their_bounds_give_the_rigid_optimum_of_every_row(monkeypatch):
    case = paper_case("I")
    kw = dict(KW, model="rigid")
    near = optimize_timing(case.robot, case.trajectory, case.limits, **kw)
    monkeypatch.setattr(driver, "near_slot_rows", _every_row)
    every = optimize_timing(case.robot, case.trajectory, case.limits, **kw)
    assert near.certified and every.certified
    assert near.T == pytest.approx(every.T, rel=2e-6)


def test_rows_left_out_that_the_law_exceeds_are_solved_again(monkeypatch, every_row):
    # Without the rows of every other slot the NLP's law exceeds them there; each such
    # solve is done again with them, and the run ends at the optimum of every row.
    case = paper_case("I")
    lines: list[str] = []
    monkeypatch.setattr(driver, "near_slot_rows", _every_other_slot)
    few = optimize_timing(case.robot, case.trajectory, case.limits, progress=lines.append, **KW)
    assert any("rows left out exceeded" in line for line in lines)
    assert few.certified
    assert few.T == pytest.approx(every_row.T, rel=1e-5)  # the exchange rounds end at 1e-6


def test_a_solve_again_with_rows_left_out_starts_warm_from_the_try_before(monkeypatch):
    # A spy on the NLP's solves: each try after "rows left out exceeded" starts from the
    # previous try's solution (clipped monotone, λ slowed) with its multipliers, in the
    # layout of every row, not from the round's start with IPOPT's own barrier.
    from dynscale.timing.nlp import SlotNlp

    case = paper_case("I")
    calls: list[tuple] = []
    solve = SlotNlp.solve

    def spy(self, x0, lam0, params, duals=None):
        out = solve(self, x0, lam0, params, duals)
        calls.append((self.keep, np.array(x0), lam0, duals, out, np.array(params)))
        return out

    monkeypatch.setattr(SlotNlp, "solve", spy)
    monkeypatch.setattr(driver, "near_slot_rows", _every_other_slot)
    lines: list[str] = []
    optimize_timing(case.robot, case.trajectory, case.limits, progress=lines.append, **KW)
    assert any("rows left out exceeded" in line for line in lines)
    again = [  # a try again: the same points (parameters), more rows
        (before, after)
        for before, after in pairwise(calls)
        if before[0] is not None
        and np.array_equal(before[5], after[5])
        and after[0].size > before[0].size
    ]
    assert again, "no try was solved again with more rows"
    for before, after in again:
        x, lam, *_, mult = before[4]
        assert np.array_equal(after[1], np.maximum.accumulate(np.clip(x, 0.0, 1.0)))
        assert lam / 1.5 < after[2] < lam  # slowed by the excess the try left
        assert after[3] is mult  # the try's multipliers, every row's layout
        assert after[4][4] < 100  # warm: far fewer iterations than a barrier from scratch


def test_an_nlp_of_the_near_rows_has_the_solution_of_every_row():
    # The oracle: the same NLP with every row. Left out where they are far from their
    # bounds at its solution, the rows change neither the solution nor the multipliers of
    # the rows kept; those left out come back at 0 in the layout of every row.
    from dynscale.timing.driver import _nlp_ratio, _problem, _start
    from dynscale.timing.nlp import SlotNlp, Slots
    from dynscale.timing.options import IPOPT_OPTIONS, TimingOptions
    from dynscale.timing.spline import free_points, spline_law

    case = paper_case("I")
    prob = _problem(
        case.robot, case.trajectory, (case.limits,), "elastic", TimingOptions(), lambda s: None
    )
    law, _ = _start(prob)
    ends = np.unique(law.knots)
    slots = Slots(ends.size - 1, ends)
    slots.add(np.linspace(ends[:-1], ends[1:], 5).ravel())
    tau, fixed, free = slots.layout(), prob.fixed, free_points(law.coefficients, prob.fixed)

    def solve(keep):
        nlp = SlotNlp(prob.nlp_rows, ends.size - 1, 5, fixed, slots.caps, IPOPT_OPTIONS, keep=keep)
        out = nlp.solve(free, 1.0 / law.duration, nlp.params(law.knots, 5, tau))
        assert out[3], out[2]
        return out

    x, lam, *_, (lam_g, _) = solve(None)
    solved = spline_law(law.knots, np.maximum.accumulate(np.clip(x, 0, 1)), 5, 1 / lam, fixed)
    keep = near_slot_rows(_nlp_ratio(prob, None, solved, tau), prob.table.kinds)
    rows = tau.size * prob.nlp_rows.rows
    assert 0 < keep.size < rows
    x2, lam2, *_, (lam_g2, _) = solve(keep)
    assert lam2 == pytest.approx(lam, rel=1e-7)
    assert np.max(np.abs(x2 - x)) < 1e-5
    head = monotone_rows(x.size)
    assert lam_g2.size == lam_g.size == head + rows
    out = np.ones(rows, dtype=bool)
    out[keep] = False
    assert np.all(lam_g2[head:][out] == 0.0)
    big = np.abs(lam_g) > 1e-3 * np.abs(lam_g).max()  # the rows that bind
    assert np.allclose(lam_g2[big], lam_g[big], rtol=1e-3)


def test_the_exact_hessian_takes_every_row():
    from dynscale.timing.driver import _problem
    from dynscale.timing.nlp import SlotNlp
    from dynscale.timing.options import TimingOptions

    case = paper_case("I")
    prob = _problem(
        case.robot, case.trajectory, (case.limits,), "elastic", TimingOptions(), lambda s: None
    )
    with pytest.raises(ValueError, match="exact Hessian"):
        SlotNlp(prob.nlp_rows, 4, 5, (5, 5), [2] * 4, {}, "exact", np.arange(3))


@settings(max_examples=200, deadline=None)
@given(ends=st.lists(st.tuples(st.floats(1e-3, 1e3), st.floats(0.0, 1.0)), min_size=0, max_size=5))
def test_the_scaling_of_a_law_is_the_feasible_lam_nearest_one(ends):
    """A law is rescaled by the λ of Λ nearest 1 in ratio, inside Λ: never 0 when Λ has a
    point, and faster when Λ lies just above 1 (an optimal law feasible only faster than
    itself, as Case II's elastic one came out on one CPU: Λ = [1 + 8e-8, 1 + 1.7e-7])."""
    feasible = [(lo, lo * (1.0 + width)) for lo, width in ends]
    lam = driver._lam_nearest_one(feasible)
    if not feasible:
        assert lam == 0.0
        return
    assert any(lo <= lam <= hi for lo, hi in feasible)
    # a dense oracle: the ends and 1 clipped into each interval
    near = min(abs(np.log(min(max(1.0, lo), hi))) for lo, hi in feasible)
    assert abs(np.log(lam)) <= near + 1e-9


def test_a_law_feasible_only_just_faster_is_run_faster():
    assert driver._lam_nearest_one([(0.3463837, 0.4724364), (1.0000000792, 1.0000001735)]) > 1.0
    assert driver._lam_nearest_one([(0.5, 0.99), (1.0, 1.0)]) == 1.0
    assert driver._lam_nearest_one([(0.25, 0.75), (2.0, 3.0)]) == pytest.approx(0.75)
