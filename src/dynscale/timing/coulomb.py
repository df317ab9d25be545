"""Coulomb friction in the timing rows: Fc,q sign(q̇) and Fc,θ sign(θ̇) along a path.

The timing monomials of :mod:`dynscale.timing.polynomials` hold the friction-free quantities;
the friction is added to their constant term (monomial 1), in u, the spring torque τ_L and
the deflection τ_L / K, as the core adds it to the λ⁰ coefficient (:mod:`dynscale.coulomb`).

*Link side (exact).* Along the path q(s) with ṡ > 0, sign(q̇) = sign(q' ṡ) = sign(q'(s)): a
constant per table point, known from the path alone. Where the path itself is at rest
(q'(s) = 0 at an inner point: a stop, or the reversal the rigid model takes) the static
friction can take any value in [−Fc,q, Fc,q]. The ends of a rest-to-rest timing are at
rest too (ṡ = 0, every derivative 0): there the rows are the constant terms alone, checked
at both extremes once (:func:`rest_table`), and the table takes the sign of the motion that
leaves or reaches them (:func:`~dynscale.coulomb.breakaway_signs`), so that its splines in s
see no step there. A joint whose q'(s) changes sign is refused in the elastic model, by the
core's :func:`~dynscale.coulomb.check_reversals` (the motor position would have to jump).

*Motor side.* In the rigid model θ̇ = q̇: the link's sign, exact. In the elastic model
θ̇ = q̇ + τ̇_L / K depends on the timing; the rows hold for both u + Fc,θ and u − Fc,θ
(valid whatever the sign: conservative) except where a sign of θ̇ is given
(``motor_sign``: the driver's signed rows, taken from the last level's solution by
:func:`motor_signs` and re-checked after the solve); docs/theory.md says what each costs in T.

A row is linear in the friction values and they enter every row through u (or τ_L) with
the same coefficient, so it holds for every value of the box [−Fc,q, Fc,q] × [−Fc,θ, Fc,θ]
exactly when it holds at the two corners "all high" and "all low" (:func:`coulomb_variants`):
the table has those rows twice where they differ. The dense check of a motion, the core's
certificate and the simulation take the friction exactly (:func:`coulomb_ratio`: the sign
of the motion's q̇ and θ̇, both extremes where one is at rest).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from ..coulomb import breakaway_signs, coulomb_values, has_coulomb
from ..jets import DynamicsJets
from ..limits import Limit, limit_ratio
from ..model import ElasticRobot
from ..polynomials import (
    LambdaPolynomials,
    at_rest,
    lambda_polynomials,
    link_coulomb_term,
    motor_coulomb_torque,
)
from .polynomials import TimingPolynomials, monomial_values

__all__ = [
    "RAMP",
    "SIGN_MARGIN",
    "SIGN_SPREAD",
    "coulomb_ratio",
    "coulomb_variants",
    "kinetic_torque",
    "motor_signs",
    "motor_velocity_at",
    "path_signs",
    "sign_band",
]


def path_signs(slope: np.ndarray, *, rest: bool = False) -> np.ndarray:
    """sign(q̇) = sign(q'(s)) at path points (S, n) where ṡ > 0: 0 (either) where the path is
    at rest, except at its two ends, which take the sign of the motion that leaves or
    reaches them; all 0 with ``rest`` (the timing at rest).

    Examples
    --------
    >>> path_signs(np.array([[0.0], [1.0], [0.0], [-2.0], [0.0]]))[:, 0].tolist()
    [1.0, 1.0, 0.0, -1.0, -1.0]
    """
    if rest:
        return np.zeros(slope.shape)
    sign = np.where(at_rest(slope), 0.0, np.sign(slope))
    sign[[0, -1]] = breakaway_signs(slope)[[0, -1]]
    return sign


#: Table points over which the friction's band narrows from [−Fc, Fc] to its sign beside a
#: point where the sign is not known: a ramp, not a step, for the table's cubic splines in s,
#: inside the known region, so the band still holds the friction. Measured on Case I with
#: Fc,θ = (5, 2.5) N·m, signed rows: with 8 points (a steep ramp, whose splines the
#: exchange rounds kept finding violated) the 24-interval level took 217 IPOPT iterations
#: and 9.6 s, with 40 points 107 and 6.3 s (three levels: 10.4 s of CPU in all).
RAMP = 40


def sign_band(sign: np.ndarray, ramp: int = RAMP) -> tuple[np.ndarray, np.ndarray]:
    """The (low, high) band ⊂ [−1, 1] that holds sign(v) at table points (S, n) whose sign is
    known (±1) or not (0): [−1, 1] where not, narrowing linearly over ``ramp`` points to
    the sign beside them.

    Examples
    --------
    >>> low, high = sign_band(np.array([[0.0], [1.0], [1.0], [1.0]]), ramp=2)
    >>> low[:, 0].tolist(), high[:, 0].tolist()
    ([-1.0, 0.0, 1.0, 1.0], [1.0, 1.0, 1.0, 1.0])
    """
    index = np.arange(sign.shape[0])
    dist = np.full(sign.shape, np.inf)
    for j in range(sign.shape[1]):
        unknown = np.flatnonzero(sign[:, j] == 0)
        if unknown.size:  # the distance to the nearest unknown point, left or right
            pos = np.searchsorted(unknown, index)
            left = unknown[np.maximum(pos - 1, 0)]
            right = unknown[np.minimum(pos, unknown.size - 1)]
            dist[:, j] = np.minimum(np.abs(index - left), np.abs(index - right))
    w = np.clip(dist / ramp, 0.0, 1.0)
    return np.where(sign > 0, 2.0 * w - 1.0, -1.0), np.where(sign < 0, 1.0 - 2.0 * w, 1.0)


def _extremes(amplitude: np.ndarray, sign: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The friction's high and low value at each point: Fc times the sign's band."""
    low, high = sign_band(sign)
    return amplitude * high, amplitude * low


def coulomb_variants(
    robot: ElasticRobot,
    poly: TimingPolynomials,
    *,
    rest: bool = False,
    motor_sign: np.ndarray | None = None,
) -> tuple[TimingPolynomials, TimingPolynomials]:
    """The friction-free timing polynomials with the friction at its high and at its low
    extreme at every point (see the module); ``rest``: every point at rest (both extremes).

    ``motor_sign`` (S, n) is sign(θ̇) of the elastic model where it is known (±1; 0 where
    not: both extremes, the default everywhere); the rigid model's is the link's.
    """
    link_sign = path_signs(poly.link_velocity[..., 1], rest=rest)  # the coefficient q' of ṡ
    if poly.model == "rigid":  # θ̇ = q̇
        motor_sign = link_sign
    elif motor_sign is None or rest:
        motor_sign = np.zeros(link_sign.shape)
    link = _extremes(robot.link_coulomb, link_sign)
    motor = _extremes(robot.motor_coulomb, motor_sign)
    return _with_friction(poly, link[0], motor[0], robot), _with_friction(
        poly, link[1], motor[1], robot
    )


#: sign(θ̇) of a law is taken as known at a table point when |θ̇| there and at its two
#: neighbours is above this fraction of the joint's largest |θ̇| (:func:`motor_signs`).
SIGN_MARGIN = 0.05


def motor_velocity_at(poly: TimingPolynomials, law: Any) -> np.ndarray:
    """θ̇ of a timing law at the table points of ``poly``, (S, n): Σ_m c_m(s) μ_m(ṡ, s̈, …)
    with the law's timing derivatives where σ(τ) = s."""
    tau = np.linspace(0.0, 1.0, 16 * poly.s.size + 1)
    sigma = np.maximum.accumulate(law.normalized(tau)[0])
    at = np.interp(poly.s, sigma, tau)  # the τ of each table point (σ is monotone)
    values = monomial_values(law.derivatives(at * law.duration)[1:], poly.monomials)
    return np.einsum("snm,sm->sn", poly.motor_velocity, values)


#: ... and at this many table points on either side. Measured on Case I with
#: Fc,θ = (5, 2.5) N·m: 16 points left more of the path at both extremes and took more
#: solves of the signed pass to settle than 1 (whose neighbours, with the band's ramp
#: beside every unknown point, already keep the rows off the crossings of 0).
SIGN_SPREAD = 1


def motor_signs(
    poly: TimingPolynomials, law: Any, margin: float = SIGN_MARGIN, spread: int = SIGN_SPREAD
) -> np.ndarray:
    """sign(θ̇) of a timing law at the table points of ``poly`` (S, n): ±1 where it is clearly
    away from 0 (|θ̇| > ``margin`` × its joint's largest, here and at the ``spread`` points
    on either side), else 0 (:func:`motor_velocity_at`)."""
    theta_dot = motor_velocity_at(poly, law)
    clear = np.abs(theta_dot) > margin * np.abs(theta_dot).max(axis=0, initial=0.0)
    sign = np.where(clear, np.sign(theta_dot), 0.0)
    size = sign.shape[0]
    same = np.ones(sign.shape, dtype=bool)
    for k in range(1, spread + 1):  # the same sign k points before and after
        same[k:] &= sign[k:] == sign[:-k]
        same[: size - k] &= sign[: size - k] == sign[k:]
    same[:spread] = same[size - spread :] = False  # the ends are at rest
    return np.where(same, sign, 0.0)


def _with_friction(
    poly: TimingPolynomials, link: np.ndarray, motor: np.ndarray, robot: ElasticRobot
) -> TimingPolynomials:
    """``poly`` with the friction values (S, n) added to the constant terms."""

    def plus(coeffs: np.ndarray, value: np.ndarray) -> np.ndarray:
        out = np.array(coeffs)
        out[..., 0] += value
        return out

    deflection = poly.deflection
    if poly.model == "elastic":
        deflection = plus(deflection, link / robot.stiffness)
    return replace(
        poly,
        torque=plus(poly.torque, link + motor),
        transmission_torque=plus(poly.transmission_torque, link),
        deflection=deflection,
    )


def kinetic_torque(
    values: LambdaPolynomials, robot: ElasticRobot, *, link: bool = False
) -> np.ndarray:
    """The motor torque of evaluated quantities (degree-0 polynomials,
    :func:`~dynscale.timing.rows.value_poly`) with the motion's kinetic Coulomb friction,
    (S, n): + Fc,θ sign(θ̇), and with ``link`` + Fc,q sign(q̇) (evaluated timing polynomials
    leave it out; the core's quantities have it), each 0 where its velocity is, as in the
    core's motion."""
    u = values.torque[..., 0]
    if not has_coulomb(robot):
        return u
    u = u + motor_coulomb_torque(values, robot, 1.0)
    return u + link_coulomb_term(values, robot) if link else u


def coulomb_ratio(
    robot: ElasticRobot,
    derivs: np.ndarray,
    jets: DynamicsJets,
    lims: tuple[Limit, ...],
    model: str,
    s: np.ndarray,
) -> np.ndarray:
    """Limit ratio of every row at samples of a motion with its exact Coulomb friction, (S, R)
    in the rows' order of :func:`~dynscale.timing.rows.rows_of`: the core's
    :func:`~dynscale.coulomb.coulomb_values` (sign(q̇), sign(θ̇); where one is zero, the
    static value farthest through the bounds)."""
    poly = lambda_polynomials(robot, derivs, jets, model)
    out = []
    for lim in lims:
        for block in lim.rows(poly, s):
            value = coulomb_values(block, poly, robot, 1.0)
            lower = np.broadcast_to(block.lower, value.shape)
            upper = np.broadcast_to(block.upper, value.shape)
            out.append(limit_ratio(value, lower, upper))
    return np.concatenate(out, axis=1)
