"""The checks of a scaling problem at the public boundary and the sampling of its
λ-polynomials: shared by scale, certify, verify, simulate and the timing optimizer. Private
to the package: these names have no leading underscore so that modules can share them."""

from __future__ import annotations

import weakref
from collections.abc import Sequence
from dataclasses import fields
from typing import TypeGuard, cast

import numpy as np

from ._checks import as_float_array, choice, fits_in_memory, is_int
from .errors import InputError, InputTypeError
from .jets import DynamicsJets, dynamics_jets
from .limits import Limit, MotorTorque
from .model import ElasticRobot
from .polynomials import (
    MODELS,
    LambdaPolynomials,
    Model,
    add_link_coulomb,
    empty_polynomials,
    fill_polynomials,
)
from .trajectory import Trajectory, check_times

__all__ = [
    "BYTES_PER_SAMPLE_JOINT",
    "as_limits",
    "check_finite",
    "check_inputs",
    "check_problem",
    "check_sample_count",
    "is_trajectory",
    "sample_count",
    "sample_derivatives",
    "sample_times",
    "sampled_polynomials",
]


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


def sample_count(samples: object, name: str = "samples") -> int:
    """A count of equally spaced samples: an integer >= 2 (not a bool). The one check of a
    count, wherever it is given (``scale``, a job, a sweep file)."""
    if not is_int(samples):
        raise InputTypeError(f"{name}: expected an integer >= 2, got {samples!r}", field=name)
    if samples < 2:
        raise InputError(f"{name}: expected an integer >= 2, got {samples}", field=name)
    return int(samples)


def check_sample_count(samples: int, dof: int) -> None:
    """Refuse a count of samples whose scaling would not fit in this machine's memory."""
    each = BYTES_PER_SAMPLE_JOINT * max(dof, 1)
    fits_in_memory("samples", samples, each, f"samples for {dof} joints")


def sample_times(samples: object, duration: float, dof: int) -> np.ndarray:
    """Sample times from a count (equally spaced on [0, T]) or given times (checked).

    A count is checked against the memory its scaling of ``dof`` joints would take.
    """
    if is_int(samples):
        count = sample_count(samples)
        check_sample_count(count, dof)
        return np.linspace(0.0, duration, count)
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


#: Classes whose instances were found to be Trajectory objects. Trajectory is a runtime
#: Protocol: ``isinstance`` looks each member up, 30 µs in Python 3.11, and a sweep task
#: asked 5 times (its job, each model's copy of it, each ``scale()``). Weak: a class goes.
_TRAJECTORY_CLASSES: weakref.WeakSet[type] = weakref.WeakSet()


def is_trajectory(value: object) -> TypeGuard[Trajectory]:
    """``isinstance(value, Trajectory)``, its answer for a class remembered once true."""
    cls = type(value)
    if cls in _TRAJECTORY_CLASSES:
        return True
    if not isinstance(value, Trajectory):
        return False
    _TRAJECTORY_CLASSES.add(cls)
    return True


def check_inputs(robot: object, trajectory: object) -> None:
    """Refuse a robot or trajectory of the wrong type or joint count."""
    if not isinstance(robot, ElasticRobot):
        raise InputTypeError(f"robot: expected an ElasticRobot, got {type(robot).__name__}")
    if not is_trajectory(trajectory):
        raise InputTypeError(
            f"trajectory: expected a Trajectory (with duration and derivatives), "
            f"got {type(trajectory).__name__}"
        )
    if trajectory.dof != robot.dof:
        raise InputError(
            f"trajectory: expected {robot.dof} joints like the robot, got {trajectory.dof}"
        )


def sample_derivatives(trajectory: Trajectory, times: np.ndarray) -> np.ndarray:
    """q and its derivatives (5, S, n) at the times, refusing another shape (a user's
    trajectory of the wrong joint count would make the compiled kernels read past its
    arrays) and NaN or infinite values."""
    derivs = np.asarray(trajectory.derivatives(times), dtype=float)
    expected = (5, np.size(times), int(trajectory.dof))
    if derivs.shape != expected:
        raise InputError(
            f"trajectory: expected derivatives of shape {expected} (q and 4 derivatives, "
            f"samples, joints), got {derivs.shape}"
        )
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


#: Samples whose derivatives and jets are computed at once (sampled_polynomials).
PIECE_SAMPLES = 8192


def sampled_polynomials(
    robot: ElasticRobot,
    trajectory: Trajectory,
    times: np.ndarray,
    model: Model,
    derivs: np.ndarray | None = None,
) -> LambdaPolynomials:
    """The λ-polynomials at the times, computed piece by piece.

    Derivatives and jets are per-sample quantities: computed for ``PIECE_SAMPLES`` samples at a
    time they are the same, and only the coefficients are ever held whole (at 100,000
    Panda samples this saves the 28 MB of derivatives and 34 MB of jets). Each piece's
    coefficients are checked to be finite (:func:`check_finite`) unless their inputs bound
    them far from overflow (:func:`_surely_finite`). ``derivs``: those of
    :func:`sample_derivatives` at the times, when the caller holds them already.
    """
    poly = empty_polynomials(times.size, robot.dof, model, robot.compliance_degree)
    factor = _factor_bound(robot)
    for start in range(0, times.size, PIECE_SAMPLES):
        piece = slice(start, start + PIECE_SAMPLES)
        d = sample_derivatives(trajectory, times[piece]) if derivs is None else derivs[:, piece]
        jets = dynamics_jets(robot, d)
        fill_polynomials(poly, start, robot, d, jets)
        if not _surely_finite(factor, d, jets):
            check_finite(poly, trajectory.duration, piece)
    add_link_coulomb(poly, robot)  # needs every sample: rest is judged against them all
    return poly


def _factor_bound(robot: ElasticRobot) -> float:
    """F >= 1 bounding every parameter that multiplies a jet or derivative in the
    λ-coefficients (J, K⁻¹, Fq, Fθ; see :mod:`dynscale.polynomials`); inf for nonlinear
    springs, whose coefficients are products of up to five jets (checked one by one)."""
    if robot.compliance_degree > 1:
        return np.inf
    params = (robot.rotor_inertia, robot.inverse_stiffness, robot.link_friction)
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
