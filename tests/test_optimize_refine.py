"""Tests of the optimizer's start and refinement: TOPP-RA's start, adaptive knots, the stop rule."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import BSpline

from dynscale.paper import paper_case
from dynscale.timing import TimingOptions, dense_check, optimize_timing
from dynscale.timing.nlp import Slots
from dynscale.timing.spline import SplineTiming, graded_ends, refine, split_knots, uniform_knots

pytest.importorskip("casadi")


@settings(max_examples=40, deadline=None)
@given(
    st.integers(4, 16),
    st.sampled_from([5, 7]),
    st.data(),
)
def test_refine_onto_split_knots_is_exact(intervals, degree, data):
    # Knot insertion keeps the spline: the oracle is scipy's evaluation of both splines.
    knots = uniform_knots(intervals, degree)
    coef = np.sort(
        data.draw(
            st.lists(st.floats(0, 1), min_size=intervals + degree, max_size=intervals + degree)
        )
    )
    coef[0], coef[-1] = 0.0, 1.0
    split = np.array(sorted(data.draw(st.sets(st.integers(0, intervals - 1), min_size=1))))
    new = split_knots(knots, degree, split)
    assert np.unique(new).size == intervals + 1 + split.size
    assert set(np.unique(knots)) <= set(np.unique(new))
    fine = refine(knots, coef, degree, new, (1, 1))
    x = np.linspace(0.0, 1.0, 1001)
    assert np.max(np.abs(BSpline(new, fine, degree)(x) - BSpline(knots, coef, degree)(x))) < 1e-9


@settings(max_examples=40, deadline=None)
@given(
    st.integers(4, 40),
    st.sampled_from([1, 5, 7]),
    st.integers(0, 3),
    st.data(),
)
def test_law_derivatives_from_its_pieces_are_scipys(intervals, degree, depth, data):
    # σ and its four derivatives by Horner's rule on the law's polynomial pieces: the oracle
    # is scipy's B-spline evaluation of each derivative, on uniform and graded knots, at the
    # knots themselves and at both ends.
    knots = graded_ends(uniform_knots(intervals, degree), degree, depth)
    n = knots.size - degree - 1
    coef = np.sort(data.draw(st.lists(st.floats(0, 1), min_size=n, max_size=n)))
    coef[0], coef[-1] = 0.0, 1.0
    law = SplineTiming(knots, coef, degree, 1.3)
    tau = np.r_[np.linspace(0.0, 1.0, 257), np.unique(knots), 1.0 - 1e-15]
    got = law.normalized(tau)
    assert got.shape == (5, tau.size)
    for k in range(5):
        want = BSpline(knots, coef, degree)(tau, nu=k) if k <= degree else np.zeros(tau.size)
        scale = max(1.0, float(np.abs(want).max()))
        assert np.abs(got[k] - want).max() <= 1e-11 * scale, k


def test_slots_follow_non_uniform_knot_intervals():
    breaks = np.array([0.0, 0.25, 0.375, 0.5, 1.0])
    slots = Slots(4, breaks)
    slots.add(np.array([0.1, 0.3, 0.374, 0.45, 0.5, 0.99, 1.0]))
    # The interval of a point is the one its value falls in (its start inclusive).
    assert slots.caps == [1, 2, 1, 3]


def test_toppra_start_is_the_fitted_toppra_optimum():
    pytest.importorskip("toppra")
    from dynscale.timing import toppra_rigid
    from dynscale.timing.driver import _problem, _toppra_law

    case = paper_case("I")
    opts = TimingOptions()
    prob = _problem(case.robot, case.trajectory, (case.limits,), "elastic", opts, lambda s: None)
    knots = uniform_knots(48, opts.degree)
    law = _toppra_law(prob, knots)
    topp = toppra_rigid(case.robot, case.trajectory, case.limits)
    assert law is not None and topp is not None
    assert law.duration == pytest.approx(topp.T, rel=1e-12)
    # The fit follows TOPP-RA's s(t) (the oracle: its own samples) and holds the fixed ends.
    s_fit = law.derivatives(np.asarray(topp.t))[0]
    assert np.max(np.abs(s_fit - np.asarray(topp.s))) < 1e-2
    lo, hi = prob.fixed
    assert np.all(law.coefficients[:lo] == 0.0) and np.all(law.coefficients[-hi:] == 1.0)
    assert np.all(np.diff(law.coefficients) >= 0.0)  # monotone


def test_adaptive_levels_halve_the_intervals_with_slack():
    from dynscale.timing.driver import SPLIT_SHARE, _finer_knots, _problem

    case = paper_case("II")
    res = optimize_timing(case.robot, case.trajectory, case.limits, levels=1, simulate=False)
    law = res.timing
    opts = TimingOptions(refinement="adaptive")
    prob = _problem(case.robot, case.trajectory, (case.limits,), "elastic", opts, lambda s: None)
    new = np.unique(_finer_knots(prob, law))
    old = np.unique(law.knots)
    split = {i for i in range(old.size - 1) if np.any((new > old[i]) & (new < old[i + 1]))}
    assert 0 < len(split) < old.size - 1
    assert new.size == old.size + len(split)  # each split interval halved once
    # The oracle: each interval's lost time (mean slack times width) by the core's dynamics
    # on a dense grid of it; the split intervals are those holding SPLIT_SHARE of it.
    slack = []
    for a, b in itertools.pairwise(old):
        tau = np.linspace(a, b, 33)
        check = dense_check(case.robot, res.motion, (case.limits,), "elastic", tau * law.duration)
        slack.append(np.clip(1.0 - check.ratio.max(axis=1), 0.0, None).mean() * (b - a))
    slack = np.array(slack)
    order = np.argsort(-slack)
    before = np.r_[0.0, np.cumsum(slack[order])[:-1]] / slack.sum()  # share ahead of each
    # Clear cases only (the scans differ a little): well inside the share split, well out not.
    assert all(i in split for i in order[before <= SPLIT_SHARE - 0.1])
    assert not any(i in split for i in order[before >= SPLIT_SHARE + 0.05])
    # The default for the elastic model halves every interval, for the rigid one it adapts.
    for model, every in (("elastic", True), ("rigid", False)):
        lims = (case.limits,)
        prob = _problem(case.robot, case.trajectory, lims, model, TimingOptions(), lambda s: None)
        assert prob.opts.refinement == ("uniform" if every else "adaptive")
        assert prob.opts.levels == (6 if every else 10)
    prob = _problem(
        case.robot, case.trajectory, (case.limits,), "elastic", TimingOptions(), lambda s: None
    )
    assert np.unique(_finer_knots(prob, law)).size == 2 * (old.size - 1) + 1


def test_levels_stop_at_level_rtol_not_at_a_level_count():
    case = paper_case("I")
    kw = dict(levels=6, simulate=False)
    loose = optimize_timing(case.robot, case.trajectory, case.limits, level_rtol=0.05, **kw)
    # Case I: the second level gains about 1.5 % (0.2909 -> 0.2865 s) < 5 %: it stops there.
    assert len(loose.levels) == 2 and loose.stop.startswith("level 2 shortened T by")
    gain = 1.0 - loose.levels[1].T / loose.levels[0].T
    assert 0.0 < gain < 0.05
    assert loose.certified
    # Two levels at most while T still falls by more than level_rtol: said, not hidden.
    strict = optimize_timing(
        case.robot, case.trajectory, case.limits, levels=2, level_rtol=1e-3, simulate=False
    )
    assert strict.T == pytest.approx(loose.T, rel=1e-3)  # the same level, exchanged apart
    assert strict.stop.startswith("not converged")
    assert "not converged" in strict.message and strict.certified
    with pytest.raises(ValueError, match="level_rtol: expected a finite number >= 0"):
        TimingOptions(level_rtol=-1e-3)
    with pytest.raises(ValueError, match="start: expected"):
        TimingOptions(start="zero")
    with pytest.raises(ValueError, match="refinement: expected"):
        TimingOptions(refinement="random")


def test_toppra_start_ends_at_the_same_certified_optimum():
    pytest.importorskip("toppra")
    case = paper_case("I")
    kw = dict(levels=1, simulate=False)
    runs = [
        optimize_timing(case.robot, case.trajectory, case.limits, start=start, **kw)
        for start in ("uniform", "toppra")
    ]
    assert all(r.certified and r.continuous for r in runs)
    # The same local optimum of the same NLP (measured 0.290889 s from both starts).
    assert runs[1].T == pytest.approx(runs[0].T, rel=2e-4)
    assert runs[1].T < 0.9 * runs[1].uniform_T


@pytest.mark.slow
def test_rigid_default_run_is_within_half_a_percent_of_toppra_on_a_tour():
    # Issue 20: on the UR5 tour the uniform levels ended +1.23 % above TOPP-RA's rigid T
    # (384 intervals, still falling by 1.3 % a level). The default (adaptive) rigid levels
    # refine where the binding limit switches and converge to level_rtol: measured
    # 1.13524 s against TOPP-RA's 1.13401 s (+0.11 %), 142 intervals (from TOPP-RA's knots,
    # knots = "toppra": 1.13522 s, 144 intervals, 7 levels instead of 9). The oracle is
    # TOPP-RA's own optimum (feasible at its gridpoints only, so it may also be above ours).
    pytest.importorskip("toppra")
    from pathlib import Path

    from dynscale.jobs import load_job
    from dynscale.timing import toppra_rigid

    job = load_job(Path(__file__).resolve().parents[1] / "examples" / "ur5_tour.toml")
    lims = tuple(job.limits)
    topp = toppra_rigid(job.robot, job.trajectory, lims, gridpoints=2001)
    res = optimize_timing(job.robot, job.trajectory, lims, model="rigid")
    assert topp is not None and topp.T is not None
    assert res.certified and res.continuous and res.simulation is not None
    assert res.stop.endswith("converged")
    assert res.T <= topp.T * 1.005
    assert res.levels[-1].intervals < 384  # fewer intervals than the uniform levels had


def test_a_free_end_is_held_by_points_packed_towards_it():
    # Case II's path rests at both ends, so only σ is fixed there and the law leaves at
    # speed. Without points packed towards the ends a level's first solve exceeded a torque
    # 6.8-fold in the first quarter of an end interval (measured at 12 intervals; every
    # uniform level from 96). The oracle is the core's dynamics on the dense grid of that
    # first law (the level's max_ratio, before the uniform slowing) and of the result.
    from dynscale.timing.driver import END_POINTS, _end_points

    ends = np.linspace(0.0, 1.0, 13)
    packed = _end_points(ends, (1, 1), 4)
    assert packed.size == 2 * END_POINTS
    h = ends[1] / 4  # the first constraint point after τ = 0
    assert np.all((packed[:END_POINTS] > 0) & (packed[:END_POINTS] < h))
    assert np.allclose(packed[END_POINTS:], 1.0 - packed[:END_POINTS])
    assert _end_points(ends, (5, 5), 4).size == 0  # σ⁽¹⁾…σ⁽⁴⁾ fixed: nothing to hold
    case = paper_case("II")
    kw = dict(levels=1, max_exchanges=0, simulate=False)
    res = optimize_timing(case.robot, case.trajectory, case.limits, **kw)
    law = res.levels[0]
    assert law.exchanges == 1
    tau = np.linspace(0.0, 1.0, 4001)
    check = dense_check(case.robot, res.motion, (case.limits,), "elastic", tau * res.T)
    # The one solve's law (its own T, NLP) exceeds the torque by a few % at most, not 7-fold.
    assert law.max_ratio < 1.1
    assert law.T < 0.5 * res.uniform_T  # the fast law, unexchanged
    # What is reported is certified (here the uniform start: a law slowed uniformly does
    # not shed an excess at rest, the exchange rounds do).
    assert res.certified and check.max_ratio <= 1.0 + 1e-6


def test_uniform_levels_grade_the_ends_where_the_law_starts_at_rest():
    from dynscale.timing.driver import END_DEPTH, _finer_knots, _first_knots, _problem
    from dynscale.timing.spline import SplineTiming, greville

    case = paper_case("I")
    lims = (case.limits,)
    for rest, graded in (("timing", True), ("auto", False)):
        opts = TimingOptions(rest=rest)
        prob = _problem(case.robot, case.trajectory, lims, "elastic", opts, lambda s: None)
        assert prob.fixed == ((5, 5) if graded else (1, 1))
        knots = _first_knots(prob)
        for level in range(4):
            ends = np.unique(knots)
            width, n = np.diff(ends), 12 * 2**level
            if graded:  # the uniform width, and at each end h/2^d, h/2^d, h/2^(d-1), ..., h/2
                end = np.r_[2.0**-END_DEPTH, 2.0 ** -np.arange(END_DEPTH, 0, -1)] / n
                assert width.size == n - 2 + 2 * (END_DEPTH + 1)
                np.testing.assert_allclose(width[: END_DEPTH + 1], end, rtol=1e-12)
                np.testing.assert_allclose(width[::-1][: END_DEPTH + 1], end, rtol=1e-12)
                np.testing.assert_allclose(width[END_DEPTH + 1 : -END_DEPTH - 1], 1 / n)
            else:  # every interval halved, as before
                np.testing.assert_allclose(width, 1 / n, rtol=1e-12)
            law = SplineTiming(knots, greville(knots, 5) ** 2, 5, 1.0)
            new = _finer_knots(prob, law)
            assert set(ends) <= set(np.unique(new))  # nested: the law carried over exactly
            full = refine(knots, law.coefficients, 5, new, (1, 1))
            tau = np.linspace(0.0, 1.0, 997)
            fine = BSpline(new, full, 5)(tau)
            np.testing.assert_allclose(fine, law.spline(tau), atol=1e-12)
            knots = new


def test_graded_ends_shorten_a_law_that_starts_and_ends_at_rest(monkeypatch):
    """σ' … σ'''' held at 0 at both ends (``rest = "timing"``): the law's s⁽⁴⁾ must ramp up
    from 0 inside its first knot interval, so uniform levels lose time in proportion to
    its width; graded ends take it back. The oracle for how far: the optimum that may leave
    its ends at speed (``rest = "auto"``, Case I's path rests there), a bound below."""
    import dynscale.timing.driver as driver

    case = paper_case("I")
    args = (case.robot, case.trajectory, case.limits)
    free = optimize_timing(*args, levels=3, simulate=False)
    graded = optimize_timing(*args, rest="timing", levels=3)
    monkeypatch.setattr(driver, "END_DEPTH", 0)  # the uniform levels of before
    uniform = optimize_timing(*args, rest="timing", levels=3)
    for res in (uniform, graded):
        assert res.certified and res.continuous and res.tracking_error < 1e-8
        # At rest at both ends: s' ... s'''' vanish there (to the round-off of their size).
        size = np.abs(res.timing.derivatives(np.linspace(0.0, res.T, 2001))).max(axis=1)
        ends = res.timing.derivatives(np.array([0.0, res.T]))
        assert np.all(np.abs(ends[1:]).max(axis=1) < 1e-8 * size[1:])
        assert res.T > free.T
    # Measured: 12, 24, 48 uniform intervals 0.4677, 0.3561, 0.3165 s; graded 0.3146,
    # 0.2975, 0.2907 s; free ends 0.2865 s.
    assert graded.T < 0.93 * uniform.T
    assert graded.T < 1.02 * free.T
    assert [lv.intervals for lv in graded.levels] == [18, 30, 54]
