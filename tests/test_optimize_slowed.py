"""A level's exchange rounds stop once the law, slowed by the scan's small excess, passes it."""

import numpy as np
import pytest

from dynscale.paper import paper_case
from dynscale.timing import driver, optimize_timing
from dynscale.timing.rows import dense_check

pytest.importorskip("casadi")

SLOWED = driver.SLOWED_EXCESS  # the default, before any test patches it


def _run(case, monkeypatch, slowed: float, model: str, **kw):
    monkeypatch.setattr(driver, "SLOWED_EXCESS", slowed)
    lines: list[str] = []
    res = optimize_timing(
        case.robot, case.trajectory, case.limits, model=model, progress=lines.append, **kw
    )
    return res, [line for line in lines if "slowed by" in line]


@pytest.mark.parametrize("model", ["elastic", "rigid"])
def test_the_slowed_law_costs_at_most_its_excess_and_keeps_the_certificate(monkeypatch, model):
    case, kw = paper_case("I"), dict(levels=2, initial_intervals=8, simulate=False)
    rounds, none = _run(case, monkeypatch, 0.0, model, **kw)  # every round to exchange_tol
    slowed, said = _run(case, monkeypatch, SLOWED, model, **kw)
    assert not none and said and said[-1].endswith("passed")
    assert rounds.certified and slowed.certified and slowed.continuous
    # at most SLOWED longer (the excess slowed away), not shorter than the rounds' optimum
    # beyond the NLP's tolerance
    assert rounds.T * (1 - 1e-6) <= slowed.T <= rounds.T * (1 + SLOWED)
    assert slowed.levels[-1].exchanges < rounds.levels[-1].exchanges
    # the core's dense check of the reported motion, not the tabulated rows
    times = np.linspace(0.0, slowed.T, 20_001)
    check = dense_check(case.robot, slowed.motion, slowed.limits, model, times)
    assert check.max_ratio <= 1.0 + 1e-6


def test_where_slowing_fails_the_rounds_go_on_to_the_same_optimum(monkeypatch):
    # Case II: slowing the law by its excess leaves a row above its bound (its part at
    # rest is near it), so the rounds go on, to the T of rounds alone.
    case, kw = paper_case("II"), dict(levels=2, initial_intervals=12, simulate=False)
    rounds, _ = _run(case, monkeypatch, 0.0, "rigid", **kw)
    res, said = _run(case, monkeypatch, SLOWED, "rigid", **kw)
    assert said and all(line.endswith("the rounds go on") for line in said)
    assert res.certified and res.T == pytest.approx(rounds.T, rel=1e-9)
