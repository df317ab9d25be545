"""Timing laws on a geometric path: every limited quantity as a polynomial in ṡ, s̈, s⁽³⁾, s⁽⁴⁾.

A trajectory q(t), t ∈ [0, T0], read as a path is q(s) = q(s T0), s ∈ [0, 1], with path
derivatives q⁽ᵏ⁾(s) = T0ᵏ (dᵏq/dtᵏ)(s T0). A timing law s(t) runs the path in a new time;
by the chain rule (Faà di Bruno)::

    q̇    = q' ṡ
    q̈    = q'' ṡ² + q' s̈
    q⁽³⁾ = q''' ṡ³ + 3 q'' ṡ s̈ + q' s⁽³⁾
    q⁽⁴⁾ = q'''' ṡ⁴ + 6 q''' ṡ² s̈ + q'' (3 s̈² + 4 ṡ s⁽³⁾) + q' s⁽⁴⁾

Weighting ṡ, s̈, s⁽³⁾, s⁽⁴⁾ by 1, 2, 3, 4, every quantity the elastic model needs is, at a path
point s, a polynomial of weighted degree ≤ 4 in the timing derivatives. There are twelve such
monomials (:data:`MONOMIALS`)::

    1;  ṡ;  ṡ², s̈;  ṡ³, ṡ s̈, s⁽³⁾;  ṡ⁴, ṡ² s̈, s̈², ṡ s⁽³⁾, s⁽⁴⁾

and their coefficient vectors depend on s alone. This one polynomial contains the paper's
λ-polynomial (uniform timing ṡ = λ/T0, the rest zero: the block of weight h is Aₕ λʰ/T0ʰ)
and the rigid a(s) s̈ + b(s) ṡ² + c(s) of time-optimal path tracking.

The coefficients are identified exactly from the core's dynamics (:func:`dynamics_jets` and
:func:`lambda_polynomials` at λ = 1) evaluated at twelve fixed timing-derivative vectors; the
12 × 12 design matrix is the same at every sample, so one small inverse serves all of them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import choice, finite_array
from ..errors import InputError
from ..jets import dynamics_jets
from ..model import ElasticRobot
from ..polynomials import MODELS, LambdaPolynomials, lambda_polynomials, polyval
from ..quantities import NAMES, QUANTITIES
from ..trajectory import ORDER, Trajectory, chain_rule, check_times

__all__ = [
    "MONOMIALS",
    "MONOMIAL_NAMES",
    "WEIGHTS",
    "TimingPolynomials",
    "chain_rule",
    "direct_quantities",
    "monomial_gradient",
    "monomial_values",
    "path_derivatives",
    "timing_polynomials",
]

#: Exponents of (ṡ, s̈, s⁽³⁾, s⁽⁴⁾) of the twelve monomials, in weighted-degree order.
MONOMIALS: tuple[tuple[int, int, int, int], ...] = (
    (0, 0, 0, 0),
    (1, 0, 0, 0),
    (2, 0, 0, 0),
    (0, 1, 0, 0),
    (3, 0, 0, 0),
    (1, 1, 0, 0),
    (0, 0, 1, 0),
    (4, 0, 0, 0),
    (2, 1, 0, 0),
    (0, 2, 0, 0),
    (1, 0, 1, 0),
    (0, 0, 0, 1),
)


#: Weighted degree of each monomial (ṡ weighs 1, s̈ 2, s⁽³⁾ 3, s⁽⁴⁾ 4).
WEIGHTS = np.array([a + 2 * b + 3 * c + 4 * d for a, b, c, d in MONOMIALS])


#: Readable names of the monomials.
MONOMIAL_NAMES = ("1", "ṡ", "ṡ²", "s̈", "ṡ³", "ṡs̈", "s⁽³⁾", "ṡ⁴", "ṡ²s̈", "s̈²", "ṡs⁽³⁾", "s⁽⁴⁾")


# Twelve timing-derivative vectors (ṡ, s̈, s⁽³⁾, s⁽⁴⁾) on which the monomials are unisolvent:
# pure ṡ at 0, ±1, ±2 (the five powers of ṡ), s̈ at ±1 with ṡ = 0, ±1 (the s̈ terms), s⁽³⁾ with
# ṡ = 0, 1, and s⁽⁴⁾ alone. Small integers keep the design matrix well conditioned.
_DESIGN = np.array(
    [
        [0, 0, 0, 0],
        [1, 0, 0, 0],
        [-1, 0, 0, 0],
        [2, 0, 0, 0],
        [-2, 0, 0, 0],
        [0, 1, 0, 0],
        [0, -1, 0, 0],
        [1, 1, 0, 0],
        [-1, 1, 0, 0],
        [0, 0, 1, 0],
        [1, 0, 1, 0],
        [0, 0, 0, 1],
    ],
    dtype=float,
)


def _timing_array(timing: np.ndarray) -> np.ndarray:
    """``timing`` as floats, checked to be (ṡ, s̈, s⁽³⁾, s⁽⁴⁾) along its first axis."""
    x = np.asarray(timing, dtype=float)
    if x.shape[:1] != (4,):
        raise InputError(f"timing: expected shape (4, ...), got {x.shape}")
    return x


def monomial_values(timing: np.ndarray) -> np.ndarray:
    """The twelve monomials at timing derivatives (ṡ, s̈, s⁽³⁾, s⁽⁴⁾).

    Parameters
    ----------
    timing : ndarray, shape (4, ...)
        ṡ, s̈, s⁽³⁾, s⁽⁴⁾.

    Returns
    -------
    ndarray, shape (..., 12)

    Examples
    --------
    >>> monomial_values(np.array([2.0, 3.0, 0.0, 0.0])).tolist()
    [1.0, 2.0, 4.0, 3.0, 8.0, 6.0, 0.0, 16.0, 12.0, 9.0, 0.0, 0.0]
    """
    x = _timing_array(timing)
    return np.stack(
        [x[0] ** a * x[1] ** b * x[2] ** c * x[3] ** d for a, b, c, d in MONOMIALS], axis=-1
    )


def monomial_gradient(timing: np.ndarray) -> np.ndarray:
    """Derivatives of the twelve monomials in (ṡ, s̈, s⁽³⁾, s⁽⁴⁾).

    Parameters
    ----------
    timing : ndarray, shape (4, ...)
        ṡ, s̈, s⁽³⁾, s⁽⁴⁾ at which to differentiate.

    Returns
    -------
    ndarray, shape (..., 12, 4)
        Entry [..., m, k] is ∂(monomial m)/∂(derivative k + 1) (see :func:`monomial_values`).

    Examples
    --------
    >>> monomial_gradient(np.array([2.0, 3.0, 0.0, 0.0]))[8].tolist()  # ṡ² s̈
    [12.0, 4.0, 0.0, 0.0]
    """
    x = _timing_array(timing)
    out = np.zeros((*x.shape[1:], len(MONOMIALS), 4))
    for m, exps in enumerate(MONOMIALS):
        for k, e in enumerate(exps):
            if e:  # e x_k^(e-1) times the other factors (no division: x_k may be 0)
                lower = [f - (j == k) for j, f in enumerate(exps)]
                out[..., m, k] = e * np.prod([x[j] ** f for j, f in enumerate(lower)], axis=0)
    return out


_DESIGN_INV = np.linalg.inv(monomial_values(_DESIGN.T))


def direct_quantities(robot: ElasticRobot, derivs: np.ndarray, model: str) -> dict:
    """Every limited quantity of a motion from its time derivatives, by the core's dynamics.

    Parameters
    ----------
    robot : ElasticRobot
    derivs : ndarray, shape (5, S, n)
        q and its first four time derivatives.
    model : {"elastic", "rigid"}

    Returns
    -------
    dict of str to ndarray, shape (S, n)
        The fields of :class:`~dynscale.polynomials.LambdaPolynomials` at λ = 1 (motor torque
        u, transmission torque, deflection, motor velocity θ̇, q̇, q̈, q⁽³⁾).
    """
    model = choice("model", model, MODELS)
    poly = lambda_polynomials(robot, derivs, dynamics_jets(robot, derivs), model)
    return {name: polyval(getattr(poly, name), 1.0) for name in NAMES}


@dataclass(frozen=True, eq=False)
class TimingPolynomials:
    """Coefficients in the twelve timing monomials of the quantities a limit can bound.

    One field per row of :data:`dynscale.quantities.QUANTITIES`.

    The attribute names are those of :class:`~dynscale.polynomials.LambdaPolynomials`, so
    every :class:`~dynscale.limits.Limit` turns these into inequality rows with twelve
    coefficients (``limit.rows(poly, s)``). Every array has shape (S, n, 12), in the order
    of :data:`MONOMIALS`.

    Attributes
    ----------
    model : {"elastic", "rigid"}
    s : ndarray, shape (S,)
        Path points.
    torque, transmission_torque, deflection, motor_velocity : ndarray
    link_velocity, link_acceleration, link_jerk : ndarray
    """

    model: str
    s: np.ndarray
    torque: np.ndarray
    transmission_torque: np.ndarray
    deflection: np.ndarray
    motor_velocity: np.ndarray
    link_velocity: np.ndarray
    link_acceleration: np.ndarray
    link_jerk: np.ndarray

    def evaluate(self, name: str, timing: np.ndarray) -> np.ndarray:
        """Quantity ``name`` at timing derivatives (4, S) given at every path point, (S, n)."""
        coeffs = getattr(self, choice("name", name, NAMES))
        return np.einsum("snm,sm->sn", coeffs, monomial_values(np.asarray(timing)))

    def uniform(self, duration: float) -> LambdaPolynomials:
        """The λ-polynomials of the uniform timing s = λ t / duration (weights collapsed).

        Parameters
        ----------
        duration : float
            T0, the time the path was read over.
        """
        scale = duration ** -WEIGHTS.astype(float)
        pure = [i for i, (a, b, c, d) in enumerate(MONOMIALS) if b == c == d == 0]
        out = {
            q.name: (getattr(self, q.name)[..., pure] * scale[pure])[..., : q.width(self.model)]
            for q in QUANTITIES
        }
        return LambdaPolynomials(self.model, **out)


def timing_polynomials(
    robot: ElasticRobot, path: np.ndarray, model: str = "elastic", *, s: np.ndarray | None = None
) -> TimingPolynomials:
    """Twelve-monomial coefficients of every limited quantity at the path points.

    Parameters
    ----------
    robot : ElasticRobot
    path : ndarray, shape (5, S, n)
        Path derivatives q(s), q', q'', q''', q'''' (see :func:`path_derivatives`).
    model : {"elastic", "rigid"}
    s : ndarray, shape (S,), optional
        The path points, stored for the limits whose bounds depend on s.

    Returns
    -------
    TimingPolynomials

    Examples
    --------
    >>> from dynscale import RestToRest, planar_2r
    >>> traj = RestToRest(np.radians([-90, 0]), np.radians([30, 60]), 1.0)
    >>> poly = timing_polynomials(planar_2r(), path_derivatives(traj, np.linspace(0, 1, 5)))
    >>> poly.torque.shape
    (5, 2, 12)
    """
    model = choice("model", model, MODELS)
    p = np.asarray(path, dtype=float)
    if p.ndim != 3 or p.shape[0] != ORDER + 1 or p.shape[2] != robot.dof:
        raise InputError(f"path: expected shape (5, S, {robot.dof}), got {p.shape}")
    samples = p.shape[1]
    k = _DESIGN.shape[0]
    # All twelve design evaluations in one vectorized pass: samples × designs stacked.
    tiled = np.repeat(p, k, axis=1)
    timing = np.tile(_DESIGN.T, (1, samples))
    values = direct_quantities(robot, chain_rule(tiled, timing), model)
    out = {}
    for name, v in values.items():
        v = v.reshape(samples, k, robot.dof)
        out[name] = np.einsum("mk,skn->snm", _DESIGN_INV, v)
    s_arr = np.linspace(0.0, 1.0, samples) if s is None else finite_array("s", s, (samples,))
    return TimingPolynomials(model, s_arr, **out)


def path_derivatives(trajectory: Trajectory, s: object) -> np.ndarray:
    """The trajectory read as a path: q(s) = q(s T0) and dᵏq/dsᵏ = T0ᵏ q⁽ᵏ⁾(s T0).

    Parameters
    ----------
    trajectory : Trajectory
        Duration T0.
    s : array_like, shape (S,)
        Path points in [0, 1].

    Returns
    -------
    ndarray, shape (5, S, n)
    """
    duration = float(trajectory.duration)
    s_arr = check_times(s, 1.0)
    derivs = np.asarray(trajectory.derivatives(s_arr * duration), dtype=float)
    return derivs * (duration ** np.arange(ORDER + 1))[:, None, None]
