"""Non-uniform time-optimal timing of a path for the elastic (or rigid) model.

Given a path q(s), s ∈ [0, 1] (a trajectory read as a path,
:func:`dynscale.timing.path_derivatives`), find a rest-to-rest timing law s(t) of least total
time T that meets every limit on the whole continuous motion.

Formulation (CasADi + IPOPT):

* s(t) = σ(t/T), σ a clamped B-spline of degree 5 or 7 on uniform knots of τ = t/T; its
  first and last five control points are fixed at 0 and 1 (σ⁽¹⁾…σ⁽⁴⁾ = 0 at both ends),
  the others non-decreasing (σ monotone); the variable λ = 1/T is maximized. Uniform
  levels grade the knots towards an end where σ⁽¹⁾…σ⁽⁴⁾ are fixed (:func:`_graded`).
* With ṡ = λ σ', s̈ = λ² σ'', …, each limited quantity is the polynomial in the timing
  monomials of :mod:`dynscale.timing.polynomials` (twelve; 50 and 120 for the elastic model
  with a cubic and a quintic spring, :func:`~dynscale.timing.monomial_table`) whose
  coefficients (functions of s alone) are tabulated once on a fine s-grid with the core's
  dynamics; the NLP's constraints are their cubic splines, evaluated with their exact
  Jacobian in numpy (:class:`~dynscale.timing.nlp.NormalizedRows`): the NLP stays small,
  smooth and cheap (the recursive Newton-Euler jets inside CasADi would cost an expression
  graph per collocation point, for the same values).
* Limits are imposed at a few points per knot interval (and a few packed towards an end
  where the law may leave at speed, :func:`_end_points`); an exchange step adds the points of
  a grid 100× denser where the tabulated rows (:class:`~dynscale.timing.rows.RowSpline`, the
  NLP's model) find a violation (a 10× coarser grid first, while the violation is large),
  and re-solves warm-started; mesh refinement doubles the knots, each level warm-started by
  exact knot insertion from the last, until the gap a level's gain leaves at the levels'
  measured rate is below ``level_rtol`` (:func:`_left_after`); the first level starts from
  the uniform timing, scaled to be feasible, or from TOPP-RA's rigid optimum fitted in its
  spline space (``start = "toppra"``, :func:`~dynscale.timing.compare.toppra_rigid`); with
  ``knots = "toppra"`` its knots are placed from TOPP-RA's profile
  (:func:`~dynscale.timing.knots.profile_knots`) and it starts from TOPP-RA's fit. The
  levels before the last are exchanged to a coarse tolerance only (they give the next level
  its start); the one the run ends at goes on, warm, to ``exchange_tol``, or until the law,
  slowed by the least factor its scan allows (an excess of at most :data:`SLOWED_EXCESS`),
  passes the scan (:func:`_slowed`).
* The level a run ends at is checked independently of the NLP: the motion s ↦ q(s(t)) is
  evaluated on the dense grid by the core's dynamics (not the table; each row's peaks
  refined between the grid's points, :func:`_refine_peaks`) and, if a limit is
  exceeded there, the law is scaled uniformly by the λ nearest 1 the core's scaling
  allows (:func:`_lam_nearest_one`), so the reported T always passes the dense check (a
  coarse level is checked so only if it could beat the best).

With a parameter box (``uncertainty=``, :class:`dynscale.Uncertainty`) the table holds the rows
of every vertex model (:func:`~dynscale.timing.robust.robust_table`), the NLP those of them
that bind (a row exchange beside the points', :func:`~dynscale.timing.robust.near_rows`; the
scans see every row), and every check above
(the dense grid, the uniform slowing, the continuous certificate, the simulation) runs at
every vertex model: the law meets every limit for every model in the box.

With Coulomb friction the rows hold it as :mod:`dynscale.timing.coulomb` says: the link side
and the rigid model's motor side exactly, the elastic model's motor side at both extremes
where sign(θ̇) is not known; with ``coulomb = "signed"`` every level after the first takes
sign(θ̇) from the last level's solution, re-checked after the last (:func:`_signed`). The
dense check, the certificate and the simulation take the friction exactly.

The TOPP-RA comparison is in :mod:`dynscale.timing.compare`, the figures in
:func:`dynscale.plots.optimize_figures`, the text in :mod:`dynscale.report` and the
``dynscale optimize`` command in :mod:`dynscale.cli`.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from functools import cached_property
from typing import Any, cast

import numpy as np

from .._problem import check_problem
from .._progress import reporter
from .._rows import local_maxima
from ..damping import has_damping
from ..errors import InputError, InputTypeError
from ..limits import Limit
from ..model import ElasticRobot
from ..polynomials import Model
from ..scaling import solve_at
from ..trajectory import Trajectory
from ..uncertainty import Uncertainty, Vertex, check_uncertainty, vertex_models
from .coulomb import motor_signs, motor_velocity_at
from .knots import fit_profile, profile_knots
from .nlp import NormalizedRows, SlotNlp, Slots, monotone_rows, near_slot_rows
from .options import ACCEPTED, IPOPT_OPTIONS, IPOPT_WARM_OPTIONS, TimingOptions
from .polynomials import TimingPolynomials, path_derivatives
from .result import LevelStats, TimingResult
from .robust import near_rows, robust_table, table_subset
from .rows import (
    DenseCheck,
    RowSpline,
    RowTable,
    dense_check,
    rest_reason,
    row_table,
    table_polynomials,
)
from .spline import (
    FIXED_POINTS,
    SplineTiming,
    TimedPath,
    free_points,
    graded_ends,
    greville,
    monotone_points,
    refine,
    spline_law,
    split_knots,
    uniform_knots,
)

__all__ = ["bounds_on_timing", "optimize_timing"]

#: Sample intervals per knot interval of the forward simulation of a result. Its torque has
#: kinks at the knots (it has s⁽⁴⁾ in it, and the fourth derivative of a quintic B-spline is
#: piecewise linear), so the simulation interpolates it on each knot interval separately
#: (``simulate(pieces=...)``): measured on the Panda at 64 intervals, 80 per interval track
#: to 3e-11 rad with 5,121 samples, where one quintic spline over 100,001 samples tracked to
#: 4e-9 rad (interpolation error 2e-2 N·m, against 1e-5) in 4 times the time.
SIM_PER_INTERVAL = 80

#: The same for a nonlinear spring, whose torque (φ'(τ_L) τ̈_L + φ''(τ_L) τ̇_L²) bends more
#: between the knots: measured on the 2R arm with c3 = 5e-5 (tests/test_optimize_spring.py),
#: 80 per interval tracked to 2e-6 rad, 160 to 5e-8 and 320 to 7e-10, each in about 2 s.
SIM_PER_INTERVAL_SPRING = 320


#: Samples of the forward simulation at least: knots graded towards a free end (TOPP-RA's,
#: ``knots = "toppra"``) leave the finest intervals too few samples at SIM_PER_INTERVAL on
#: average. Measured on Case I, rigid, 43 intervals, 20 of them of the finest width 1/192:
#: 18 samples each tracked to 8.8e-6 rad, 40 to 1.0e-7, 72 to 2.7e-9 (13,825 samples,
#: 0.16 s of CPU).
SIM_MIN_SAMPLES = 12288

#: The simulation's samples are doubled, up to this many times, while its torque's
#: interpolation error is above this fraction of the largest torque. A path fitted to
#: samples has kinks of its own (its spline's knots in s) that the law's knots do not
#: show: measured on a stop-and-go chain of S-curves (the 2R arm, elastic), 80 samples per
#: interval drove the plant with a torque 0.1 N·m off (of 90) and reported a tracking error
#: of 2.3e-6 rad; 16 times as many samples, 3.5e-9 rad (a simulation costs 0.02 s there).
SIM_INTERP_RTOL = 1e-6
SIM_DOUBLINGS = 4


def _path_rests(path: Trajectory, tol: float = 1e-9) -> tuple[bool, bool]:
    """Whether the path's derivatives 1..4 vanish at s = 0 and at s = 1."""
    d = path_derivatives(path, np.array([0.0, 1.0]))
    size = max(float(np.max(np.abs(path_derivatives(path, np.linspace(0, 1, 65))[1:]))), 1.0)
    flat = np.max(np.abs(d[1:]), axis=(0, 2)) <= tol * size
    return bool(flat[0]), bool(flat[1])


@dataclass(frozen=True, eq=False)
class _Problem:
    """What every level of one optimization shares."""

    robot: ElasticRobot
    path: Trajectory
    lims: tuple[Limit, ...]
    model: str
    table: RowTable
    fixed: tuple[int, int]
    opts: TimingOptions
    say: Callable[[str], None]
    uniform_T: float  # the certified uniform optimum (inf when none is feasible)
    box: Uncertainty | None = None
    vertices: tuple[Vertex, ...] = ()  # the box's vertex models (none without a box)
    # The signed rows of motor-side Coulomb friction (_signs_apply): the table's timing
    # polynomials, and the sign of θ̇ the table assumes (None: conservative rows).
    poly: TimingPolynomials | None = None
    motor_sign: np.ndarray | None = None

    @cached_property
    def nlp_rows(self) -> NormalizedRows:
        """The table's rows as the NLP's constraints."""
        return NormalizedRows(self.table)

    @cached_property
    def rows(self) -> RowSpline:
        """The same rows in numpy, for the exchange scans."""
        return RowSpline.of(self.table)


def _solve_level(
    prob: _Problem,
    law: SplineTiming,
    intervals: int,
    extra: np.ndarray,
    tol: float,
    *,
    cold_near: bool = False,
    then: Callable[[SplineTiming], float | None] | None = None,
) -> _Run:
    """Exchange rounds of one level from ``law`` (in this level's spline space).

    The rounds stop when the scan's max ratio is ≤ 1 + ``tol``; then ``then`` (if given)
    is asked, with the law, for a tighter tolerance to go on to (None: stop), and the
    rounds go on warm, as they were (measured on Case II at 192 intervals, the level the
    run ends at: 8 solves and 282 IPOPT iterations when its tight rounds restarted from a
    cold solve, 7 and 193 going on). The warm re-solves (with
    the L-BFGS Hessian) have only the rows near their bounds at the last law, slot by slot
    (:func:`near_slot_rows`, :func:`_solve_near`); the first, cold, solve too with
    ``cold_near`` (:func:`_run_level` says when).

    The first solve starts from ``law`` (the last level's law, knot-inserted) with IPOPT's
    own barrier (a level moves T by percents: measured, a warm barrier from the coarser
    level's multipliers took 3x the iterations); the exchange re-solves are warm-started.

    Returns
    -------
    _Run
    """
    opts, fixed, degree = prob.opts, prob.fixed, law.degree
    m = opts.points_per_interval
    ends = np.unique(law.knots)
    slots = Slots(intervals, ends)
    slots.add(np.linspace(ends[:-1], ends[1:], m + 1).ravel())
    slots.add(_end_points(ends, fixed, m))
    slots.add(extra)
    active = _start_rows(prob, law, slots.layout().size)  # None: every row (no box)
    nlp_rows = prob.nlp_rows if active is None else NormalizedRows(table_subset(prob.table, active))
    rows = nlp_rows.rows
    cold = {**IPOPT_OPTIONS, "ipopt.max_iter": opts.max_iter}
    warm = {**cold, **IPOPT_WARM_OPTIONS}

    free, lam = free_points(law.coefficients, fixed), 1.0 / law.duration
    found_all: list[np.ndarray] = []
    duals: tuple[np.ndarray, np.ndarray] | None = None
    caps = list(slots.caps)
    iters, solves, rounds, status, ok, ratio = 0, 0, 0, "", False, np.inf
    base = 0  # the rounds before the tolerance last changed
    tried_slowed = False  # once a level: where slowing fails once, it fails again (Case II)
    while True:
        use_warm = duals is not None and opts.warm_start
        if duals is not None and use_warm and caps != slots.caps:  # new points: carry over
            duals = (slots.remap(caps, duals[0], monotone_rows(free.size), rows), duals[1])
        caps = list(slots.caps)
        tau = slots.layout()
        options = warm if use_warm else cold
        start = spline_law(law.knots, free, degree, 1.0 / lam, fixed)
        # The rows near their bounds at the last law (not at its slowed restart: slowed by
        # a large excess, no row would be near): see cold_near.
        near_ratio = (
            _nlp_ratio(prob, active, law, tau)
            if (use_warm or cold_near) and opts.hessian != "exact"
            else None
        )
        (x, lam_new, status, ok, it, mult), tries, keep = _solve_near(
            prob,
            (nlp_rows, active),
            start,
            caps,
            tau,
            options,
            duals if use_warm else None,
            near_ratio,
            tol,
        )
        iters, solves, rounds = iters + it, solves + tries, rounds + 1
        if not ok and status not in ACCEPTED:
            break
        duals = mult
        free = monotone_points(x)
        lam = lam_new
        law = spline_law(law.knots, free, degree, 1.0 / lam, fixed)
        last = rounds - base > opts.max_exchanges  # its ratio is the run's: on the fine grid
        scan, scan_ratio = _scan(prob, law, tau.size, tol, fine_only=last)
        ratio = float(scan_ratio.max())
        excess = ratio - 1.0
        kept = "" if keep is None else f", {keep.size} of {tau.size * rows} rows"
        prob.say(
            f"    solve {solves}: {status} ({it} it), T = {1 / lam:.8g} s, "
            f"{tau.size} points{kept}, scan excess {excess:.3e}"
        )
        if excess <= tol and then is not None and not last:
            tighter, then = then(law), None
            if tighter is not None and tighter < tol:
                tol, base = tighter, rounds  # the tight rounds have their own max_exchanges
        if tol < excess <= SLOWED_EXCESS and not last and not tried_slowed:
            tried_slowed, (slowed, worst) = True, _slowed(prob, law, tau.size, scan_ratio, tol)
            passed = worst <= 1.0 + tol
            prob.say(
                f"    slowed by {slowed.duration / law.duration - 1.0:.3e}: T = "
                f"{slowed.duration:.8g} s, scan excess "
                f"{worst - 1.0:.3e}, " + ("passed" if passed else "the rounds go on")
            )
            if passed:
                law, ratio = slowed, worst
                break
        if excess <= tol or last:
            break
        threshold = 1.0 + 0.5 * opts.exchange_tol
        found = _exchange_points(scan_ratio, scan, threshold, 4 * intervals)
        if active is not None:  # the rows left out that the law violates join the NLP
            table = prob.table
            violated = near_rows(scan_ratio, table.kinds, table.joints, threshold)
            more = np.union1d(active, violated)
            if more.size > active.size:
                if duals is not None:
                    duals = (
                        _remap_rows(duals[0], monotone_rows(free.size), caps, active, more),
                        duals[1],
                    )
                active, nlp_rows = more, NormalizedRows(table_subset(prob.table, more))
                rows = nlp_rows.rows
                prob.say(f"    {rows} of {prob.table.lower.shape[1]} rows in the NLP")
        found_all.append(found)
        slots.add(found)
        # Restart inside the new constraints (slower by the excess): an interior point.
        lam = lam / (1.0 + excess)
    found = np.concatenate(found_all) if found_all else np.empty(0)
    return _Run(law, status, ok, iters, solves, slots.points(), found, ratio)


#: A level's rounds stop once the scan's excess is at most this and the law, slowed
#: uniformly as little as its scan allows, passes the scan at the rounds' tolerance
#: (:func:`_slowed`); it costs T at most this fraction.
SLOWED_EXCESS = 1e-4


def _slowed(
    prob: _Problem, law: SplineTiming, points: int, scan_ratio: np.ndarray, tol: float
) -> tuple[SplineTiming, float]:
    """The law slowed uniformly, as little as its scan allows, and the max ratio of its scan.

    The last rounds of a level chase excesses of 1e-5 or less, each a solve for a change of
    T below 1e-6 (the Panda through 4 waypoints, rigid: the last level's solves 6-8 of 8).
    Run 1 + e times slower (e the excess of ``scan_ratio``, the law's scan), every ratio
    falls by that factor to a power (1 for a speed, about 2 for a torque): each (point,
    row) of the scan about linearly in the log of the slowing, so the two scans give the
    least slowing that brings every one to 1 + ``tol``/2, scanned too: the law ends at its
    bound, as a solved one does (a motion read back has λ_max = 1): a law slowed by more
    than it needs, its ratios well below their bounds, is never returned as passing. Slowing
    need not lower every ratio (Case II: a row whose part at rest is near its bound), hence
    the scans: the caller goes on with the rounds when the max ratio returned is above
    1 + ``tol``.
    """
    excess = float(scan_ratio.max()) - 1.0
    full = np.log1p(excess)
    slowed = law.with_duration(law.duration * (1.0 + excess))
    after = _scan(prob, slowed, points, 0.0, fine_only=True)[1]
    worst = float(after.max())
    if after.shape != scan_ratio.shape:  # not the same grid: no step to interpolate
        return slowed, np.inf
    if worst > 1.0 + tol:
        return slowed, worst
    target = 1.0 + 0.5 * tol
    need = (scan_ratio > target) & (after < scan_ratio)
    fall = scan_ratio[need] - after[need]
    step = full * float(np.max((scan_ratio[need] - target) / fall)) if need.any() else full
    if step >= full:  # the whole excess is needed: the slowed law is at its bound already
        return slowed, worst
    tight = law.with_duration(law.duration * np.exp(step))
    return tight, float(_scan(prob, tight, points, 0.0, fine_only=True)[1].max())


#: Constraint points added towards each end where the law may leave at speed (see
#: :func:`_end_points`).
END_POINTS = 6


def _end_points(ends: np.ndarray, fixed: tuple[int, int], m: int) -> np.ndarray:
    """Points packed geometrically towards an end where only σ is fixed (the path rests
    there, ``rest = "auto"``): h/m · 2⁻ᵏ, k = 1..:data:`END_POINTS`, from it.

    There the law leaves the end at speed while the path's derivatives vanish, so the
    rows' coefficients change by orders of magnitude inside the first interval, and a
    level's first solve, free in σ⁽⁴⁾ between its points, exceeded a torque 7-fold in
    its first quarter (Case II, every uniform level from 96 intervals): the exchange
    rounds then restarted from a law 7 times slower.
    """
    step = 2.0 ** -np.arange(1, END_POINTS + 1)
    out = []
    if fixed[0] == 1:
        out.append(ends[0] + (ends[1] - ends[0]) / m * step)
    if fixed[1] == 1:
        out.append(ends[-1] - (ends[-1] - ends[-2]) / m * step)
    return np.concatenate(out) if out else np.empty(0)


def _nlp_ratio(
    prob: _Problem, active: np.ndarray | None, law: SplineTiming, tau: np.ndarray
) -> np.ndarray:
    """The limit ratio of the NLP's rows (``active``; None: every row) at ``tau``, (P, R)."""
    ratio = prob.rows.ratio(law, tau)
    return ratio if active is None else ratio[:, active]


def _solve_near(
    prob: _Problem,
    nlp_rows: tuple[NormalizedRows, np.ndarray | None],
    start: SplineTiming,
    caps: list[int],
    tau: np.ndarray,
    options: dict,
    duals: tuple[np.ndarray, np.ndarray] | None,
    near_ratio: np.ndarray | None,
    tol: float,
) -> tuple[tuple, int, np.ndarray | None]:
    """One exchange round's solve from ``start`` at the slots ``tau``: IPOPT's answer
    (:meth:`SlotNlp.solve`), the solves it took and the rows kept (None: every row).

    With ``near_ratio`` (the NLP rows' ratios at the last law, (P, R)) only the rows near
    their bounds are in the NLP (:func:`near_slot_rows`); if its solution exceeds a row
    left out at a slot by more than ``tol``, it is solved again with that row, warm from
    that solution slowed by the excess and its multipliers (the rows added at 0), as an
    exchange round restarts: a cold try again from ``start`` repeated the whole barrier
    (measured on the Panda through 24 waypoints, rigid: 5 of its 13 levels tried twice,
    99-178 iterations each time). The iterations of every try are counted. ``nlp_rows`` is
    the NLP's rows and their indices in the table (None: every row).
    """
    rows, active = nlp_rows
    kinds, opts = _nlp_kinds(prob, active), prob.opts
    intervals, degree = np.unique(start.knots).size - 1, start.degree
    free, lam, tries, iters = free_points(start.coefficients, prob.fixed), 1 / start.duration, 0, 0
    again = {**options, **IPOPT_WARM_OPTIONS} if opts.warm_start else options
    while True:
        keep = None if near_ratio is None else near_slot_rows(near_ratio, kinds)
        # Built for this round's points (about 30 ms): see Slots.
        nlp = SlotNlp(rows, intervals, degree, prob.fixed, caps, options, opts.hessian, keep)
        out = nlp.solve(free, lam, nlp.params(start.knots, degree, tau), duals)
        tries, iters = tries + 1, iters + out[4]
        if near_ratio is None or keep is None or not (out[3] or out[2] in ACCEPTED):
            break
        left, at_slots = _left_out(prob, active, start, out[0], out[1], tau, keep)
        if left <= tol or tries > opts.max_exchanges:
            break
        prob.say(f"    rows left out exceeded by {left:.3e}: solved again with them")
        near_ratio = np.maximum(near_ratio, at_slots)
        if opts.warm_start:
            free, lam = monotone_points(out[0]), out[1] / (1.0 + left)
            options, duals = again, out[5]
    return (*out[:4], iters, out[5]), tries, keep


def _nlp_kinds(prob: _Problem, active: np.ndarray | None) -> tuple[str, ...]:
    """The kind of each of the NLP's rows (``active``; None: every row)."""
    kinds = prob.table.kinds
    return kinds if active is None else tuple(kinds[i] for i in active)


def _left_out(
    prob: _Problem,
    active: np.ndarray | None,
    law: SplineTiming,
    x: np.ndarray,
    lam: float,
    tau: np.ndarray,
    keep: np.ndarray,
) -> tuple[float, np.ndarray]:
    """How far the rows left out of an NLP (all but ``keep``) exceed their bounds at its
    slots ``tau`` under its solution (x, λ) in the spline space of ``law`` (0 when none
    does), and every NLP row's ratio there, (P, R)."""
    free = monotone_points(x)
    solved = spline_law(law.knots, free, law.degree, 1.0 / lam, prob.fixed)
    ratio = _nlp_ratio(prob, active, solved, tau)
    left = ratio.ravel().copy()
    left[keep] = -np.inf
    return max(float(left.max()) - 1.0, 0.0), ratio


def _start_rows(prob: _Problem, law: SplineTiming, points: int) -> np.ndarray | None:
    """The rows a level's NLP of ``points`` points starts with: with a box,
    :func:`~dynscale.timing.robust.near_rows` on a scan of its start law as coarse as an
    exchange round's first; None (every row) without a box."""
    if not prob.vertices:
        return None
    scan = np.linspace(0.0, 1.0, max(prob.opts.scan_density // COARSE_SCAN, 1) * points + 1)
    table = prob.table
    rows = near_rows(prob.rows.ratio(law, scan), table.kinds, table.joints)
    prob.say(f"    {rows.size} of {table.lower.shape[1]} rows in the NLP")
    return rows


def _remap_rows(
    lam_g: np.ndarray, head: int, caps: list[int], old: np.ndarray, new: np.ndarray
) -> np.ndarray:
    """Constraint multipliers of an NLP of the rows ``old`` moved to one of the rows ``new``
    (a superset, both sorted) at the same slots; a row added starts at 0."""
    slots = int(sum(caps))
    out = np.zeros((slots, new.size))
    out[:, np.searchsorted(new, old)] = lam_g[head:].reshape(slots, old.size)
    return np.r_[lam_g[:head], out.ravel()]


#: A first scan is this many times coarser than the level's certificate grid; it decides
#: a round while the law is clearly infeasible (see :func:`_scan`).
COARSE_SCAN = 10


def _scan(
    prob: _Problem, law: SplineTiming, points: int, tol: float, *, fine_only: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """The grid of an exchange scan and every row's ratio on it, (S,) and (S, R).

    The fine grid is the one the level's certificate will use (``scan_density`` × the
    points). A grid :data:`COARSE_SCAN` times coarser (its points, up to round-off of
    ``linspace``) is scanned first:
    unless ``fine_only``, while it finds an excess above max(10 ``tol``, 1e-3) the round is
    far from the end and its peaks serve as well (measured on the Panda: the elastic run
    10.8 -> 7.7 s, the same T; below 1e-3 its peaks were too far from the fine ones, and
    the rounds took longer to converge). Otherwise the fine grid is scanned where the
    coarse one finds a row near its bound (:func:`_fine_ratio`).
    """
    fine = prob.opts.scan_density
    if fine % COARSE_SCAN != 0 or fine < 2 * COARSE_SCAN:
        scan = np.linspace(0.0, 1.0, fine * points + 1)
        return scan, prob.rows.ratio(law, scan)
    coarse = np.linspace(0.0, 1.0, fine // COARSE_SCAN * points + 1)
    ratio = prob.rows.ratio(law, coarse)
    if not fine_only and ratio.max() - 1.0 > max(10.0 * tol, 1e-3):
        return coarse, ratio
    scan = np.linspace(0.0, 1.0, fine * points + 1)
    return scan, _fine_ratio(prob.rows, law, scan, ratio)


#: The fine scan evaluates a row in a cell of the coarse grid (and the cells beside it)
#: only where the coarse grid finds it at this ratio or more (see :func:`_fine_ratio`).
HOT_RATIO = 0.9


def _fine_ratio(rows: RowSpline, law: SplineTiming, scan: np.ndarray, coarse: np.ndarray):
    """Every row's ratio on the fine grid ``scan`` from its values ``coarse`` on the grid
    :data:`COARSE_SCAN` times coarser, (S, R).

    A row is evaluated on the fine grid only in the coarse cells where it reaches
    :data:`HOT_RATIO` at an end, and in the cells beside those; elsewhere it stands at the
    larger of its cell's two coarse values (all below :data:`HOT_RATIO`, so below any
    exchange threshold). A time-optimal law keeps one or two rows near their bounds at
    each point: measured on the UR5 tour, rigid, 13 % of the (cell, row) pairs of its last
    level reach 0.9, and no row rose by more than 0.01 inside a coarse cell. That is a
    measurement, not a bound: on the runs measured the fine grid's max and peaks were
    those of a full scan. A peak it missed would cost time, not safety: the level's
    certificate is the core's dense check, not this scan.
    """
    k = COARSE_SCAN
    cell = np.maximum(coarse[:-1], coarse[1:])  # (C - 1, R): the larger end of each cell
    near = cell >= HOT_RATIO
    grow = near.copy()
    grow[1:] |= near[:-1]
    grow[:-1] |= near[1:]
    hot = np.vstack([np.repeat(grow, k, axis=0), grow[-1:]])
    hot[::k] = False  # the coarse points: known
    out = rows.ratio_where(law, scan, hot)
    fill = np.vstack([np.repeat(cell, k, axis=0), cell[-1:]])
    out = np.where(np.isnan(out), fill, out)
    out[::k] = coarse
    return out


@dataclass(frozen=True, eq=False)
class _Run:
    """The exchange rounds of one level: the NLP's last law and what they cost."""

    law: SplineTiming
    status: str  # IPOPT's, of the last solve
    ok: bool
    iterations: int
    solves: int
    points: np.ndarray  # the constraint points
    found: np.ndarray  # the exchange points added
    ratio: float  # max ratio of the last scan (the grid of the level's certificate)

    @property
    def solved(self) -> bool:
        return self.ok or self.status in ACCEPTED

    def then(self, more: _Run) -> _Run:
        """These rounds followed by ``more`` at the same level."""
        return dataclasses.replace(
            more, iterations=self.iterations + more.iterations, solves=self.solves + more.solves
        )


@dataclass(frozen=True, eq=False)
class _Candidate:
    """A law with its dense check; of two, the certified one of least T is the better."""

    certified: bool
    law: SplineTiming
    check: DenseCheck

    @property
    def T(self) -> float:
        return self.law.duration

    def better(self, other: _Candidate) -> _Candidate:
        return min(self, other, key=lambda c: (not c.certified, c.T))


@dataclass(eq=False)
class _Refinement:
    """What the refinement levels found so far (updated level by level, then read once)."""

    best: _Candidate
    stats: list[LevelStats]
    iterations: int = 0
    status: str = ""  # IPOPT's, of the last solve
    failure: str = ""  # why a level failed
    ended: str = ""  # why the refinement ended before its last level
    motor_sign: np.ndarray | None = None  # the sign of θ̇ the last level's rows assumed


def optimize_timing(
    robot: ElasticRobot,
    path: Trajectory,
    limits: object,
    options: TimingOptions | None = None,
    *,
    model: str = "elastic",
    uncertainty: Uncertainty | None = None,
    progress: bool | Callable[[str], None] = False,
    **overrides: Any,
) -> TimingResult:
    """A rest-to-rest timing of least total time along a path, within every limit.

    Parameters
    ----------
    robot : ElasticRobot
    path : Trajectory
        Read as the path q(s) = q(s T0), s ∈ [0, 1] (its own timing is discarded).
    limits : Limit, sequence of Limit, or array_like (n,)
        As for :func:`dynscale.scale` (an array is |u| ≤ U, N·m).
    options : TimingOptions, optional
        Discretization, tolerances and stopping rules (defaults: ``TimingOptions()``).
    model : {"elastic", "rigid"}
    uncertainty : Uncertainty, optional
        A box of robot parameters: the timing is optimized under the rows of every vertex
        model together (:mod:`dynscale.timing.robust`), so it meets every limit for every
        model in the box; certified and simulated at every vertex model, and
        ``uniform_T`` is the robust uniform optimum.
    progress : bool or callable
        True prints one line per level on stderr; a callable receives each line.
    **overrides
        Fields of :class:`TimingOptions` replacing those of ``options`` (``levels=1``).

    Returns
    -------
    TimingResult
        ``success`` False, with the reason in ``message``, when no feasible timing was found.

    Raises
    ------
    InputError
        For bad input; among it link-side Coulomb friction on a joint whose path reverses,
        in the elastic model (naming the joint and the times, as :func:`dynscale.scale`).

    Notes
    -----
    Coulomb friction (``link_coulomb``, ``motor_coulomb``) is in the rows as
    :mod:`dynscale.timing.coulomb` says (``TimingOptions.coulomb`` for the elastic model's
    motor side); the result is certified with the exact friction.

    ``rest``: "timing" fixes σ⁽¹⁾…σ⁽⁴⁾ = 0 at both ends (the first and last five control
    points). "auto" does the same except at an end where the path itself is at rest
    (q', …, q'''' = 0 there, as for a trajectory read as a path): the motion is at rest there
    whatever σ' is, so only σ = 0 (or 1) is fixed and the law may leave the end at speed.

    The levels halve the knot intervals (``refinement = "uniform"``; with "adaptive" only
    those with the most slack, where no limit is at its bound) until a level shortens T
    by less than ``level_rtol`` (or ``levels`` is reached, or the ``time_limit``). The
    first starts from the uniform timing, or from TOPP-RA's rigid optimum fitted in its
    spline space (``start = "toppra"``; see :class:`TimingOptions` for why it is not the
    default); with ``knots = "toppra"`` (or "auto" for the rigid model, when toppra is
    installed) its knots are placed from TOPP-RA's profile and it starts from that fit.
    """
    if isinstance(robot, ElasticRobot) and has_damping(robot):
        raise InputError(
            "damping: expected 0 (no damper) for optimize, which does not model visco-elastic "
            "joints yet; scale and verify do",
            field="damping",
        )
    import casadi  # noqa: F401  (fail early and clearly when the extra is missing)

    t_start = time.perf_counter()
    model, lims = check_problem(robot, path, limits, model)
    box = None if uncertainty is None else check_uncertainty(uncertainty, robot)
    opts = _options(options, overrides)
    prob = _problem(robot, path, lims, model, opts, reporter(progress), box)
    reason = rest_reason(prob.table)
    if reason is not None:
        return _failure(prob, reason, t_start)
    prob.say(f"optimize ({model}): uniform optimum T = {prob.uniform_T:.6g} s")
    law, best = _start(prob)
    return _finish(prob, _signed(prob, _refine(prob, law, best, t_start), t_start), t_start)


def _options(options: object, overrides: dict[str, Any]) -> TimingOptions:
    """``options`` (default ``TimingOptions()``) with the keyword ``overrides`` applied."""
    opts = options if options is not None else TimingOptions()
    if not isinstance(opts, TimingOptions):
        raise InputTypeError(f"options: expected a TimingOptions, got {type(opts).__name__}")
    if not overrides:
        return opts
    try:
        return dataclasses.replace(opts, **overrides)
    except TypeError as e:
        raise InputTypeError(f"optimize_timing: {e}") from e


def _problem(
    robot: ElasticRobot,
    path: Trajectory,
    lims: tuple[Limit, ...],
    model: str,
    opts: TimingOptions,
    say: Callable[[str], None],
    box: Uncertainty | None = None,
) -> _Problem:
    opts = opts.for_model(model)  # "auto" refinement and the default levels made concrete
    rests = _path_rests(path) if opts.rest == "auto" else (False, False)
    fixed = (1 if rests[0] else FIXED_POINTS, 1 if rests[1] else FIXED_POINTS)
    uniform_T = _uniform_optimum(robot, path, lims, model, box)
    if box is None:
        vertices: tuple[Vertex, ...] = ()
        table = row_table(robot, path, lims, model, opts.table_samples, _margin(opts))
    else:
        vertices = vertex_models(box, robot, cast(Model, model))
        table, _ = robust_table(vertices, path, lims, model, opts.table_samples, _margin(opts))
        say(f"robust over {box}: {len(vertices)} vertex models, {table.lower.shape[1]} rows")
    return _Problem(robot, path, lims, model, table, fixed, opts, say, uniform_T, box, vertices)


def _margin(opts: TimingOptions) -> float:
    """The row table's margin below each bound: half the certificate's ``rtol``, so that a
    law the NLP keeps within the table's rows passes the dense check."""
    return 0.5 * opts.rtol


def _first_knots(prob: _Problem) -> np.ndarray:
    """The first level's uniform knots, the ends graded where :func:`_graded` says."""
    opts = prob.opts
    knots = uniform_knots(opts.initial_intervals, opts.degree)
    return graded_ends(knots, opts.degree, END_DEPTH, _graded(prob))


def _start(prob: _Problem) -> tuple[SplineTiming, _Candidate]:
    """The first level's start, and the first candidate: the uniform timing in the spline
    space, slowed to be feasible (the result is never worse than the uniform timing).

    With ``knots = "toppra"`` the first level's knots are placed from TOPP-RA's rigid
    profile (:func:`~dynscale.timing.knots.profile_knots`) and it starts from TOPP-RA's
    fit in them; otherwise, uniform knots, and the start ``start`` says."""
    opts, fixed, degree = prob.opts, prob.fixed, prob.opts.degree
    knots = _first_knots(prob)
    free = free_points(greville(knots, degree), fixed)
    start_T = prob.uniform_T if np.isfinite(prob.uniform_T) else prob.path.duration
    uniform = spline_law(knots, free, degree, start_T, fixed)
    best, _ = _candidate(prob, uniform, opts.points_per_interval * opts.initial_intervals)
    law = None
    if opts.knots == "toppra":
        profile = _toppra_profile(prob)
        if profile is not None:
            law = _fitted(prob, _profile_knots(prob, profile), profile)
    elif opts.start == "toppra":
        law = _toppra_law(prob, knots)
    return (best.law if law is None else law), best


#: The first level's knots from TOPP-RA's profile (:func:`_profile_knots`): the fit's error
#: in σ' at most (a fraction of the mean speed), the intervals at most per initial one,
#: and the halvings of an initial interval at most.
PROFILE_TOL = 1e-2
PROFILE_INTERVALS = 4
PROFILE_DEPTH = 7
#: Samples of TOPP-RA's s(t) per grid segment (s is quadratic in t on each).
PROFILE_SAMPLES = 4

#: TOPP-RA's rigid optimum as :func:`_toppra_profile` gives it: T, and τ, σ, σ' (G,).
_Profile = tuple[float, np.ndarray, np.ndarray, np.ndarray]


def _toppra_profile(prob: _Problem) -> _Profile | None:
    """TOPP-RA's rigid optimum as its T and σ, σ' (in τ = t/T) sampled exactly on each of its
    grid segments (constant s̈ there), or None when toppra is missing or finds none."""
    from .compare import toppra_rigid

    topp = toppra_rigid(prob.robot, prob.path, prob.lims)
    if topp is None or not topp.success or topp.t is None or topp.T is None:
        prob.say("start: the uniform timing (no TOPP-RA optimum)")
        return None
    T, t = float(topp.T), np.asarray(topp.t)
    s, sd, sdd = np.asarray(topp.s), np.asarray(topp.sdot), np.asarray(topp.sddot)
    frac = np.arange(PROFILE_SAMPLES) / PROFILE_SAMPLES
    dt = np.diff(t)[:, None] * frac  # (G - 1, PROFILE_SAMPLES) from each segment's start
    sigma = s[:-1, None] + sd[:-1, None] * dt + 0.5 * sdd[:, None] * dt**2
    speed = sd[:-1, None] + sdd[:, None] * dt
    tau = np.r_[((t[:-1, None] + dt) / T).ravel(), 1.0]
    prob.say(f"start: TOPP-RA's rigid optimum T = {T:.6g} s")
    return T, tau, np.r_[sigma.ravel(), s[-1]], np.r_[speed.ravel(), sd[-1]] * T


def _profile_knots(prob: _Problem, profile: _Profile) -> np.ndarray:
    """The first level's knots from TOPP-RA's profile (see ``TimingOptions.knots``)."""
    opts = prob.opts
    _, tau, sigma, speed = profile
    knots = profile_knots(
        tau,
        sigma,
        speed,
        opts.degree,
        prob.fixed,
        opts.initial_intervals,
        tol=PROFILE_TOL,
        max_intervals=PROFILE_INTERVALS * opts.initial_intervals,
        depth=PROFILE_DEPTH,
    )
    prob.say(f"knots from TOPP-RA's profile: {np.unique(knots).size - 1} intervals")
    return knots


def _fitted(prob: _Problem, knots: np.ndarray, profile: _Profile) -> SplineTiming:
    """TOPP-RA's rigid optimum as a law of the spline space of ``knots``.

    Its s(t) is fitted by least squares with the fixed control points held, in its own T
    (the elastic optimum is about 1 % slower: IPOPT starts just outside the limits, which
    it handles as well as a start inside).
    """
    T, tau, sigma, _ = profile
    free = fit_profile(knots, prob.opts.degree, prob.fixed, tau, sigma)
    return spline_law(knots, free, prob.opts.degree, T, prob.fixed)


def _toppra_law(prob: _Problem, knots: np.ndarray) -> SplineTiming | None:
    """TOPP-RA's rigid optimum as a law of the spline space of ``knots`` (:func:`_fitted`
    to its s(τ) on a uniform grid of 16 points per knot, not to its samples, which crowd
    where the law is fast), or None when toppra is missing or fails."""
    profile = _toppra_profile(prob)
    if profile is None:
        return None
    T, tau, sigma, speed = profile
    grid = np.linspace(0.0, 1.0, 16 * knots.size + 1)
    uniform = (T, grid, np.interp(grid, tau, sigma), np.interp(grid, tau, speed))
    return _fitted(prob, knots, uniform)


def _refine(prob: _Problem, law: SplineTiming, best: _Candidate, t_start: float) -> _Refinement:
    """The refinement levels from ``law``: each doubles the knots, warm-started from the last."""
    opts, say = prob.opts, prob.say
    out = _Refinement(best, [])
    intervals, extra, nlp_T = np.unique(law.knots).size - 1, np.empty(0), np.inf
    gains = (np.inf, np.inf)  # the last two levels' gains in T, the latest last
    coarse: list[tuple[SplineTiming, int]] = []  # coarse levels' laws and points: see below
    for level in range(opts.max_levels):
        t_level = time.perf_counter()
        if level > 0:  # the last level's law, exactly, in the finer space
            knots = _finer_knots(prob, law)
            full = refine(law.knots, law.coefficients, opts.degree, knots, prob.fixed)
            law = SplineTiming(knots, full, opts.degree, law.duration)
            intervals = np.unique(knots).size - 1
            if _signs_apply(prob):  # sign(θ̇) from the last level's solution
                prob = _signed_problem(prob, motor_signs(_table_poly(prob), law))
                out.motor_sign = prob.motor_sign
        run, stop, tight = _run_level(
            prob, level, law, intervals, extra, (nlp_T, *gains), t_start, t_level
        )
        law, out.status = run.law, run.status
        extra = np.concatenate([extra, run.found])
        out.iterations += run.iterations
        size = run.points.size
        if not run.solved:
            inf = float("inf")  # no solution at this level: no finite time or ratio
            elapsed = time.perf_counter() - t_level
            out.stats.append(
                LevelStats(
                    intervals, size, run.solves, inf, inf, inf, run.status, run.iterations, elapsed
                )
            )
            say(f"level {level + 1}: {intervals} intervals: IPOPT {run.status}")
            out.failure = f"level {level + 1} ({intervals} intervals): IPOPT returned {run.status}"
            break
        gains = (gains[1], _gain(nlp_T, law.duration))
        nlp_T = law.duration
        if tight:
            candidate, raw_ratio = _candidate(prob, law, size)
            out.best = out.best.better(candidate)
            own = f"level's own {candidate.T:.6g} s"
        else:
            coarse.append((law, size))
            raw_ratio = run.ratio  # of its last scan: a coarse level is not checked itself
            own = "not certified: a coarse level"
        elapsed = time.perf_counter() - t_level
        out.stats.append(
            LevelStats(
                intervals,
                size,
                run.solves,
                law.duration,
                out.best.T,
                raw_ratio,
                run.status,
                run.iterations,
                elapsed,
            )
        )
        say(
            f"level {level + 1}: {intervals} intervals, {size} points, {run.solves} solves, "
            f"T = {out.best.T:.6g} s (NLP {law.duration:.6g} s, {own}, dense ratio "
            f"{raw_ratio:.9g}), {run.iterations} it, {elapsed:.2f} s"
        )
        if opts.target is not None and out.best.certified and out.best.T <= opts.target:
            out.ended = f"target T <= {opts.target:g} s reached at level {level + 1}"
        elif stop and stop != TARGET:
            out.ended = stop.format(level=level + 1)
        if out.ended:
            say(out.ended)
            break
    if not (out.ended or out.failure) and len(out.stats) >= 2:
        gain = 1.0 - out.stats[-1].T / out.stats[-2].T
        if gain >= opts.level_rtol:  # said in the result, not left to be guessed
            out.ended = (
                f"{NOT_CONVERGED}: the last of {opts.max_levels} levels shortened T by {gain:.2e} "
                ">= level_rtol"
            )
            say(out.ended)
    out.best = _best_with_coarse(prob, out.best, coarse)
    return out


#: Coarse solves of the signed pass at most (:func:`_signed`), before its last one.
SIGN_ROUNDS = 6


def _signs_apply(prob: _Problem) -> bool:
    """Whether the rows take the sign of θ̇ (``TimingOptions.coulomb``): motor-side Coulomb
    friction in the elastic model, whose θ̇ depends on the timing."""
    return (
        prob.opts.coulomb == "signed"
        and prob.model == "elastic"
        and bool(np.any(prob.robot.motor_coulomb))
    )


def _table_poly(prob: _Problem) -> TimingPolynomials:
    """The timing polynomials of the problem's table points."""
    if prob.poly is not None:
        return prob.poly
    return table_polynomials(prob.robot, prob.path, prob.model, prob.opts.table_samples)


def _signed_problem(prob: _Problem, motor_sign: np.ndarray) -> _Problem:
    """The problem with the rows of the motor friction at the sign ``motor_sign`` (S, n) of
    θ̇ at the table points (both extremes where it is 0)."""
    poly = _table_poly(prob)
    table = row_table(
        prob.robot,
        prob.path,
        prob.lims,
        prob.model,
        prob.opts.table_samples,
        _margin(prob.opts),
        motor_sign=motor_sign,
        poly=poly,
    )
    return dataclasses.replace(prob, table=table, poly=poly, motor_sign=motor_sign)


def _signed(prob: _Problem, out: _Refinement, t_start: float) -> _Refinement:
    """The re-check of the signed rows of the elastic model's motor-side Coulomb friction
    (``TimingOptions.coulomb``), after the levels.

    The levels after the first take sign(θ̇) at each table point from the last level's
    solution where it is clearly away from 0 (:func:`~dynscale.timing.coulomb.motor_signs`),
    both extremes elsewhere; the first level's rows hold for either sign. The best law's θ̇
    is compared with the signs its rows assumed: where a table point has not the sign
    assumed (or a single level ran: none was), a signed pass solves the last level's knots
    again, that point at both extremes, from the law and its points, until the solution
    has the signs it assumed (coarse solves while signs change, then one to
    ``exchange_tol``). Kept when its certified T is the better. Not started when it would
    end past the ``time_limit`` (it costs about what the last level did).
    """
    if not _signs_apply(prob) or out.failure or not out.best.certified:
        return out
    limit, spent = prob.opts.time_limit, time.perf_counter() - t_start
    last_level = out.stats[-1].solve_time if out.stats else 0.0
    if limit is not None and spent + last_level > limit:
        prob.say(f"signed rows: not re-checked, the {TIME_LIMIT} {limit:g} s")
        return out
    t_pass, law = time.perf_counter(), out.best.law
    poly = _table_poly(prob)
    theta_sign = np.sign(motor_velocity_at(poly, law))
    if out.motor_sign is None:
        assumed = motor_signs(poly, law)
    else:
        wrong = (out.motor_sign != 0) & (theta_sign != out.motor_sign)
        prob.say(f"signed rows: {int(wrong.sum())} signs of θ̇ not as assumed")
        if not wrong.any():
            return out
        assumed = np.where(wrong, 0.0, out.motor_sign)
    intervals = np.unique(law.knots).size - 1
    run: _Run | None = None
    points, rounds, settled = np.empty(0), 0, False
    opts = prob.opts
    while True:  # coarse solves until the signs settle, then one to exchange_tol
        last = settled or rounds == SIGN_ROUNDS
        tol = opts.exchange_tol if last else opts.coarse_tol
        more = _solve_level(_signed_problem(prob, assumed), law, intervals, points, tol)
        run = more if run is None else run.then(more)
        if not more.solved:
            break
        wrong = (assumed != 0) & (np.sign(motor_velocity_at(poly, more.law)) != assumed)
        prob.say(
            f"  signed pass: T = {more.law.duration:.8g} s, {more.solves} solves, "
            f"{int(wrong.sum())} signs wrong"
        )
        law, points = more.law, more.points
        if last:
            break
        assumed = np.where(wrong, 0.0, assumed)
        settled, rounds = not wrong.any(), rounds + 1
    if run is None or not run.solved:
        return out
    candidate, raw_ratio = _candidate(prob, run.law, run.points.size)
    out.best = out.best.better(candidate)
    out.iterations += run.iterations
    elapsed = time.perf_counter() - t_pass
    out.stats.append(
        LevelStats(
            intervals,
            run.points.size,
            run.solves,
            run.law.duration,
            out.best.T,
            raw_ratio,
            run.status,
            run.iterations,
            elapsed,
        )
    )
    prob.say(f"signed pass: T = {out.best.T:.6g} s (own {candidate.T:.6g} s), {elapsed:.2f} s")
    return out


#: A level halves the knot intervals that hold this share of the law's slack, most first.
SPLIT_SHARE = 0.9
#: Scan points per knot interval of :func:`_finer_knots`.
SLACK_SCAN = 16


#: Halvings of an end knot interval below the uniform width where σ⁽¹⁾…σ⁽⁴⁾ are fixed
#: (see :func:`_graded`).
END_DEPTH = 3


def _graded(prob: _Problem) -> tuple[bool, bool]:
    """The ends whose knot intervals uniform levels grade, :data:`END_DEPTH` halvings
    below the uniform width: those where σ⁽¹⁾…σ⁽⁴⁾ are fixed at 0 (the path moves there).

    There the law starts (or stops) with s⁽⁴⁾ = 0, and the limits let it jump: the motor
    torque of the elastic model has s⁽⁴⁾ in it, so the law ramps s⁽⁴⁾ up inside its first
    knot interval, slower than the limits allow, and the time it loses is in proportion to
    that interval's width. Measured on the UR5 tour (elastic, 192 -> 384 uniform
    intervals): 8.6 of the 15.3 ms gained were in the first and last 0.2 % of the path, and
    the gains halved level by level (first order), ending 0.6 % above the 768-interval T.
    Where the path rests only σ is fixed (the law leaves at speed): no ramp to grade.
    """
    if prob.opts.refinement != "uniform" or prob.opts.knots != "uniform" or END_DEPTH == 0:
        return (False, False)
    return (prob.fixed[0] == FIXED_POINTS, prob.fixed[1] == FIXED_POINTS)


def _finer_knots(prob: _Problem, law: SplineTiming) -> np.ndarray:
    """The next level's knots: every interval halved, or (``refinement = "adaptive"``)
    those that hold the most slack.

    A time-optimal law keeps some limit at its bound almost everywhere; where none is, the
    spline is too coarse to follow the bound (it must round the corner where the binding
    limit switches, which costs time in proportion to the interval's width). An interval's
    slack is the mean over its scan points of 1 − the binding row's ratio, times its
    width: the time it loses, roughly. The intervals holding ``SPLIT_SHARE`` of the total
    are halved, so each level about halves what is lost, as a uniform level does, at a
    fraction of its points (measured on the UR5 tour, rigid: ...).
    """
    ends = np.unique(law.knots)
    every = np.arange(ends.size - 1)
    if prob.opts.refinement == "uniform":
        graded = _graded(prob)
        if not any(graded):
            return split_knots(law.knots, law.degree, every)
        # The uniform (widest) intervals halved, and the end ones once more: the ends
        # graded as far below the new width, every knot of the last level kept.
        width = np.diff(ends)
        knots = split_knots(law.knots, law.degree, np.flatnonzero(width >= 0.75 * width.max()))
        return graded_ends(knots, law.degree, 1, graded)
    tau = np.linspace(ends[:-1], ends[1:], SLACK_SCAN + 1).T  # (intervals, SLACK_SCAN + 1)
    ratio = prob.rows.ratio(law, tau.ravel()).reshape(*tau.shape, -1)
    slack = np.clip(1.0 - ratio.max(axis=2), 0.0, None).mean(axis=1) * np.diff(ends)
    order = np.argsort(-slack)
    total = np.cumsum(slack[order])
    count = int(np.searchsorted(total, SPLIT_SHARE * total[-1])) + 1 if total[-1] > 0 else 0
    split = order[:count] if count else every
    return split_knots(law.knots, law.degree, split)


def _run_level(
    prob: _Problem,
    level: int,
    law: SplineTiming,
    intervals: int,
    extra: np.ndarray,
    last: tuple[float, float, float],
    t_start: float,
    t_level: float,
) -> tuple[_Run, str, bool]:
    """One level's exchange rounds; the reason the run may end after it; whether it was
    exchanged to ``exchange_tol`` (a level the run ends at always is).

    ``last`` is the last level's NLP T and the gains of the two levels before, the latest
    last. A level expected to be the last (the gap :func:`_left_after` its predicted gain,
    the last one times their rate, is below level_rtol) is exchanged to ``exchange_tol``
    from its start; otherwise it is exchanged to ``coarse_tol`` and, if it ends the run,
    its rounds go on warm to ``exchange_tol`` (:func:`_solve_level`'s ``then``). A level
    whose coarse rounds end at ``max_exchanges`` above ``coarse_tol`` stays coarse (it is
    certified with the others, :func:`_best_with_coarse`).
    """
    opts = prob.opts
    nlp_T, before, last_gain = last
    tight = (
        level == opts.max_levels - 1
        or opts.coarse_tol <= opts.exchange_tol
        or _left_after(last_gain * _rate(before, last_gain), last_gain) < opts.level_rtol
    )
    # A level's cold solve has the near rows when the level refines a solved law where it
    # has slack only (adaptive): measured on the Panda line, rigid, no row left out was
    # exceeded (8.3 s CPU with every row, 7.8 s with the near rows in the warm solves
    # only, 6.5 s in the cold ones too); uniform levels free the law's higher derivatives
    # everywhere, and there a cold solve of the near rows exceeded one left out by 93 %
    # (elastic, 96 intervals), which cost a solve again.
    cold_near = level > 0 and opts.refinement == "adaptive"
    tol = opts.exchange_tol if tight else opts.coarse_tol
    decided: list[str] = []

    def stop_here(law: SplineTiming) -> float | None:
        """Why the run ends after this level's law (kept in ``decided``), and the tolerance
        to go on to if it does (the level the run ends at: exchanged on, to exchange_tol)."""
        gain = _gain(nlp_T, law.duration)
        spent = time.perf_counter() - t_start
        decided.append(
            _stop_reason(opts, level, (last_gain, gain), law.duration, spent, t_level, tight)
        )
        return opts.exchange_tol if decided[-1] and not tight else None

    run = _solve_level(
        prob, law, intervals, extra, tol, cold_near=cold_near, then=None if tight else stop_here
    )
    if not run.solved:
        return run, "", tight
    if not decided:  # a tight level, or the coarse rounds ended at max_exchanges
        stop_here(run.law)
    return run, decided[0], tight or (bool(decided[0]) and run.ratio - 1.0 <= opts.exchange_tol)


def _gain(before: float, T: float) -> float:
    """The fraction of ``before`` (the last level's NLP T; inf for none) that T shortens it
    by: inf at the first level."""
    return (before - T) / before if np.isfinite(before) else np.inf


#: The gap :func:`_left_after` a level is taken this much above what the levels' measured
#: rate predicts (see there).
RATE_MARGIN = 1.5


def _rate(before: float, gain: float) -> float:
    """The rate at which the levels' gains shrink, ``gain`` / ``before``, at most 1/2 (the
    halving of a level that halves a first-order error); 1/2 when it is not known."""
    if not (np.isfinite(before) and np.isfinite(gain)) or before <= 0.0:
        return 0.5
    return float(np.clip(gain / before, 0.0, 0.5))


def _left_after(gain: float, before: float) -> float:
    """The gap to the converged optimum, a fraction of T, left after a level that shortened
    T by ``gain`` following one that shortened it by ``before``.

    Each level shrinks the gap by about the same rate r (:func:`_rate`), so what is left is
    the sum of the gains to come, ``gain`` r / (1 − r): ``gain`` itself for levels that halve
    it (r = 1/2, the rule "stop at a gain below level_rtol"). A faster measured rate is
    taken :data:`RATE_MARGIN` times larger, and never leaves more than ``gain``: measured,
    the rate of the last two levels predicted 20-25 % too little (Case II, 96 -> 192
    intervals: r = 0.26, 0.157 % predicted, 0.19 % left; the Panda line, elastic, 48 -> 96:
    r = 0.28, 0.23 % predicted, 0.30 % left).

    Examples
    --------
    >>> _left_after(0.004, 0.008), round(_left_after(0.001, 0.01), 6)
    (0.004, 0.000167)
    """
    r = _rate(before, gain)
    return gain * min(1.0, RATE_MARGIN * r / (1.0 - r))


#: :func:`_stop_reason` when the NLP's T reaches the target: the run ends if the
#: certified T does too.
TARGET = "target"
#: The start of :func:`_stop_reason`'s reason when the time limit ends the run.
TIME_LIMIT = "time limit"
#: The start of the stop reason when every level ran while T still fell by level_rtol.
NOT_CONVERGED = "not converged"


def _stop_reason(
    opts: TimingOptions,
    level: int,
    gains: tuple[float, float],
    nlp_T: float,
    spent: float,
    t_level: float,
    tight: bool,
) -> str:
    """Why the run may end after this level ("" to go on); ``{level}`` is left to fill in.

    Judged on the level's NLP, not its certified T: a level exchanged to ``coarse_tol`` is
    certified a little slower than its NLP, by what its scan left. Converged when the gap
    :func:`_left_after` the NLP's gain (the level before's and this one's, ``gains``) is
    below ``level_rtol``; :data:`TARGET` when its T reaches the
    target. A level costs about 2-3 times the last one, 5 times after a ``coarse_tol``
    one: a level that would overrun the time limit is not started.
    """
    if opts.target is not None and nlp_T <= opts.target:
        return TARGET
    before, gain = gains
    left = _left_after(gain, before)
    if level > 0 and left < opts.level_rtol:
        rate = "" if left == gain else f", about {left:.2e} left at the levels' rate"
        return f"level {{level}} shortened T by {gain:.2e}{rate} < level_rtol: converged"
    elapsed = time.perf_counter() - t_level
    if (
        opts.time_limit is not None
        and level + 1 < opts.max_levels
        and spent + (2.5 if tight else 5.0) * elapsed > opts.time_limit
    ):
        return f"{TIME_LIMIT} {opts.time_limit:g} s: stopping after level {{level}}"
    return ""


def _best_with_coarse(
    prob: _Problem, best: _Candidate, coarse: list[tuple[SplineTiming, int]]
) -> _Candidate:
    """The best candidate once the coarse levels that could beat it are certified.

    A law is certified at its NLP's T or slower, so a coarse level whose NLP T is not
    below the best certified T cannot win and is never checked (the usual case: the
    finer levels are faster).
    """
    for law, points in sorted(coarse, key=lambda c: c[0].duration):
        if best.certified and law.duration >= best.T:
            break
        best = best.better(_candidate(prob, law, points)[0])
    return best


def _candidate(prob: _Problem, law: SplineTiming, points: int) -> tuple[_Candidate, float]:
    """A level's law certified on the grid ``density`` times denser than its ``points``,
    and the law's own max ratio there."""
    opts = prob.opts
    dense_tau = np.linspace(0.0, 1.0, opts.density * points + 1)
    cert_law, check, raw_ratio = _certify_law(prob, law, dense_tau)
    return _Candidate(check.max_ratio <= 1.0 + opts.rtol, cert_law, check), raw_ratio


def _finish(prob: _Problem, out: _Refinement, t_start: float) -> TimingResult:
    """The continuous certificate, the forward simulation and the message of the best law."""
    robot, path, lims, model, rtol = prob.robot, prob.path, prob.lims, prob.model, prob.opts.rtol
    law, continuous = _certify_continuous(robot, path, out.best.law, lims, model, rtol, prob.box)
    check = out.best.check
    if law is not out.best.law:  # rescaled by the continuous certificate: check what is reported
        check = _dense_check(
            prob, TimedPath(path, law), check.times * law.duration / check.times[-1]
        )
    T = law.duration
    motion = TimedPath(path, law)
    certified = check.max_ratio <= 1.0 + rtol
    sim, track, final_v = None, float("inf"), float("inf")
    if prob.opts.simulate:
        sim, track, final_v = _simulate_all(prob, motion)
    message = f"optimized timing T = {T:.6g} s{_versus_uniform(prob, T)}"
    if not certified:
        message += f"; NOT certified: dense max ratio {check.max_ratio:.9g}"
    elif not continuous:
        message += "; no continuous certificate (scale_certified did not settle, or its Λ is empty)"
    if out.failure:
        message += f"; refinement stopped: {out.failure}"
    elif out.ended.startswith(NOT_CONVERGED):
        message += f"; {out.ended} (more levels would shorten it)"
    return TimingResult(
        success=certified and not out.failure,
        message=message,
        status=out.status,
        T=T,
        timing=law,
        motion=motion,
        levels=tuple(out.stats),
        max_ratio=check.max_ratio,
        check_samples=check.times.size,
        certified=certified,
        tracking_error=track,
        final_velocity=final_v,
        simulation=sim,
        check=check,
        solve_time=time.perf_counter() - t_start,
        iterations=out.iterations,
        continuous=continuous,
        stop=out.ended,
        stopped_by_time_limit=out.ended.startswith(TIME_LIMIT),
        **_problem_fields(prob),
    )


def _versus_uniform(prob: _Problem, T: float) -> str:
    """How T compares with the uniform optimum, for the result's message."""
    uniform_T = prob.uniform_T
    if not np.isfinite(uniform_T):
        return " (no uniform scaling is feasible)"
    if not all(_path_rests(prob.path)):
        return (
            f"; the path moves at its ends, so its uniform optimum {uniform_T:.6g} s does not "
            "start and end at rest and is not comparable"
        )
    gain = 1.0 - T / uniform_T
    if gain <= 0.0:  # the uniform law itself (a fallback), certified at its own T or slower
        return f", no shorter than the uniform optimum {uniform_T:.6g} s"
    share = f"{100 * gain:.1f}" if gain >= 5e-4 else f"{100 * gain:.2g}"
    return f", {share} % shorter than the uniform optimum {uniform_T:.6g} s"


def _problem_fields(prob: _Problem) -> dict[str, Any]:
    """The fields of a TimingResult that come from the problem itself."""
    return dict(
        model=prob.model,
        uniform_T=prob.uniform_T,
        robot=prob.robot,
        limits=prob.lims,
        tolerance=prob.opts.rtol,
        uncertainty=prob.box,
        vertices=max(1, len(prob.vertices)),
    )


def _failure(prob: _Problem, message: str, t_start: float) -> TimingResult:
    return TimingResult(
        success=False,
        message=message,
        status="",
        T=float("inf"),
        timing=None,
        motion=None,
        levels=(),
        max_ratio=float("inf"),
        check_samples=0,
        certified=False,
        tracking_error=float("inf"),
        final_velocity=float("inf"),
        simulation=None,
        check=None,
        solve_time=time.perf_counter() - t_start,
        iterations=0,
        **_problem_fields(prob),
    )


def _dense_check(prob: _Problem, motion: TimedPath, times: np.ndarray) -> DenseCheck:
    """The dense check of a motion: of the robot, or of every vertex model of the box, its
    peaks refined between the grid's points (:func:`_refine_peaks`)."""
    check = dense_check(prob.robot, motion, prob.lims, prob.model, times, prob.vertices)
    return _refine_peaks(prob, motion, check)


#: Points a peak's two grid intervals are split into when :func:`_refine_peaks` refines it
#: (each round cuts the error of the peak's value about 16²-fold), and the rounds at most.
PEAK_POINTS, PEAK_ROUNDS = 33, 3


def _refine_peaks(prob: _Problem, motion: TimedPath, check: DenseCheck) -> DenseCheck:
    """The check with every row's grid peak refined where a parabola through it and its two
    neighbours rises above 1 + rtol / 2: a grid finer there, merged into the check.

    A law steep at an end (ṡ(0) > 0, the Coulomb friction's rows binding at once) has
    peaks a few µs wide: on Case I with friction, rigid, a grid of 5 µs stepped over one
    of ratio 1.0000115 (found at 0.5 µs), so the law was called certified.
    """
    target = 1.0 + 0.5 * prob.opts.rtol
    for _ in range(PEAK_ROUNDS):
        t, r = check.times, check.ratio
        if t.size < 3:
            return check
        left, mid, right = r[:-2], r[1:-1], r[2:]
        curve = left - 2.0 * mid + right  # < 0 at a strict peak
        with np.errstate(divide="ignore", invalid="ignore"):
            top = mid - (right - left) ** 2 / (8.0 * curve)
        peak = (mid >= left) & (mid >= right) & (curve < 0) & (top > target)
        at = np.unique(np.flatnonzero(peak.any(axis=1)))
        if at.size == 0:
            return check
        fine = np.linspace(t[at], t[at + 2], PEAK_POINTS)[1:-1].T.ravel()
        fine = np.setdiff1d(fine, t)
        if fine.size == 0:
            return check
        more = dense_check(prob.robot, motion, prob.lims, prob.model, fine, prob.vertices)
        times = np.r_[t, more.times]
        order = np.argsort(times, kind="stable")
        check = dataclasses.replace(
            check, times=times[order], ratio=np.vstack([r, more.ratio])[order]
        )
    return check


def _simulate_all(prob: _Problem, motion: TimedPath) -> tuple[Any, float, float]:
    """The forward simulation of the robot, or of every vertex model of the box: the first
    vertex's (the heaviest) simulation, and the worst tracking error and final velocity."""
    if not prob.vertices:
        return _simulate(prob.robot, motion, prob.model, prob.say)
    runs = [_simulate(v.robot, motion, prob.model, prob.say) for v in prob.vertices]
    return runs[0][0], max(r[1] for r in runs), max(r[2] for r in runs)


def _sim_grid(ends: np.ndarray, dense: int) -> tuple[int, int]:
    """The simulation's pieces and samples per piece for the knot intervals ``ends``.

    The torque's kinks are at the knots, all on the uniform grid of the finest interval:
    its samples are that grid's cells times ``dense`` samples per knot interval on
    average (at least 10 per cell, and :data:`SIM_MIN_SAMPLES` in all when the knots are
    graded), and its pieces
    the coarsest grid of cells, halving
    that one, with at least as many pieces as knot intervals (uniform knots: one piece
    each). A piece is integrated on its own, so one per cell of the finest grid cost
    every adaptive knot's restarts: measured on the UR5 tour, rigid (142 intervals, cells
    of 1/3072), 3072 pieces 4.0 s of CPU, tracking 2.1e-8 rad; 192 pieces of the same
    30,721 samples 0.7 s, 2.4e-10 rad.
    """
    cells = round(float(1.0 / np.diff(ends).min()))
    per = max(10, round(dense * (ends.size - 1) / cells))
    if cells > ends.size - 1:  # graded knots: the finest intervals have fewer than dense
        per = max(per, -(-SIM_MIN_SAMPLES // cells))
    pieces = cells
    while pieces % 2 == 0 and pieces // 2 >= ends.size - 1:
        pieces //= 2
    return pieces, per * cells // pieces


def _simulate(robot, motion: TimedPath, model: str, say: Callable[[str], None]):
    from ..simulation import simulate

    # The simulation's progress goes where the optimizer's goes: dropped when it is quiet.
    law = motion.timing
    ends = np.unique(law.knots)
    spring = model == "elastic" and robot.compliance_degree > 1
    dense = SIM_PER_INTERVAL_SPRING if spring else SIM_PER_INTERVAL
    pieces, per = _sim_grid(ends, dense)
    for _ in range(SIM_DOUBLINGS + 1):
        sim = simulate(
            robot,
            cast(Trajectory, motion),
            1.0,
            model=model,
            samples=pieces * per + 1,
            pieces=pieces,
            progress=say,
        )
        # The path's own kinks (a fitted path's knots in s) are not at the law's knots:
        # the torque the plant saw may differ from the feed-forward between the samples.
        top = float(np.max(np.abs(sim.torque)))
        if not sim.success or sim.interpolation_error <= SIM_INTERP_RTOL * top:
            break
        per *= 2
    if not sim.success:  # it stopped early: no final state to speak of
        return sim, sim.tracking_error, float("inf")
    final = max(float(np.max(np.abs(sim.dq[-1]))), float(np.max(np.abs(sim.dtheta[-1]))))
    return sim, sim.tracking_error, final


def bounds_on_timing(lims: tuple[Limit, ...], law: SplineTiming) -> tuple[Limit, ...]:
    """The limits with every bound that depends on the path parameter read at s = σ(t/T).

    The core's scaling (:func:`dynscale.scaling.solve_at`, :func:`dynscale.scale_certified`)
    reads a callable bound at s = t/T of the trajectory it is given, which for the motion
    q(t) = path(σ(t/T)) is the normalized time τ, not the path parameter. Composing each
    callable bound with σ makes it right; τ is unchanged by the uniform slowing λ those
    functions apply, so the composition holds for every λ. Constant bounds are kept.
    """
    import dataclasses

    def compose(bound):
        return lambda tau: bound(np.clip(law.normalized(tau)[0], 0.0, 1.0))

    out = []
    for lim in lims:
        data: Any = lim  # every Limit is a frozen dataclass
        changes = {
            f.name: compose(getattr(lim, f.name))
            for f in dataclasses.fields(data)
            if callable(getattr(lim, f.name))
        }
        out.append(dataclasses.replace(data, **changes) if changes else lim)
    return tuple(out)


def _lam_nearest_one(feasible: Iterable[tuple[float, float]]) -> float:
    """The λ of a feasible set nearest to 1 in ratio (1 when λ = 1 is feasible), a hair
    inside its interval; 0 when the set is empty: the uniform scaling that makes a law keep
    its limits. An optimal law can be feasible only just faster than itself (Λ = [1 + 8e-8,
    1 + 1.7e-7] for Case II's): then it is run that much faster, not given up."""
    best = 0.0
    for lo, hi in feasible:
        if lo <= 1.0 <= hi:
            return 1.0
        if hi < 1.0:
            lam = hi * (1.0 - 1e-12) if hi * (1.0 - 1e-12) >= lo else 0.5 * (lo + hi)
        else:
            lam = lo * (1.0 + 1e-12) if lo * (1.0 + 1e-12) <= hi else 0.5 * (lo + hi)
        if lam > 0 and (best == 0.0 or abs(np.log(lam)) < abs(np.log(best))):
            best = lam
    return best


def _certify_law(
    prob: _Problem, law: SplineTiming, times_tau: np.ndarray
) -> tuple[SplineTiming, DenseCheck, float]:
    """Dense check of a law (at every vertex model of a box), scaled uniformly if a limit is
    exceeded: the law, its check, and the max ratio of the law as given."""
    robot, path, lims, model, rtol = prob.robot, prob.path, prob.lims, prob.model, prob.opts.rtol
    motion = TimedPath(path, law)
    check = _dense_check(prob, motion, times_tau * law.duration)
    if check.max_ratio <= 1.0 + rtol:
        return law, check, check.max_ratio
    # The law run uniformly scaled: the λ nearest 1 of the core's scaling on the dense grid.
    timed = cast(Trajectory, motion)
    tau = times_tau * law.duration
    res = solve_at(
        robot, timed, bounds_on_timing(lims, law), tau, cast(Model, model), prob.vertices
    )
    lam = _lam_nearest_one(res.feasible)
    if lam > 0:
        slow = law.with_duration(law.duration / lam)
        check2 = _dense_check(prob, TimedPath(path, slow), times_tau * slow.duration)
        if check2.max_ratio <= 1.0 + rtol:
            return slow, check2, check.max_ratio
    # The core's scaling found no common λ (its sets are those of its own samples): slow
    # step by step, each step checked on the dense grid; unless slowing cannot help
    # (gravity alone), a few steps suffice.
    step = 1.0 + max(check.max_ratio - 1.0, rtol)
    for k in range(1, 41):
        slow = law.with_duration(law.duration * step ** (0.5 * k))
        check2 = _dense_check(prob, TimedPath(path, slow), times_tau * slow.duration)
        if check2.max_ratio <= 1.0 + rtol:
            return slow, check2, check.max_ratio
    return law, check, check.max_ratio  # keep the law, uncertified


def _certify_continuous(
    robot: ElasticRobot,
    path: Trajectory,
    law: SplineTiming,
    lims: tuple[Limit, ...],
    model: str,
    rtol: float,
    box: Uncertainty | None = None,
) -> tuple[SplineTiming, bool]:
    """Certify the law on the whole continuous motion with the core's certified scaling.

    :func:`dynscale.scale_certified` refines its samples of the motion until Λ settles; if
    λ = 1 is not in Λ the law is scaled by the feasible λ nearest 1
    (:func:`_lam_nearest_one`). Returns the law (the same object when it is not scaled) and
    whether the certificate holds. Bounds that depend on the path parameter are composed
    with σ first (:func:`bounds_on_timing`): the core reads them at t/T. With a ``box``,
    the robust certificate (every vertex model).
    """
    from ..certify import scale_certified

    res = scale_certified(
        robot,
        cast(Trajectory, TimedPath(path, law)),
        bounds_on_timing(lims, law),
        model=model,
        rtol=rtol,
        uncertainty=box,
    )
    if not res.certified or not res.success:
        return law, False
    lam = _lam_nearest_one(res.feasible)
    if lam <= 0:
        return law, False
    if lam == 1.0:
        return law, True
    return law.with_duration(law.duration / lam), True


def _exchange_points(
    ratio: np.ndarray, tau_dense: np.ndarray, threshold: float, limit: int
) -> np.ndarray:
    """The scan points of the ``limit`` worst peaks above ``threshold`` and their neighbours.

    ``ratio`` (S, R) is every row's limit ratio at ``tau_dense`` (S,).
    """
    worst = ratio.max(axis=1)
    hot = worst > threshold
    if not hot.any():
        return np.empty(0)
    idx = np.flatnonzero(hot & local_maxima(worst))
    idx = idx[np.argsort(-worst[idx])][:limit]
    # The peak and its dense-grid neighbours pin the bulge down in fewer rounds.
    idx = np.clip(np.concatenate([idx - 1, idx, idx + 1]), 0, tau_dense.size - 1)
    return tau_dense[idx]


def _uniform_optimum(
    robot: ElasticRobot,
    path: Trajectory,
    lims: tuple[Limit, ...],
    model: str,
    box: Uncertainty | None = None,
) -> float:
    """Total time of the certified uniform optimum (inf when no uniform scaling is feasible),
    robust over the ``box`` when one is given.

    Raises
    ------
    InputError
        When the feasible set is unbounded (no limit bounds the speed along the path, e.g. a
        path that does not move, or only a deflection limit with the rigid model): there is
        no least time to find.
    """
    from ..certify import scale_certified

    res = scale_certified(robot, path, lims, model=model, uncertainty=box)
    if not res.success or res.lambda_max <= 0:
        return float("inf")
    if not np.isfinite(res.lambda_max):
        moves = float(np.ptp(path_derivatives(path, np.linspace(0.0, 1.0, 201))[0], axis=0).max())
        why = "the path does not move" if moves == 0.0 else "no limit bounds its speed"
        raise InputError(
            f"limits: expected limits that bound the speed along the path, got an unbounded "
            f"feasible set for the {model} model ({why}): there is no least time to find"
        )
    return float(path.duration / res.lambda_max)
