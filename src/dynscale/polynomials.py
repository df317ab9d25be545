"""λ-polynomials: every limited quantity as a polynomial in the uniform scaling factor.

Under uniform scaling τ = t/λ the h-th derivative of q is multiplied by λʰ, so each term of
the inverse dynamics scales with the power of its differential order. With τ = M q̈ + c
(degree 2), its derivatives τ̇ (3) and τ̈ (4), gravity g (0) and its derivatives ġ (1), g̈ (2),
the motor torque of the elastic model (Spong's reduced model) is

    u(λ) = g + λ A1 + λ² A2 + λ³ A3 + λ⁴ A4
    A1 = (Fq + Fθ) q̇ + Fθ K⁻¹ ġ
    A2 = τ + J q̈ + J K⁻¹ g̈ + Fθ K⁻¹ Fq q̈
    A3 = Fθ K⁻¹ τ̇ + J K⁻¹ Fq q⁽³⁾
    A4 = J K⁻¹ τ̈

and of the rigid model (K → ∞) u(λ) = g + λ (Fq + Fθ) q̇ + λ² (τ + J q̈).

A nonlinear spring, deflection δ = φ(τ_L) = c1 τ_L + c3 τ_L³ + c5 τ_L⁵ of the spring torque
τ_L = g + λ Fq q̇ + λ² τ (degree 2 in λ), keeps every quantity a polynomial in λ:

    θ − q = φ(τ_L)                                  degree 2d
    θ̇ = λ q̇ + φ'(τ_L) τ̇_L                          degree 2d + 1
    u = τ_L + J (λ² q̈ + φ'(τ_L) τ̈_L + φ''(τ_L) τ̇_L²) + Fθ θ̇      degree 2d + 2

with τ̇_L = λ ġ + λ² Fq q̈ + λ³ τ̇ and τ̈_L = λ² g̈ + λ³ Fq q⁽³⁾ + λ⁴ τ̈, d the degree of φ
(1, 3 or 5); these products are formed coefficient by coefficient. With d = 1 (c1 = 1/K)
they are the formulas above, which are computed as they are (the linear robots' numbers do
not change).
Link-side Coulomb friction Fc,q sign(q̇) does not depend on λ: it is added to the λ⁰
coefficients of u, K (θ − q) and θ − q by :func:`add_link_coulomb` (0 where the link is at
rest; motor-side Coulomb friction is not a polynomial in λ: see :mod:`dynscale.coulomb`).
All coefficient arrays are (samples, dof, degree + 1) in ascending powers of λ.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ._memory import mapped_zeros
from .jets import DynamicsJets
from .model import ElasticRobot
from .quantities import NAMES, QUANTITIES

__all__ = ["MODELS", "LambdaPolynomials", "Model", "lambda_polynomials", "polyval"]
# Shared with dynscale._problem and dynscale.uncertainty (not public): empty_polynomials,
# fill_polynomials, add_link_coulomb, without_roundoff; with dynscale.timing.polynomials:
# spring_polynomials; with dynscale.coulomb, motion and
# simulation: REST_RTOL, MIXED, at_rest, link_coulomb_term, switch_codes,
# motor_coulomb_torque.

#: The dynamics model: Spong's elastic-joint model, or the rigid one (K → ∞).
Model = Literal["elastic", "rigid"]
MODELS: tuple[Model, ...] = ("elastic", "rigid")


@dataclass(frozen=True, eq=False)
class LambdaPolynomials:
    """Coefficients in λ of the quantities a limit can bound, at every sample and joint.

    One field per row of :data:`dynscale.quantities.QUANTITIES` (its widths per model). The
    shapes below are those of linear springs; a nonlinear spring of degree d (3 or 5) widens
    the elastic model's torque to 2d + 3 coefficients, the deflection to 2d + 1 and the
    motor velocity to 2d + 2 (θ − q = φ(τ_L), θ̇ = q̇ + φ'(τ_L) τ̇_L).

    Attributes
    ----------
    model : {"elastic", "rigid"}
    torque : ndarray, shape (S, n, 5)
        Motor torque u: [g, A1, A2, A3, A4] (A3 = A4 = 0 for the rigid model), N·m.
    transmission_torque : ndarray, shape (S, n, 3)
        Torque through the joint spring, K (θ − q) = τ + Fq q̇ + g, N·m (the link-side torque
        also for the rigid model).
    deflection : ndarray, shape (S, n, 3)
        θ − q = K⁻¹ τ_L, rad (zero for the rigid model, the limit K → ∞).
    motor_velocity : ndarray, shape (S, n, 4)
        θ̇ = q̇ + K⁻¹ τ̇_L in the scaled time, rad/s (θ̇ = q̇ for the rigid model).
    link_velocity, link_acceleration, link_jerk : ndarray, shapes (S, n, 2), (S, n, 3), (S, n, 4)
        λ q̇, λ² q̈, λ³ q⁽³⁾.
    """

    model: str
    torque: np.ndarray
    transmission_torque: np.ndarray
    deflection: np.ndarray
    motor_velocity: np.ndarray
    link_velocity: np.ndarray
    link_acceleration: np.ndarray
    link_jerk: np.ndarray


#: Samples computed at once by fill_polynomials: the temporaries of a block stay in cache.
BLOCK_SAMPLES = 4096


def lambda_polynomials(
    robot: ElasticRobot, derivs: np.ndarray, jets: DynamicsJets, model: str
) -> LambdaPolynomials:
    """λ-polynomial coefficients of all limited quantities.

    Parameters
    ----------
    robot : ElasticRobot
    derivs : ndarray, shape (5, S, n)
        q and its first four derivatives at the samples.
    jets : DynamicsJets
        From :func:`dynscale.jets.dynamics_jets` on the same samples.
    model : {"elastic", "rigid"}
    """
    shape = derivs.shape[1:]
    out = empty_polynomials(shape[0], shape[1], model, robot.compliance_degree)
    fill_polynomials(out, 0, robot, derivs, jets)
    add_link_coulomb(out, robot)
    return out


#: A value at most this fraction of its largest magnitude over the samples (per joint) is
#: taken for zero when telling whether a joint is at rest (round-off of a velocity of 0).
REST_RTOL = 1e-12


def at_rest(x: np.ndarray) -> np.ndarray:
    """Where samples (S, n) of a velocity are zero: |x| ≤ REST_RTOL · max over S of |x|."""
    return np.abs(x) <= REST_RTOL * np.max(np.abs(x), axis=0, initial=0.0)


def link_coulomb_term(poly: LambdaPolynomials, robot: ElasticRobot) -> np.ndarray:
    """Fc,q sign(q̇) at the samples, (S, n), 0 where the link is at rest (:func:`at_rest`)."""
    qd = poly.link_velocity[..., 1]
    return robot.link_coulomb * np.where(at_rest(qd), 0.0, np.sign(qd))


MIXED = 2  # switch code of a θ̇ whose sign changes with λ


def switch_codes(vel: np.ndarray) -> np.ndarray:
    """Sign code of θ̇(λ) over λ > 0 at every sample and joint, (S, n): 1 or -1 when constant,
    0 when θ̇ ≡ 0 (at rest), 2 when it changes with λ (coefficients of both signs)."""
    zero = np.stack([at_rest(vel[..., h]) for h in range(vel.shape[-1])], axis=-1)
    v = np.where(zero, 0.0, vel)
    pos, neg = (v > 0).any(axis=-1), (v < 0).any(axis=-1)
    return np.select([pos & neg, pos, neg], [MIXED, 1, -1], 0).astype(np.int8)


def motor_coulomb_torque(poly: LambdaPolynomials, robot: ElasticRobot, lam: float) -> np.ndarray:
    """Fc,θ sign(θ̇) of the motion scaled by λ at the samples, (S, n), N·m (0 where θ̇ = 0)."""
    theta_dot = polyval(poly.motor_velocity, lam)
    rest = switch_codes(poly.motor_velocity) == 0
    return np.where(rest, 0.0, robot.motor_coulomb * np.sign(theta_dot))


def add_link_coulomb(out: LambdaPolynomials, robot: ElasticRobot) -> None:
    """Add Fc,q sign(q̇) to the λ⁰ coefficients of u, K (θ − q) and θ − q (of all samples at
    once: whether a joint is at rest is judged against its largest velocity, :func:`at_rest`).

    sign(λ q̇) = sign(q̇) for every λ > 0. At rest the friction is static, anywhere in
    [−Fc,q, Fc,q]: 0 here, and both extremes in the limits (:mod:`dynscale.coulomb`).
    """
    if not np.any(robot.link_coulomb):
        return
    term = link_coulomb_term(out, robot)
    out.torque[..., 0] += term
    out.transmission_torque[..., 0] += term
    if out.model != "rigid":
        out.deflection[..., 0] += term / robot.stiffness


def empty_polynomials(
    samples: int, dof: int, model: str, compliance_degree: int = 1
) -> LambdaPolynomials:
    """Zeroed coefficients of (samples, dof), for :func:`fill_polynomials` to fill, with
    the widths of ``model`` for springs of that compliance degree.

    Coefficient planes first, seen as (S, n, k): the planes that stay zero (most of the
    link-side monomials, and the friction terms of a robot without friction) are never
    touched, so the operating system never backs them with memory. Seen as rows, a
    quantity's (S * n, k) coefficients are a view (no copy).
    """
    shape = (samples, dof)
    out = {q.name: zero_planes(q.width(model, compliance_degree), shape) for q in QUANTITIES}
    return LambdaPolynomials(model=model, **out)


def fill_polynomials(
    out: LambdaPolynomials,
    start: int,
    robot: ElasticRobot,
    derivs: np.ndarray,
    jets: DynamicsJets,
    *,
    clean: bool = True,
) -> None:
    """Write the coefficients of samples ``start:start + S`` into ``out`` (zeroed there).

    ``derivs`` (5, S, n) and ``jets`` are those of these samples only, so that a caller
    can compute a long motion piece by piece and never hold its derivatives and jets
    whole. Written block by block: every temporary is one block of samples, so the time
    per sample does not grow with S, and no extra copy is made. ``clean=False`` takes jets
    that :func:`without_roundoff` cleaned already (once for robots of the same links).
    """
    reach = _reach(robot) if clean else np.zeros(0)
    fields = {name: getattr(out, name) for name in NAMES}
    for first in range(0, derivs.shape[1], BLOCK_SAMPLES):
        rows = slice(first, first + BLOCK_SAMPLES)
        dest = slice(start + first, start + min(first + BLOCK_SAMPLES, derivs.shape[1]))
        block = {name: v[dest] for name, v in fields.items()}
        d = derivs[:, rows]
        tau, grav = jets.inertial[:, rows], jets.gravity[:, rows]
        if clean:
            tau, grav = _without_roundoff(robot, reach, d, tau, grav)
        if out.model == "elastic" and robot.compliance_degree > 1:
            _fill_nonlinear(block, robot, d, tau, grav)
        else:
            _fill_block(block, robot, d, tau, grav, out.model)


# Jets below this fraction of the magnitude of the terms they are sums of are round-off
# (a sum of such terms computed in floating point is exact to a few hundred ulps of them).
_ROUNDOFF_RTOL = 1e-13


def _reach(robot: ElasticRobot) -> np.ndarray:
    """Distance bound of each link's centre of mass from the base at q = 0, shape (n,), m.

    The sum of the joint offsets from the base to the link and of its centre of mass
    (prismatic joints' travel is not included: it makes the bound smaller, so fewer
    values are taken for round-off, never more).
    """
    tree = robot.tree
    offset = np.linalg.norm(np.reshape(tree.translation, (tree.dof, 3)), axis=1)
    to_joint = np.zeros(tree.dof)
    for i in range(tree.dof):  # parents come before children
        parent = int(tree.parent[i])
        to_joint[i] = offset[i] + (to_joint[parent] if parent >= 0 else 0.0)
    return to_joint + np.linalg.norm(np.reshape(tree.com, (tree.dof, 3)), axis=1)


def _without_roundoff(
    robot: ElasticRobot, reach: np.ndarray, derivs: np.ndarray, tau: np.ndarray, grav: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The jets with the entries that are round-off of their own terms set to exactly 0.

    The Newton-Euler sums cancel to round-off where the dynamics vanish (a single joint
    at constant velocity has no inertial torque, yet the jets give ~1e-20 N·m). Judged
    against the bound ``sum_k (m_k r_k^2 + tr I_k) e_{h+2}`` of the terms of the h-th
    derivative of τ (``m_k r_k |g| e_h`` for g), where ``e_h`` is the h-th Taylor bound
    of the motion (``e_1 = |q̇|_1``, ``e_2 = |q̈|_1 + e_1^2``, ...), the rule is free of
    units: running the motion c times slower scales both sides by ``c**-(h+2)``, so the
    sets stay exactly proportional to the duration. A value of at most 1e-13 of that
    bound is below what the sums can resolve anyway.
    """
    if robot.dof == 0:  # nothing moves: no sums, no round-off
        return tau, grav
    tree = robot.tree
    v1, v2, v3, v4 = np.abs(derivs[1:5]).sum(axis=-1)
    e = np.stack(
        [
            np.ones_like(v1),
            v1,
            v2 + v1 * v1,
            v3 + 3.0 * v2 * v1 + v1**3,
            v4 + 4.0 * v3 * v1 + 3.0 * v2 * v2 + 6.0 * v2 * v1 * v1 + v1**4,
        ]
    )
    inertia = float(np.sum(tree.mass * reach**2 + np.trace(tree.inertia, axis1=1, axis2=2)))
    weight = float(np.linalg.norm(robot.gravity)) * float(np.sum(tree.mass * reach))
    # Every order at once, against its own tolerance (H, S).
    tau = _zero_below(tau, _ROUNDOFF_RTOL * inertia * e[2 : 2 + len(tau)])
    grav = _zero_below(grav, _ROUNDOFF_RTOL * weight * e[: len(grav)])
    return tau, grav


def without_roundoff(robot: ElasticRobot, derivs: np.ndarray, jets: DynamicsJets) -> DynamicsJets:
    """The jets with the entries that are round-off of their own terms set to 0, as
    :func:`fill_polynomials` sets them (see ``_without_roundoff``): for robots that share
    these links and jets, cleaned once and filled with ``clean=False``."""
    tau, grav = _without_roundoff(robot, _reach(robot), derivs, jets.inertial, jets.gravity)
    return DynamicsJets(inertial=tau, gravity=grav)


def _zero_below(x: np.ndarray, tol: np.ndarray) -> np.ndarray:
    """``x`` (H, S, n) with the entries of magnitude at most ``tol`` (H, S) set to 0."""
    return np.where(np.abs(x) <= tol[..., None], 0.0, x)


def zero_planes(k: int, shape: tuple[int, ...]) -> np.ndarray:
    """Zeros of shape (*shape, k) stored plane by plane (coefficient axis first).

    Large ones are an anonymous memory map (:func:`dynscale._memory.mapped_zeros`), whose
    pages the operating system backs only when written: the planes that stay zero take no
    memory.
    """
    return np.moveaxis(mapped_zeros((k, *shape)), 0, -1)


def _fill_block(
    out: dict[str, np.ndarray],
    robot: ElasticRobot,
    derivs: np.ndarray,
    tau: np.ndarray,
    grav: np.ndarray,
    model: str,
) -> None:
    """The nonzero coefficients of one block of samples, written into ``out`` (zeroed).

    Each coefficient is computed into its own plane (``out=``), without temporaries of
    the block's size but where a term needs one.
    """
    k_inv = robot.inverse_stiffness
    jm, fq, ft = robot.rotor_inertia, robot.link_friction, robot.motor_friction
    q1, q2, q3 = derivs[1], derivs[2], derivs[3]
    # Terms of a friction that is zero are not written: their planes stay untouched zeros.
    has_fq, has_ft = bool(np.any(fq)), bool(np.any(ft))
    torque, velocity = out["torque"], out["motor_velocity"]
    torque[..., 0] = grav[0]
    if model == "elastic":
        if has_fq or has_ft:
            torque[..., 1] = (fq + ft) * q1 + ft * k_inv * grav[1]
        # u2 = τ + J q̈ + J K⁻¹ g̈ + Fθ K⁻¹ Fq q̈, summed in this order
        u2 = torque[..., 2]
        np.multiply(jm, q2, out=u2)
        np.add(tau[0], u2, out=u2)
        u2 += (jm * k_inv) * grav[2]
        if has_fq and has_ft:
            u2 += (ft * k_inv * fq) * q2
        if has_fq or has_ft:
            torque[..., 3] = ft * k_inv * tau[1] + jm * k_inv * fq * q3
        np.multiply(jm * k_inv, tau[2], out=torque[..., 4])
        # θ̇ = q̇ + K⁻¹ (ġ + Fq q̈ + τ̇), each term with its own power of λ.
        np.multiply(k_inv, grav[1], out=velocity[..., 1])
        np.add(q1, velocity[..., 1], out=velocity[..., 1])
        if has_fq:
            velocity[..., 2] = k_inv * fq * q2
        np.multiply(k_inv, tau[1], out=velocity[..., 3])
    else:
        if has_fq or has_ft:
            torque[..., 1] = (fq + ft) * q1
        np.multiply(jm, q2, out=torque[..., 2])
        np.add(tau[0], torque[..., 2], out=torque[..., 2])
        velocity[..., 1] = q1
    transmission = out["transmission_torque"]
    transmission[..., 0] = grav[0]
    if has_fq:
        transmission[..., 1] = fq * q1
    transmission[..., 2] = tau[0]
    if model != "rigid":  # zero for the rigid model, the limit K → ∞
        deflection = out["deflection"]
        for h in (0, 1, 2) if has_fq else (0, 2):
            np.multiply(transmission[..., h], k_inv, out=deflection[..., h])
    out["link_velocity"][..., 1] = q1
    out["link_acceleration"][..., 2] = q2
    out["link_jerk"][..., 3] = q3


def _fill_nonlinear(
    out: dict[str, np.ndarray],
    robot: ElasticRobot,
    derivs: np.ndarray,
    tau: np.ndarray,
    grav: np.ndarray,
) -> None:
    """The coefficients of one block of samples for a nonlinear spring (elastic model),
    written into ``out`` (see the module's formulas)."""
    fq = robot.link_friction
    q1, q2, q3 = derivs[1], derivs[2], derivs[3]
    zero = np.zeros_like(q1)
    spring = np.stack([grav[0], fq * q1, tau[0]], axis=-1)  # τ_L
    rate = np.stack([zero, grav[1], fq * q2, tau[1]], axis=-1)  # τ̇_L
    accel = np.stack([zero, zero, grav[2], fq * q3, tau[2]], axis=-1)  # τ̈_L
    link = (np.stack([zero, q1], axis=-1), np.stack([zero, zero, q2], axis=-1))
    phi, velocity, torque = spring_polynomials(robot, spring, rate, accel, link, _polymul)
    for name, value in (
        ("torque", torque),
        ("transmission_torque", spring),
        ("deflection", phi),
        ("motor_velocity", velocity),
    ):
        dest = out[name]  # zeroed; the top coefficients of a cubic φ's products are 0
        dest[...] = value[..., : dest.shape[-1]]
    out["link_velocity"][..., 1] = q1
    out["link_acceleration"][..., 2] = q2
    out["link_jerk"][..., 3] = q3


def spring_polynomials(
    robot: ElasticRobot,
    spring: np.ndarray,
    rate: np.ndarray,
    accel: np.ndarray,
    link: tuple[np.ndarray, np.ndarray],
    times: Callable[[np.ndarray, np.ndarray], np.ndarray],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """φ(τ_L), θ̇ and u of a nonlinear spring as polynomials in one basis (the module's
    formulas), from τ_L, τ̇_L, τ̈_L and ``link`` = (q̇, q̈) in that basis (..., k).

    The basis is that of ``times``, the product of two such coefficient arrays: ascending
    powers of λ here, the timing monomials in :mod:`dynscale.timing.polynomials`. Its first
    coefficient is the constant; shorter arrays are the first terms of longer ones.
    """
    c1, c3, c5 = (robot.compliance[:, i] for i in range(3))
    jm, ft = robot.rotor_inertia, robot.motor_friction
    degree = robot.compliance_degree
    powers = [np.ones_like(spring[..., :1]), spring]  # τ_L^k, k = 0..degree
    for _ in range(degree - 1):
        powers.append(times(powers[-1], spring))

    def poly(terms: list[tuple[int, object]]) -> np.ndarray:  # Σ factor τ_L^k, k ≤ degree
        return _combine([(f, powers[k]) for k, f in terms if k <= degree])

    # φ(τ_L), φ'(τ_L) and φ''(τ_L): per joint, the parameters broadcast over the samples
    phi = poly([(1, c1), (3, c3), (5, c5)])
    slope = poly([(0, c1), (2, 3.0 * c3), (4, 5.0 * c5)])
    bend = poly([(1, 6.0 * c3), (3, 20.0 * c5)])
    velocity = _combine([(1.0, times(slope, rate)), (1.0, link[0])])
    motor_accel = _combine(
        [(1.0, times(slope, accel)), (1.0, times(bend, times(rate, rate))), (1.0, link[1])]
    )
    torque = _combine([(1.0, spring), (jm, motor_accel), (ft, velocity)])
    return phi, velocity, torque


def _polymul(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Product of polynomials in λ given by their ascending coefficients (..., a), (..., b)."""
    out = np.zeros(
        (*np.broadcast_shapes(x.shape[:-1], y.shape[:-1]), x.shape[-1] + y.shape[-1] - 1)
    )
    for i in range(x.shape[-1]):
        out[..., i : i + y.shape[-1]] += x[..., i : i + 1] * y
    return out


def _combine(terms: list[tuple[object, np.ndarray]]) -> np.ndarray:
    """``sum factor * poly`` over polynomials of any widths (the factors broadcast over the
    coefficient axis: per joint, (n,))."""
    width = max(p.shape[-1] for _, p in terms)
    shape = np.broadcast_shapes(*(p.shape[:-1] for _, p in terms))
    out = np.zeros((*shape, width))
    for factor, p in terms:
        out[..., : p.shape[-1]] += np.asarray(factor)[..., None] * p
    return out


def polyval(coeffs: np.ndarray, lam: float | np.ndarray) -> np.ndarray:
    """Evaluate ascending-power coefficients (..., D+1) at λ (Horner)."""
    lam = np.asarray(lam, dtype=float)
    out = np.zeros(np.broadcast_shapes(coeffs.shape[:-1], lam.shape))
    for h in range(coeffs.shape[-1] - 1, -1, -1):
        out = out * lam + coeffs[..., h]
    return out
