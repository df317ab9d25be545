"""Fixtures shared by the test files: the paper's cases and their scalings.

Session-scoped: each is computed once per run; results are frozen dataclasses, and no test
may write into their arrays.
"""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile

import pytest

import dynscale
from dynscale.paper import PaperCase, paper_case

# matplotlib's font cache of this run, not the home folder's: a cache written there by
# another matplotlib (e.g. a system one without its own fonts) makes it log "findfont"
# warnings, which the CLI tests would read as extra lines on stderr. The CLI subprocesses
# inherit it. A folder given by the user is kept; ours is removed when the run ends (only
# by the process that made it: the CLI subprocesses inherit the variable).
if "MPLCONFIGDIR" not in os.environ:
    os.environ["MPLCONFIGDIR"] = tempfile.mkdtemp(prefix="dynscale-tests-mpl-")
    atexit.register(shutil.rmtree, os.environ["MPLCONFIGDIR"], ignore_errors=True)


def _both_models(case: PaperCase, samples: int = 51) -> dict:
    return {
        m: dynscale.scale(case.robot, case.trajectory, case.limits, samples=samples, model=m)
        for m in ("elastic", "rigid")
    }


@pytest.fixture(scope="session")
def paper_i() -> PaperCase:
    """Case I of the paper (2R arm, motor torque limits)."""
    return paper_case("I")


@pytest.fixture(scope="session")
def paper_ii() -> PaperCase:
    """Case II of the paper."""
    return paper_case("II")


@pytest.fixture(scope="session")
def case_i(paper_i):
    """(case I, its elastic scaling at the default samples)."""
    return paper_i, dynscale.scale(paper_i.robot, paper_i.trajectory, paper_i.limits)


@pytest.fixture(scope="session")
def case_ii(paper_ii):
    """(case II, its elastic scaling at the default samples)."""
    return paper_ii, dynscale.scale(paper_ii.robot, paper_ii.trajectory, paper_ii.limits)


@pytest.fixture(scope="session")
def models_i(paper_i):
    """(case I, model → its scaling at 51 samples), both models."""
    return paper_i, _both_models(paper_i)


@pytest.fixture(scope="session")
def models_ii(paper_ii):
    """(case II, model → its scaling at 51 samples), both models."""
    return paper_ii, _both_models(paper_ii)
