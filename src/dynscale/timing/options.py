"""Options of :func:`~dynscale.timing.optimize_timing`, and the IPOPT options it uses."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .._checks import choice, is_int, is_real
from ..errors import InputError

__all__ = [
    "ACCEPTED",
    "COULOMB",
    "DEFAULT_LEVELS",
    "HESSIANS",
    "IPOPT_OPTIONS",
    "IPOPT_WARM_OPTIONS",
    "KNOTS",
    "REFINEMENTS",
    "RESTS",
    "STARTS",
    "TimingOptions",
]

#: How the motion is made rest-to-rest (see :class:`TimingOptions`).
RESTS = ("timing", "auto")
#: Where the first level starts (see :class:`TimingOptions`).
STARTS = ("uniform", "toppra")
#: Where the first level's knots are (see :class:`TimingOptions`).
KNOTS = ("auto", "uniform", "toppra")
#: Which knot intervals a level halves (see :class:`TimingOptions`).
REFINEMENTS = ("auto", "uniform", "adaptive")
#: Levels at most by default, of uniform and of adaptive refinement (see :class:`TimingOptions`).
DEFAULT_LEVELS = {"uniform": 6, "adaptive": 10}
#: IPOPT's Hessian of the Lagrangian (see :class:`TimingOptions`).
HESSIANS = ("limited-memory", "exact")
#: How the elastic model's motor-side Coulomb friction enters the rows (see
#: :class:`TimingOptions`).
COULOMB = ("signed", "conservative")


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
    # With the L-BFGS Hessian IPOPT updates each factorization by a matrix of rank twice
    # the history, a solve per column: 3 pairs instead of 6 saved 5-12 % of the CPU at the
    # same T and iterations (the UR5 tour, elastic, 23.3 -> 20.6 s; the Panda through 4
    # waypoints, rigid, 7.3 -> 6.8 s; Case II, elastic, 5.9 -> 5.4 s); 2 pairs took more
    # iterations.
    "ipopt.limited_memory_max_history": 3,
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
    levels : int, optional
        Refinement levels at most, a guard on time and memory (the levels stop at
        ``level_rtol``; when the last one still shortened T by more, the result says so in
        ``stop`` and ``message``). By default 6 uniform levels (384 intervals) or 10
        adaptive ones (:data:`DEFAULT_LEVELS`: an adaptive level adds about half as many
        intervals). Measured: a 3-waypoint Panda path ran 8 uniform levels to 1536
        intervals in 124 s of CPU and 2.1 GB, 0.3 % from its limit at 768.
    level_rtol : float
        Stop refining when the gap to the converged optimum a level leaves is below this
        fraction of T. Each level shrinks the gap by about the same rate r (the Panda: gains
        1.7, 0.86, 0.42 %, r = 1/2), so a level that shortened T by g leaves about
        g r / (1 − r): g itself at r = 1/2, the rate taken at most 1/2 and, when the last two
        levels measure it faster, 1.5 times what it predicts (Case II: gains 1.72 and 0.45 %,
        r = 0.26, 0.24 % left by the rule: it stops at 192 intervals, 0.13 % above the
        384-interval T, in a fifth of the time).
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
        uniform optimum 2.1167 s, against 0.9715 s at 1e-6): hence 1e-6. Re-measured for
        the rigid model alone (the adaptive levels, TOPP-RA's knots): 1e-4 cut the UR5
        tour 14.2 → 10.7 s and the Panda through 4 waypoints 10.7 → 6.0 s of CPU (T
        +0.006 % and +0.003 %), but Case II, rigid, again ended at its uniform optimum
        (2.14598 s against 0.96193 s): 1e-6 for both models. The rounds stop earlier where
        slowing the law by the least factor its scan allows passes the scan
        (``SLOWED_EXCESS`` in :mod:`dynscale.timing.driver`: an excess at most 1e-4).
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
    refinement : {"auto", "uniform", "adaptive"}
        Which knot intervals each level halves: every one, or those that hold most of the
        law's slack (where no limit is at its bound: the time lost rounding the corners
        where the binding limit switches). "auto" is adaptive for the rigid model and
        uniform for the elastic one. A rigid optimum has s̈ jumping at each switch, which a
        smooth spline follows to within its knot spacing there: the gap to the converged
        optimum is first order in the intervals at the switches, so uniform levels only
        halve it at twice the cost each. Measured on the UR5 tour, rigid: uniform, 6
        levels, 384 intervals, T = 1.14793 s (+1.23 % from TOPP-RA's 1.13401 s, still
        falling by 1.3 % a level), 29.8 s of CPU; adaptive, 9 levels to 142 intervals,
        1.13524 s (+0.11 %), converged to level_rtol, 36.5 s. The elastic optimum is smooth
        in s̈ and its gap is spread over the path: adaptive levels split about 40 % of the
        intervals and gained 0.5-0.9 % each (the Panda line: 70 intervals after 6 levels,
        1.1 % above the converged optimum), so elastic levels are uniform. Re-measured on
        Case II, elastic: the slack rule stopped at 31 intervals, 0.995444 s, 3 % above the
        uniform levels' 0.965812 s; splitting instead where σ⁽⁴⁾ changes most, or σ⁽⁵⁾ jumps
        (9 of 10 of the total, 7 levels), gave 0.98835 s at 53 intervals against the uniform
        48's 0.98842 s: the elastic gap is spread over the path, and no interval is worth
        more than another, except at an end where σ⁽¹⁾…σ⁽⁴⁾ are held at 0 (the path moves
        there): its knot intervals are graded, 3 halvings below the uniform width at every
        uniform level (the law ramps s⁽⁴⁾ up from 0 in its first interval, losing time in
        proportion to its width: 56 % of what the UR5 tour's 384-interval level gained;
        graded, the tour's default elastic T is 1.1352 s at 390 intervals, against
        1.1448 s at 384 uniform ones and 1.1379 s at 768).
    knots : {"auto", "uniform", "toppra"}
        The first level's knots: ``initial_intervals`` uniform ones, or placed from TOPP-RA's rigid
        profile (:func:`~dynscale.timing.knots.profile_knots`: intervals halved, without a solve,
        where the spline's fit of its σ' is worst, typically where its s̈ jumps), the level then
        started from TOPP-RA's fit in them. "auto" is "toppra" with adaptive refinement (the rigid
        model) when toppra is installed. The rounds stop at an error of 1e-2 or 4 ×
        ``initial_intervals`` intervals, before a solve (``PROFILE_*`` in
        :mod:`dynscale.timing.driver`). Measured against uniform knots (CPU, the same session,
        paired runs, load 4-5 on 2 cores; TOPP-RA's 0.4-0.6 s included): the Panda through 4
        waypoints 12.7 → 9.7 s, 6 → 3 levels, T 0.678531 → 0.678220 s; the UR5 tour 15.7 → 14.1 s, 9
        → 7 levels, T 1.135237 → 1.135216 s; against the code before (its simulation's pieces too):
        the Panda line 4.4 → 4.9 s (within the noise), 5 → 2 levels, T 0.230905 → 0.230737 s; the
        12-waypoint tour 25.6 → 25.7 s, 9 → 6 levels, T 1.634873 → 1.634820 s. The knots save only
        the first, cheap levels: the fit's error does not place knots better than the solved levels'
        slack does (its first level at 47 intervals of the 12-waypoint tour: NLP T 1.7457 s, the
        adaptive levels' at 45: 1.7311 s), and a finer first level (up to 144 intervals: the UR5
        tour's 126, NLP T 1.14205 s, 3 levels) made the run slower, not faster (the last level's
        exchange rounds, 7-10 solves, are what cost most). Not the default ("uniform"): the Panda
        line and the 12-waypoint tour gain nothing, and the graded knots (the finest 1.3 ms on the
        2R arm of tests/test_round_trip.py, 46 intervals at one level) change the motion faster than
        a 1 kHz export resolves: read back, its λ_max was 0.999965, not 1 to 1e-6 (the uniform
        level's finest interval: 22 ms).
    hessian : {"limited-memory", "exact"}
        IPOPT's Hessian of the Lagrangian: its quasi-Newton (L-BFGS) approximation, or the
        exact one (each point's rows are polynomials in its few local values,
        :meth:`~dynscale.timing.nlp.NormalizedRows.hessian`). Measured, the exact Hessian
        saves no iterations: a solve takes 15-25 either way, set by the barrier and the
        warm starts rather than by the curvature (λ is maximized against rows mostly at
        their bounds: nearly a linear program), and its callback costs about 10 ms a
        call. Rigid, the same T: the Panda line 279 iterations and 10.7 s of CPU against
        L-BFGS's 217 and 8.8 s; the Panda through 4 waypoints 519 and 29.3 s against
        433 and 25.8 s; the UR5 tour (6 uniform levels) 328 and 29.8 s against 329 and
        27.5 s. Hence the default.
    coulomb : {"signed", "conservative"}
        How the elastic model's motor-side Coulomb friction Fc,θ sign(θ̇) enters the rows
        (:mod:`dynscale.timing.coulomb`; the link side and the rigid model's are exact
        whatever this is). "conservative": the rows hold for u + Fc,θ and u − Fc,θ, valid
        for any sign. "signed": the first level's rows are those; every later level fixes
        sign(θ̇) per table point where the last level's solution has it clearly away from 0
        (both extremes elsewhere), and after the last level the signs are re-checked: where
        one is wrong its point takes both extremes and the last level's knots are solved
        again (kept when its certified T is shorter). Measured on Case I with
        Fc,θ = (5, 2.5), Fc,q = (2, 1) N·m: T 0.287595 s signed, 29.6 s of CPU, against
        0.294689 s, 6.6 s conservative. See docs/theory.md, "Coulomb friction in the
        timing rows".
    """

    degree: int = 5
    initial_intervals: int = 12
    levels: int | None = None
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
    refinement: str = "auto"
    knots: str = "uniform"
    hessian: str = "limited-memory"
    coulomb: str = "signed"

    def __post_init__(self) -> None:
        if not is_int(self.degree) or self.degree not in (5, 7):
            raise InputError(f"degree: expected 5 or 7, got {self.degree!r}", field="degree")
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
            if value is None and name == "levels":  # the default of its refinement
                continue
            if not is_int(value) or value < low:
                raise InputError(f"{name}: expected an int >= {low}, got {value!r}", field=name)
        for name in ("level_rtol", "exchange_tol", "coarse_tol"):
            value = getattr(self, name)
            if not (is_real(value) and np.isfinite(value) and value >= 0):
                raise InputError(
                    f"{name}: expected a finite number >= 0, got {value!r}", field=name
                )
        # The certificates (dynscale.scale_certified) take an rtol in (0, 1).
        if not (is_real(self.rtol) and 0 < self.rtol < 1):
            raise InputError(f"rtol: expected a number in (0, 1), got {self.rtol!r}", field="rtol")
        for name in ("time_limit", "target"):
            value = getattr(self, name)
            if value is not None and not (is_real(value) and np.isfinite(value) and value > 0):
                raise InputError(
                    f"{name}: expected a finite number > 0 or None, got {value!r}", field=name
                )
        for name in ("simulate", "warm_start"):  # a string such as "no" would be true
            value = getattr(self, name)
            if not isinstance(value, (bool, np.bool_)):
                raise InputError(f"{name}: expected True or False, got {value!r}", field=name)
        object.__setattr__(self, "rest", choice("rest", self.rest, RESTS))
        object.__setattr__(self, "start", choice("start", self.start, STARTS))
        object.__setattr__(self, "refinement", choice("refinement", self.refinement, REFINEMENTS))
        object.__setattr__(self, "knots", choice("knots", self.knots, KNOTS))
        object.__setattr__(self, "hessian", choice("hessian", self.hessian, HESSIANS))
        object.__setattr__(self, "coulomb", choice("coulomb", self.coulomb, COULOMB))

    @property
    def max_levels(self) -> int:
        """``levels``, or the default of the refinement (of "adaptive" for "auto")."""
        if self.levels is not None:
            return self.levels
        return DEFAULT_LEVELS.get(self.refinement, DEFAULT_LEVELS["adaptive"])

    def for_model(self, model: str) -> TimingOptions:
        """These options with "auto" refinement and the default ``levels`` made concrete
        for ``model`` (see ``refinement``)."""
        refinement = self.refinement
        if refinement == "auto":
            refinement = "adaptive" if model == "rigid" else "uniform"
        levels = DEFAULT_LEVELS[refinement] if self.levels is None else self.levels
        knots = self.knots
        if knots == "auto":
            knots = "toppra" if refinement == "adaptive" and _has_toppra() else "uniform"
        return dataclasses.replace(self, refinement=refinement, levels=levels, knots=knots)


def _has_toppra() -> bool:
    """Whether the toppra package can be imported (without importing it)."""
    from importlib.util import find_spec

    return find_spec("toppra") is not None
