"""Nonlinear joint springs: the deflection as an odd polynomial of the spring torque.

A joint's spring deflects by δ = φ(τ) = c1 τ + c3 τ³ + c5 τ⁵ under the torque τ it carries
(c1 = 1/K for a linear spring). φ must be strictly increasing on all of ℝ, so that the
torque of a deflection is unique (the simulation inverts φ): c1 > 0, c5 ≥ 0, and c3 ≥ 0 or
9 c3² < 20 c1 c5 (then φ'(τ) = c1 + 3 c3 τ² + 5 c5 τ⁴ has no real root). A harmonic
drive, whose stiffness rises with the torque, has c3 < 0 and needs c5 > 0.

Datasheets give a harmonic drive's stiffness as three segments, K1 up to the torque T1, K2
up to T2 and K3 beyond: :func:`fit_datasheet` fits φ to that piecewise-linear curve and says
how far the fit is from it.

Examples
--------
>>> fit = fit_datasheet(k1=3.1e4, k2=5.0e4, k3=5.7e4, t1=29.0, t2=108.0)
>>> fit.coefficients.shape, bool(fit.coefficients[1] < 0 < fit.coefficients[2])
((3,), True)
>>> bool(fit.max_error < 0.05 * fit.deflection_at_span)
True
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._checks import as_float_array, positive_scalar
from .errors import InputError

__all__ = [
    "DatasheetFit",
    "check_compliance",
    "compliance_degree",
    "datasheet_deflection",
    "deflection",
    "fit_datasheet",
    "spring_torque",
]

#: Torque span of a datasheet fit, in units of T2: the fit covers [0, 2 T2].
FIT_SPAN = 2.0
_FIT_POINTS = 401  # samples of the datasheet curve the fit is made on (and judged on)
_NEWTON_STEPS = 100  # safeguarded Newton steps of spring_torque (about 5 are taken)


def _increasing(c: np.ndarray) -> np.ndarray:
    """Per joint, whether φ' = c1 + 3 c3 s + 5 c5 s², s = τ² ≥ 0, is positive for every s."""
    c1, c3, c5 = c[:, 0], c[:, 1], c[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        hump = 9.0 * c3 * c3 < 20.0 * c1 * c5
    return (c1 > 0) & (c5 >= 0) & ((c3 >= 0) | hump)


def check_compliance(name: str, value: object, dof: int) -> np.ndarray:
    """``[c1, c3, c5]`` for all joints (shape (3,)) or per joint ((n, 3)), as an (n, 3)
    array, refused unless each φ is strictly increasing (see the module).

    Examples
    --------
    >>> check_compliance("compliance", [0.01, 1e-6, 0.0], 2).shape
    (2, 3)
    >>> try:
    ...     check_compliance("compliance", [0.01, -1e-6, 0.0], 1)
    ... except ValueError as e:
    ...     print(str(e).split("got ")[-1])
    [0.01, -1e-06, 0] for joint 1
    """
    arr = as_float_array(name, value)
    if arr.shape == (3,):
        arr = np.tile(arr, (dof, 1))
    if arr.shape != (dof, 3):
        raise InputError(
            f"{name}: expected [c1, c3, c5] or {dof} such rows (one per joint), got shape "
            f"{arr.shape}",
            field=name,
        )
    if not np.isfinite(arr).all():
        raise InputError(f"{name}: expected finite values, got {arr.tolist()}", field=name)
    ok = _increasing(arr)
    if not ok.all():
        j = int(np.flatnonzero(~ok)[0])
        shown = "[" + ", ".join(f"{x:g}" for x in arr[j]) + "]"
        raise InputError(
            f"{name}: expected [c1, c3, c5] with c1 > 0, c5 ≥ 0 and c3 ≥ 0 or 9 c3² < 20 c1 c5 "
            f"(deflection increasing with the torque), got {shown} for joint {j + 1}",
            field=name,
        )
    return arr


def compliance_degree(coefficients: np.ndarray) -> int:
    """Degree of φ over all joints of (n, 3) coefficients: 5, 3 or 1 (linear)."""
    c = np.asarray(coefficients)
    if np.any(c[:, 2] != 0):
        return 5
    return 3 if np.any(c[:, 1] != 0) else 1


def deflection(coefficients: np.ndarray, torque: np.ndarray) -> np.ndarray:
    """φ(τ) per joint: ``coefficients`` (n, 3), ``torque`` (..., n)."""
    c1, c3, c5 = (coefficients[:, i] for i in range(3))
    t2 = torque * torque
    return torque * (c1 + t2 * (c3 + t2 * c5))


def _torque_bound(
    c1: np.ndarray, c3: np.ndarray, c5: np.ndarray, slope_min: np.ndarray, target: np.ndarray
) -> np.ndarray:
    """An upper bound of φ⁻¹(|δ|) within a small factor of it, for Newton's start.

    φ(τ) ≥ min φ' τ, φ(τ) ≥ c3 τ³ (c3 ≥ 0, c5 ≥ 0) and φ(τ) ≥ a c5 τ⁵ with
    a = 1 − min(c3, 0)² / (4 c1 c5) > 4/9 (c1 + c3 s + (1 − a) c5 s² ≥ 0 for s ≥ 0): each
    bounds the root from above, and the term of φ that dominates at the root makes its
    bound tight. From |δ| / c1 alone, Newton on a hardening spring at a large deflection
    shrinks its step by only 4/5 per iteration and stopped far from the root.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        a = 1.0 - np.minimum(c3, 0.0) ** 2 / (4.0 * c1 * c5)
        cubic = np.where((c3 > 0) & (c5 >= 0), np.cbrt(target / c3), np.inf)
        quintic = np.where(c5 > 0, (target / (a * c5)) ** 0.2, np.inf)
    return np.minimum(np.minimum(target / slope_min, cubic), quintic)


def spring_torque(coefficients: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """φ⁻¹(δ) per joint: the torque of the deflection ``delta`` (..., n).

    Newton's iteration from δ/c1 or a tighter upper bound of the root, kept in the bracket
    ``[0, that bound]`` (φ is odd and increasing) by bisection; to a few ulps.
    """
    c = np.asarray(coefficients, dtype=float)
    c1, c3, c5 = c[:, 0], c[:, 1], c[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        dip = np.where((c3 < 0) & (c5 > 0), 9.0 * c3 * c3 / (20.0 * c5), 0.0)
    slope_min = c1 - dip
    target = np.abs(delta)
    lo, hi = np.zeros_like(target), _torque_bound(c1, c3, c5, slope_min, target)
    t = np.minimum(target / c1, hi)
    for _ in range(_NEWTON_STEPS):
        t2 = t * t
        f = t * (c1 + t2 * (c3 + t2 * c5)) - target
        lo, hi = np.where(f < 0, t, lo), np.where(f > 0, t, hi)
        step = f / (c1 + t2 * (3.0 * c3 + 5.0 * c5 * t2))
        new = t - step
        new = np.where((new < lo) | (new > hi), 0.5 * (lo + hi), new)
        done = np.abs(new - t) <= 4.0 * np.finfo(float).eps * np.abs(new)
        t = new
        if done.all():
            break
    return np.copysign(t, delta)


def datasheet_deflection(
    torque: np.ndarray, k1: float, k2: float, k3: float, t1: float, t2: float
) -> np.ndarray:
    """The datasheet's piecewise-linear deflection at ``torque``: slope 1/K1 up to T1, 1/K2
    up to T2, 1/K3 beyond (odd in the torque)."""
    a = np.abs(np.asarray(torque, dtype=float))
    d = np.minimum(a, t1) / k1 + np.clip(a - t1, 0.0, t2 - t1) / k2 + np.maximum(a - t2, 0.0) / k3
    return np.copysign(d, torque)


@dataclass(frozen=True)
class DatasheetFit:
    """φ fitted to a datasheet's stiffness segments.

    Attributes
    ----------
    coefficients : ndarray, shape (3,)
        [c1, c3, c5] (rad/(N·m), rad/(N·m)³, rad/(N·m)⁵).
    span : float
        Torque up to which the fit is made, N·m (``FIT_SPAN`` T2).
    max_error : float
        Largest |φ(τ) − δ_datasheet(τ)| on [0, span], rad.
    deflection_at_span : float
        The datasheet's deflection at ``span``, rad (the scale of ``max_error``).
    segments : tuple of float
        The datasheet fitted: (K1, K2, K3, T1, T2), N·m/rad and N·m.
    """

    coefficients: np.ndarray
    span: float
    max_error: float
    deflection_at_span: float
    segments: tuple[float, ...] = ()

    @property
    def relative_error(self) -> float:
        """``max_error / deflection_at_span``."""
        return self.max_error / self.deflection_at_span


def fit_datasheet(
    *, k1: object, k2: object, k3: object, t1: object, t2: object, name: str = "datasheet"
) -> DatasheetFit:
    """The quintic φ closest (least squares on [0, 2 T2]) to a datasheet's three segments.

    Parameters
    ----------
    k1, k2, k3 : float
        Stiffness of the segments, N·m/rad, > 0.
    t1, t2 : float
        Torques where the segments meet, N·m, 0 < T1 < T2.
    name : str
        Named in messages (e.g. the job file's field).

    Raises
    ------
    InputError
        For values that are not positive, T1 ≥ T2, or a fit that is not increasing (no odd
        quintic follows such segments).
    """
    k1, k2, k3 = (positive_scalar(f"{name}.K{i}", v) for i, v in enumerate((k1, k2, k3), 1))
    t1, t2 = positive_scalar(f"{name}.T1", t1), positive_scalar(f"{name}.T2", t2)
    if t1 >= t2:
        raise InputError(
            f"{name}.T1: expected a torque below T2 = {t2:g} N·m, got {t1:g}", field=f"{name}.T1"
        )
    span = FIT_SPAN * t2
    tau = np.linspace(0.0, span, _FIT_POINTS)
    target = datasheet_deflection(tau, k1, k2, k3, t1, t2)
    # In the units of the span (τ/span, δ/δ(span)), where the basis is well conditioned.
    x = tau / span
    scale = float(target[-1])
    basis = np.stack([x, x**3, x**5], axis=1)
    coef, *_ = np.linalg.lstsq(basis, target / scale, rcond=None)
    coef[np.abs(coef) <= 1e-12] = 0.0  # round-off of the solve (one segment: linear)
    c = coef * scale / span ** np.array([1.0, 3.0, 5.0])
    if not _increasing(c[None, :])[0]:
        raise InputError(
            f"{name}: expected stiffness segments that an increasing odd quintic follows, got "
            f"K1, K2, K3 = {k1:g}, {k2:g}, {k3:g} N·m/rad, T1, T2 = {t1:g}, {t2:g} N·m "
            f"(fit {c.tolist()})",
            field=name,
        )
    # Judged on the fit's grid and at the kinks T1, T2 (off the grid, where the largest
    # error usually is: measured 0.7 % above the grid's largest for K = 90, 130, 150).
    tau = np.union1d(tau, [t1, t2])
    target = datasheet_deflection(tau, k1, k2, k3, t1, t2)
    error = float(np.max(np.abs(deflection(c[None, :], tau[:, None])[:, 0] - target)))
    c.setflags(write=False)
    return DatasheetFit(c, span, error, scale, (k1, k2, k3, t1, t2))
