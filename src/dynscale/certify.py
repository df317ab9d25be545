"""Feasible sets certified on the whole continuous trajectory, not only at samples.

Imposing the limits at finitely many samples can only enlarge a feasible set. Each pass
solves on the current grid and on a grid 16× denser; it adds the dense points where a limit
is exceeded most at a λ of interest (an exchange step) — the ends of each set, and one λ
inside every hole that the denser grid opens in it — plus the midpoints next to the samples
that set the ends. The sets are Λ and every per-joint Λ(joint) (checked against that joint's
limits): a certified result vouches for every set it shows. They are certified when their
ends moved by less than ``rtol`` (relative, so independent of the unit of λ) in the last
pass, the two grids give the same intervals with every end within ``rtol``, and no limit
exceeds its bound by more than ``rtol`` at those λ on the dense grid.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from ._problem import check_problem
from ._progress import Reporter, reporter
from ._rows import Rows, densify, excess, max_excess
from .errors import InputError
from .feasible import intersect_rows
from .intervals import IntervalSet
from .limits import Limit
from .model import ElasticRobot
from .polynomials import Model
from .scaling import Certificate, ScalingResult, solve_at, with_nominal
from .trajectory import Trajectory
from .uncertainty import Uncertainty, Vertex, check_uncertainty, vertex_models

__all__ = ["scale_certified"]

DENSITY = 16  # the dense check grid subdivides every step of the final grid this many times
#: Most sample times of a trajectory of samples put into the first grid.
SAMPLE_TIMES = 5000
_MAX_PASSES = 60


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


def _worst_times(
    rows: Rows, times: np.ndarray, lams: np.ndarray, mask: np.ndarray | None = None
) -> np.ndarray:
    """Times of the dense grid where some row (of ``mask``) exceeds its bound at one of the λ
    most (local maxima over time), with their neighbours: the exchange step."""
    picked = []
    sample = rows.sample if mask is None else rows.sample[mask]
    for lam in lams:
        per_sample = np.full(times.size, -np.inf)
        np.maximum.at(per_sample, sample, excess(rows, lam, mask))
        padded = np.concatenate([[-np.inf], per_sample, [-np.inf]])
        peak = (per_sample > 0) & (per_sample >= padded[:-2]) & (per_sample >= padded[2:])
        idx = np.flatnonzero(peak)
        picked.append(np.concatenate([idx - 1, idx, idx + 1]))
    if not picked:
        return np.empty(0)
    return times[np.unique(np.clip(np.concatenate(picked), 0, times.size - 1))]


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


def _check_dense(result: ScalingResult, dense: ScalingResult) -> tuple[float, np.ndarray]:
    """Largest excess on the dense grid at the λ of interest of every set, and the dense
    times to add (the exchange step), over Λ (all rows) and each Λ(joint) (its rows)."""
    rows, times = dense.rows, dense.times
    probes = _probes(result.feasible, dense.feasible)
    largest = max_excess(rows, probes)
    extra = [_worst_times(rows, times, probes)]
    for i, (sampled, dense_i) in enumerate(zip(result.per_joint, dense.per_joint, strict=True)):
        mask = rows.joint == i
        probes_i = _probes(sampled, dense_i)
        largest = max(largest, max_excess(rows, probes_i, mask))
        extra.append(_worst_times(rows, times, probes_i, mask))
    return largest, np.concatenate(extra)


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
        Relative tolerance on the ends of Λ and on the limits at the dense check.
    initial_samples : int
        Equally spaced samples to start from (at least 2).
    max_samples : int
        Give up (``certified`` False) beyond this many samples.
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
    box = None if uncertainty is None else check_uncertainty(uncertainty, robot)
    if not (isinstance(rtol, float | int | np.floating) and 0 < rtol < 1):
        raise InputError(f"rtol: expected a number in (0, 1), got {rtol!r}")
    if not (isinstance(initial_samples, int | np.integer) and initial_samples >= 2):
        raise InputError(f"initial_samples: expected an int >= 2, got {initial_samples!r}")
    if not (isinstance(max_samples, int | np.integer) and max_samples >= initial_samples):
        raise InputError(
            f"max_samples: expected an int >= initial_samples ({initial_samples}), "
            f"got {max_samples!r}"
        )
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
    times = np.linspace(0.0, trajectory.duration, int(initial_samples))
    # a trajectory of samples names them (GivenSamples): in the grid, the limits hold at each
    # one exactly; beyond SAMPLE_TIMES (a 16x denser check grid of each pass would cost 10x
    # the time at 20,000) they hold within rtol, as everywhere
    given = getattr(trajectory, "sample_times", times)
    if given.size <= SAMPLE_TIMES:
        times = np.union1d(times, given)
    history: list[tuple[int, tuple[float, ...]]] = []
    previous = None
    for iteration in range(1, _MAX_PASSES + 1):
        result = solve_at(robot, trajectory, lims, times, model, vertices)
        history.append((times.size, tuple(result.feasible.finite_ends.tolist())))
        # refining around the samples that set the ends halves the local spacing each pass:
        # an end that moves by less than rtol in one pass has settled
        # every set shown is certified: Λ and each Λ(joint)
        no_ends = all(s.finite_ends.size == 0 for s in _all_sets(result))
        settled = no_ends or (previous is not None and _same_all(result, previous, rtol))
        dense_times = densify(times, DENSITY)
        dense = solve_at(robot, trajectory, lims, dense_times, model, vertices)
        largest, worst = _check_dense(result, dense)
        say(
            f"pass {iteration}: {times.size} samples, Λ = {result.feasible}, "
            f"dense Λ = {dense.feasible}, dense excess {largest:.2e}"
        )
        # Sampling only enlarges sets: empty ones are certified as they are; the others must
        # settle, agree with the dense grid and hold on it.
        if all(s.is_empty for s in _all_sets(result)) or (
            settled and _same_all(result, dense, rtol) and largest <= rtol
        ):
            return _certified(result, rtol, largest, dense_times.size, iteration, history)
        extra = np.concatenate([worst, _active_times(result)])
        new_times = np.union1d(times, extra)
        if new_times.size == times.size or new_times.size > max_samples:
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
        "refinement stopped before the ends settled",
    )
    return replace(result, certificate=cert)


def _certified(result, rtol, excess, dense_size, iteration, history) -> ScalingResult:
    message = (
        f"certified: ends settled to {rtol:g} and a {DENSITY}x denser check found a largest "
        f"excess of {excess:.2e}"
    )
    if result.feasible.is_empty:
        message = "certified: Λ is empty already at the samples" + (
            "" if all(s.is_empty for s in result.per_joint) else f"; {message[11:]}"
        )
    cert = Certificate(
        True, rtol, excess, result.times.size, dense_size, iteration, tuple(history), message
    )
    return replace(result, certificate=cert)
