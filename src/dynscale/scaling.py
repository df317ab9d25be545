"""Uniform time scaling: the complete set Λ of feasible scaling factors.

The pipeline: trajectory samples → dynamics jets → λ-polynomials → one inequality row per
(limit, sample, joint) → exact row sets → intersections per joint and overall.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from ._checks import choice, is_int, is_real, joint_text
from ._problem import check_problem, sample_times, sampled_polynomials
from ._rows import Rows, no_rows, solved_rows
from .coulomb import coulomb_rows, has_coulomb
from .damping import DAMPED, LAM_RTOL, check_damping, damped_rows, damped_values, has_damping
from .errors import InputError, InputTypeError
from .feasible import RowSets, intersect_bounds, intersect_rows
from .intervals import IntervalSet, format_inward
from .limits import Limit, LimitRows
from .model import ElasticRobot
from .motion import DEFAULT_RATE, Motion, scaled_motion
from .polynomials import LambdaPolynomials, Model, motor_coulomb_torque, polyval
from .quantities import NAMES
from .trajectory import Trajectory
from .uncertainty import (
    Uncertainty,
    Vertex,
    check_uncertainty,
    nominal_vertex,
    robust_rows,
    vertex_models,
)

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
    joint_name : str
        The joint's name in the model (``robot.joint_names[joint]``); "" when unknown.
    vertex : str
        For a robust Λ (``uncertainty=``), the vertex model whose limit it is, in words
        (e.g. "K = 0.8 K₀, J = 1.2 J₀, payload 3 kg"); "" otherwise.
    """

    lam: float
    end: str
    kind: str
    joint: int
    sample: int
    time: float
    bound: str
    joint_name: str = ""
    vertex: str = ""

    def describe(self) -> str:
        """The limit, bound, joint (1-based number and model name) and time, in words.

        Examples
        --------
        >>> LimitingEnd(2.5, "upper", "torque", 1, 20, 0.4, "upper", "elbow").describe()
        'torque upper bound of joint 2 (elbow) at t = 0.4 s'

        A name that only repeats the number is left out, as everywhere in text and figures:

        >>> LimitingEnd(2.5, "upper", "torque", 1, 20, 0.4, "upper", "joint2").describe()
        'torque upper bound of joint 2 at t = 0.4 s'
        """
        joint = joint_text(self.joint, self.joint_name)
        text = f"{self.kind} {self.bound} bound of {joint} at t = {self.time:.4g} s"
        return f"{text}, {self.vertex}" if self.vertex else text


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
    rows : dynscale._rows.Rows
        The inequality rows (limit, sample, joint) and their sets, for the stages that
        refine or plot them (package-internal layout).
    certificate : Certificate
        Whether and how Λ was certified between samples.
    robot : ElasticRobot
    trajectory : Trajectory
        What was scaled (for :meth:`motion`).
    uncertainty : Uncertainty or None
        For a robust result, the parameter box Λ holds over (``feasible`` is then the
        intersection over its vertex models, ``polynomials`` those of the nominal robot).
    nominal : ScalingResult or None
        For a robust result, the same scaling of the nominal robot, computed alike.
    vertices : int
        Vertex models intersected (1 for one model).
    trimmed : bool
        Whether the rows and polynomials were dropped (:meth:`summary`).
    """

    model: Model
    duration: float
    times: np.ndarray
    feasible: IntervalSet
    per_joint: tuple[IntervalSet, ...]
    ends: tuple[LimitingEnd, ...]
    polynomials: LambdaPolynomials
    limits: tuple[Limit, ...]
    success: bool
    message: str
    rows: Rows = field(repr=False)
    certificate: Certificate = field(default_factory=Certificate)
    robot: ElasticRobot | None = field(default=None, repr=False)
    trajectory: Trajectory | None = field(default=None, repr=False)
    uncertainty: Uncertainty | None = field(default=None, repr=False)
    nominal: ScalingResult | None = field(default=None, repr=False)
    vertices: int = 1
    trimmed: bool = False

    def summary(self) -> ScalingResult:
        """The result without its rows and λ-polynomials, the arrays of the size of the
        samples: its sets, ends, certificate, text and JSON are the same.

        For a caller that keeps many results, or large ones, only to report them (the
        command line keeps one per model). What needs the samples' values refuses
        (:meth:`sample_sets`, :meth:`scaled_torque`, :meth:`scaled_quantity`).

        Examples
        --------
        >>> import dynscale as ds
        >>> case = ds.paper_case("I")
        >>> res = ds.scale(case.robot, case.trajectory, case.limits, samples=11)
        >>> small = res.summary()
        >>> str(small) == str(res), small.rows.coeffs.shape, small.trimmed
        (True, (0, 5), True)
        """
        poly = self.polynomials
        arrays: dict[str, Any] = {
            f.name: np.array(getattr(poly, f.name)[:0])  # copies: no view keeps a buffer
            for f in fields(poly)
            if isinstance(getattr(poly, f.name), np.ndarray)
        }
        nominal = None if self.nominal is None else self.nominal.summary()
        rows = no_rows(self.rows)
        return replace(
            self, rows=rows, polynomials=replace(poly, **arrays), nominal=nominal, trimmed=True
        )

    def _check_whole(self, what: str) -> None:
        if self.trimmed:
            raise InputError(
                f"{what}: expected a result with its rows (of scale()), got its summary()"
            )

    def motion(
        self, lam: float, rate: float = DEFAULT_RATE, tolerance: float | None = None
    ) -> Motion:
        """The motion scaled by λ as it will run, sampled at ``rate`` Hz (and, with a
        ``tolerance``, wherever its reading needs it: :func:`dynscale.motion.scaled_motion`)."""
        if self.robot is None or self.trajectory is None:
            raise InputError("motion: expected a result of scale() (with robot and trajectory)")
        return scaled_motion(
            self.robot, self.trajectory, lam, model=self.model, rate=rate, tolerance=tolerance
        )

    @property
    def certified(self) -> bool:
        """Whether Λ holds on the whole continuous trajectory (see :class:`Certificate`)."""
        return self.certificate.certified

    @property
    def tolerance(self) -> float:
        """Relative tolerance of the certificate (0 for plain sampling)."""
        return self.certificate.rtol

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
        lam = self.lambda_min  # inf when Λ is empty: no slowest motion, not T/∞ = 0
        return self.duration / lam if 0 < lam < float("inf") else float("inf")

    def scaled_times(self, lam: float) -> np.ndarray:
        """Times at which the scaled motion passes the samples, t/λ, shape (S,)."""
        return self.times / _check_lam(lam)

    def scaled_torque(self, lam: float) -> np.ndarray:
        """Motor torque of the motion scaled by λ at the samples, shape (S, n), N·m.

        With Coulomb friction, its kinetic value (0 where the joint is at rest, the middle of
        the static friction's range [−Fc, Fc]); with dampers, the damped model's
        (:mod:`dynscale.damping`).

        Raises
        ------
        InputError
            If ``lam`` is not a finite number > 0 (InputTypeError if not a number).
        """
        lam = _check_lam(lam)
        self._check_whole("scaled_torque")
        robot, trajectory = self.robot, self.trajectory
        if robot is not None and trajectory is not None and self.model == "elastic":
            if has_damping(robot):  # visco-elastic joints: the damped filter's torque
                return self._damped_values(robot, trajectory, lam)["torque"]
        torque = polyval(self.polynomials.torque, lam)
        if self.robot is not None and np.any(self.robot.motor_coulomb):
            torque = torque + motor_coulomb_torque(self.polynomials, self.robot, lam)
        return torque

    def scaled_quantity(self, lam: float, name: str) -> np.ndarray:
        """A limited quantity of the motion scaled by λ at the samples, shape (S, n).

        ``name`` is a field of :class:`~dynscale.polynomials.LambdaPolynomials` (e.g.
        "deflection", "motor_velocity"); the torque is :meth:`scaled_torque`'s, and with
        dampers the damped model's values replace the polynomials'.

        Examples
        --------
        >>> import dynscale as ds
        >>> case = ds.paper_case("I")
        >>> res = ds.scale(case.robot, case.trajectory, case.limits, samples=11)
        >>> res.scaled_quantity(2.0, "deflection").shape
        (11, 2)
        """
        lam = _check_lam(lam)
        name = choice("name", name, NAMES)
        self._check_whole("scaled_quantity")
        if name == "torque":
            return self.scaled_torque(lam)
        robot, trajectory = self.robot, self.trajectory
        if robot is not None and trajectory is not None and self.model == "elastic":
            if has_damping(robot) and name in DAMPED:
                return self._damped_values(robot, trajectory, lam)[name]
        return polyval(getattr(self.polynomials, name), lam)

    def _damped_values(
        self, robot: ElasticRobot, trajectory: Trajectory, lam: float
    ) -> dict[str, np.ndarray]:
        """The damped model's quantities at the samples: from the series the rows were
        solved with when they are at these times, else anew."""
        damped = self.rows.damped
        if damped is not None and np.array_equal(damped.series.times, self.times):
            return damped.series.values(lam)
        return damped_values(robot, trajectory, self.times, lam)

    def sample_sets(self, joint: int) -> list[IntervalSet]:
        """Λ(joint, t) at every sample: the λ meeting all limits of that joint there.

        Parameters
        ----------
        joint : int
            Joint index, 0-based, ``0 <= joint < n``.
        """
        dof = len(self.per_joint)
        self._check_whole("sample_sets")
        if not is_int(joint):
            raise InputTypeError(f"joint: expected an int index, got {joint!r}")
        if not 0 <= joint < dof:
            raise InputError(f"joint: expected an index in [0, {dof}), got {joint}")
        rows = self.rows
        mask = rows.joint == joint
        sub = RowSets(*(getattr(rows.sets, f)[mask] for f in RowSets.__dataclass_fields__))
        bounds = intersect_rows(sub, rows.sample[mask], self.times.size)
        return [b.set for b in bounds]

    def to_dict(self) -> dict:
        """JSON-ready summary: feasible, per_joint, lambda_max, lambda_min (None is +∞)."""

        def num(x: float) -> float | None:
            return None if np.isinf(x) else float(x)

        out = {
            "feasible": self.feasible.to_list(),
            "per_joint": [s.to_list() for s in self.per_joint],
            "lambda_max": num(self.lambda_max),
            "lambda_min": num(self.lambda_min),
        }
        if self.uncertainty is not None and self.nominal is not None:
            out["uncertainty"] = {**self.uncertainty.to_dict(), "vertex_models": self.vertices}
            out["nominal"] = self.nominal.to_dict()
        return out

    def __str__(self) -> str:
        lines = [
            f"{self.model} model, T = {self.duration:g} s, {self.times.size} samples",
            f"  Λ = {self.feasible}",
        ]
        lines += [f"  Λ(joint {i + 1}) = {s}" for i, s in enumerate(self.per_joint)]
        if self.uncertainty is not None and self.nominal is not None:
            lines.insert(1, f"  robust over {self.uncertainty} ({self.vertices} vertex models)")
            nominal = self.nominal
            lines.append(
                f"  nominal Λ = {nominal.feasible}, λ_max = "
                f"{nominal.format_end(nominal.lambda_max, 'upper')}"
            )
        if self.success:  # ends rounded inward, within their interval: a printed λ is feasible
            lines.append(
                f"  λ_max = {self.format_end(self.lambda_max, 'upper')} "
                f"(T = {self.fastest_time:.6g} s), "
                f"λ_min = {self.format_end(self.lambda_min, 'lower')}"
            )
        lines += [
            f"  {e.end} end {self.format_end(e.lam, e.end)}: {e.describe()}" for e in self.ends
        ]
        lines.append(f"  {self.message}")
        return "\n".join(lines)

    def format_end(self, lam: float, end: str) -> str:
        """An end of Λ (``end`` "lower" or "upper") in 6 digits, rounded inward without
        leaving its interval, however narrow: the printed λ is feasible."""
        s = self.feasible
        k = int(np.searchsorted(s.lo, lam, side="right")) - 1  # the interval holding lam
        other = None
        if 0 <= k < len(s) and s.lo[k] <= lam <= s.hi[k]:
            other = float(s.hi[k] if end == "lower" else s.lo[k])
        return format_inward(lam, end, other=other)

    def _repr_markdown_(self) -> str:
        return "```\n" + str(self) + "\n```"


def _check_lam(lam: object) -> float:
    """λ as a float, refusing what is not a finite number > 0."""
    if not is_real(lam):
        raise InputTypeError(f"lam: expected a number > 0, got {lam!r}")
    if not 0.0 < float(lam) < np.inf:
        raise InputError(f"lam: expected a finite number > 0, got {lam!r}")
    return float(lam)


def scale(
    robot: ElasticRobot,
    trajectory: Trajectory,
    limits: object,
    *,
    samples: int | np.ndarray = 51,
    model: Model = "elastic",
    uncertainty: Uncertainty | None = None,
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
    uncertainty : Uncertainty, optional
        A box of parameters: Λ is then the robust set, every λ meeting every limit for every
        model in the box (the intersection over its vertex models, see
        :mod:`dynscale.uncertainty`), each end naming its vertex, with the nominal result in
        ``nominal``.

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
    if has_damping(robot):
        check_damping(lims, uncertainty)
    box = None if uncertainty is None else check_uncertainty(uncertainty, robot)
    times = sample_times(samples, trajectory.duration, robot.dof)
    nominal = solve_at(robot, trajectory, lims, times, model)
    if box is None:
        return nominal
    vertices = vertex_models(box, robot, model)
    inside = nominal_vertex(box, robot, vertices)
    if inside is None:
        robust = solve_at(robot, trajectory, lims, times, model, vertices)
    else:  # the nominal model's rows, solved already, bound the robust sets: reused
        known = (nominal.rows, nominal.polynomials)
        robust = solve_at(robot, trajectory, lims, times, model, (inside, *vertices), known)
    return with_nominal(robust, nominal, box)


def with_nominal(robust: ScalingResult, nominal: ScalingResult, box: Uncertainty) -> ScalingResult:
    """The robust result with the box, and the nominal result and its polynomials beside it."""
    return replace(robust, polynomials=nominal.polynomials, uncertainty=box, nominal=nominal)


# -- the solve step: the feasible sets at given times -----------------------------------


def solve_at(
    robot: ElasticRobot,
    trajectory: Trajectory,
    lims: tuple[Limit, ...],
    times: np.ndarray,
    model: Model,
    vertices: tuple[Vertex, ...] = (),
    known: tuple[Rows, LambdaPolynomials] | None = None,
) -> ScalingResult:
    """The feasible sets with every limit imposed at the given times (inputs checked); with
    ``vertices``, those of all these vertex models (the robust sets), ``known`` the rows and
    polynomials of the first when they are solved already (see
    :func:`dynscale.uncertainty.robust_rows`; the first is then not counted in
    ``vertices``)."""
    if vertices:
        rows, poly = robust_rows(vertices, trajectory, lims, times, model, known)
    else:
        poly = sampled_polynomials(robot, trajectory, times, model)  # checked finite
        blocks = limit_blocks(lims, poly, times, trajectory.duration)
        if has_coulomb(robot):
            rows = coulomb_rows(blocks, poly, robot, times, trajectory.duration)
        elif has_damping(robot) and model == "elastic":  # the rigid model has no damper
            rows = damped_rows(blocks, robot, trajectory, times, trajectory.duration)
        else:
            rows = solved_rows(blocks, trajectory.duration)
    res = _result(model, trajectory.duration, times, poly, lims, rows, robot.joint_names, vertices)
    count = max(1, len(vertices) - (known is not None))
    res = replace(res, robot=robot, trajectory=trajectory, vertices=count)
    if rows.damped is not None:
        res = replace(res, certificate=Certificate(message=damped_text(rows.damped.enclosed)))
    return res


def damped_text(done: bool) -> str:
    """The certificate's words for the damped model's sets at the samples."""
    if not done:
        return (
            "damped joints: limits imposed at the samples; the λ refinement stopped before "
            "every end was enclosed (cell budget or search window): Λ is given from inside"
        )
    return (
        f"damped joints: limits imposed at the samples, Λ enclosed in λ by interval "
        f"arithmetic (every end to {LAM_RTOL:g} relative, from inside)"
    )


def limit_blocks(
    lims: tuple[Limit, ...], poly: LambdaPolynomials, times: np.ndarray, duration: float
) -> list[LimitRows]:
    """The inequality blocks of every limit at the times of ``poly`` (in the order of the
    rows of :func:`solve_at`)."""
    s = times / duration
    return [r for lim in lims for r in lim.rows(poly, s)]


def _result(
    model: Model,
    duration: float,
    times: np.ndarray,
    poly: LambdaPolynomials,
    lims: tuple[Limit, ...],
    rows: Rows,
    names: tuple[str, ...],
    vertices: tuple[Vertex, ...] = (),
) -> ScalingResult:
    dof = poly.torque.shape[1]
    per_joint = intersect_rows(rows.sets, rows.joint, dof)
    # Λ = ∩ Λ(i), with each end's row taken from the joints' bounds: no second sweep.
    overall = intersect_bounds(per_joint)
    ends = _ends(overall, rows, times, names, vertices)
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


def _ends(
    bound, rows: Rows, times: np.ndarray, names: tuple[str, ...], vertices: tuple[Vertex, ...] = ()
) -> tuple[LimitingEnd, ...]:
    out = []
    for k, (lo, hi) in enumerate(bound.set):
        for end, lam, row, side in (
            ("lower", lo, bound.lo_row[k], bound.lo_side[k]),
            ("upper", hi, bound.hi_row[k], bound.hi_side[k]),
        ):
            if row < 0 or not np.isfinite(lam) or lam == 0:
                continue
            kind, joint = rows.kinds[rows.kind[row]], int(rows.joint[row])
            vertex = ""
            if vertices and rows.vertex is not None:
                vertex = vertices[int(rows.vertex[row])].describe(joint, kind)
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
                    vertex,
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
                f": its λ-independent part (gravity for torque, with any Coulomb friction) is "
                f"{const:.6g}, outside [{lo:.6g}, {hi:.6g}], and no λ > 0 brings it within"
            )
        return f"no scaling meets the {kind} limit of joint {joint} at t = {t:.4g} s{detail}"
    empty_joint = [i + 1 for i, b in enumerate(per_joint) if b.set.is_empty]
    if empty_joint:
        return f"no single scaling meets the limits of joint {empty_joint[0]} at every sample"
    return "the joints' feasible sets do not overlap: " + "; ".join(
        f"joint {i + 1}: {b.set}" for i, b in enumerate(per_joint)
    )
