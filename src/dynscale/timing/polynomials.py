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

A nonlinear spring δ = φ(τ_L) of degree d (3 or 5) has more monomials
(:func:`monomial_table`). The spring torque τ_L = g + Fq q̇ + τ has those of weight ≤ 2
(1, ṡ, ṡ², s̈), τ̇_L those of weight 1 to 3 and τ̈_L those of weight 2 to 4; then

    θ − q = φ(τ_L)                         products of d factors τ_L         weight ≤ 2d
    θ̇ = q̇ + φ'(τ_L) τ̇_L                   d − 1 factors τ_L, one τ̇_L        weight ≤ 2d + 1
    u = τ_L + J (q̈ + φ'(τ_L) τ̈_L + φ''(τ_L) τ̇_L²) + Fθ θ̇                   weight ≤ 2d + 2

so s⁽³⁾ enters at most squared, s⁽⁴⁾ at most once and never with s⁽³⁾: 50 monomials for
a cubic φ (of the 53 of weight ≤ 8) and 120 for a quintic (of the 155 of weight ≤ 12), the
twelve first. Their coefficients are products formed exactly in that basis (the core's
:func:`~dynscale.polynomials.spring_polynomials`, the same formulas as the λ-polynomials)
from the twelve-monomial coefficients of τ_L, τ̇_L, τ̈_L, q̇ and q̈.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np

from .._checks import choice, finite_array
from .._problem import sample_derivatives
from ..coulomb import without_coulomb
from ..errors import InputError
from ..jets import DynamicsJets, dynamics_jets
from ..model import ElasticRobot
from ..polynomials import (
    MODELS,
    LambdaPolynomials,
    lambda_polynomials,
    polyval,
    spring_polynomials,
    without_roundoff,
)
from ..quantities import NAMES, QUANTITIES
from ..trajectory import ORDER, Trajectory, chain_rule, check_times

__all__ = [
    "MONOMIALS",
    "MONOMIAL_NAMES",
    "WEIGHTS",
    "Exponents",
    "TimingPolynomials",
    "chain_rule",
    "design_derivatives",
    "direct_quantities",
    "monomial_gradient",
    "monomial_table",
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

#: A table of monomials: the exponents of (ṡ, s̈, s⁽³⁾, s⁽⁴⁾) of each.
Exponents = tuple[tuple[int, int, int, int], ...]


def _weight(e: tuple[int, ...]) -> int:
    return e[0] + 2 * e[1] + 3 * e[2] + 4 * e[3]


def _products(a: set, b: set) -> set:
    return {tuple(x + y for x, y in zip(p, q, strict=True)) for p in a for q in b}


def _power(a: set, k: int) -> set:
    out = {(0, 0, 0, 0)}
    for _ in range(k):
        out = _products(out, a)
    return out


@cache
def monomial_table(compliance_degree: int = 1) -> Exponents:
    """Exponents of (ṡ, s̈, s⁽³⁾, s⁽⁴⁾) of the monomials of every limited quantity for
    springs whose compliance φ has degree ``compliance_degree`` (1, 3 or 5).

    The twelve :data:`MONOMIALS` first (a linear spring's, and the rigid model's), then
    the products of a nonlinear spring (see the module) by weighted degree. The one source
    of the monomials of a row table: its coefficient axis is in this order.

    Examples
    --------
    >>> [len(monomial_table(d)) for d in (1, 3, 5)]
    [12, 50, 120]
    >>> monomial_table(3)[12:15]
    ((5, 0, 0, 0), (3, 1, 0, 0), (1, 2, 0, 0))
    """
    if compliance_degree not in (1, 3, 5):
        raise InputError(f"compliance_degree: expected 1, 3 or 5, got {compliance_degree!r}")
    if compliance_degree == 1:
        return MONOMIALS
    d = compliance_degree
    spring = {m for m in MONOMIALS if _weight(m) <= 2}  # τ_L
    rate = {m for m in MONOMIALS if 1 <= _weight(m) <= 3}  # τ̇_L
    accel = {m for m in MONOMIALS if 2 <= _weight(m) <= 4}  # τ̈_L
    terms = (
        _power(spring, d)  # φ(τ_L)
        | _products(_power(spring, d - 1), rate | accel)  # φ'(τ_L) τ̇_L, φ'(τ_L) τ̈_L
        | _products(_power(spring, d - 2), _products(rate, rate))  # φ''(τ_L) τ̇_L²
    )
    extra = sorted(terms - set(MONOMIALS), key=lambda e: (_weight(e), e[::-1]))
    return MONOMIALS + tuple(extra)


def _table_degree(monomials: Exponents) -> int:
    """The compliance degree of a table of :func:`monomial_table` (weight 2d + 2 at most)."""
    return (max(_weight(e) for e in monomials) - 2) // 2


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


def monomial_values(timing: np.ndarray, monomials: Exponents = MONOMIALS) -> np.ndarray:
    """The monomials at timing derivatives (ṡ, s̈, s⁽³⁾, s⁽⁴⁾).

    Parameters
    ----------
    timing : ndarray, shape (4, ...)
        ṡ, s̈, s⁽³⁾, s⁽⁴⁾.
    monomials : tuple of exponents
        A table of :func:`monomial_table` (M of them); the twelve :data:`MONOMIALS` by default.

    Returns
    -------
    ndarray, shape (..., M)

    Examples
    --------
    >>> monomial_values(np.array([2.0, 3.0, 0.0, 0.0])).tolist()
    [1.0, 2.0, 4.0, 3.0, 8.0, 6.0, 0.0, 16.0, 12.0, 9.0, 0.0, 0.0]
    """
    x = _timing_array(timing)
    powers = _powers(x, monomials)
    return np.stack([_monomial(powers, exps, x.shape[1:]) for exps in monomials], axis=-1)


def _powers(x: np.ndarray, monomials: Exponents) -> list[list[np.ndarray]]:
    """x_k^e for each derivative k and e = 1 … its largest exponent in ``monomials`` (entry
    e - 1), by repeated products: exact to a rounding each, and the same on every CPU
    (numpy's ``power`` is vectorized differently by CPU: its last bits differed between
    AVX-512 and AVX2 machines)."""
    top = np.max(np.asarray(monomials, dtype=int), axis=0) if len(monomials) else np.zeros(4, int)
    out = []
    for k in range(4):
        row = [x[k]]
        for _ in range(2, int(top[k]) + 1):
            row.append(row[-1] * x[k])
        out.append(row)
    return out


def _monomial(powers: list[list[np.ndarray]], exps: tuple[int, ...], shape: tuple) -> np.ndarray:
    """The monomial of exponents ``exps`` from the table of :func:`_powers`."""
    term = None
    for k, e in enumerate(exps):
        if e:
            term = powers[k][e - 1] if term is None else term * powers[k][e - 1]
    return np.ones(shape) if term is None else term


def monomial_gradient(timing: np.ndarray, monomials: Exponents = MONOMIALS) -> np.ndarray:
    """Derivatives of the monomials in (ṡ, s̈, s⁽³⁾, s⁽⁴⁾).

    Parameters
    ----------
    timing : ndarray, shape (4, ...)
        ṡ, s̈, s⁽³⁾, s⁽⁴⁾ at which to differentiate.
    monomials : tuple of exponents
        As for :func:`monomial_values` (M of them).

    Returns
    -------
    ndarray, shape (..., M, 4)
        Entry [..., m, k] is ∂(monomial m)/∂(derivative k + 1) (see :func:`monomial_values`).

    Examples
    --------
    >>> monomial_gradient(np.array([2.0, 3.0, 0.0, 0.0]))[8].tolist()  # ṡ² s̈
    [12.0, 4.0, 0.0, 0.0]
    """
    x = _timing_array(timing)
    powers = _powers(x, monomials)
    out = np.zeros((*x.shape[1:], len(monomials), 4))
    for m, exps in enumerate(monomials):
        for k, e in enumerate(exps):
            if e:  # e x_k^(e-1) times the other factors (no division: x_k may be 0)
                lower = tuple(f - (j == k) for j, f in enumerate(exps))
                out[..., m, k] = e * _monomial(powers, lower, x.shape[1:])
    return out


_DESIGN_INV = np.linalg.inv(monomial_values(_DESIGN.T))


def direct_quantities(
    robot: ElasticRobot, derivs: np.ndarray, model: str, *, jets: DynamicsJets | None = None
) -> dict:
    """Every limited quantity of a motion from its time derivatives, by the core's dynamics.

    Parameters
    ----------
    robot : ElasticRobot
    derivs : ndarray, shape (5, S, n)
        q and its first four time derivatives.
    model : {"elastic", "rigid"}
    jets : DynamicsJets, optional
        :func:`~dynscale.jets.dynamics_jets` of these derivatives, computed already (for
        robots of the same links, e.g. the vertex models of a box at one payload mass).

    Returns
    -------
    dict of str to ndarray, shape (S, n)
        The fields of :class:`~dynscale.polynomials.LambdaPolynomials` at λ = 1 (motor torque
        u, transmission torque, deflection, motor velocity θ̇, q̇, q̈, q⁽³⁾).
    """
    model = _undamped_model(robot, model)
    if jets is None:
        jets = dynamics_jets(robot, derivs)
    poly = lambda_polynomials(robot, derivs, jets, model)
    return {name: polyval(getattr(poly, name), 1.0) for name in NAMES}


def _undamped_model(robot: ElasticRobot, model: object) -> str:
    """The model, checked; the elastic one refused for dampers, whose deflection is a
    filter of the timing's past, not a polynomial in its local derivatives."""
    model = choice("model", model, MODELS)
    if model == "elastic" and np.any(robot.damping):
        raise InputError(
            "damping: expected 0 (no damper) for the elastic model's timing rows "
            "(dynscale.damping models the damped joints under uniform scaling only)",
            field="damping",
        )
    return model


@dataclass(frozen=True, eq=False)
class TimingPolynomials:
    """Coefficients in the timing monomials of the quantities a limit can bound.

    One field per row of :data:`dynscale.quantities.QUANTITIES`.

    The attribute names are those of :class:`~dynscale.polynomials.LambdaPolynomials`, so
    every :class:`~dynscale.limits.Limit` turns these into inequality rows with one
    coefficient per monomial (``limit.rows(poly, s)``). Every array has shape (S, n, M), in
    the order of ``monomials``.

    Attributes
    ----------
    model : {"elastic", "rigid"}
    s : ndarray, shape (S,)
        Path points.
    torque, transmission_torque, deflection, motor_velocity : ndarray
    link_velocity, link_acceleration, link_jerk : ndarray
    monomials : tuple of exponents
        The table of :func:`monomial_table` (M monomials): the twelve :data:`MONOMIALS`
        unless the elastic model has nonlinear springs.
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
    monomials: Exponents = MONOMIALS

    def evaluate(self, name: str, timing: np.ndarray) -> np.ndarray:
        """Quantity ``name`` at timing derivatives (4, S) given at every path point, (S, n)."""
        coeffs = getattr(self, choice("name", name, NAMES))
        values = monomial_values(np.asarray(timing), self.monomials)
        return np.einsum("snm,sm->sn", coeffs, values)

    def uniform(self, duration: float) -> LambdaPolynomials:
        """The λ-polynomials of the uniform timing s = λ t / duration (weights collapsed).

        Parameters
        ----------
        duration : float
            T0, the time the path was read over.
        """
        # The pure powers of ṡ, in ascending order: ṡʰ = (λ/T0)ʰ.
        pure = sorted((e[0], i) for i, e in enumerate(self.monomials) if not any(e[1:]))
        index = [i for _, i in pure]
        scale = duration ** -np.array([a for a, _ in pure], dtype=float)
        degree = _table_degree(self.monomials)
        out = {
            q.name: (getattr(self, q.name)[..., index] * scale)[..., : q.width(self.model, degree)]
            for q in QUANTITIES
        }
        return LambdaPolynomials(self.model, **out)


def timing_polynomials(
    robot: ElasticRobot,
    path: np.ndarray,
    model: str = "elastic",
    *,
    s: np.ndarray | None = None,
    jets: DynamicsJets | None = None,
    design: np.ndarray | None = None,
) -> TimingPolynomials:
    """Coefficients in the timing monomials of every limited quantity at the path points.

    Parameters
    ----------
    robot : ElasticRobot
    path : ndarray, shape (5, S, n)
        Path derivatives q(s), q', q'', q''', q'''' (see :func:`path_derivatives`).
    model : {"elastic", "rigid"}
    s : ndarray, shape (S,), optional
        The path points, stored for the limits whose bounds depend on s.
    jets : DynamicsJets, optional
        :func:`~dynscale.jets.dynamics_jets` of the robot's links at
        :func:`design_derivatives` of the path, computed already (the vertex models of a
        parameter box share them per payload mass); linear springs only.
    design : ndarray, shape (5, S·12, n), optional
        :func:`design_derivatives` of the path, computed already (the vertex models of a
        box share them).

    Returns
    -------
    TimingPolynomials
        In the twelve :data:`MONOMIALS`, or for the elastic model of a robot with nonlinear
        springs in the ``monomial_table(robot.compliance_degree)``. Without the robot's
        Coulomb friction, which is no polynomial in the timing (its sign is the motion's):
        :mod:`dynscale.timing.coulomb` adds it to the rows.

    Examples
    --------
    >>> from dynscale import RestToRest, planar_2r
    >>> traj = RestToRest(np.radians([-90, 0]), np.radians([30, 60]), 1.0)
    >>> poly = timing_polynomials(planar_2r(), path_derivatives(traj, np.linspace(0, 1, 5)))
    >>> poly.torque.shape
    (5, 2, 12)
    """
    model = _undamped_model(robot, model)
    robot = without_coulomb(robot)  # its identification would take sign(q̇) for a monomial
    p = np.asarray(path, dtype=float)
    if p.ndim != 3 or p.shape[0] != ORDER + 1 or p.shape[2] != robot.dof:
        raise InputError(f"path: expected shape (5, S, {robot.dof}), got {p.shape}")
    samples = p.shape[1]
    s_arr = np.linspace(0.0, 1.0, samples) if s is None else finite_array("s", s, (samples,))
    derivs = design_derivatives(p) if design is None else design
    if model == "elastic" and robot.compliance_degree > 1:
        return _spring_timing(robot, p, derivs, s_arr)
    values = direct_quantities(robot, derivs, model, jets=jets)
    out: dict[str, Any] = {name: _identify(v, samples) for name, v in values.items()}
    return TimingPolynomials(model, s_arr, **out)


def design_derivatives(path: np.ndarray) -> np.ndarray:
    """The time derivatives (5, S·12, n) at which :func:`timing_polynomials` evaluates the
    dynamics: the path derivatives (5, S, n) under each of the twelve design timings, all
    in one vectorized pass (samples × designs stacked)."""
    p = np.asarray(path, dtype=float)
    tiled = np.repeat(p, _DESIGN.shape[0], axis=1)
    return chain_rule(tiled, np.tile(_DESIGN.T, (1, p.shape[1])))


def _identify(values: np.ndarray, samples: int) -> np.ndarray:
    """Twelve-monomial coefficients (S, n, 12) of values at the design vectors (S·12, n)."""
    v = values.reshape(samples, _DESIGN.shape[0], -1)
    return np.einsum("mk,skn->snm", _DESIGN_INV, v)


def _spring_timing(
    robot: ElasticRobot, path: np.ndarray, derivs: np.ndarray, s: np.ndarray
) -> TimingPolynomials:
    """The elastic model's coefficients for nonlinear springs (see the module).

    τ_L, τ̇_L and τ̈_L are identified at the design vectors, and their coefficients outside
    their monomials (round-off of the identification) set to 0, so that their products stay
    in the table; q̇ and q̈ are the chain rule's, exactly.
    """
    table = monomial_table(robot.compliance_degree)
    samples, weight = path.shape[1], np.array([_weight(e) for e in MONOMIALS])
    jets = without_roundoff(robot, derivs, dynamics_jets(robot, derivs))
    tau, grav, fq = jets.inertial, jets.gravity, robot.link_friction

    def fit(values: np.ndarray, low: int, high: int) -> np.ndarray:
        return np.where((weight >= low) & (weight <= high), _identify(values, samples), 0.0)

    spring = fit(grav[0] + fq * derivs[1] + tau[0], 0, 2)  # τ_L
    rate = fit(grav[1] + fq * derivs[2] + tau[1], 1, 3)  # τ̇_L
    accel = fit(grav[2] + fq * derivs[3] + tau[2], 2, 4)  # τ̈_L
    p1, p2, p3 = path[1], path[2], path[3]
    link = [np.zeros((*p1.shape, len(MONOMIALS))) for _ in range(3)]
    link[0][..., 1] = p1  # q̇ = q' ṡ
    link[1][..., 2], link[1][..., 3] = p2, p1  # q̈ = q'' ṡ² + q' s̈
    link[2][..., 4], link[2][..., 5], link[2][..., 6] = p3, 3.0 * p2, p1  # q⁽³⁾
    phi, velocity, torque = spring_polynomials(
        robot, spring, rate, accel, (link[0], link[1]), _product(table)
    )
    out = {
        "torque": torque,
        "transmission_torque": spring,
        "deflection": phi,
        "motor_velocity": velocity,
        "link_velocity": link[0],
        "link_acceleration": link[1],
        "link_jerk": link[2],
    }
    full: dict[str, Any] = {name: _widened(v, len(table)) for name, v in out.items()}
    return TimingPolynomials("elastic", s, **full, monomials=table)


def _widened(x: np.ndarray, width: int) -> np.ndarray:
    """Coefficients (..., k) padded with zeros to (..., width)."""
    out = np.zeros((*x.shape[:-1], width))
    out[..., : x.shape[-1]] = x
    return out


def _product(table: Exponents) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """The product of two coefficient arrays (..., a), (..., b) over the first a, b monomials
    of ``table``, as (..., len(table)).

    Terms with a factor that is zero at every sample are skipped; a nonzero product outside
    the table would be a table that misses a monomial of the formulas: an error (a bug),
    never dropped.
    """
    where = {e: i for i, e in enumerate(table)}

    def times(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        out = np.zeros((*np.broadcast_shapes(x.shape[:-1], y.shape[:-1]), len(table)))
        xs = [i for i in range(x.shape[-1]) if np.any(x[..., i])]
        ys = [j for j in range(y.shape[-1]) if np.any(y[..., j])]
        for i in xs:
            for j in ys:
                e = tuple(a + b for a, b in zip(table[i], table[j], strict=True))
                if e not in where:
                    raise RuntimeError(f"monomial_table: the product {e} is missing (a bug)")
                out[..., where[e]] += x[..., i] * y[..., j]
        return out

    return times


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
    derivs = sample_derivatives(trajectory, s_arr * duration)
    return derivs * (duration ** np.arange(ORDER + 1))[:, None, None]
