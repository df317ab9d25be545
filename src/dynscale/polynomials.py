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

from ._checks import choice
from ._memory import mapped_zeros
from ._numba import njit, run_chunks
from .errors import InputError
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


#: Samples computed at once by fill_polynomials: a block of a nonlinear spring's temporaries
#: stays in cache; linear springs' samples go in chunks of this many to threads.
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
    model = choice("model", model, MODELS)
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
    whole. Linear springs in one compiled pass, in chunks of ``BLOCK_SAMPLES`` on threads
    (:func:`_fill_block`); nonlinear ones block by block (every temporary is one block of
    samples, so the time per sample does not grow with S). ``clean=False`` takes jets that
    :func:`without_roundoff` cleaned already (once for robots of the same links).
    """
    _check_orders(derivs, jets)
    reach = _reach(robot) if clean else None
    if out.model != "elastic" or robot.compliance_degree == 1:
        _fill_block(out, start, robot, derivs, jets.inertial, jets.gravity, reach)
        return
    fields = {name: getattr(out, name) for name in NAMES}
    for first in range(0, derivs.shape[1], BLOCK_SAMPLES):
        rows = slice(first, first + BLOCK_SAMPLES)
        dest = slice(start + first, start + min(first + BLOCK_SAMPLES, derivs.shape[1]))
        block = {name: v[dest] for name, v in fields.items()}
        d = derivs[:, rows]
        tau, grav = jets.inertial[:, rows], jets.gravity[:, rows]
        if reach is not None:
            tau, grav = _without_roundoff(robot, reach, d, tau, grav)
        _fill_nonlinear(block, robot, d, tau, grav)


def _check_orders(derivs: np.ndarray, jets: DynamicsJets) -> None:
    """Refuse derivatives or jets of too few orders (the compiled passes read q⁽⁴⁾, τ̈, g̈)."""
    if derivs.ndim != 3 or derivs.shape[0] < 5:
        raise InputError(f"derivs: expected q and 4 derivatives (5, S, n), got {derivs.shape}")
    for name, x in (("inertial", jets.inertial), ("gravity", jets.gravity)):
        if x.ndim != 3 or x.shape[0] < 3 or x.shape[1:] != derivs.shape[1:]:
            want = f"(3, {derivs.shape[1]}, {derivs.shape[2]})"
            raise InputError(f"jets.{name}: expected shape {want}, got {x.shape}")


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
    tol_tau, tol_grav = _roundoff_tols(robot, reach, derivs)
    # Every order at once, against its own tolerance (H, S).
    return _zero_below(tau, tol_tau[: len(tau)]), _zero_below(grav, tol_grav[: len(grav)])


def _roundoff_tols(
    robot: ElasticRobot, reach: np.ndarray, derivs: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The round-off tolerances of :func:`_without_roundoff` of the jets τ, τ̇, τ̈ and g, ġ,
    g̈ at each sample, (3, S) each."""
    c_tau, c_grav = _tol_scales(robot, reach)
    d = np.asarray(derivs, dtype=float)
    out = np.empty((2, 3, d.shape[1]))
    _tols_kernel(d, c_tau, c_grav, out)
    return out[0], out[1]


def _tol_scales(robot: ElasticRobot, reach: np.ndarray) -> tuple[float, float]:
    """The factors of the Taylor bounds ``e_h`` in the tolerances of τ's jets and g's."""
    tree = robot.tree
    inertia = float(np.sum(tree.mass * reach**2 + np.trace(tree.inertia, axis1=1, axis2=2)))
    weight = float(np.linalg.norm(robot.gravity)) * float(np.sum(tree.mass * reach))
    return _ROUNDOFF_RTOL * inertia, _ROUNDOFF_RTOL * weight


@njit
def _tols_kernel(d, c_tau, c_grav, out):
    """:func:`_sample_tols` at every sample of ``d`` (5, S, n), into ``out`` (2, 3, S)."""
    for s in range(d.shape[1]):
        tau, grav = _sample_tols(d, s, c_tau, c_grav)
        for h in range(3):
            out[0, h, s], out[1, h, s] = tau[h], grav[h]


@njit(inline="always")
def _sample_tols(d, s, c_tau, c_grav):
    """The tolerances of τ, τ̇, τ̈ and of g, ġ, g̈ at sample ``s`` of the derivatives ``d``
    (5, S, n): ``c_tau e_{h+2}`` and ``c_grav e_h`` (see :func:`_without_roundoff`), each
    sum formed as numpy forms it on arrays (``np.abs(x).sum(axis=-1)``), so the same bits.
    Powers are products: a SIMD ``pow`` (numpy's on AVX-512) and libm's differ in the last
    bit, and a tolerance must not depend on the CPU."""
    n = d.shape[2]
    if n <= 128:  # inline (a call would count references to d)
        v1, v2 = _abs_block(d, 1, s, 0, n), _abs_block(d, 2, s, 0, n)
        v3, v4 = _abs_block(d, 3, s, 0, n), _abs_block(d, 4, s, 0, n)
    else:
        v1, v2 = _abs_sum(d, 1, s, 0, n), _abs_sum(d, 2, s, 0, n)
        v3, v4 = _abs_sum(d, 3, s, 0, n), _abs_sum(d, 4, s, 0, n)
    e2 = v2 + v1 * v1
    e3 = v3 + 3.0 * v2 * v1 + v1 * v1 * v1
    e4 = v4 + 4.0 * v3 * v1 + 3.0 * v2 * v2 + 6.0 * v2 * v1 * v1 + v1 * v1 * v1 * v1
    return (c_tau * e2, c_tau * e3, c_tau * e4), (c_grav * 1.0, c_grav * v1, c_grav * e2)


@njit
def _abs_sum(x, h, s, first, n):
    """``sum_j |x[h, s, first + j]|`` over ``j < n`` in the order of numpy's pairwise sum:
    a running sum below 8 terms, 8 running sums up to 128 (:func:`_abs_block`), halves
    above (a multiple of 8 on the left), summed as numpy's recursion does, on a stack of
    its own (numba does not cache recursive functions)."""
    if n <= 128:
        return _abs_block(x, h, s, first, n)
    firsts, sizes = np.empty(64, np.int64), np.empty(64, np.int64)
    left, done_left = np.empty(64), np.zeros(64, np.bool_)
    firsts[0], sizes[0] = first, n
    top, value, rising = 0, 0.0, False
    while True:
        if not rising:  # descend into frame ``top``
            f, m = firsts[top], sizes[top]
            if m <= 128:
                value, rising, top = _abs_block(x, h, s, f, m), True, top - 1
                continue
            half = m // 2 - (m // 2) % 8
            done_left[top] = False
            top += 1
            firsts[top], sizes[top] = f, half
            continue
        if top < 0:  # ``value`` is the root's
            return value
        if not done_left[top]:  # the left half's sum is in: now the right half
            left[top], done_left[top] = value, True
            f, m = firsts[top], sizes[top]
            half = m // 2 - (m // 2) % 8
            top += 1
            firsts[top], sizes[top] = f + half, m - half
            rising = False
        else:
            value, top = left[top] + value, top - 1


@njit(inline="always")
def _abs_block(x, h, s, first, n):
    """numpy's pairwise sum of ``|x[h, s, first:first + n]|`` for ``n <= 128``."""
    if n < 8:
        r = 0.0
        for j in range(first, first + n):
            r += abs(x[h, s, j])
        return r
    r0, r1, r2, r3, r4, r5, r6, r7 = _abs8(x, h, s, first)
    end = first + n - n % 8
    for i in range(first + 8, end, 8):
        a0, a1, a2, a3, a4, a5, a6, a7 = _abs8(x, h, s, i)
        r0, r1, r2, r3 = r0 + a0, r1 + a1, r2 + a2, r3 + a3
        r4, r5, r6, r7 = r4 + a4, r5 + a5, r6 + a6, r7 + a7
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    for j in range(end, first + n):
        total += abs(x[h, s, j])
    return total


@njit(inline="always")
def _abs8(x, h, s, i):
    """``|x[h, s, i:i + 8]|`` as a tuple."""
    return (
        abs(x[h, s, i]), abs(x[h, s, i + 1]), abs(x[h, s, i + 2]), abs(x[h, s, i + 3]),
        abs(x[h, s, i + 4]), abs(x[h, s, i + 5]), abs(x[h, s, i + 6]), abs(x[h, s, i + 7]),
    )  # fmt: skip


def without_roundoff(robot: ElasticRobot, derivs: np.ndarray, jets: DynamicsJets) -> DynamicsJets:
    """The jets with the entries that are round-off of their own terms set to 0, as
    :func:`fill_polynomials` sets them (see ``_without_roundoff``): for robots that share
    these links and jets, cleaned once and filled with ``clean=False``."""
    _check_orders(derivs, jets)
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
    out: LambdaPolynomials,
    start: int,
    robot: ElasticRobot,
    derivs: np.ndarray,
    tau: np.ndarray,
    grav: np.ndarray,
    reach: np.ndarray | None = None,
) -> None:
    """The nonzero coefficients of linear springs at samples ``start:start + S``, written
    into ``out`` (zeroed there); with ``reach`` (:func:`_reach`), the jets' round-off is
    zeroed first, as :func:`_without_roundoff` does.

    One compiled pass (:func:`_fill_kernel`) reads each sample's derivatives and jets once
    and writes every coefficient, where numpy took a pass over the block per term and wrote
    the cleaned jets whole first: the same operations in the same order, so the same bits.
    Each sample is computed alone: chunks of ``BLOCK_SAMPLES`` run on threads
    (:func:`dynscale._numba.run_chunks`) with the same results.
    """
    clean = reach is not None and robot.dof > 0
    c_tau, c_grav = _tol_scales(robot, reach) if reach is not None and clean else (0.0, 0.0)
    params = np.stack(
        [robot.rotor_inertia, robot.inverse_stiffness, robot.link_friction, robot.motor_friction]
    ).astype(float)
    # Terms of a friction that is zero are not written: their planes stay untouched zeros.
    has_fq, has_ft = bool(np.any(robot.link_friction)), bool(np.any(robot.motor_friction))
    # Whole planes (k, S, n) and an offset, not a piece's views: C-ordered as made
    # (empty_polynomials), so one compiled signature serves every piece and size.
    planes = [np.moveaxis(getattr(out, name), -1, 0) for name in NAMES]
    flags = (clean, has_fq, has_ft, out.model == "elastic")
    args = (derivs, tau, grav, c_tau, c_grav, params, *flags, *planes, start)
    run_chunks(_fill_kernel, args, derivs.shape[1], BLOCK_SAMPLES)


@njit(nogil=True)
def _fill_kernel(
    d, tau, grav, c_tau, c_grav, params, clean, has_fq, has_ft, elastic,
    torque, transmission, deflection, velocity, link_velocity, link_acceleration, link_jerk,
    start, first, last,
):  # fmt: skip
    """The coefficients of the module's formulas at the samples ``first:last`` of ``d``
    (every joint), written at ``start + first:start + last`` of the planes (k, S, n) of each
    quantity (in the order of :data:`dynscale.quantities.NAMES`), the jets within their
    round-off tolerance (:func:`_sample_tols`, scaled by ``c_tau`` and ``c_grav``) taken
    for 0 when ``clean``. Every sum is formed in the order of the
    numpy code it replaced, without contraction into FMAs: the same bits."""
    n = d.shape[2]
    for s in range(first, last):
        o = start + s
        (tt0, tt1, tt2), (tg0, tg1, tg2) = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        if clean:
            (tt0, tt1, tt2), (tg0, tg1, tg2) = _sample_tols(d, s, c_tau, c_grav)
        for j in range(n):
            jm, ki, fq, ft = params[0, j], params[1, j], params[2, j], params[3, j]
            q1, q2, q3 = d[1, s, j], d[2, s, j], d[3, s, j]
            t0, t1, t2 = tau[0, s, j], tau[1, s, j], tau[2, s, j]
            g0, g1, g2 = grav[0, s, j], grav[1, s, j], grav[2, s, j]
            if clean:
                t0 = 0.0 if abs(t0) <= tt0 else t0
                t1 = 0.0 if abs(t1) <= tt1 else t1
                t2 = 0.0 if abs(t2) <= tt2 else t2
                g0 = 0.0 if abs(g0) <= tg0 else g0
                g1 = 0.0 if abs(g1) <= tg1 else g1
                g2 = 0.0 if abs(g2) <= tg2 else g2
            torque[0, o, j] = g0
            if elastic:
                if has_fq or has_ft:
                    torque[1, o, j] = (fq + ft) * q1 + ft * ki * g1
                # u2 = τ + J q̈ + J K⁻¹ g̈ + Fθ K⁻¹ Fq q̈, summed in this order
                u2 = t0 + jm * q2 + (jm * ki) * g2
                if has_fq and has_ft:
                    u2 += (ft * ki * fq) * q2
                torque[2, o, j] = u2
                if has_fq or has_ft:
                    torque[3, o, j] = ft * ki * t1 + jm * ki * fq * q3
                torque[4, o, j] = (jm * ki) * t2
                # θ̇ = q̇ + K⁻¹ (ġ + Fq q̈ + τ̇), each term with its own power of λ.
                velocity[1, o, j] = q1 + ki * g1
                if has_fq:
                    velocity[2, o, j] = ki * fq * q2
                velocity[3, o, j] = ki * t1
            else:
                if has_fq or has_ft:
                    torque[1, o, j] = (fq + ft) * q1
                torque[2, o, j] = t0 + jm * q2
                velocity[1, o, j] = q1
            transmission[0, o, j] = g0
            if has_fq:
                transmission[1, o, j] = fq * q1
            transmission[2, o, j] = t0
            if elastic:  # zero for the rigid model, the limit K → ∞
                deflection[0, o, j] = g0 * ki
                if has_fq:
                    deflection[1, o, j] = (fq * q1) * ki
                deflection[2, o, j] = t0 * ki
            link_velocity[1, o, j] = q1
            link_acceleration[2, o, j] = q2
            link_jerk[3, o, j] = q3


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
