"""Coulomb friction in the feasible sets: Fc,q sign(q̇) on the link side, Fc,θ sign(θ̇) on the
motor side.

With Coulomb friction the drive model is::

    M(q) q̈ + c(q, q̇) + Fq q̇ + Fc,q sign(q̇) + g(q) = K (θ − q) = τ_L
    J θ̈ + Fθ θ̇ + Fc,θ sign(θ̇) + τ_L = u

Structure under uniform scaling
-------------------------------
*Link side.* sign(λ q̇) = sign(q̇) for every λ > 0: at each sample the term is a constant, added
to the λ⁰ coefficient of τ_L, of the deflection τ_L / K and of u
(:func:`dynscale.polynomials.add_link_coulomb`). Away from a reversal of q̇ its time
derivatives vanish, so θ̇ and θ̈ do not change. Where q̇ changes sign while the link moves, τ_L
steps by 2 Fc,q; in the elastic model θ = q + τ_L / K would have to step too (an unbounded
motor velocity and torque for exact tracking), so that case is refused with the joint and the
times between which it reverses (:func:`check_reversals`); the rigid model takes the step in u.

*Motor side.* θ̇(λ) = Σ_h v_h λʰ is a polynomial at each sample: its positive roots split the
λ axis into pieces on each of which sign(θ̇) is constant and every row holding u is a
polynomial. A row lower ≤ p(λ) + Fc,θ sign(θ̇(λ)) ≤ upper therefore holds exactly on

    ({θ̇ ≥ 0} ∩ {lower ≤ p + Fc,θ ≤ upper}) ∪ ({θ̇ ≤ 0} ∩ {lower ≤ p − Fc,θ ≤ upper}),

four exact row sets of the polynomial solver (:mod:`dynscale.feasible`) combined. A row whose
θ̇ has coefficients of one sign has no such root and is the single polynomial row of that sign.

*At rest* (conservative). Where q̇ = 0 (or θ̇ ≡ 0 in λ: every coefficient zero), the friction is
static and can take any value in [−Fc, Fc]; the limits are required for all of them, i.e. for
both extremes (a row is linear in the friction value). A quantity is at rest at a sample when
its magnitude is at most :data:`dynscale.polynomials.REST_RTOL` of its largest over the
samples (round-off of a zero). At the isolated λ where θ̇ crosses 0 the sets are closed: their
ends there are limits of feasible λ (the friction takes every value of [−Fc, Fc] only at that
one λ).

Every result with Fc,q = Fc,θ = 0 is computed without this module, bit for bit as before.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ._checks import joint_text
from ._numba import njit
from ._rows import Rows, solved_rows
from .errors import InputError
from .feasible import LOWER, NO_BOUND, UPPER, RowSets, solve_compact
from .limits import KINDS, LimitRows, limit_ratio
from .model import ElasticRobot
from .polynomials import (
    MIXED,
    LambdaPolynomials,
    at_rest,
    polyval,
    switch_codes,
)

__all__ = [
    "FREE_KINDS",
    "LINK_KINDS",
    "MOTOR_KINDS",
    "breakaway_signs",
    "check_reversals",
    "coulomb_rows",
    "coulomb_values",
    "has_coulomb",
    "without_coulomb",
]

#: Limit kinds whose rows hold the motor torque u (motor- and link-side friction).
MOTOR_KINDS = ("torque", "torque_speed")
#: Limit kinds whose rows hold the spring torque τ_L (link-side friction).
LINK_KINDS = ("torque", "torque_speed", "transmission_torque", "deflection")
#: Limit kinds that no Coulomb friction term enters (velocities and link derivatives).
FREE_KINDS = ("motor_velocity", "velocity", "acceleration", "jerk")


def has_coulomb(robot: ElasticRobot) -> bool:
    """Whether the robot has any Coulomb friction."""
    return bool(np.any(robot.link_coulomb) or np.any(robot.motor_coulomb))


def without_coulomb(robot: ElasticRobot) -> ElasticRobot:
    """The same robot without Coulomb friction (the robot itself when it has none)."""
    if not has_coulomb(robot):
        return robot
    zero = np.zeros(robot.dof)
    return replace(robot, link_coulomb=zero, motor_coulomb=zero)


def _weights(kind: str, robot: ElasticRobot, model: str) -> tuple[np.ndarray, np.ndarray]:
    """Amplitudes (link, motor) of the Coulomb terms in the rows of a limit kind, (n,) each."""
    if kind not in KINDS or kind not in (*LINK_KINDS, *FREE_KINDS):
        # a kind this module does not know: refusing beats a set that misses the friction
        raise InputError(f"limits: Coulomb friction is not supported with {kind} limits")
    zero = np.zeros(robot.dof)
    link = robot.link_coulomb if kind in LINK_KINDS else zero
    if kind == "deflection":  # θ − q = τ_L / K, zero for the rigid model
        link = link / robot.stiffness if model == "elastic" else zero
    motor = robot.motor_coulomb if kind in MOTOR_KINDS else zero
    return link, motor


def check_reversals(robot: ElasticRobot, poly: LambdaPolynomials, times: np.ndarray) -> None:
    """Refuse link-side Coulomb friction on a joint whose q̇ changes sign in the elastic model.

    Raises
    ------
    InputError
        Naming the joint and the sample times between which q̇ changes sign.
    """
    if poly.model != "elastic" or not np.any(robot.link_coulomb):
        return
    qd = poly.link_velocity[..., 1]
    moving = ~at_rest(qd)
    for j in np.flatnonzero(robot.link_coulomb > 0):
        k = np.flatnonzero(moving[:, j])
        flip = np.flatnonzero(np.diff(np.sign(qd[k, j])) != 0)
        if flip.size:
            a, b = times[k[flip[0]]], times[k[flip[0] + 1]]
            joint = joint_text(int(j), robot.joint_names[j])
            raise InputError(
                f"link_coulomb: expected {joint} not to reverse while it has link-side Coulomb "
                f"friction in the elastic model, got q̇ changing sign between t = {a:.6g} s and "
                f"t = {b:.6g} s (link_coulomb = {robot.link_coulomb[j]:g}): the spring torque "
                "steps by 2 Fc there, so the motor position would have to jump; set its "
                "link_coulomb to 0 or use the rigid model"
            )


def _shifted(coeffs: np.ndarray, add: np.ndarray) -> np.ndarray:
    """A copy of (S, n, k) coefficients with ``add`` (broadcast to (S, n)) added to λ⁰."""
    out = np.array(coeffs, dtype=float)
    out[..., 0] += add
    return out


def coulomb_rows(
    blocks: list[LimitRows],
    poly: LambdaPolynomials,
    robot: ElasticRobot,
    times: np.ndarray,
    lam_unit: float,
) -> Rows:
    """The rows of the limit blocks with Coulomb friction, solved (see the module text).

    Each block becomes up to four: the link friction at rest at both extremes, and for each
    the motor friction with the sign of θ̇ where it is constant and at both extremes where θ̇
    is at rest (all rows hold: an intersection). A row whose θ̇ changes sign with λ has a
    "plus" and a "minus" row; their sets are replaced by the union of their pieces.
    """
    check_reversals(robot, poly, times)
    link_rest = at_rest(poly.link_velocity[..., 1])
    switch = switch_codes(poly.motor_velocity)
    out: list[LimitRows] = []
    gates: list[tuple[int, int, np.ndarray, np.ndarray]] = []
    for b in blocks:
        link, motor = _weights(b.kind, robot, poly.model)
        rest = link_rest & (link > 0)
        variants = (
            [b.coeffs] if not rest.any() else [_shifted(b.coeffs, s * link * rest) for s in (1, -1)]
        )
        for c in variants:
            if not np.any(motor):
                out.append(LimitRows(b.kind, c, b.lower, b.upper))
                continue
            plus = np.where(switch == -1, -1.0, 1.0) * motor
            minus = np.where(switch == 1, 1.0, -1.0) * motor
            gates.append((len(out), len(out) + 1, (switch == MIXED) & (motor > 0), motor))
            out.append(LimitRows(b.kind, _shifted(c, plus), b.lower, b.upper))
            out.append(LimitRows(b.kind, _shifted(c, minus), b.lower, b.upper))
    rows = solved_rows(out, lam_unit)
    return _gated(rows, out, gates, poly.motor_velocity, lam_unit)


def _gated(
    rows: Rows,
    blocks: list[LimitRows],
    gates: list[tuple[int, int, np.ndarray, np.ndarray]],
    vel: np.ndarray,
    lam_unit: float,
) -> Rows:
    """The rows with the sets of every row whose θ̇ changes sign replaced by the union of its
    pieces (in its plus row; its minus row then holds everywhere), and the friction and
    θ̇ of those rows recorded for evaluating them at a λ (:func:`dynscale._rows.excess`)."""
    offsets = np.cumsum([0] + [b.coeffs.shape[0] * b.coeffs.shape[1] for b in blocks])
    n = vel.shape[1]
    parts = []
    for bp, bm, mixed, amp in gates:
        s, j = np.nonzero(mixed)
        parts.append((offsets[bp] + s * n + j, offsets[bm] + s * n + j, amp[j], vel[s, j]))
    if not parts or not sum(p[0].size for p in parts):
        return rows
    rp, rm, amp, sw = (np.concatenate([p[k] for p in parts]) for k in range(4))
    pos = solve_compact(sw, 0.0, np.inf, lam_unit=lam_unit)
    neg = solve_compact(sw, -np.inf, 0.0, lam_unit=lam_unit)
    coeffs = np.array(rows.coeffs)
    coeffs[rp, 0] -= amp  # both rows hold p, the friction-free part
    coeffs[rm, 0] += amp
    sets = _with_unions(rows.sets, rp, rm, pos, neg, coeffs, rows.lower, rows.upper, amp)
    coulomb = np.zeros(coeffs.shape[0])
    coulomb[rp] = coulomb[rm] = amp
    switch = np.zeros((coeffs.shape[0], 4))
    switch[rp, : sw.shape[1]] = switch[rm, : sw.shape[1]] = sw
    return replace(rows, coeffs=coeffs, sets=sets, coulomb=coulomb, switch=switch)


def _with_unions(
    old: RowSets,
    rp: np.ndarray,
    rm: np.ndarray,
    pos: RowSets,
    neg: RowSets,
    coeffs: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    amp: np.ndarray,
) -> RowSets:
    """The row sets with (P ∩ A+) ∪ (N ∩ A−) in the rows ``rp`` (A+ their own set, A− that of
    ``rm``, P and N the rows of ``pos`` and ``neg``) and (0, ∞) in the rows ``rm``."""
    m = old.lo.shape[1]
    width = max(m, 2 * (m + max(pos.lo.shape[1], neg.lo.shape[1])))
    r = old.n_rows
    new = RowSets.empty(r, width)
    for name in ("lo", "hi", "valid", "lo_side", "hi_side"):
        getattr(new, name)[:, :m] = getattr(old, name)
    lo, hi, count = _k_unions(
        old.lo,
        old.hi,
        old.valid,
        pos.lo,
        pos.hi,
        pos.valid,
        neg.lo,
        neg.hi,
        neg.valid,
        rp,
        rm,
        width,
    )
    cols = np.arange(width)
    valid = cols < count[:, None]
    for name, value in (("lo", np.nan), ("hi", np.nan), ("valid", False)):
        getattr(new, name)[rp] = getattr(new, name)[rm] = value
    new.lo_side[rp] = new.hi_side[rp] = new.lo_side[rm] = new.hi_side[rm] = NO_BOUND
    new.lo[rm, 0], new.hi[rm, 0], new.valid[rm, 0] = 0.0, np.inf, True
    new.lo[rp], new.hi[rp], new.valid[rp] = (
        np.where(valid, lo, np.nan),
        np.where(valid, hi, np.nan),
        valid,
    )
    for ends, sides in ((lo, new.lo_side), (hi, new.hi_side)):
        sides[rp] = np.where(valid, _sides(ends, coeffs[rp], lower[rp], upper[rp], amp), NO_BOUND)
    return new


def _sides(
    lam: np.ndarray, coeffs: np.ndarray, lower: np.ndarray, upper: np.ndarray, amp: np.ndarray
) -> np.ndarray:
    """The bound met at ends λ (R, W) of union sets: the one nearest to either friction value
    (NO_BOUND at 0 and ∞)."""
    inner = np.isfinite(lam) & (lam > 0)
    x = np.where(inner, lam, 1.0)
    p = np.zeros(x.shape)
    for h in range(coeffs.shape[1] - 1, -1, -1):
        p = p * x + coeffs[:, h, None]
    a, lo, hi = amp[:, None], lower[:, None], upper[:, None]
    gap_hi = np.minimum(hi - (p + a), hi - (p - a))
    gap_lo = np.minimum((p + a) - lo, (p - a) - lo)
    side = np.where(gap_hi <= gap_lo, UPPER, LOWER)
    return np.where(inner, side, NO_BOUND).astype(np.int8)


@njit(cache=True)
def _k_meet(lo1, hi1, v1, lo2, hi2, v2, out_lo, out_hi):  # pragma: no cover (compiled)
    """Intersection of two sorted disjoint interval rows into ``out``; returns its count."""
    i = j = k = 0
    while i < lo1.size and v1[i] and j < lo2.size and v2[j]:
        a, b = max(lo1[i], lo2[j]), min(hi1[i], hi2[j])
        if a <= b:
            out_lo[k], out_hi[k] = a, b
            k += 1
        if hi1[i] < hi2[j]:
            i += 1
        else:
            j += 1
    return k


@njit(cache=True)
def _k_unions(alo, ahi, aval, plo, phi, pval, nlo, nhi, nval, rp, rm, width):  # pragma: no cover
    """(P ∩ A+) ∪ (N ∩ A−) for every pair (rp[k], rm[k]) of rows; (lo, hi, count) per pair."""
    n = rp.size
    lo, hi = np.full((n, width), np.nan), np.full((n, width), np.nan)
    count = np.zeros(n, dtype=np.int64)
    half = width // 2
    ulo, uhi = np.empty(width), np.empty(width)
    for k in range(n):
        c1 = _k_meet(plo[k], phi[k], pval[k], alo[rp[k]], ahi[rp[k]], aval[rp[k]], ulo, uhi)
        c2 = _k_meet(
            nlo[k], nhi[k], nval[k], alo[rm[k]], ahi[rm[k]], aval[rm[k]], ulo[half:], uhi[half:]
        )
        # merge the two sorted lists, joining intervals that touch or overlap
        i, j, c = 0, half, 0
        while i < c1 or j < half + c2:
            if j >= half + c2 or (i < c1 and ulo[i] <= ulo[j]):
                a, b = ulo[i], uhi[i]
                i += 1
            else:
                a, b = ulo[j], uhi[j]
                j += 1
            if c > 0 and a <= hi[k, c - 1]:
                hi[k, c - 1] = max(hi[k, c - 1], b)
            else:
                lo[k, c], hi[k, c] = a, b
                c += 1
        count[k] = c
    return lo, hi, count


def breakaway_signs(v: np.ndarray) -> np.ndarray:
    """The sign of the friction at samples (S, n) of a velocity: sign(v) while moving; at rest
    the sign of the motion that follows (of the one before, at the end of a motion): the
    static friction of a joint about to start or just stopped (0 for a joint that never
    moves)."""
    sign = np.where(at_rest(v), 0.0, np.sign(v))
    out = sign.copy()
    for j in range(sign.shape[1]):
        moving = np.flatnonzero(sign[:, j])
        if moving.size:
            nxt = np.minimum(np.searchsorted(moving, np.arange(sign.shape[0])), moving.size - 1)
            out[:, j] = np.where(sign[:, j] != 0, sign[:, j], sign[moving[nxt], j])
    return out


def coulomb_values(
    block: LimitRows, poly: LambdaPolynomials, robot: ElasticRobot, lam: float
) -> np.ndarray:
    """The values of a limit block's rows at λ with Coulomb friction, (S, n): where the
    friction is static (at rest) the value of [−Fc, Fc] farthest through the bounds."""
    base = polyval(block.coeffs, lam)
    link, motor = _weights(block.kind, robot, poly.model)
    if not (np.any(link) or np.any(motor)):
        return base
    rest = at_rest(poly.link_velocity[..., 1])
    theta_dot = np.sign(polyval(poly.motor_velocity, lam))
    theta_dot = np.where(switch_codes(poly.motor_velocity) == 0, 0.0, theta_dot)
    best, worst = base, np.full(base.shape, -np.inf)
    for s_link in (1.0, -1.0):
        for s_motor in (1.0, -1.0):
            value = (
                base + s_link * link * rest + motor * np.where(theta_dot == 0, s_motor, theta_dot)
            )
            ratio = limit_ratio(value, block.lower, block.upper)
            best = np.where(ratio > worst, value, best)
            worst = np.maximum(ratio, worst)
    return best
