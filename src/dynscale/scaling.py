"""Uniform time scaling: the complete set Λ of feasible scaling factors.

The pipeline: trajectory samples → dynamics jets → λ-polynomials → one inequality row per
(limit, sample, joint) → exact row sets → intersections per joint and overall.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ._checks import as_float_array, choice
from .errors import InputError, InputTypeError
from .feasible import RowSets, _intersect_bounds, _solve_compact, intersect_rows
from .intervals import IntervalSet, format_inward
from .jets import dynamics_jets
from .limits import Limit, LimitRows, MotorTorque
from .model import ElasticRobot
from .polynomials import MODELS, LambdaPolynomials, lambda_polynomials, polyval
from .trajectory import Trajectory, check_times

__all__ = ["Certificate", "LimitingEnd", "ScalingResult", "scale"]


@dataclass(frozen=True)
class LimitingEnd:
    """What sets one end of an interval of Λ.

    Attributes
    ----------
    lam : float
        The end, λ.
    end : {"lower", "upper"}
        Which end of its interval.
    kind : str
        Limit kind, e.g. "torque".
    joint : int
        Joint index, 0-based.
    sample : int
        Sample index.
    time : float
        Original time of the sample, s (the scaled motion reaches it at time / λ).
    bound : {"lower", "upper"}
        Which bound of the limit is reached.
    """

    lam: float
    end: str
    kind: str
    joint: int
    sample: int
    time: float
    bound: str

    def describe(self) -> str:
        return f"{self.kind} {self.bound} bound of joint {self.joint + 1} at t = {self.time:.4g} s"


@dataclass(frozen=True)
class Certificate:
    """How far a feasible set is known to hold between samples.

    Attributes
    ----------
    certified : bool
        True when Λ and every per-joint set were refined until their ends moved by less than
        ``rtol`` (relative) and a check on a grid ``density`` times denser found no violation
        above ``rtol``.
    rtol : float
        The relative tolerance of the certificate (0 for plain sampling).
    max_violation : float
        Largest relative excess of any limit over its bound found by the dense check at the
        ends of Λ (0 when nothing was checked or nothing exceeded).
    samples : int
        Samples of the final grid.
    check_samples : int
        Samples of the dense check grid (0 for plain sampling).
    iterations : int
        Refinement passes.
    history : tuple of (int, tuple of float)
        Per pass: the number of samples and the finite ends of Λ.
    message : str
    """

    certified: bool = False
    rtol: float = 0.0
    max_violation: float = 0.0
    samples: int = 0
    check_samples: int = 0
    iterations: int = 0
    history: tuple = ()
    message: str = "limits imposed at the samples only"


@dataclass(frozen=True, eq=False)
class _Rows:
    """All inequality rows of a problem, flattened, with their labels."""

    coeffs: np.ndarray  # (R, 5)
    lower: np.ndarray  # (R,)
    upper: np.ndarray  # (R,)
    kind: np.ndarray  # (R,) index into kinds
    sample: np.ndarray  # (R,)
    joint: np.ndarray  # (R,)
    kinds: tuple[str, ...]
    sets: RowSets


def _stack_rows(blocks: list[LimitRows], lam_unit: float = 1.0) -> _Rows:
    kinds = tuple(dict.fromkeys(b.kind for b in blocks))
    # Filled in place rather than concatenated from per-block copies: at 100,000 samples
    # each (R,) array is 5.6 MB and the coefficients 28 MB, so copies would add up.
    sizes = [b.coeffs.shape[0] * b.coeffs.shape[1] for b in blocks]
    n_rows = sum(sizes)
    single = len(blocks) == 1 and blocks[0].coeffs.shape[-1] == 5
    # one quartic block (motor torque alone, the common case) is used as it is, not copied
    c = blocks[0].coeffs.reshape(n_rows, 5) if single else np.zeros((n_rows, 5))
    lo, hi = np.empty(n_rows), np.empty(n_rows)
    kind, sample, joint = (np.empty(n_rows, dtype=np.int32) for _ in range(3))
    start = 0
    for b, size in zip(blocks, sizes, strict=True):
        s, n, d = b.coeffs.shape
        part = slice(start, start + size)
        if not single:
            c[part, :d] = b.coeffs.reshape(size, d)
        lo[part], hi[part] = b.lower.reshape(-1), b.upper.reshape(-1)
        kind[part] = kinds.index(b.kind)
        sample[part].reshape(s, n)[...] = np.arange(s)[:, None]
        joint[part].reshape(s, n)[...] = np.arange(n)
        start += size
    # Compact row sets: the same sets in as many columns as the most intervals of a row,
    # with round-off judged with λ in units of the duration (sets proportional to it).
    sets = _solve_compact(c, lo, hi, lam_unit=lam_unit)
    return _Rows(c, lo, hi, kind, sample, joint, kinds, sets)


@dataclass(frozen=True, eq=False)
class ScalingResult:
    """The feasible uniform scalings of one trajectory under one model.

    Scaling by λ runs the same path in time T/λ (λ > 1 is faster).

    Attributes
    ----------
    model : {"elastic", "rigid"}
    duration : float
        T of the original trajectory, s.
    times : ndarray, shape (S,)
        Sample times of the original trajectory, s.
    feasible : IntervalSet
        Λ, every λ > 0 meeting every limit at every sample (possibly empty).
    per_joint : tuple of IntervalSet
        Λ(i) = ∩_t Λ(i, t) for each joint.
    ends : tuple of LimitingEnd
        What sets each finite, non-zero end of Λ.
    polynomials : LambdaPolynomials
        The λ-coefficients of every quantity at the samples.
    limits : tuple of Limit
    success : bool
        Whether Λ is non-empty.
    message : str
        A sentence on the outcome (why Λ is empty when it is).
    certificate : Certificate
        Whether and how Λ was certified between samples.
    """

    model: str
    duration: float
    times: np.ndarray
    feasible: IntervalSet
    per_joint: tuple[IntervalSet, ...]
    ends: tuple[LimitingEnd, ...]
    polynomials: LambdaPolynomials
    limits: tuple[Limit, ...]
    success: bool
    message: str
    _rows: _Rows = field(repr=False)
    certificate: Certificate = field(default_factory=Certificate)

    @property
    def certified(self) -> bool:
        """Whether Λ holds on the whole continuous trajectory (see :class:`Certificate`)."""
        return self.certificate.certified

    @property
    def tolerance(self) -> float:
        """Relative tolerance of the certificate (0 for plain sampling)."""
        return self.certificate.rtol

    @property
    def coefficients(self) -> np.ndarray:
        """Motor-torque coefficients [g, A1, A2, A3, A4], shape (S, n, 5)."""
        return self.polynomials.torque

    @property
    def lambda_max(self) -> float:
        """sup Λ (fastest scaling); 0.0 when Λ is empty; inf when unbounded."""
        return self.feasible.sup if self.success else 0.0

    @property
    def lambda_min(self) -> float:
        """inf Λ (slowest scaling); 0.0 when Λ reaches down to 0; inf when Λ is empty."""
        return self.feasible.inf if self.success else float("inf")

    @property
    def fastest_time(self) -> float:
        """T / λ_max, s (inf when Λ is empty, 0 when Λ is unbounded)."""
        return self.duration / self.lambda_max if self.lambda_max > 0 else float("inf")

    @property
    def slowest_time(self) -> float:
        """T / λ_min, s (inf when Λ reaches 0, i.e. any slower motion is feasible, or is empty)."""
        return self.duration / self.lambda_min if self.lambda_min > 0 else float("inf")

    def scaled_times(self, lam: float) -> np.ndarray:
        """Times at which the scaled motion passes the samples, t/λ, shape (S,)."""
        return self.times / _check_lam(lam)

    def scaled_torque(self, lam: float) -> np.ndarray:
        """Motor torque of the motion scaled by λ at the samples, shape (S, n), N·m.

        Raises
        ------
        InputError
            If ``lam`` is not a finite number > 0 (InputTypeError if not a number).
        """
        return polyval(self.polynomials.torque, _check_lam(lam))

    def sample_sets(self, joint: int) -> list[IntervalSet]:
        """Λ(joint, t) at every sample: the λ meeting all limits of that joint there.

        Parameters
        ----------
        joint : int
            Joint index, 0-based, ``0 <= joint < n``.
        """
        dof = len(self.per_joint)
        if isinstance(joint, bool) or not isinstance(joint, int | np.integer):
            raise InputTypeError(f"joint: expected an int index, got {joint!r}")
        if not 0 <= joint < dof:
            raise InputError(f"joint: expected an index in [0, {dof}), got {joint}")
        rows = self._rows
        mask = rows.joint == joint
        sub = RowSets(*(getattr(rows.sets, f)[mask] for f in RowSets.__dataclass_fields__))
        bounds = intersect_rows(sub, rows.sample[mask], self.times.size)
        return [b.set for b in bounds]

    def to_dict(self) -> dict:
        """JSON-ready summary: feasible, per_joint, lambda_max, lambda_min (None is +∞)."""

        def num(x: float) -> float | None:
            return None if np.isinf(x) else float(x)

        return {
            "feasible": self.feasible.to_list(),
            "per_joint": [s.to_list() for s in self.per_joint],
            "lambda_max": num(self.lambda_max),
            "lambda_min": num(self.lambda_min),
        }

    def __str__(self) -> str:
        lines = [
            f"{self.model} model, T = {self.duration:g} s, {self.times.size} samples",
            f"  Λ = {self.feasible}",
        ]
        lines += [f"  Λ(joint {i + 1}) = {s}" for i, s in enumerate(self.per_joint)]
        if self.success:  # ends rounded inward: a printed λ is feasible
            lines.append(
                f"  λ_max = {format_inward(self.lambda_max, 'upper')} "
                f"(T = {self.fastest_time:.6g} s), "
                f"λ_min = {format_inward(self.lambda_min, 'lower')}"
            )
        lines += [f"  {e.end} end {format_inward(e.lam, e.end)}: {e.describe()}" for e in self.ends]
        lines.append(f"  {self.message}")
        return "\n".join(lines)

    def _repr_markdown_(self) -> str:
        return "```\n" + str(self) + "\n```"


def _check_lam(lam: object) -> float:
    """λ as a float, refusing what is not a finite number > 0."""
    if isinstance(lam, bool) or not isinstance(lam, int | float | np.integer | np.floating):
        raise InputTypeError(f"lam: expected a number > 0, got {lam!r}")
    if not 0.0 < float(lam) < np.inf:
        raise InputError(f"lam: expected a finite number > 0, got {lam!r}")
    return float(lam)


def _as_limits(limits: object) -> tuple[Limit, ...]:
    if isinstance(limits, Limit):
        return (limits,)
    if isinstance(limits, Sequence) and limits and all(isinstance(x, Limit) for x in limits):
        return tuple(limits)
    if isinstance(limits, Sequence) and not limits:
        raise InputError("limits: expected at least one limit, got none")
    return (MotorTorque(as_float_array("limits", limits)),)


def _sample_times(samples: object, duration: float) -> np.ndarray:
    if isinstance(samples, (int, np.integer)) and not isinstance(samples, bool):
        if samples < 2:
            raise InputError(f"samples: expected at least 2 samples, got {samples}")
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


def _check_inputs(robot: object, trajectory: object) -> None:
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


def scale(
    robot: ElasticRobot,
    trajectory: Trajectory,
    limits: object,
    *,
    samples: int | np.ndarray = 51,
    model: str = "elastic",
) -> ScalingResult:
    """All uniform time scalings λ that keep every limit met at the samples.

    Parameters
    ----------
    robot : ElasticRobot
    trajectory : Trajectory
        q(t) on [0, T] with derivatives up to order 4.
    limits : Limit, sequence of Limit, or array_like (n,)
        An array is read as symmetric motor-torque limits |u| ≤ U, N·m.
    samples : int or array_like
        Number of equally spaced samples on [0, T] (endpoints included), or the times.
    model : {"elastic", "rigid"}
        Spong's elastic-joint model, or the rigid model (K → ∞).

    Returns
    -------
    ScalingResult
        An empty ``feasible`` set (``success`` False) when no scaling works.

    Examples
    --------
    >>> import numpy as np
    >>> from dynscale import RestToRest, planar_2r, scale
    >>> traj = RestToRest(np.radians([-90, 0]), np.radians([30, 60]), 1.0)
    >>> result = scale(planar_2r(), traj, [90.0, 30.0])
    >>> round(result.lambda_max, 4)
    2.5365
    """
    model, lims = check_problem(robot, trajectory, limits, model)
    times = _sample_times(samples, trajectory.duration)
    return solve_at(robot, trajectory, lims, times, model)


def check_problem(
    robot: object, trajectory: object, limits: object, model: str
) -> tuple[str, tuple[Limit, ...]]:
    """Check a scaling problem at the public boundary; returns the model and the limits."""
    _check_inputs(robot, trajectory)
    model = choice("model", model, MODELS)
    lims = _as_limits(limits)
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
            raise InputError(
                f"limits: expected 1 or {robot.dof} positive motor torque limits U (N·m), got "
                f"{np.asarray(limits).tolist()}"
            ) from e
    return model, lims


def solve_at(
    robot: ElasticRobot,
    trajectory: Trajectory,
    lims: tuple[Limit, ...],
    times: np.ndarray,
    model: str,
) -> ScalingResult:
    """The feasible sets with every limit imposed at the given times (inputs checked)."""
    derivs = sample_derivatives(trajectory, times)
    poly = lambda_polynomials(robot, derivs, dynamics_jets(robot, derivs), model)
    del derivs  # not needed any more: frees 5 S n floats before the rows are built
    s = times / trajectory.duration
    rows = _stack_rows([r for lim in lims for r in lim.rows(poly, s)], trajectory.duration)
    return _result(model, trajectory.duration, times, poly, lims, rows)


def _result(
    model: str,
    duration: float,
    times: np.ndarray,
    poly: LambdaPolynomials,
    lims: tuple[Limit, ...],
    rows: _Rows,
) -> ScalingResult:
    dof = poly.torque.shape[1]
    per_joint = intersect_rows(rows.sets, rows.joint, dof)
    # Λ = ∩ Λ(i), with each end's row taken from the joints' bounds: no second sweep.
    overall = _intersect_bounds(per_joint)
    ends = _ends(overall, rows, times)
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


def _ends(bound, rows: _Rows, times: np.ndarray) -> tuple[LimitingEnd, ...]:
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
                )
            )
    return tuple(out)


def _why_empty(rows: _Rows, times: np.ndarray, per_joint) -> str:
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
