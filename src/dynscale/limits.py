"""Limits: each a polynomial inequality lower ≤ p(λ) ≤ upper at every sample and joint.

A limit reads one quantity of :class:`~dynscale.polynomials.LambdaPolynomials` and gives its
bounds: one value for all joints, one per joint, or a function of the path parameter
s = t/T ∈ [0, 1] returning (S, n) values (bounds along the path do not move when time is
scaled).
"""

from __future__ import annotations

import weakref
from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np

from ._checks import SIGN_WORDS, as_float_array, out_of_sign
from .errors import InputError
from .polynomials import LambdaPolynomials
from .quantities import NAMES, by_name

__all__ = [
    "KINDS",
    "UNITS",
    "Acceleration",
    "Deflection",
    "Jerk",
    "Limit",
    "LimitRows",
    "MotorTorque",
    "MotorVelocity",
    "PathProfile",
    "TorqueSpeed",
    "TransmissionTorque",
    "Velocity",
    "limit_ratio",
]

Bound = float | np.ndarray | Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True, eq=False)
class LimitRows:
    """The inequalities of one limit: lower ≤ Σ_h coeffs[..., h] λʰ ≤ upper.

    Attributes
    ----------
    kind : str
        Name of the limit kind, reported when it sets an end of Λ.
    coeffs : ndarray, shape (S, n, D+1)
    lower, upper : ndarray, shape (S, n)
    """

    kind: str
    coeffs: np.ndarray
    lower: np.ndarray
    upper: np.ndarray


def bound_values(
    name: str, bound: Bound, s: np.ndarray, dof: int, *, sign: str = "positive"
) -> np.ndarray:
    """A bound as an (S, n) array, checked to be finite and of the given sign.

    ``sign`` is "positive", "nonnegative" or "any".
    """
    arr = as_float_array(name, bound(s) if callable(bound) else bound)
    if callable(bound) and arr.ndim not in (0, 2):
        # a 1-D result is ambiguous: one value per sample, or one per joint?
        raise InputError(
            f"{name}: expected a function of s returning shape ({s.size}, {dof}) or "
            f"({s.size}, 1), got shape {arr.shape}",
            field=name,
        )
    if not callable(bound) and arr.ndim == 1 and arr.size == 1 and dof != 1:
        # one rule with the job file: one number for all joints is a number, not [U]
        raise InputError(
            f"{name}: expected 1 or {dof} values, got shape {arr.shape} (one value in an "
            f"array; give the number {arr[0]:g} itself for all joints)",
            field=name,
        )
    if arr.ndim > 2 or (arr.ndim >= 1 and arr.shape[-1] not in (1, dof)):
        raise InputError(f"{name}: expected 1 or {dof} values, got shape {arr.shape}", field=name)
    try:
        arr = np.broadcast_to(arr, (s.size, dof))
    except ValueError as e:
        raise InputError(
            f"{name}: expected shape ({s.size}, {dof}), got {arr.shape}", field=name
        ) from e
    bad = out_of_sign(arr, sign)
    if bad.any():
        shown = np.unique(arr[bad])[:4].tolist()
        raise InputError(
            f"{name}: expected {dof} {SIGN_WORDS[sign]} values, got {shown}", field=name
        )
    return arr


def negated(bound: np.ndarray) -> np.ndarray:
    """−bound for a bound of :func:`bound_values`, a broadcast view kept as one (a bound
    constant in s is not spread over the samples: at 10⁶ Panda samples that is 56 MB).

    Examples
    --------
    >>> lower = negated(np.broadcast_to([90.0, 30.0], (1000, 2)))
    >>> lower[999].tolist(), lower.strides[0]
    ([-90.0, -30.0], 0)
    """
    if bound.ndim == 2 and bound.strides[0] == 0:
        return np.broadcast_to(-bound[:1], bound.shape)
    return -bound


def _frozen(name: str, bound: Bound | None) -> Bound | None:
    """Array-like bounds as read-only float arrays; callables and None unchanged."""
    if bound is None or callable(bound):
        return bound
    arr = np.array(as_float_array(name, bound), dtype=float)
    arr.setflags(write=False)
    return arr


def limit_ratio(value: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """How far a quantity is through its bounds: ≤ 1 inside, > 1 outside.

    Parameters
    ----------
    value, lower, upper : ndarray, same shape
        The quantity and its bounds, lower < upper.

    Returns
    -------
    ndarray
        value/upper (value ≥ 0) or value/lower (value < 0) where lower < 0 < upper, else
        |value − mid|/half-width.

    Examples
    --------
    >>> limit_ratio(np.array([45.0, -60.0, 3.0]), np.array([-90.0, -30.0, 1.0]),
    ...             np.array([90.0, 30.0, 3.0])).tolist()
    [0.5, 2.0, 1.0]
    """
    value, lower, upper = np.broadcast_arrays(
        *(np.asarray(x, dtype=float) for x in (value, lower, upper))
    )
    straddle = (lower < 0) & (upper > 0)
    bound = np.where(value >= 0, upper, lower)
    out = np.empty(value.shape)
    np.divide(value, bound, out=out, where=straddle)
    half = 0.5 * (upper - lower)
    general = np.abs(value - 0.5 * (upper + lower))
    np.divide(general, half, out=out, where=~straddle)
    return out


@dataclass(frozen=True, eq=False)
class PathProfile:
    """A bound that varies along the path: values at path parameters s, linear in between.

    Parameters
    ----------
    s : array_like, shape (m,)
        Strictly increasing, from 0 to 1 (the path parameter s = t/T).
    values : array_like, shape (m,) or (m, n)
        The bound at each s: one value for all joints, or one per joint.

    Examples
    --------
    >>> profile = PathProfile([0.0, 0.5, 1.0], [[90.0, 30.0], [50.0, 30.0], [90.0, 30.0]])
    >>> profile(np.array([0.25])).tolist()
    [[70.0, 30.0]]
    """

    s: np.ndarray
    values: np.ndarray

    def __post_init__(self) -> None:
        s = as_float_array("s", self.s)
        values = as_float_array("values", self.values)
        if s.ndim != 1 or s.size < 2 or s[0] != 0 or s[-1] != 1 or not np.all(np.diff(s) > 0):
            raise InputError(f"s: expected increasing values from 0 to 1, got {s.tolist()}")
        if values.ndim not in (1, 2) or values.shape[0] != s.size:
            raise InputError(
                f"values: expected {s.size} rows (one per s), got shape {values.shape}"
            )
        if not np.isfinite(values).all():
            bad = values[~np.isfinite(values)].ravel()[0]
            raise InputError(f"values: expected finite values, got {bad}")
        values = values.reshape(s.size, -1)
        for name, arr in (("s", s), ("values", values)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    def __call__(self, s: np.ndarray) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        cols = [np.interp(s, self.s, self.values[:, j]) for j in range(self.values.shape[1])]
        return np.stack(cols, axis=-1)


class Limit:
    """Base of all limits: ``rows`` turns λ-polynomials into inequalities.

    A subclass names the quantity it bounds (a field of the polynomials); its kind is that
    quantity's in :mod:`dynscale.quantities` unless the subclass sets its own.
    """

    kind: ClassVar[str]
    quantity: ClassVar[str]

    def __init_subclass__(cls, **kwargs: object) -> None:
        super().__init_subclass__(**kwargs)
        if "quantity" in cls.__dict__ and "kind" not in cls.__dict__:
            cls.kind = by_name(cls.quantity).kind

    def __post_init__(self) -> None:
        for f in fields(self):  # type: ignore[arg-type]
            value = _frozen(f"{self.kind}.{f.name}", getattr(self, f.name))
            object.__setattr__(self, f.name, value)

    def rows(self, poly: LambdaPolynomials, s: np.ndarray) -> list[LimitRows]:
        """Inequalities at the samples with path parameters s, shape (S,)."""
        raise NotImplementedError

    def check(self, dof: int) -> None:
        """Raise ValueError where the bounds do not fit ``dof`` joints.

        Bounds given as functions of s are evaluated on a few points of [0, 1]. A limit is
        frozen, so a joint count it fits is checked once: a job checks its limits, and each
        ``scale()`` it runs checks them again at its public boundary.
        """
        fits = _fitting(self)
        if fits is not None and dof in fits:
            return
        s = np.linspace(0.0, 1.0, 11)
        zeros = np.zeros((s.size, dof, 5))
        quantities = dict.fromkeys(NAMES, zeros)
        self.rows(LambdaPolynomials(model="elastic", **quantities), s)
        if fits is not None:
            fits.add(dof)


#: Per limit, the joint counts it was found to fit (weak: an entry goes with its limit).
#: Checking one again cost a Panda sweep task 4 checks, 0.3 ms of its 10 ms.
_FITS: weakref.WeakKeyDictionary[Limit, set[int]] = weakref.WeakKeyDictionary()


def _fitting(limit: Limit) -> set[int] | None:
    """The joint counts ``limit`` fits, as far as checked; None for a limit that cannot be
    a weak key (a subclass made hashable by value, or unhashable: checked every time)."""
    if type(limit).__hash__ is not object.__hash__:
        return None
    return _FITS.setdefault(limit, set())


@dataclass(frozen=True, eq=False)
class _Symmetric(Limit):
    """|quantity| ≤ maximum."""

    maximum: Bound

    def rows(self, poly: LambdaPolynomials, s: np.ndarray) -> list[LimitRows]:
        coeffs = getattr(poly, self.quantity)
        upper = bound_values(f"{self.kind}.maximum", self.maximum, s, coeffs.shape[1])
        return [LimitRows(self.kind, coeffs, negated(upper), upper)]


@dataclass(frozen=True, eq=False)
class MotorTorque(Limit):
    """Motor torque lower ≤ u ≤ upper; symmetric −upper ≤ u ≤ upper when lower is None.

    Parameters
    ----------
    upper : float, array_like (n,), or callable s -> (S, n)
        Upper bound, N·m (positive when symmetric).
    lower : same, optional
        Lower bound, N·m, below ``upper``; defaults to −upper.

    Examples
    --------
    >>> MotorTorque([90.0, 30.0]).kind
    'torque'
    """

    upper: Bound
    lower: Bound | None = None
    quantity: ClassVar[str] = "torque"

    def rows(self, poly: LambdaPolynomials, s: np.ndarray) -> list[LimitRows]:
        dof = poly.torque.shape[1]
        if self.lower is None:
            upper = bound_values("torque.upper", self.upper, s, dof)
            return [LimitRows(self.kind, poly.torque, negated(upper), upper)]
        upper = bound_values("torque.upper", self.upper, s, dof, sign="any")
        lower = bound_values("torque.lower", self.lower, s, dof, sign="any")
        if np.any(lower >= upper):
            bad = np.argwhere(lower >= upper)[0]
            raise InputError(
                f"torque.lower: expected values below torque.upper, got {lower[tuple(bad)]:g} "
                f">= {upper[tuple(bad)]:g} for joint {bad[1] + 1}",
                field="torque.lower",
            )
        return [LimitRows(self.kind, poly.torque, lower, upper)]


@dataclass(frozen=True, eq=False)
class MotorVelocity(_Symmetric):
    """|θ̇| ≤ maximum, rad/s: the motor side, which differs from q̇ on elastic joints."""

    quantity: ClassVar[str] = "motor_velocity"


@dataclass(frozen=True, eq=False)
class TransmissionTorque(_Symmetric):
    """|K (θ − q)| ≤ maximum, N·m: the torque τ_L carried by the joint spring (φ⁻¹(θ − q)
    for a nonlinear spring, :mod:`dynscale.compliance`)."""

    quantity: ClassVar[str] = "transmission_torque"


@dataclass(frozen=True, eq=False)
class Deflection(_Symmetric):
    """|θ − q| ≤ maximum, rad: joint deflection, K⁻¹ τ_L or φ(τ_L) for a nonlinear spring
    (always met by the rigid model)."""

    quantity: ClassVar[str] = "deflection"


@dataclass(frozen=True, eq=False)
class Velocity(_Symmetric):
    """|q̇| ≤ maximum, rad/s (link side)."""

    quantity: ClassVar[str] = "link_velocity"


@dataclass(frozen=True, eq=False)
class Acceleration(_Symmetric):
    """|q̈| ≤ maximum, rad/s²."""

    quantity: ClassVar[str] = "link_acceleration"


@dataclass(frozen=True, eq=False)
class Jerk(_Symmetric):
    """|q⁽³⁾| ≤ maximum, rad/s³."""

    quantity: ClassVar[str] = "link_jerk"


@dataclass(frozen=True, eq=False)
class TorqueSpeed(Limit):
    """Torque-speed envelope of the motor, |u| ≤ stall − slope·|θ̇|.

    The same as the four linear conditions ±u ± slope·θ̇ ≤ stall, i.e. the two two-sided
    rows u + slope·θ̇ ∈ [−stall, stall] and u − slope·θ̇ ∈ [−stall, stall].

    Parameters
    ----------
    stall : float or array_like (n,)
        Torque at zero speed U0, N·m, > 0.
    slope : float or array_like (n,)
        kv, N·m·s/rad, ≥ 0.
    """

    stall: Bound
    slope: Bound
    kind: ClassVar[str] = "torque_speed"
    quantity: ClassVar[str] = "torque"  # with the motor velocity

    def rows(self, poly: LambdaPolynomials, s: np.ndarray) -> list[LimitRows]:
        dof = poly.torque.shape[1]
        stall = bound_values("torque_speed.stall", self.stall, s, dof)
        slope = bound_values("torque_speed.slope", self.slope, s, dof, sign="nonnegative")
        vel = np.zeros_like(poly.torque)
        vel[..., : poly.motor_velocity.shape[-1]] = poly.motor_velocity
        return [
            LimitRows(self.kind, poly.torque + sign * slope[..., None] * vel, -stall, stall)
            for sign in (1.0, -1.0)
        ]


_CLASSES: tuple[type[Limit], ...] = (
    MotorTorque,
    MotorVelocity,
    TransmissionTorque,
    Deflection,
    Velocity,
    Acceleration,
    Jerk,
    TorqueSpeed,
)

KINDS: dict[str, Callable[..., Limit]] = {cls.kind: cls for cls in _CLASSES}

#: Units of the bounds of each limit kind (revolute joints), for messages and tables: those
#: of the quantity it bounds.
UNITS: dict[str, str] = {cls.kind: by_name(cls.quantity).unit for cls in _CLASSES}
