"""Feasible sets certified on the whole continuous trajectory, not only at samples.

Imposing the limits at finitely many samples can only enlarge a feasible set. Each pass
solves on the current grid and on a grid 16× denser; it adds the dense points where a limit
is exceeded most at a λ of interest (an exchange step) — the ends of each set, and one λ
inside every hole that the denser grid opens in it — plus the midpoints next to the samples
that set the ends. The sets are Λ and every per-joint Λ(joint) (checked against that joint's
limits): a certified result vouches for every set it shows. They are certified when their
ends moved by less than ``rtol`` (relative, so independent of the unit of λ) in the last
pass, the two grids give the same intervals with every end within ``rtol``, and no limit
exceeds its bound by more than ``rtol`` at those λ on the dense grid nor between its points.

Between the points: a limit can peak between two dense points by up to an eighth of its
second difference there (2.5e-6 of the limit on 1-joint chains of the tests). So every
local maximum in time of a row's excess that the dense grid shows, and that could exceed
the bound, is located on the continuous trajectory (a grid 8× finer in its bracket, then
parabolic steps, to round-off for a smooth row) and must meet the bound within ``rtol``;
a peak that does not is added to the samples (an exchange step at the true peak, so the
ends it sets are those of the continuous trajectory). Before that, the same is done at λ
inside every set where some dense row peaks in λ nearest its bound (the critical points of
its polynomial): a hole that neither grid opens, between ends that all hold, is deepest
there. With Coulomb friction
(:mod:`dynscale.coulomb`) and for robust sets (:mod:`dynscale.uncertainty`) the rows are not
the one model's polynomials (variants per sign of the friction, one block per vertex model):
there the largest excess over a set's rows at each time is what is refined, its rows solved
at the times looked at. Not covered: a peak narrower than two dense steps, which no dense
point shows rising; and the peaks between the dense points of visco-elastic joints
(:mod:`dynscale.damping`), whose rows are not polynomials in λ: their sets at each grid are
enclosed in λ by interval arithmetic, and only the dense check evaluates the damped model.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields, replace
from functools import partial

import numpy as np

from ._checks import ASSUMED_MEMORY, fits_in_memory, is_int, is_real, machine_memory
from ._problem import BYTES_PER_SAMPLE_JOINT, check_problem, sampled_polynomials
from ._progress import Reporter, reporter
from ._rows import Rows, densify, local_maxima, neighbours, sample_series, slot_series
from .coulomb import has_coulomb
from .damping import check_damping, has_damping
from .errors import InputError
from .feasible import intersect_rows, solve_compact
from .intervals import IntervalSet
from .limits import Limit, limit_ratio
from .model import ElasticRobot
from .polynomials import Model, polyval
from .scaling import Certificate, ScalingResult, limit_blocks, solve_at, with_nominal
from .trajectory import Trajectory
from .uncertainty import Uncertainty, Vertex, check_uncertainty, vertex_models

__all__ = ["scale_certified"]

DENSITY = 16  # the dense check grid subdivides every step of the final grid this many times
#: Most sample times of a trajectory of samples put into the first grid.
SAMPLE_TIMES = 5000
_MAX_PASSES = 60

#: What the dynamics are evaluated from: robot, trajectory, limits and model.
_Problem = tuple[ElasticRobot, Trajectory, tuple[Limit, ...], Model]
#: The λ to check of one set, and the joint whose rows it is checked against (None: all).
_ProbeSet = tuple[np.ndarray, int | None]


def _probes(sampled: IntervalSet, dense: IntervalSet) -> np.ndarray:
    """λ values to check on the dense grid: the ends of both sets, and one λ inside each
    piece of the sampled set that the dense grid removes (a hole opening between samples)."""
    gaps = IntervalSet.positive()
    for lo, hi in dense:
        below = IntervalSet.from_pairs([(0.0, lo)]) if lo > 0 else IntervalSet.empty()
        above = IntervalSet.from_pairs([(hi, None)]) if hi < np.inf else IntervalSet.empty()
        gaps = gaps & (below | above)
    inside = [
        np.sqrt(lo * hi) if 0 < lo and hi < np.inf else (hi / 2 if lo == 0 else 2 * lo)
        for lo, hi in sampled & gaps
        if hi > lo
    ]
    return np.unique(np.concatenate([sampled.finite_ends, dense.finite_ends, np.array(inside)]))


#: Most λ inside each set checked for a hole that no grid shows (:func:`_hole_probes`).
_HOLE_PROBES = 8


def _hole_probes(result: ScalingResult, dense: ScalingResult, rtol: float) -> list[_ProbeSet]:
    """λ inside each set where a dense row peaks in λ nearest its bound: the critical points
    of the rows' polynomials, largest excess first, at most ``_HOLE_PROBES`` per set.

    A limit exceeded between the dense points only at λ inside a set (a hole of Λ that
    neither grid opens) exceeds it most where its row peaks in λ, while every end holds:
    the peaks in time at these λ are then refined like those at the ends. None for damped
    rows (not polynomials in λ)."""
    rows = dense.rows
    if rows.damped is not None or rows.coeffs.shape[1] < 3:
        return []
    crit, excess = _row_peaks(rows, dense.duration)
    out: list[_ProbeSet] = []
    for joint, s in [(None, result.feasible), *enumerate(result.per_joint)]:
        here = s.contains(crit)  # NaN is never a member
        if joint is not None:
            here &= rows.joint[:, None] == joint
        out.append((_spread(crit[here], excess[here], s.finite_ends, rtol), joint))
    return out


def _row_peaks(rows: Rows, duration: float) -> tuple[np.ndarray, np.ndarray]:
    """The λ > 0 where each row's polynomial has a critical point, (R, m) padded with NaN,
    and the row's excess there (the Coulomb term left out: it only picks the λ)."""
    c = rows.coeffs
    deriv = c[:, 1:] * np.arange(1, c.shape[1])
    sets = solve_compact(deriv, 0.0, np.inf, lam_unit=duration)  # p' >= 0: its ends
    ends = np.concatenate([np.where(sets.valid, sets.lo, np.nan), sets.hi], axis=1)
    ends = np.where((ends > 0) & np.isfinite(ends), ends, np.nan)
    value = polyval(c[:, None, :], np.nan_to_num(ends))
    excess = limit_ratio(value, rows.lower[:, None], rows.upper[:, None]) - 1.0
    return ends, np.where(np.isnan(ends), -np.inf, excess)


def _spread(lams: np.ndarray, value: np.ndarray, ends: np.ndarray, rtol: float) -> np.ndarray:
    """Of ``lams``, the best (largest ``value``) per relative 1e-3 of λ, not within ``rtol``
    of an end (checked already), at most ``_HOLE_PROBES``, best first."""
    order = np.argsort(-value)
    lams = lams[order]
    _, first = np.unique(np.round(np.log(lams) * 1e3), return_index=True)
    lams = lams[np.sort(first)]  # sorted indices: still best first
    near = np.abs(lams[:, None] - ends[None, :]) <= rtol * ends[None, :]
    return lams[~near.any(axis=1)][:_HOLE_PROBES]


def _same_sets(a: IntervalSet, b: IntervalSet, rtol: float) -> bool:
    """Same number of intervals and every end within rtol (0 and ∞ exactly)."""
    if len(a) != len(b):
        return False
    x = np.concatenate([a.lo, a.hi])
    y = np.concatenate([b.lo, b.hi])
    exact = ~np.isfinite(x) | (x == 0)
    if np.any(exact & (x != y)):
        return False
    return bool(np.all(np.abs(x[~exact] - y[~exact]) <= rtol * np.abs(y[~exact])))


def _all_sets(result: ScalingResult) -> list[IntervalSet]:
    """Λ and every Λ(joint): the sets a certified result vouches for."""
    return [result.feasible, *result.per_joint]


def _same_all(a: ScalingResult, b: ScalingResult, rtol: float) -> bool:
    return all(_same_sets(x, y, rtol) for x, y in zip(_all_sets(a), _all_sets(b), strict=True))


def _end_samples(result: ScalingResult) -> np.ndarray:
    """Samples whose rows set a finite end of Λ or of some Λ(joint)."""
    rows = result.rows
    bounds = intersect_rows(rows.sets, rows.joint, len(result.per_joint))
    picked = [np.array([end.sample for end in result.ends], dtype=np.intp)]
    for b in bounds:
        for row, lam in ((b.lo_row, b.set.lo), (b.hi_row, b.set.hi)):
            keep = (row >= 0) & (lam > 0) & np.isfinite(lam)
            picked.append(rows.sample[row[keep]].astype(np.intp))
    return np.unique(np.concatenate(picked))


# -- the peaks between the dense points -------------------------------------------------


@dataclass(frozen=True)
class _Peaks:
    """Local maxima in time of the excess of single rows' series at given λ, each in a
    bracket [lo, hi] of the time axis: slot (limit block · n + joint, as in
    :func:`~dynscale._rows.slot_series`; or, for peaks of the largest excess over a set's
    rows, the set's joint, -1 for Λ: :func:`_time_excess`), λ, and the time and excess of the
    best point found so far."""

    slot: np.ndarray
    lam: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    t: np.ndarray
    value: np.ndarray


def _joined(parts: list[_Peaks]) -> _Peaks:
    """The peaks of all parts as one."""
    if not parts:
        return _Peaks(np.empty(0, dtype=np.intp), *(np.empty(0) for _ in range(5)))
    return _Peaks(*(np.concatenate([getattr(p, f.name) for p in parts]) for f in fields(_Peaks)))


def _peaks_of(slots: np.ndarray, series: np.ndarray, lam: float, times: np.ndarray) -> _Peaks:
    """The local maxima of each slot's series over the dense grid that could exceed 0
    between grid points: a parabola through a maximum b and its neighbours a, c rises at
    most (2b − a − c)/8 above b, so b + (2b − a − c) > 0 keeps every peak of a smooth
    series that the grid resolves, and few others."""
    (a, c), b = neighbours(series), series
    row, k = np.nonzero(local_maxima(b) & (b + (2 * b - a - c) > 0))
    lo, hi = times[np.maximum(k - 1, 0)], times[np.minimum(k + 1, times.size - 1)]
    return _Peaks(slots[row], np.full(k.size, lam), lo, hi, times[k], b[row, k])


def _slot_excess(problem: _Problem, slot: np.ndarray, lam: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Excess of each slot's row at its λ and time, on the continuous trajectory."""
    robot, trajectory, lims, model = problem
    order = np.argsort(t)  # in time order for the trajectory's evaluation
    poly = sampled_polynomials(robot, trajectory, t[order], model)
    blocks = limit_blocks(lims, poly, t[order], trajectory.duration)
    out = np.empty(t.size)
    block, joint = np.divmod(slot[order], robot.dof)
    for b, rows in enumerate(blocks):
        sel = np.flatnonzero(block == b)
        c = rows.coeffs[sel, joint[sel]]
        value = polyval(c, lam[order][sel])
        ratio = limit_ratio(value, rows.lower[sel, joint[sel]], rows.upper[sel, joint[sel]])
        out[order[sel]] = ratio - 1.0
    return out


def _time_excess(
    problem: _Problem,
    vertices: tuple[Vertex, ...],
    grid: np.ndarray,
    code: np.ndarray,
    lam: np.ndarray,
    t: np.ndarray,
) -> np.ndarray:
    """Largest excess over the rows of each peak's set (``code``: its joint, -1 for Λ) at its
    λ and time, on the continuous trajectory: the rows solved at these times, as on the grids
    (Coulomb friction's variants per sign, every vertex model's rows). Solved together with
    the sample ``grid``: a velocity is at rest relative to its largest over the samples
    (:func:`~dynscale.polynomials.at_rest`), which times near a rest end alone would not
    show (their round-off velocities would count as motion, or as a reversal)."""
    robot, trajectory, lims, model = problem
    at = np.union1d(t, grid)
    where = np.searchsorted(at, t)
    rows = solve_at(robot, trajectory, lims, at, model, vertices).rows
    out = np.empty(t.size)
    for joint, lam_j in set(zip(code.tolist(), lam.tolist(), strict=True)):
        sel = (code == joint) & (lam == lam_j)
        series = sample_series(rows, at.size, lam_j, None if joint < 0 else joint)
        out[sel] = series[where[sel]]
    return out


#: Points per peak's bracket (two dense steps) in the first look between the dense points:
#: the excess missed there is 1/64 of what the dense grid can miss.
_SUBGRID = 17
#: Parabolic steps after it, each to the vertex through the best point and its neighbours:
#: at spacing δ the vertex misses the peak by O(δ²) and its excess by O(δ⁴), so two steps
#: reach round-off for a smooth row.
_PARABOLA_STEPS = 2


_Three = tuple[np.ndarray, np.ndarray, np.ndarray]


def _vertex(x: _Three, f: _Three) -> np.ndarray:
    """Where the parabola through (x0, f0), (x1, f1), (x2, f2) peaks, within [x0, x2] (x1
    where the three are on a line)."""
    d0, d2 = x[1] - x[0], x[2] - x[1]
    num = d0 * d0 * (f[1] - f[2]) - d2 * d2 * (f[1] - f[0])
    den = d0 * (f[1] - f[2]) + d2 * (f[1] - f[0])
    shift = np.divide(num, den, out=np.zeros_like(num), where=den > 0)
    return np.clip(x[1] - 0.5 * shift, x[0], x[2])


_Excess = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]


def _refine(excess_at: _Excess, peaks: _Peaks) -> _Peaks:
    """Each peak's maximum on the continuous trajectory, its excess given by ``excess_at``
    (slot, λ, time): a finer grid in its bracket, then parabolic steps from the best point
    (all peaks at once, one evaluation of the dynamics per step)."""
    m = peaks.slot.size
    if m == 0:
        return peaks
    grid = peaks.lo[:, None] + (peaks.hi - peaks.lo)[:, None] * np.linspace(0, 1, _SUBGRID)
    each = np.repeat(peaks.slot, _SUBGRID), np.repeat(peaks.lam, _SUBGRID)
    values = excess_at(*each, grid.ravel()).reshape(m, _SUBGRID)
    rows = np.arange(m)
    k = np.argmax(values, axis=1)
    best_t, best = grid[rows, k], values[rows, k]
    k = np.clip(k, 1, _SUBGRID - 2)
    x = (grid[rows, k - 1], grid[rows, k], grid[rows, k + 1])
    f = (values[rows, k - 1], values[rows, k], values[rows, k + 1])
    for _ in range(_PARABOLA_STEPS):
        xv = _vertex(x, f)
        fv = excess_at(peaks.slot, peaks.lam, xv)
        better = fv > best
        best_t, best = np.where(better, xv, best_t), np.where(better, fv, best)
        # the three points around the better of the vertex and the middle point
        up, right = fv > f[1], xv >= x[1]
        x = _keep(up, right, x, xv)
        f = _keep(up, right, f, fv)
    keep = best > peaks.value  # never below the dense point itself
    t, value = np.where(keep, best_t, peaks.t), np.where(keep, best, peaks.value)
    return replace(peaks, t=t, value=value)


def _keep(up: np.ndarray, right: np.ndarray, old: _Three, new: np.ndarray) -> _Three:
    """The three points of a parabolic step: the vertex replaces the middle point when it
    is higher (the middle becomes its neighbour on that side), else an outer point."""
    a, b, c = old
    return (
        np.where(up, np.where(right, b, a), np.where(right, a, new)),
        np.where(up, new, b),
        np.where(up, np.where(right, c, b), np.where(right, new, c)),
    )


def _probe_sets(result: ScalingResult, dense: ScalingResult) -> list[_ProbeSet]:
    """The λ of interest of Λ (checked against all rows) and of each Λ(joint) (its rows)."""
    out: list[_ProbeSet] = [(_probes(result.feasible, dense.feasible), None)]
    for i, (sampled, dense_i) in enumerate(zip(result.per_joint, dense.per_joint, strict=True)):
        out.append((_probes(sampled, dense_i), i))
    return out


def _check_dense(
    dense: ScalingResult, dof: int, probe_sets: list[_ProbeSet], peak_rows: str
) -> tuple[float, np.ndarray, _Peaks]:
    """At the λ of interest of every set, over its rows: the largest excess on the dense
    grid, the dense times to add (where some row exceeds its bound most, local maxima over
    time, with their neighbours: the exchange step) and the peaks to refine between the
    dense points (of each row, or of the largest excess per time: ``peak_rows``,
    :func:`_peak_rows`)."""
    rows, times = dense.rows, dense.times
    largest, picked, peaks = 0.0, [np.empty(0, dtype=np.intp)], []
    for lams, joint in probe_sets:
        for lam in lams:
            if rows.vertex is not None:  # robust rows, pruned: per sample
                worst = sample_series(rows, times.size, lam, joint)
            else:
                slots, series = slot_series(rows, times.size, dof, lam, joint)
                worst = series.max(axis=0)
            if peak_rows == "slot":
                peaks.append(_peaks_of(slots, series, lam, times))
            elif peak_rows == "time":
                code = np.array([-1 if joint is None else joint])
                peaks.append(_peaks_of(code, worst[None], lam, times))
            largest = max(largest, float(worst.max()))
            idx = np.flatnonzero((worst > 0) & local_maxima(worst))
            picked.append(np.concatenate([idx - 1, idx, idx + 1]))
    add = times[np.unique(np.clip(np.concatenate(picked), 0, times.size - 1))]
    return largest, add, _joined(peaks)


def _check_peaks(
    problem: _Problem,
    vertices: tuple[Vertex, ...],
    grid: np.ndarray,
    peaks: _Peaks,
    peak_rows: str,
) -> tuple[float, np.ndarray]:
    """Largest excess at the peaks between the dense points, each refined on the continuous
    trajectory, and the times of those that exceed their bound (the exchange step), ``grid``
    the sample grid (:func:`_time_excess`). None for damped joints (``peak_rows`` "", said in
    the module text)."""
    if not peak_rows:
        return 0.0, np.empty(0)
    if peak_rows == "slot":
        excess_at: _Excess = partial(_slot_excess, problem)
    else:
        excess_at = partial(_time_excess, problem, vertices, grid)
    peaks = _refine(excess_at, peaks)
    return max(0.0, float(peaks.value.max(initial=-np.inf))), peaks.t[peaks.value > 0]


def _active_times(result: ScalingResult) -> np.ndarray:
    """Midpoints towards both neighbours of the samples that set the ends (of Λ and of every
    Λ(joint))."""
    t = result.times
    out = []
    for k in _end_samples(result):
        if k > 0:
            out.append(0.5 * (t[k - 1] + t[k]))
        if k < t.size - 1:
            out.append(0.5 * (t[k] + t[k + 1]))
    return np.array(out)


def scale_certified(
    robot: ElasticRobot,
    trajectory: Trajectory,
    limits: object,
    *,
    model: str = "elastic",
    rtol: float = 1e-6,
    initial_samples: int = 51,
    max_samples: int = 200_000,
    progress: bool | Callable[[str], None] = False,
    uncertainty: Uncertainty | None = None,
) -> ScalingResult:
    """Feasible uniform scalings that hold on the whole continuous trajectory.

    Parameters
    ----------
    robot, trajectory, limits, model
        As in :func:`dynscale.scale`.
    rtol : float
        Relative tolerance on the ends of Λ and on the limits at the dense check. At the
        ends of every set shown (and a λ inside each of its holes opened between samples)
        each limit holds within ``rtol`` (its ratio, :func:`~dynscale.limits.limit_ratio`,
        is at most 1 + rtol) on the dense grid and at every peak between its points that
        the dense grid shows, located on the continuous trajectory.
    initial_samples : int
        Equally spaced samples to start from (at least 2).
    max_samples : int
        Give up (``certified`` False) beyond this many samples, or beyond the grid whose
        16x denser check would not fit in this machine's memory.
    progress : bool or callable
        True prints one line per pass on stderr; a callable receives each line.
    uncertainty : Uncertainty, optional
        A box of parameters: the robust sets, certified like one model's (every vertex
        model's rows are on the grids), with the nominal result, certified alike, in
        ``nominal`` (see :func:`dynscale.scale`).

    Returns
    -------
    ScalingResult
        With ``certificate`` telling whether it is certified, to what tolerance, and the
        refinement history.

    Examples
    --------
    >>> import numpy as np
    >>> from dynscale import RestToRest, planar_2r
    >>> traj = RestToRest(np.radians([-90, 0]), np.radians([30, 60]), 1.0)
    >>> result = scale_certified(planar_2r(), traj, [90.0, 30.0])
    >>> result.certified, round(result.lambda_max, 5)
    (True, 2.53588)
    """
    model, lims = check_problem(robot, trajectory, limits, model)
    if has_damping(robot):
        check_damping(lims, uncertainty)
    box = None if uncertainty is None else check_uncertainty(uncertainty, robot)
    if not (is_real(rtol) and 0 < rtol < 1):
        raise InputError(f"rtol: expected a number in (0, 1), got {rtol!r}")
    max_samples = _check_grid_sizes(initial_samples, max_samples, robot.dof)
    say = reporter(progress)
    if box is not None:
        robust = _certify(
            robot,
            trajectory,
            lims,
            model,
            rtol,
            initial_samples,
            max_samples,
            say,
            vertex_models(box, robot, model),
        )
        nominal = _certify(robot, trajectory, lims, model, rtol, initial_samples, max_samples, say)
        return with_nominal(robust, nominal, box)
    return _certify(robot, trajectory, lims, model, rtol, initial_samples, max_samples, say)


def _check_grid_sizes(initial_samples: object, max_samples: object, dof: int) -> int:
    """``max_samples`` checked and capped at the largest grid whose dense check fits in this
    machine's memory, after refusing an ``initial_samples`` whose first one would not."""
    if not (is_int(initial_samples) and initial_samples >= 2):
        raise InputError(f"initial_samples: expected an int >= 2, got {initial_samples!r}")
    each = DENSITY * BYTES_PER_SAMPLE_JOINT * max(dof, 1)
    what = f"samples for {dof} joints (each pass also checks a grid {DENSITY}x denser)"
    fits_in_memory("initial_samples", int(initial_samples), each, what)
    if not (is_int(max_samples) and max_samples >= initial_samples):
        raise InputError(
            f"max_samples: expected an int >= initial_samples ({initial_samples}), "
            f"got {max_samples!r}"
        )
    most = int((machine_memory() or ASSUMED_MEMORY) // each)
    return min(int(max_samples), most)


def _certify(
    robot: ElasticRobot,
    trajectory: Trajectory,
    lims: tuple[Limit, ...],
    model: Model,
    rtol: float,
    initial_samples: int,
    max_samples: int,
    say: Reporter,
    vertices: tuple[Vertex, ...] = (),
) -> ScalingResult:
    """The refinement of :func:`scale_certified` on checked inputs (of the vertex models)."""
    problem: _Problem = (robot, trajectory, lims, model)
    peak_rows = _peak_rows(robot, model, bool(vertices))
    times = np.linspace(0.0, trajectory.duration, int(initial_samples))
    # a trajectory of samples names them (GivenSamples): in the grid, the limits hold at each
    # one exactly; beyond SAMPLE_TIMES (a 16x denser check grid of each pass would cost 10x
    # the time at 20,000) they hold within rtol, as everywhere
    given = getattr(trajectory, "sample_times", times)
    if given.size <= SAMPLE_TIMES:
        times = np.union1d(times, given)
    history: list[tuple[int, tuple[float, ...]]] = []
    previous = None
    largest, dense_times, why = 0.0, times, "refinement stopped before the ends settled"
    for iteration in range(1, _MAX_PASSES + 1):
        result = solve_at(robot, trajectory, lims, times, model, vertices)
        history.append((times.size, tuple(result.feasible.finite_ends.tolist())))
        if result.rows.damped is not None and not result.rows.damped.enclosed:
            why = _NOT_ENCLOSED
            break
        # refining around the samples that set the ends halves the local spacing each pass:
        # an end that moves by less than rtol in one pass has settled
        # every set shown is certified: Λ and each Λ(joint)
        no_ends = all(s.finite_ends.size == 0 for s in _all_sets(result))
        settled = no_ends or (previous is not None and _same_all(result, previous, rtol))
        dense_times = densify(times, DENSITY)
        dense = solve_at(robot, trajectory, lims, dense_times, model, vertices)
        if dense.rows.damped is not None and not dense.rows.damped.enclosed:
            why = _NOT_ENCLOSED
            break
        probe_sets = _probe_sets(result, dense)
        largest, worst, peaks = _check_dense(dense, robot.dof, probe_sets, peak_rows)
        say(
            f"pass {iteration}: {times.size} samples, Λ = {result.feasible}, "
            f"dense Λ = {dense.feasible}, dense excess {largest:.2e}"
        )
        # Sampling only enlarges sets: empty ones are certified as they are; the others must
        # settle, agree with the dense grid and hold on it and between its points.
        if all(s.is_empty for s in _all_sets(result)):
            return _certified(result, rtol, largest, dense_times.size, iteration, history)
        # damped rows: only once their λ enclosure finished (dynscale.damping)
        enclosed = result.rows.damped is None or result.rows.damped.enclosed
        if settled and enclosed and _same_all(result, dense, rtol) and largest <= rtol:
            # a hole no grid shows: at the λ where rows peak in λ inside the sets
            holes = _hole_probes(result, dense, rtol)
            inner, more, hole_peaks = _check_dense(dense, robot.dof, holes, peak_rows)
            largest, worst = max(largest, inner), np.concatenate([worst, more])
            peaks = _joined([peaks, hole_peaks])
            # only now: the peaks are refined once or twice per run, not every pass
            between, peak_times = _check_peaks(problem, vertices, times, peaks, peak_rows)
            say(f"pass {iteration}: excess between the dense points {between:.2e}")
            largest = max(largest, between)
            if largest <= rtol:
                return _certified(result, rtol, largest, dense_times.size, iteration, history)
            worst = np.concatenate([worst, peak_times])
        extra = np.concatenate([worst, _active_times(result)])
        new_times = np.union1d(times, extra)
        if new_times.size > max_samples:
            why = (
                f"refinement stopped before the ends settled: the next grid, {new_times.size} "
                f"samples, is beyond max_samples or what fits in memory ({max_samples})"
            )
            break
        if new_times.size == times.size:
            break
        previous, times = result, new_times
    cert = Certificate(
        False,
        rtol,
        largest,
        times.size,
        dense_times.size,
        iteration,
        tuple(history),
        why,
    )
    return replace(result, certificate=cert)


_NOT_ENCLOSED = (
    "refinement stopped: the damped sets could not be enclosed in λ on the grid (the cell "
    "budget spent, or cells whose enclosures stop narrowing: see dynscale.damping)"
)


def _peak_rows(robot: ElasticRobot, model: str, robust: bool) -> str:
    """What the peaks between the dense points are refined on: "slot", each row of the one
    model's polynomials (:func:`_slot_excess`); "time", the largest excess over a set's rows
    at each time, for rows that are not those (:func:`_time_excess`: Coulomb friction's
    variants, every vertex model's rows); "" for damped joints, not refined (their rows are
    not polynomials in λ; the damper combines with neither of the others)."""
    if has_damping(robot) and model == "elastic":
        return ""
    return "time" if robust or has_coulomb(robot) else "slot"


def _certified(result, rtol, excess, dense_size, iteration, history) -> ScalingResult:
    message = (
        f"certified: ends settled to {rtol:g} and a {DENSITY}x denser check, its peaks "
        f"refined between its points, found a largest excess of {excess:.2e}"
    )
    if result.rows.damped is not None:  # the damped rows' peaks: on the dense grid only
        message = (
            f"certified: ends settled to {rtol:g}, the damped model's Λ enclosed in λ, and a "
            f"{DENSITY}x denser check found a largest excess of {excess:.2e} (peaks between "
            "its points not refined for damped joints)"
        )
    if result.feasible.is_empty:
        message = "certified: Λ is empty already at the samples" + (
            "" if all(s.is_empty for s in result.per_joint) else f"; {message[11:]}"
        )
    cert = Certificate(
        True, rtol, excess, result.times.size, dense_size, iteration, tuple(history), message
    )
    return replace(result, certificate=cert)
