"""Tests of the first level's knots from a rigid profile and of the simulation's pieces."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import make_lsq_spline

from dynscale.paper import paper_case
from dynscale.timing import TimingOptions, optimize_timing
from dynscale.timing.knots import profile_knots
from dynscale.timing.spline import split_knots, uniform_knots

pytest.importorskip("casadi")


def _kinked_profile(corner: float, size: int = 1001):
    """σ(τ) whose σ' = c (1 + |τ − corner|) has a kink at ``corner`` (σ'' jumps by 2c),
    normalized so that σ(1) = 1: the shape of a rigid optimum where its limit switches."""
    tau = np.linspace(0.0, 1.0, size)
    area = 1.0 + 0.5 * (corner**2 + (1.0 - corner) ** 2)
    speed = (1.0 + np.abs(tau - corner)) / area
    sigma = (tau + 0.5 * np.sign(tau - corner) * (tau - corner) ** 2 + 0.5 * corner**2) / area
    return tau, sigma, speed


@settings(max_examples=8, deadline=None)
@given(st.floats(0.2, 0.8))
def test_profile_knots_gather_at_the_corner_of_the_profile(corner):
    tau, sigma, speed = _kinked_profile(corner)
    assert sigma[-1] == pytest.approx(1.0, abs=1e-12)
    tol = 2e-4
    knots = profile_knots(tau, sigma, speed, 5, (1, 1), 4, tol=tol, max_intervals=200, depth=8)
    ends = np.unique(knots)
    widths = np.diff(ends)
    at = int(np.searchsorted(ends, corner, "right") - 1)
    # The interval holding the corner is among the finest, and most intervals are coarse.
    assert widths[at] <= 2.0 * widths.min()
    assert widths.min() <= 0.25 / 4  # halved there at least twice
    assert ends.size - 1 < 1.0 / widths.min()  # fewer than uniform knots that fine
    # The oracle: scipy's own least-squares spline on these knots fits σ' to the tolerance
    # (within a factor for the ends it does not hold, as the rule does).
    fit = make_lsq_spline(tau, sigma, knots, 5)
    err = np.abs(fit(tau, nu=1) - speed) * np.gradient(tau)
    assert err.sum() <= 3.0 * tol


def test_profile_knots_stop_at_their_budget():
    tau, sigma, speed = _kinked_profile(0.37)
    knots = profile_knots(tau, sigma, speed, 5, (1, 1), 4, tol=0.0, max_intervals=20, depth=30)
    assert np.unique(knots).size - 1 <= 20
    deep = profile_knots(tau, sigma, speed, 5, (1, 1), 4, tol=0.0, max_intervals=10**4, depth=3)
    assert np.diff(np.unique(deep)).min() >= 0.25 / 2**3 * (1 - 1e-9)  # at most 3 halvings


@settings(max_examples=30, deadline=None)
@given(st.integers(4, 16), st.lists(st.integers(0, 10**6), min_size=0, max_size=6))
def test_simulation_pieces_are_fewer_but_hold_the_same_samples(intervals, picks):
    from dynscale.timing.driver import SIM_MIN_SAMPLES, SIM_PER_INTERVAL, _sim_grid

    knots = uniform_knots(intervals, 5)
    for pick in picks:  # adaptive levels: halve some intervals
        ends = np.unique(knots)
        split = np.unique(np.array([pick, pick // 7]) % (ends.size - 1))
        knots = split_knots(knots, 5, split)
    ends = np.unique(knots)
    cells = round(1.0 / np.diff(ends).min())
    pieces, per = _sim_grid(ends, SIM_PER_INTERVAL)
    # The samples are those of one piece per cell of the finest grid (the rule before, with
    # a floor), so every knot is a sample; the pieces divide the cells, at least one per
    # knot interval.
    rule = max(10, round(SIM_PER_INTERVAL * (ends.size - 1) / cells))
    graded = cells > ends.size - 1  # then at least SIM_MIN_SAMPLES
    rule = max(rule, -(-SIM_MIN_SAMPLES // cells)) if graded else rule
    assert pieces * per == cells * rule
    assert pieces * per >= (SIM_MIN_SAMPLES if graded else SIM_PER_INTERVAL * (ends.size - 1))
    assert cells % pieces == 0 and pieces >= ends.size - 1
    assert np.allclose(np.round(ends * pieces * per), ends * pieces * per)
    if np.allclose(np.diff(ends), np.diff(ends)[0]):  # uniform knots: one piece each
        assert pieces == ends.size - 1


def test_auto_knots_start_the_rigid_run_at_toppra_knots():
    pytest.importorskip("toppra")
    case = paper_case("I")
    lines: list[str] = []
    kw = dict(model="rigid", levels=1, progress=lines.append)
    res = optimize_timing(case.robot, case.trajectory, case.limits, **kw, knots="auto")
    assert any(line.startswith("knots from TOPP-RA's profile") for line in lines)
    lines.clear()
    uniform = optimize_timing(case.robot, case.trajectory, case.limits, **kw, simulate=False)
    assert not any(line.startswith("knots from") for line in lines)  # the default: uniform
    assert res.levels[0].intervals > TimingOptions().initial_intervals
    assert uniform.levels[0].intervals == TimingOptions().initial_intervals
    # Kept: the certificate and the forward simulation; finer knots, a shorter first level.
    assert res.certified and res.continuous and res.simulation is not None
    assert res.tracking_error <= 1e-7
    assert res.T < uniform.T
    # "auto": TOPP-RA's knots for the adaptive (rigid) levels only.
    auto = TimingOptions(knots="auto")
    assert auto.for_model("rigid").knots == "toppra"
    assert auto.for_model("elastic").knots == "uniform"
    with pytest.raises(ValueError, match="knots: expected one of"):
        TimingOptions(knots="random")
