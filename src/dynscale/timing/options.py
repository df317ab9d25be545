"""Options of :func:`~dynscale.timing.optimize_timing`, and the IPOPT options it uses."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import choice
from ..errors import InputError

__all__ = [
    "ACCEPTED",
    "HESSIANS",
    "IPOPT_OPTIONS",
    "IPOPT_WARM_OPTIONS",
    "REFINEMENTS",
    "RESTS",
    "STARTS",
    "TimingOptions",
]

#: How the motion is made rest-to-rest (see :class:`TimingOptions`).
RESTS = ("timing", "auto")
#: Where the first level starts (see :class:`TimingOptions`).
STARTS = ("uniform", "toppra")
#: Which knot intervals a level halves (see :class:`TimingOptions`).
REFINEMENTS = ("uniform", "adaptive")
#: IPOPT's Hessian of the Lagrangian (see :class:`TimingOptions`).
HESSIANS = ("exact", "limited-memory")


#: IPOPT options of every solve (CasADi ``nlpsol`` names); ``ipopt.max_iter`` is an option.
IPOPT_OPTIONS: dict = {
    "ipopt.print_level": 0,
    "print_time": False,
    "ipopt.sb": "yes",
    "ipopt.tol": 1e-7,  # T to ~1e-8: the certificate asks 1e-6 (1e-9 cost 20 % more iterations)
    "ipopt.acceptable_tol": 1e-7,
    "ipopt.mu_strategy": "adaptive",
    # The Hessian (exact or L-BFGS) is set by the NLP itself (TimingOptions.hessian).
    # MUMPS orders the KKT matrix by approximate minimum degree, not by its automatic
    # choice: the matrix is a few dozen spline variables bordered by thousands of
    # constraint rows, which AMD orders as well at half the cost per iteration (measured:
    # the Panda's 64-interval solves 1.13 -> 0.63 s, the same iterates).
    "ipopt.mumps_pivot_order": 0,
}


#: Added for the re-solves of an exchange round: start at the last primal-dual point.
IPOPT_WARM_OPTIONS: dict = {
    "ipopt.warm_start_init_point": "yes",
    "ipopt.warm_start_bound_push": 1e-9,
    "ipopt.warm_start_bound_frac": 1e-9,
    "ipopt.warm_start_slack_bound_push": 1e-9,
    "ipopt.warm_start_slack_bound_frac": 1e-9,
    "ipopt.warm_start_mult_bound_push": 1e-9,
    "ipopt.mu_init": 1e-7,
}


#: IPOPT statuses whose point is used.
ACCEPTED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


@dataclass(frozen=True)
class TimingOptions:
    """Options of :func:`optimize_timing` (frozen; ``dataclasses.replace`` makes variants).

    Attributes
    ----------
    degree : {5, 7}
        Degree of the B-spline σ(τ).
    initial_intervals : int
        Knot intervals of the first level (≥ 4); each further level doubles them.
    levels : int
        Refinement levels at most, a guard on time and memory (the levels stop at
        ``level_rtol``; when the last one still shortened T by more, the result says so in
        ``stop`` and ``message``). Measured: a 3-waypoint Panda path ran all 8 levels to
        1536 intervals in 124 s of CPU and 2.1 GB, 0.3 % from its limit at 768.
    level_rtol : float
        Stop refining when a level shortens T by less than this fraction. Each level about
        halves the gap to the converged optimum (measured on the Panda: 1.7, 0.86, 0.42 %),
        so the run ends about this far above it.
    points_per_interval : int
        Constraint points per knot interval.
    density : int
        The dense check grid has this many times more points than the collocation.
    scan_density : int
        The exchange rounds look for violations on a grid this many times finer than the
        constraint points (with ``density``, the grid of the level's certificate).
    table_samples : int
        Points of the s-grid on which the twelve-monomial coefficients are tabulated.
    rtol : float
        Certified when the dense check finds max ratio ≤ 1 + rtol.
    exchange_tol : float
        A level's exchange rounds stop when the scan's max ratio is ≤ 1 + exchange_tol (the
        final dense check then slows the law uniformly by what is left, if anything).
        1e-4 saved 27 % of the CPU time on the Panda (rigid, T 0.003 % longer), but on
        Case II the law left at 1 + 6e-5 was not certified at any level (T stayed the
        uniform optimum 2.1167 s, against 0.9715 s at 1e-6): hence 1e-6.
    coarse_tol : float
        The same for the levels before the one the run ends at: they only give the next
        level its start and its constraint points, and the next level moves T by percents
        (measured on the Panda: 1e-2 here and 1e-6 at the last level give the same T as
        1e-6 everywhere, in a third of the time). The level a run ends at is exchanged on
        to ``exchange_tol``.
    max_exchanges : int
        Exchange rounds per level at most.
    rest : {"timing", "auto"}
        How the motion is made rest-to-rest (see :func:`optimize_timing`).
    simulate : bool
        Run the forward simulation of the result (:func:`dynscale.simulation.simulate`).
    max_iter : int
        IPOPT iterations per solve at most.
    time_limit : float, optional
        Do not start a level expected to end after this many seconds (a level takes about
        2.5 times the last); the best level so far is returned.
    target : float, optional
        Stop refining once a level's certified T is at most this, s.
    warm_start : bool
        Start every exchange re-solve from the last solve's primal and dual point (IPOPT
        warm start); False solves each round from the primal point only.
    start : {"uniform", "toppra"}
        The first level's start: the uniform timing, slowed to be feasible, or TOPP-RA's
        rigid optimum fitted in its spline space (the uniform timing when toppra is not
        installed or finds none). Measured, TOPP-RA's start does not shorten the solves:
        IPOPT's barrier moves the start into the interior, and the exchange rounds, not the
        start, set the cost (Case I, 12 intervals: 85 iterations against 78; the Panda,
        rigid: 38 against 34, the same T at every level; started directly at 24 intervals,
        160 against 151), while TOPP-RA costs about 0.5 s of CPU; so it is not the default.
    refinement : {"uniform", "adaptive"}
        Which knot intervals each level halves: every one, or those with the most slack
        (where no limit is at its bound). Measured on the UR5 tour, rigid, 4 levels:
        adaptive 56 intervals, T = 1.19772 s in 5.8 s of CPU, uniform 96 intervals,
        1.19517 s in 6.0 s. But a level that halves a few intervals gains little, so
        ``level_rtol`` ends the run early: on the Panda line, elastic, adaptive stopped
        at 58 intervals 2.3 % above the converged optimum. Uniform levels about halve the
        gap each, which is what ``level_rtol`` assumes; hence the default.
    """

    degree: int = 5
    initial_intervals: int = 12
    levels: int = 6
    level_rtol: float = 3e-3
    points_per_interval: int = 4
    density: int = 100
    scan_density: int = 100
    table_samples: int = 4001
    rtol: float = 1e-6
    exchange_tol: float = 1e-6
    coarse_tol: float = 1e-2
    max_exchanges: int = 10
    rest: str = "auto"
    simulate: bool = True
    max_iter: int = 3000
    time_limit: float | None = None
    target: float | None = None
    warm_start: bool = True
    start: str = "uniform"
    refinement: str = "uniform"
    hessian: str = "exact"

    def __post_init__(self) -> None:
        if self.degree not in (5, 7):
            raise InputError(f"degree: expected 5 or 7, got {self.degree!r}")
        for name, low in (
            ("initial_intervals", 4),
            ("levels", 1),
            ("points_per_interval", 1),
            ("density", 1),
            ("scan_density", 1),
            ("table_samples", 8),
            ("max_exchanges", 0),
            ("max_iter", 1),
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
                raise InputError(f"{name}: expected an int >= {low}, got {value!r}")
        for name in ("level_rtol", "rtol", "exchange_tol", "coarse_tol"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value >= 0):
                raise InputError(f"{name}: expected a finite number >= 0, got {value!r}")
        for name in ("time_limit", "target"):
            value = getattr(self, name)
            if value is not None and not (
                isinstance(value, (int, float)) and np.isfinite(value) and value > 0
            ):
                raise InputError(f"{name}: expected a finite number > 0 or None, got {value!r}")
        object.__setattr__(self, "rest", choice("rest", self.rest, RESTS))
        object.__setattr__(self, "start", choice("start", self.start, STARTS))
        object.__setattr__(self, "refinement", choice("refinement", self.refinement, REFINEMENTS))
        object.__setattr__(self, "hessian", choice("hessian", self.hessian, HESSIANS))
