"""What the stages of the pipeline share: one home, imported under these names.

Problem checking (:func:`check_problem`, :func:`check_inputs`, :func:`as_limits`,
:func:`sample_times`), sampling (:func:`sample_derivatives`), the rows of a problem
(:class:`Rows`, :func:`stack_rows`), the compact solve and the intersection of bounds
(:func:`solve_compact`, :func:`intersect_bounds`, from :mod:`dynscale.feasible`), solving at
given times (:func:`solve_at`), and the dense check of certification (:func:`densify`,
:func:`excess`, :func:`max_excess`). Private to the package: these names have no leading
underscore so that modules can share them, not because users should.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields, replace
from typing import TYPE_CHECKING, cast

import numpy as np

from ._checks import as_float_array, choice, fits_in_memory
from .errors import InputError, InputTypeError
from .feasible import RowSets, intersect_bounds, intersect_rows, solve_compact
from .jets import DynamicsJets, dynamics_jets
from .limits import Limit, LimitRows, MotorTorque, limit_ratio
from .model import ElasticRobot
from .polynomials import (
    MODELS,
    LambdaPolynomials,
    Model,
    empty_polynomials,
    fill_polynomials,
    polyval,
)
from .trajectory import Trajectory, check_times

if TYPE_CHECKING:
    from .scaling import LimitingEnd, ScalingResult

__all__ = [
    "Rows",
    "as_limits",
    "check_inputs",
    "check_problem",
    "densify",
    "excess",
    "intersect_bounds",
    "max_excess",
    "sample_derivatives",
    "sample_times",
    "sampled_polynomials",
    "solve_at",
    "solve_compact",
    "stack_rows",
]


@dataclass(frozen=True, eq=False)
class Rows:
    """All inequality rows of a problem, flattened, with their labels and row sets.

    Attributes
    ----------
    coeffs : ndarray, shape (R, 5)
        λ-coefficients of each row, ascending powers.
    lower, upper : ndarray, shape (R,)
        Bounds of each row.
    kind : ndarray of int32, shape (R,)
        Index into ``kinds`` (a read-only view of 0 when there is one kind).
    sample, joint : ndarray of int32, shape (R,)
        Sample and joint (0-based) of each row.
    kinds : tuple of str
        Limit kinds, e.g. ("torque",).
    sets : RowSets
        The row sets (compact: as many columns as the most intervals of a row).
    """

    coeffs: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    kind: np.ndarray
    sample: np.ndarray
    joint: np.ndarray
    kinds: tuple[str, ...]
    sets: RowSets


def stack_rows(blocks: list[LimitRows], lam_unit: float = 1.0) -> Rows:
    """The rows of all limit blocks, solved; round-off judged with λ in units of ``lam_unit``
    (the duration, so that sets scale with the time unit)."""
    return _solved(_stacked(blocks), lam_unit)


_Stacked = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, tuple]


def _stacked(blocks: list[LimitRows]) -> _Stacked:
    """The rows of all limit blocks, flattened: coeffs, lower, upper, kind, sample, joint and
    the kinds (the fields of :class:`Rows` but the sets)."""
    kinds = tuple(dict.fromkeys(b.kind for b in blocks))
    # Filled in place rather than concatenated from per-block copies: at 100,000 samples
    # each (R,) array is 5.6 MB and the coefficients 28 MB, so copies would add up.
    sizes = [b.coeffs.shape[0] * b.coeffs.shape[1] for b in blocks]
    n_rows = sum(sizes)
    single = len(blocks) == 1 and blocks[0].coeffs.shape[-1] == 5
    # one quartic block (motor torque alone, the common case) is used as it is, not copied
    c = blocks[0].coeffs.reshape(n_rows, 5) if single else np.zeros((n_rows, 5))
    lo, hi = np.empty(n_rows), np.empty(n_rows)
    sample, joint = np.empty(n_rows, dtype=np.int32), np.empty(n_rows, dtype=np.int32)
    # one kind (the common case): every row's index is 0, a read-only view of one value
    one = len(kinds) == 1
    kind = np.broadcast_to(np.int32(0), (n_rows,)) if one else np.empty(n_rows, dtype=np.int32)
    start = 0
    for b, size in zip(blocks, sizes, strict=True):
        s, n, d = b.coeffs.shape
        part = slice(start, start + size)
        if not single:
            c[part, :d] = b.coeffs.reshape(size, d)
        np.copyto(lo[part].reshape(s, n), b.lower)  # no flat copy of a broadcast bound
        np.copyto(hi[part].reshape(s, n), b.upper)
        if not one:
            kind[part] = kinds.index(b.kind)
        sample[part].reshape(s, n)[...] = np.arange(s)[:, None]
        joint[part].reshape(s, n)[...] = np.arange(n)
        start += size
    return c, lo, hi, kind, sample, joint, kinds


def _solved(stacked: _Stacked, lam_unit: float) -> Rows:
    """The stacked rows with their sets: compact (as many columns as the most intervals of a
    row), round-off judged with λ in units of the duration (sets proportional to it)."""
    c, lo, hi = stacked[:3]
    return Rows(*stacked, solve_compact(c, lo, hi, lam_unit=lam_unit))


def as_limits(limits: object) -> tuple[Limit, ...]:
    """Limits as a tuple; an array is read as symmetric motor-torque limits."""
    if isinstance(limits, Limit):
        return (limits,)
    if isinstance(limits, Sequence) and limits and all(isinstance(x, Limit) for x in limits):
        return tuple(limits)
    if isinstance(limits, Sequence) and not limits:
        raise InputError("limits: expected at least one limit, got none")
    return (MotorTorque(as_float_array("limits", limits)),)


#: Estimated memory of scaling per sample and joint, bytes (measured: Panda, 100k samples).
BYTES_PER_SAMPLE_JOINT = 1000


def check_sample_count(samples: int, dof: int) -> None:
    """Refuse a count of samples whose scaling would not fit in this machine's memory."""
    each = BYTES_PER_SAMPLE_JOINT * max(dof, 1)
    fits_in_memory("samples", samples, each, f"samples for {dof} joints")


def sample_times(samples: object, duration: float, dof: int) -> np.ndarray:
    """Sample times from a count (equally spaced on [0, T]) or given times (checked).

    A count is checked against the memory its scaling of ``dof`` joints would take.
    """
    if isinstance(samples, (int, np.integer)) and not isinstance(samples, bool):
        if samples < 2:
            raise InputError(f"samples: expected at least 2 samples, got {samples}")
        check_sample_count(int(samples), dof)
        return np.linspace(0.0, duration, int(samples))
    times = as_float_array("samples", samples)
    if times.ndim != 1 or times.size < 2:
        shown = times.tolist() if times.size <= 8 else f"an array of shape {times.shape}"
        raise InputError(f"samples: expected an int >= 2 or at least 2 times, got {shown}")
    if not np.isfinite(times).all():
        raise InputError(f"samples: expected finite times, got {times[~np.isfinite(times)][:4]}")
    check_times(times, duration, name="samples")
    if np.any(np.diff(times) <= 0):
        k = int(np.argmax(np.diff(times) <= 0))
        raise InputError(
            f"samples: expected strictly increasing times, got {times[k]:g} then {times[k + 1]:g}"
        )
    return times


def check_inputs(robot: object, trajectory: object) -> None:
    """Refuse a robot or trajectory of the wrong type or joint count."""
    if not isinstance(robot, ElasticRobot):
        raise InputTypeError(f"robot: expected an ElasticRobot, got {type(robot).__name__}")
    if not isinstance(trajectory, Trajectory):
        raise InputTypeError(
            f"trajectory: expected a Trajectory (with duration and derivatives), "
            f"got {type(trajectory).__name__}"
        )
    if trajectory.dof != robot.dof:
        raise InputError(
            f"trajectory: expected {robot.dof} joints like the robot, got {trajectory.dof}"
        )


def sample_derivatives(trajectory: Trajectory, times: np.ndarray) -> np.ndarray:
    """q and its derivatives (5, S, n) at the times, refusing NaN or infinite values."""
    derivs = np.asarray(trajectory.derivatives(times), dtype=float)
    bad = ~np.isfinite(derivs)
    if bad.any():
        order, sample, joint = np.argwhere(bad)[0]
        raise InputError(
            f"trajectory: expected finite values, got {derivs[order, sample, joint]} in "
            f"derivative {order} of joint {joint + 1} at t = {times[sample]:g} s"
        )
    return derivs


def check_finite(poly: LambdaPolynomials, duration: float, rows: slice = slice(None)) -> None:
    """Refuse a motion whose λ-coefficients (of the samples ``rows``) overflow (a motion far
    too short or too fast)."""
    for f in fields(poly):
        value = getattr(poly, f.name)
        if (
            isinstance(value, np.ndarray)
            and value.dtype.kind == "f"
            and not np.isfinite(value[rows]).all()
        ):
            raise InputError(
                f"trajectory: expected a motion whose dynamics are finite numbers, got "
                f"{f.name} overflowing (duration {duration:g} s: too short or too fast)"
            )


_PIECE = 8192  # samples whose derivatives and jets are computed at once


def sampled_polynomials(
    robot: ElasticRobot, trajectory: Trajectory, times: np.ndarray, model: Model
) -> LambdaPolynomials:
    """The λ-polynomials at the times, computed piece by piece.

    Derivatives and jets are per-sample quantities: computed for ``_PIECE`` samples at a
    time they are the same, and only the coefficients are ever held whole (at 100,000
    Panda samples this saves the 28 MB of derivatives and 34 MB of jets). Each piece's
    coefficients are checked to be finite (:func:`check_finite`) unless their inputs bound
    them far from overflow (:func:`_surely_finite`).
    """
    poly = empty_polynomials(times.size, robot.dof, model)
    factor = _factor_bound(robot)
    for start in range(0, times.size, _PIECE):
        derivs = sample_derivatives(trajectory, times[start : start + _PIECE])
        jets = dynamics_jets(robot, derivs)
        fill_polynomials(poly, start, robot, derivs, jets)
        if not _surely_finite(factor, derivs, jets):
            check_finite(poly, trajectory.duration, slice(start, start + _PIECE))
    return poly


def _factor_bound(robot: ElasticRobot) -> float:
    """F >= 1 bounding every parameter that multiplies a jet or derivative in the
    λ-coefficients (J, K⁻¹, Fq, Fθ; see :mod:`dynscale.polynomials`)."""
    params = (robot.rotor_inertia, 1.0 / robot.stiffness, robot.link_friction)
    values = [np.abs(np.asarray(x, dtype=float)) for x in (*params, robot.motor_friction)]
    return max([1.0, *(float(v.max(initial=0.0)) for v in values)])


def _surely_finite(factor: float, derivs: np.ndarray, jets: DynamicsJets) -> bool:
    """Whether the coefficients of these samples cannot have overflowed: each is a sum of
    at most 4 terms, each a product of at most 3 parameters (each at most ``factor``) and
    one derivative or jet (at most M), so at most 4 F³ M; False when that bound is not far
    below the largest float (or some input is not finite), and the coefficients are then
    checked one by one."""
    m = max(float(np.abs(x).max(initial=0.0)) for x in (derivs, jets.inertial, jets.gravity))
    return 4.0 * factor * factor * factor * m < 1e300  # False for inf or NaN (no ** error)


def check_problem(
    robot: object, trajectory: object, limits: object, model: object
) -> tuple[Model, tuple[Limit, ...]]:
    """Check a scaling problem at the public boundary; returns the model and the limits."""
    check_inputs(robot, trajectory)
    robot = cast(ElasticRobot, robot)  # checked just above
    checked = cast(Model, choice("model", model, MODELS))
    lims = as_limits(limits)
    plain = not isinstance(limits, Limit) and not (
        isinstance(limits, Sequence) and all(isinstance(x, Limit) for x in limits)
    )
    for lim in lims:
        try:
            lim.check(robot.dof)
        except ValueError as e:
            if not plain:
                raise
            # An array given for ``limits`` is read as |u| ≤ U: name the argument the user gave.
            given = np.asarray(limits)
            hint = ""
            if given.shape == (1,):
                hint = f" (one value in an array; give the number {given[0]} itself for all joints)"
            raise InputError(
                f"limits: expected 1 or {robot.dof} positive motor torque limits U (N·m), got "
                f"{given.tolist()}{hint}"
            ) from e
    return checked, lims


def solve_at(
    robot: ElasticRobot,
    trajectory: Trajectory,
    lims: tuple[Limit, ...],
    times: np.ndarray,
    model: Model,
) -> ScalingResult:
    """The feasible sets with every limit imposed at the given times (inputs checked)."""
    poly = sampled_polynomials(robot, trajectory, times, model)  # checked finite
    s = times / trajectory.duration
    # The limits' blocks (their bound arrays) are gone before the rows are solved.
    rows = _solved(_stacked([r for lim in lims for r in lim.rows(poly, s)]), trajectory.duration)
    res = _result(model, trajectory.duration, times, poly, lims, rows, robot.joint_names)
    return replace(res, robot=robot, trajectory=trajectory)


def _result(
    model: Model,
    duration: float,
    times: np.ndarray,
    poly: LambdaPolynomials,
    lims: tuple[Limit, ...],
    rows: Rows,
    names: tuple[str, ...],
) -> ScalingResult:
    from .scaling import ScalingResult  # the result type lives with scale(), which imports this

    dof = poly.torque.shape[1]
    per_joint = intersect_rows(rows.sets, rows.joint, dof)
    # Λ = ∩ Λ(i), with each end's row taken from the joints' bounds: no second sweep.
    overall = intersect_bounds(per_joint)
    ends = _ends(overall, rows, times, names)
    success = not overall.set.is_empty
    message = "Λ is non-empty" if success else _why_empty(rows, times, per_joint)
    return ScalingResult(
        model,
        duration,
        times,
        overall.set,
        tuple(b.set for b in per_joint),
        ends,
        poly,
        lims,
        success,
        message,
        rows,
    )


def _ends(bound, rows: Rows, times: np.ndarray, names: tuple[str, ...]) -> tuple[LimitingEnd, ...]:
    from .scaling import LimitingEnd

    out = []
    for k, (lo, hi) in enumerate(bound.set):
        for end, lam, row, side in (
            ("lower", lo, bound.lo_row[k], bound.lo_side[k]),
            ("upper", hi, bound.hi_row[k], bound.hi_side[k]),
        ):
            if row < 0 or not np.isfinite(lam) or lam == 0:
                continue
            out.append(
                LimitingEnd(
                    float(lam),
                    end,
                    rows.kinds[rows.kind[row]],
                    int(rows.joint[row]),
                    int(rows.sample[row]),
                    float(times[rows.sample[row]]),
                    "upper" if side == 1 else "lower",
                    names[int(rows.joint[row])],
                )
            )
    return tuple(out)


def _why_empty(rows: Rows, times: np.ndarray, per_joint) -> str:
    empty_row = ~rows.sets.valid.any(axis=1)
    if empty_row.any():
        r = int(np.argmax(empty_row))
        kind, joint, t = rows.kinds[rows.kind[r]], rows.joint[r] + 1, times[rows.sample[r]]
        const, lo, hi = rows.coeffs[r, 0], rows.lower[r], rows.upper[r]
        detail = ""
        if not lo <= const <= hi:
            detail = (
                f": its λ-independent part (gravity alone for torque) is {const:.6g}, outside "
                f"[{lo:.6g}, {hi:.6g}], and no λ > 0 brings it within"
            )
        return f"no scaling meets the {kind} limit of joint {joint} at t = {t:.4g} s{detail}"
    empty_joint = [i + 1 for i, b in enumerate(per_joint) if b.set.is_empty]
    if empty_joint:
        return f"no single scaling meets the limits of joint {empty_joint[0]} at every sample"
    return "the joints' feasible sets do not overlap: " + "; ".join(
        f"joint {i + 1}: {b.set}" for i, b in enumerate(per_joint)
    )


# -- the dense check of certification ---------------------------------------------------


def densify(times: np.ndarray, factor: int) -> np.ndarray:
    """Every step of a sorted grid split into ``factor`` equal steps."""
    frac = np.arange(factor) / factor
    inner = (times[:-1, None] + np.diff(times)[:, None] * frac).ravel()
    return np.append(inner, times[-1])


def excess(rows: Rows, lam: float, mask: np.ndarray | None = None) -> np.ndarray:
    """Relative excess of every row (of ``mask``) over its bound at λ, shape (R,); ≤ 0 where
    met (the measure of :func:`dynscale.limits.limit_ratio`)."""
    if mask is None:
        return limit_ratio(polyval(rows.coeffs, lam), rows.lower, rows.upper) - 1.0
    c, lo, hi = rows.coeffs[mask], rows.lower[mask], rows.upper[mask]
    return limit_ratio(polyval(c, lam), lo, hi) - 1.0


def max_excess(rows: Rows, lams: np.ndarray, mask: np.ndarray | None = None) -> float:
    """Largest :func:`excess` over the rows (of ``mask``) and the λ; 0 when all are met."""
    return max([0.0, *(float(excess(rows, lam, mask).max(initial=-np.inf)) for lam in lams)])
