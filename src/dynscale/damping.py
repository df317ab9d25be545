"""Visco-elastic joints: a damper D in parallel with the spring K, and its certified Λ.

The drive model (per joint, D ≥ 0 the damping, δ = θ − q the deflection)::

    M(q) q̈ + c(q, q̇) + Fq q̇ + g(q) = τ_L = K δ + D δ̇
    J θ̈ + Fθ θ̇ + τ_L = u

The link equation fixes τ_L(t) from the path as before; the joint is now a first-order
filter of it, δ̇ = (τ_L − K δ) / D, of time constant D / K.

Structure under uniform scaling
-------------------------------
In the original time s (t = s / λ) the input is τ_L(λ, s) = g + λ Fq q' + λ² τ, and the
filter reads ε δ' + δ = τ_L / K with ε = λ D / K: its time constant meets the slowed input,
so δ is not a polynomial in λ. On the sample grid τ_L is taken as the quintic Hermite
interpolant of its value and first two s-derivatives at the samples (the jets give them; C²,
exact to O(h⁶)), and for that piecewise-polynomial input δ is exact. On a grid finer than
the knots' least spacing (:func:`knot_spacing`) the interpolant goes through a subset of
the samples, the knots, and the samples between them take its value and derivatives where
they are. On a piece with input
w(σ) (σ = s − s_k ∈ [0, h_k]) the particular solution is the polynomial
P(σ) = Σ_m (−ε)^m w⁽ᵐ⁾(σ) / K, and δ = P + r e^{−σ/ε}. Because w is C², the transient r
changes at a knot only by the jumps of w''', w⁽⁴⁾, w⁽⁵⁾: with ρ = r / ε³,

    ρ_{k+1} = ρ_k e^{−h_k/ε} + Σ_{m=3..5} (−1)^m ε^{m−3} [w⁽ᵐ⁾]_{k+1} / K

and at sample k: δ = P_k + ε³ ρ_k, δ' = P'_k − ε² ρ_k, δ'' = P''_k + ε ρ_k. So each damped
quantity is a polynomial in λ (degree 7) plus β λ³ ρ_k(λ), β per joint:

    θ − q = P(λ) + (D/K)³ λ³ ρ
    θ̇ = λ (q' + P'(λ)) − (D/K)² λ³ ρ
    u = τ_L + J λ² (q'' + P''(λ)) + Fθ λ (q' + P'(λ)) + (J D/K − Fθ (D/K)²) λ³ ρ

Nothing is divided by ε: D → 0 is the elastic model (ρ's terms vanish, P → τ_L / K), K → ∞
the rigid one (P → 0). The transmission torque is the joint's whole torque τ_L = Kδ + Dδ̇,
a polynomial in λ as before.

*Initial condition.* The filter starts in the steady state of the second-order Taylor
polynomial of its input at the start: δ(0) = (τ_L − ε τ_L' + ε² τ_L'') / K at s = 0 (exact
jets, no interpolated derivative), i.e. ρ_0 = Σ_{m=3..5} (−1)^{m+1} ε^{m−3} w⁽ᵐ⁾(0) / K. Then
δ''(0) = τ_L''(0) / K: the motor starts with the elastic model's acceleration, and
θ̇(0) = q̇ + (τ_L' − ε τ_L'') / K. At a rest start whose τ_L has no derivatives that is the
static equilibrium δ = τ_L / K = g / K. A start in motion (or a rest start with a jerk, where
the elastic model too has the motor moving at t = 0, θ̇ = q̇ + τ̇_L / K) is taken the same way:
it keeps the damped model continuous with the elastic one as D → 0. The held rest start
(δ = τ_L / K, δ̇ = 0 with a jerk) is not built: it needs a motor torque ∝ 1 / D at t = 0 and
has no D → 0 limit. The simulation starts from this state.

Certified Λ
-----------
The λ axis (0, λ_top] is cut into cells; on a cell [a, b] every quantity is enclosed by
interval arithmetic: each polynomial term c_h λʰ is monotone for λ ≥ 0, e^{−h/ε} is
increasing in λ, and the recurrence of ρ is run on intervals (its factor is in [0, 1], so
the enclosures do not blow up). A row is certainly met on a cell when its enclosure lies
within its bounds, certainly broken when it lies outside; a cell where some joint is
neither is cut into 4, down to a width of ``lam_rtol`` relative. No interval or island of Λ is
missed: a λ counts as feasible only when its cell is certainly met, and every end lies in a
cell of relative width at most ``lam_rtol`` (the undecided cells, left out: Λ is given from
inside; where the enclosures' round-off spans more than one cell, the undecided cells at an
end are a few, each that narrow). The enclosures are padded by 1e-13 of their terms'
magnitudes for the round-off of the sums, and the pieces' third to fifth derivatives
(differences of the samples' values over h³ to h⁵, formed in double-double arithmetic: their
cancellation costs ε_mach² of the values, not ε_mach) by a bound of their round-off,
2^16 ε_mach² of those values over h^m plus 64 ε_mach of the terms (:func:`_hermite`). That
round-off enters the tails weighted by (λ D / (K h))⁵, so the input is interpolated through
knots no closer than 1/2000 of the duration or 1/1000 of the filter's time constant at the
undamped model's largest end, whichever is smaller (:func:`knot_spacing`): on a finer grid,
the samples between two knots take their piece's quintic where they are, and the sets are
those of the knots' input at every sample. A cell (below 1e-6 relative) whose
enclosures stop narrowing when cut is left open, as is every open cell once the budget of
20,000 cells is spent, and the result says so (Λ from inside, not enclosed to
``lam_rtol``; certified scaling then stops, not certified). λ_top starts
at twice the largest finite end of the undamped model's sets and is doubled until some limit
is certainly broken on the top cell (at most 30 times).

Supported: linear springs, viscous friction, every limit kind but torque_speed, the elastic
model (the rigid model has no spring, and no damper: its results do not change). Nonlinear
springs, Coulomb friction, parameter boxes, torque-speed limits and ``optimize`` are refused
with damping. With D = 0 (the default) this module is never called: every result is bit for
bit that of the elastic model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba.typed import List

from ._numba import njit
from ._problem import sample_derivatives
from ._rows import Rows, solved_rows, stacked_rows
from .errors import InputError
from .feasible import LOWER, NO_BOUND, UPPER, RowSets, intersect_rows
from .jets import dynamics_jets
from .limits import Limit, LimitRows
from .model import ElasticRobot
from .polynomials import polyval, without_roundoff
from .quantities import by_kind
from .trajectory import Trajectory

__all__ = [
    "DAMPED",
    "LAM_RTOL",
    "DampedRows",
    "DampedSeries",
    "check_damping",
    "damped_rows",
    "damped_series",
    "damped_values",
    "has_damping",
]

#: The quantities the damper changes (the others stay polynomials in λ).
DAMPED = ("deflection", "motor_velocity", "torque")
#: Relative width of the λ-cells at which the refinement stops: the ends' tolerance.
LAM_RTOL = 1e-9
_WIDTH = 5  # λ-coefficients of the damped quantities' polynomial parts (degree 4)
_PAD = 1e-13  # round-off padding of an enclosure, relative to its terms' magnitudes
_START_CELLS = 32
_SPLIT = 4  # parts an open cell is cut into
_SCREEN = 8  # first cells per wider cell whose decided rows they take (_screened)
_DOUBLINGS = 30
_MAX_CELLS = 20_000
_RHO_VALUES = 2_000_000  # ρ's enclosures held at once by _decide (both bounds: 32 MB)


def has_damping(robot: ElasticRobot) -> bool:
    """Whether any joint of the robot has a damper."""
    return bool(np.any(robot.damping))


def check_damping(limits: tuple[Limit, ...], uncertainty: object = None) -> None:
    """Refuse what the damped model does not support (the robot's own drive models are
    checked by :class:`~dynscale.model.ElasticRobot`).

    Raises
    ------
    InputError
        For a torque_speed limit or a parameter box, naming the field.
    """
    for lim in limits:
        if lim.kind not in (*DAMPED, *_PLAIN):
            raise InputError(
                f"limits: expected limits of kinds {', '.join((*DAMPED, *_PLAIN))} with "
                f"damping, got {lim.kind} (its bound moves with θ̇, not built for the damper)",
                field=lim.kind,
            )
    if uncertainty is not None:
        raise InputError(
            "uncertainty: expected no parameter box with damping (the damped sets are not "
            "multi-affine in the parameters), got one",
            field="uncertainty",
        )


_PLAIN = ("transmission_torque", "velocity", "acceleration", "jerk")


# -- the filter's input and the damped quantities' structure ----------------------------


def _input(robot: ElasticRobot, derivs: np.ndarray) -> np.ndarray:
    """W (3, 3, S, n): the λʰ-coefficient (axis 1) of the m-th s-derivative (axis 0) of τ_L."""
    jets = without_roundoff(robot, derivs, dynamics_jets(robot, derivs))
    tau, grav, fq = jets.inertial, jets.gravity, robot.link_friction
    return np.stack([np.stack([grav[m], fq * derivs[1 + m], tau[m]]) for m in range(3)])


def _hermite(w: np.ndarray, gaps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Derivatives d_m = w⁽ᵐ⁾ at the start of each piece, m = 0..5, and their changes Δ_m
    across it, m = 3..5, of the C² quintic through value, slope and curvature at the
    samples, with a bound of their round-off.

    ``w`` (3, H, S, n) as from :func:`_input`; returns (9, H, S, n): d0..d5 then Δ3..Δ5,
    with the last sample a piece of zero higher derivatives (its jump ends the recurrence),
    and the bound (3, H, S − 1, n) of orders 3..5 (both d_m and Δ_m).

    The quintic's top coefficients are differences of the samples' values over h³ to h⁵:
    formed in double-double arithmetic (:func:`_pieces`), their cancellation costs ε² of
    the values, not ε, so that a grid finer than the filter's time constant λ D / K (whose
    tails weigh w⁽⁵⁾ by ε²) stays decidable down to the knots' spacing
    (:func:`knot_spacing`). The changes Δ_m are formed as such, not as differences of the
    ends' derivatives.
    """
    out = np.zeros((9, *w.shape[1:]))
    out[:3] = w
    bound = np.zeros((3, w.shape[1], gaps.size, w.shape[3]))
    _pieces(np.ascontiguousarray(w), gaps, out, bound)
    return out, bound


_SPLITTER = 2.0**27 + 1.0  # Veltkamp's split of a double into two halves of 26 bits
_EPS = float(np.finfo(float).eps)


@njit
def _pieces(w, gaps, out, bound):  # pragma: no cover
    """:func:`_hermite`'s derivatives and bounds of every piece, into ``out`` and
    ``bound``. The round-off: relative (the divisions, products, the sum of Δ3) plus the
    absolute ε² of the double-double differences (≤ 150 ε² of the values in each x_m, times
    the factors up to 120, over h^m: 2^16 covers it)."""
    for p in range(w.shape[1]):
        for k in range(gaps.size):
            h = gaps[k]
            hm = (math.pow(h, 3.0), math.pow(h, 4.0), math.pow(h, 5.0))
            for j in range(w.shape[3]):
                v0, v1, v2 = w[0, p, k, j], w[1, p, k, j], w[2, p, k, j]
                n0, n1, n2 = w[0, p, k + 1, j], w[1, p, k + 1, j], w[2, p, k + 1, j]
                # a = n0 − v0 − v1 h − ½ v2 h², b = (n1 − v1 − v2 h) h, c = (n2 − v2) h²
                ah, al = _dd_add(n0, 0.0, -v0, 0.0)
                ph, pl = _two_prod(v1, h)
                ah, al = _dd_add(ah, al, -ph, -pl)
                ph, pl = _two_prod(0.5 * v2, h)
                ph, pl = _dd_times(ph, pl, h)
                ah, al = _dd_add(ah, al, -ph, -pl)
                bh, bl = _dd_add(n1, 0.0, -v1, 0.0)
                ph, pl = _two_prod(v2, h)
                bh, bl = _dd_add(bh, bl, -ph, -pl)
                bh, bl = _dd_times(bh, bl, h)
                ch, cl = _dd_add(n2, 0.0, -v2, 0.0)
                ch, cl = _dd_times(ch, cl, h)
                ch, cl = _dd_times(ch, cl, h)
                # the quintic's top coefficients c3, c4, c5 (factors of powers of 2: exact)
                xh, xl = _dd_times(ah, al, 10.0)
                xh, xl = _dd_add(xh, xl, -4.0 * bh, -4.0 * bl)
                c3 = _dd_add(xh, xl, 0.5 * ch, 0.5 * cl)[0] / hm[0]
                xh, xl = _dd_times(ah, al, -15.0)
                ph, pl = _dd_times(bh, bl, 7.0)
                xh, xl = _dd_add(xh, xl, ph, pl)
                c4 = _dd_add(xh, xl, -ch, -cl)[0] / hm[1]
                xh, xl = _dd_times(ah, al, 6.0)
                ph, pl = _dd_times(bh, bl, -3.0)
                xh, xl = _dd_add(xh, xl, ph, pl)
                c5 = _dd_add(xh, xl, 0.5 * ch, 0.5 * cl)[0] / hm[2]
                d3, d4, d5 = 6 * c3, 24 * c4, 120 * c5
                t3, t4 = 24 * c4 * h, 60 * c5 * h * h
                out[3, p, k, j], out[4, p, k, j], out[5, p, k, j] = d3, d4, d5
                out[6, p, k, j] = t3 + t4
                out[7, p, k, j] = 120 * c5 * h
                size = abs(n0) + abs(v0) + (abs(v1) + abs(n1)) * h + (abs(v2) + abs(n2)) * h * h
                magnitude = (abs(d3) + abs(t3) + abs(t4), abs(d4) + abs(out[7, p, k, j]), abs(d5))
                for m in range(3):
                    tiny = 2.0**16 * _EPS**2 * size / hm[m]
                    bound[m, p, k, j] = 64 * _EPS * magnitude[m] + tiny


@njit(inline="always")
def _two_prod(x, y):  # pragma: no cover
    """x y as a double-double (hi, lo), exactly (Dekker's product)."""
    p = x * y
    t = _SPLITTER * x
    xh = t - (t - x)
    t = _SPLITTER * y
    yh = t - (t - y)
    xl, yl = x - xh, y - yh
    return p, ((xh * yh - p) + xh * yl + xl * yh) + xl * yl


@njit(inline="always")
def _dd_times(xh, xl, y):  # pragma: no cover
    """A double-double times a double (error ≤ a few ε² of the product)."""
    p, e = _two_prod(xh, y)
    e = e + xl * y
    hi = p + e
    return hi, e - (hi - p)


@njit(inline="always")
def _dd_add(hi, lo, xh, xl):  # pragma: no cover
    """(hi, lo) + (xh, xl) as a double-double (error ≤ a few ε² of the terms)."""
    s = hi + xh  # Knuth's two-sum of hi and xh
    v = s - hi
    err = (hi - (s - v)) + (xh - v)
    lo = lo + err + xl
    hi = s + lo
    return hi, lo - (hi - s)


def _taylor(w: np.ndarray, ratio: np.ndarray, first: int, shift: int) -> np.ndarray:
    """Σ_{m=first..2} (−ratio λ)^(m−first) w_m(λ) λ^shift as (S, n, _WIDTH) coefficients."""
    out = np.zeros((*w.shape[2:], _WIDTH))
    for m in range(first, 3):
        for h in range(3):
            out[..., m - first + h + shift] += (-ratio) ** (m - first) * w[m, h]
    return out


def _tail(d: np.ndarray, ratio: np.ndarray, kinv: np.ndarray) -> np.ndarray:
    """Σ_{m=3..5} (−1)^m (ratio λ)^(m−3) d_m(λ) / K as (..., n, 5) coefficients, ``d`` the
    (3, 3, ..., n) derivatives of orders 3..5 by λ-power."""
    out = np.zeros((*d.shape[2:], 5))
    for m in range(3):
        for h in range(3):
            out[..., m + h] += (-1.0) ** (m + 3) * ratio**m * kinv * d[m, h]
    return out


@dataclass(frozen=True, eq=False)
class DampedSeries:
    """The damped quantities at the samples, each ``poly(λ) + beta λ³ ρ(λ)``, with
    ρ_{k+1} = E_k ρ_k + (A_k − B_k)(λ) + (1 − E_k) B_k(λ), ρ_0 = 0, E_k = e^{−h_k / ε}
    (module text; the change A_k − B_k is formed in the coefficients, exactly).

    Attributes
    ----------
    polys : dict of str to ndarray, shape (S, n, 5)
        λ-coefficients of the polynomial part of "deflection", "motor_velocity", "torque".
    beta : dict of str to ndarray, shape (n,)
        Weight of λ³ ρ in each.
    start, change : ndarray, shape (S - 1, n, 5)
        λ-coefficients of B_k and A_k − B_k, A_k and B_k the tails
        Σ_{m≥3} (−1)^m ε^{m−3} w⁽ᵐ⁾ / K of each piece's input at its end and its start.
    gaps : ndarray, shape (S - 1,)
        Sample spacing h_k, s.
    ratio : ndarray, shape (n,)
        D / K, s.
    noise : ndarray, shape (S - 1, n, 5)
        Non-negative λ-coefficients of a bound of the tails' round-off.
    times : ndarray, shape (S,)
        The sample times, s.
    """

    polys: dict[str, np.ndarray]
    beta: dict[str, np.ndarray]
    start: np.ndarray
    change: np.ndarray
    gaps: np.ndarray
    ratio: np.ndarray
    noise: np.ndarray
    times: np.ndarray

    def rho(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Enclosures (lo, hi) of ρ at every sample on the λ-cells [a, b], (C, S, n)."""
        need = np.ones((a.size, self.ratio.size), dtype=np.bool_)
        return _recurrence(self.terms, a, b, need)

    @property
    def terms(self) -> tuple[np.ndarray, ...]:
        """What :func:`_recurrence` reads: ``start``, ``change``, ``noise``, the distinct
        gaps and each piece's index into them, ``ratio``."""
        gaps, gap_of = np.unique(self.gaps, return_inverse=True)
        return self.start, self.change, self.noise, gaps, gap_of, self.ratio

    def enclose(self, name: str, a: np.ndarray, b: np.ndarray, rho=None):
        """Enclosures (lo, hi) of a damped quantity on the λ-cells [a, b], (C, S, n)."""
        r_lo, r_hi = self.rho(a, b) if rho is None else rho
        p_lo, p_hi = enclose(self.polys[name], a, b)
        beta = self.beta[name]
        lo3, hi3 = (a**3)[:, None, None], (b**3)[:, None, None]
        # beta λ³ ρ: a product of intervals, λ³ ≥ 0
        cands = [beta * x * y for x in (lo3, hi3) for y in (r_lo, r_hi)]
        t_lo, t_hi = np.minimum.reduce(cands), np.maximum.reduce(cands)
        pad = _PAD * np.maximum(np.abs(t_lo), np.abs(t_hi))
        return p_lo + t_lo - pad, p_hi + t_hi + pad

    def values(self, lam: float) -> dict[str, np.ndarray]:
        """The damped quantities at one λ, (S, n) each."""
        x = np.array([float(lam)])
        lo, hi = self.rho(x, x)
        rho = 0.5 * (lo + hi)[0]
        return {
            name: polyval(p, lam) + self.beta[name] * lam**3 * rho for name, p in self.polys.items()
        }


#: Least spacing of the filter's knots: this fraction of the duration or of the filter's
#: time constant at the λ of interest, whichever is smaller (see :func:`knot_spacing`).
KNOT_SPACING = (1 / 2000, 1 / 1000)


@njit
def _greedy(times, gap):  # pragma: no cover
    """Each next sample at least ``gap`` after the last one picked, from the first; the
    last sample always (the one picked before it dropped when nearer than gap / 2)."""
    picked = np.empty(times.size, dtype=np.intp)
    picked[0], count = 0, 1
    for i in range(1, times.size - 1):
        if times[i] - times[picked[count - 1]] >= gap:
            picked[count] = i
            count += 1
    if count > 1 and times[-1] - times[picked[count - 1]] < 0.5 * gap:
        count -= 1
    picked[count] = times.size - 1
    return picked[: count + 1].copy()


def knot_spacing(robot: ElasticRobot, times: np.ndarray, lam: float) -> float:
    """The least spacing of the filter's knots (s) for the values near ``lam``: the smaller
    of :data:`KNOT_SPACING` times the duration and times the filter's time constant
    λ max(D / K) in the original time.

    On a grid much finer than both the pieces' higher derivatives, differences over h³ to
    h⁵, are round-off weighted by (λ D / (K h))⁵ in the tails: the enclosures widen until
    no cell is decided (10,001 samples of a 1 s motion with D / K = 0.1 s gave λ_max 1.27
    for 2.36, in 50 s). Both scales are needed: the duration alone would space the knots of
    a short move before a long hold far too widely for the move, the time constant alone
    those of a motion short against the filter. Both scale with the duration (λ does), so
    the sets of a slower motion are still proportional to it."""
    duration = float(times[-1] - times[0])
    filter_time = float(lam) * float(np.max(robot.damping / robot.stiffness, initial=0.0))
    return min(KNOT_SPACING[0] * duration, KNOT_SPACING[1] * filter_time)


def _knots(times: np.ndarray, spacing: float) -> np.ndarray:
    """The samples the filter's input is interpolated through: every one on a grid no finer
    than ``spacing`` (:func:`knot_spacing`), else a subset spaced at least that; the samples
    between two knots take their piece's quintic where they are (:func:`_between`)."""
    gap = spacing * (1 - 1e-9)  # a grid of that spacing keeps every sample
    if times.size < 3 or np.min(np.diff(times)) >= gap:
        return np.arange(times.size)
    return _greedy(np.asarray(times, dtype=float), gap)


def _between(
    d: np.ndarray, bound: np.ndarray, knots: np.ndarray, times: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_hermite`'s derivatives and bounds at every sample from those of the pieces
    between the knots (``d``, ``bound``): a sample at σ into its piece takes that quintic's
    value and derivatives d0..d5 at σ (the input is the knots' quintic at every sample, not
    the exact jets with the quintic's higher derivatives: that mix is exact only to O(h⁴)),
    its change to the next sample formed as such (no difference of nearly equal values), and
    a bound of the piece's round-off carried to σ ≤ h (plus its own products')."""
    piece = np.searchsorted(knots, np.arange(times.size - 1), side="right") - 1
    c = d[3:6][:, :, piece]  # d3, d4, d5 at each sample's piece start
    at = times[knots]
    s0 = (times[:-1] - at[piece])[:, None]
    step = np.diff(times)[:, None]
    h = (at[piece + 1] - at[piece])[:, None]
    out = np.zeros((9, d.shape[1], times.size, d.shape[3]))
    out[:3, :, -1] = d[:3, :, -1]  # the last sample is the last knot
    v = d[:3][:, :, piece]  # value, slope and curvature at each sample's piece start
    top = c[0] / 6 + s0 * (c[1] / 24 + s0 * c[2] / 120)  # the value's terms of order 3-5 / σ³
    out[0, :, :-1] = v[0] + s0 * (v[1] + s0 * (v[2] / 2 + s0 * top))
    out[1, :, :-1] = v[1] + s0 * (v[2] + s0 * (c[0] / 2 + s0 * (c[1] / 6 + s0 * c[2] / 24)))
    out[2, :, :-1] = v[2] + s0 * (c[0] + s0 * (c[1] / 2 + s0 * c[2] / 6))
    out[3, :, :-1] = c[0] + s0 * (c[1] + 0.5 * s0 * c[2])
    out[4, :, :-1] = c[1] + s0 * c[2]
    out[5, :, :-1] = c[2]
    out[6, :, :-1] = step * (c[1] + c[2] * (s0 + 0.5 * step))
    out[7, :, :-1] = step * c[2]  # a quintic's fifth derivative is constant: Δ5 = 0
    b, mag = bound[:, :, piece], np.abs(c)
    carried = np.empty((3, *b.shape[1:]))
    carried[0] = (
        b[0] + h * (b[1] + 0.5 * h * b[2]) + 8 * _EPS * (mag[0] + h * (mag[1] + h * mag[2]))
    )
    carried[1] = b[1] + h * b[2] + 8 * _EPS * (mag[1] + h * mag[2])
    carried[2] = b[2]
    return out, carried


def damped_series(
    robot: ElasticRobot, derivs: np.ndarray, times: np.ndarray, spacing: float
) -> DampedSeries:
    """The structure of the damped quantities of the module text at the sample ``times``
    (``derivs`` (5, S, n) the path's derivatives there, in the original time), the filter's
    knots spaced at least ``spacing`` (:func:`knot_spacing`)."""
    gaps = np.diff(times)
    w = _input(robot, derivs)
    knots = _knots(times, spacing)
    if knots.size == times.size:
        d, bound = _hermite(w, gaps)
    else:  # the quintic through the knots, at every sample
        d, bound = _hermite(np.ascontiguousarray(w[:, :, knots]), np.diff(times[knots]))
        d, bound = _between(d, bound, knots, times)
        w = d[:3]
    kinv, ratio = robot.inverse_stiffness, robot.damping / robot.stiffness
    jm, ft = robot.rotor_inertia, robot.motor_friction
    deflection = kinv[:, None] * _taylor(w, ratio, 0, 0)  # (τ_L − ε τ_L' + ε² τ_L'') / K
    velocity = kinv[:, None] * _taylor(w, ratio, 1, 1)  # λ (τ_L' − ε τ_L'') / K
    velocity[..., 1] += derivs[1]
    torque = ft[:, None] * velocity
    torque[..., :3] += np.moveaxis(w[0], 0, -1)  # τ_L
    torque[..., 2:5] += (jm * kinv)[:, None] * np.moveaxis(w[2], 0, -1)  # J λ² τ_L'' / K
    torque[..., 2] += jm * derivs[2]
    beta = {
        "deflection": ratio**3,
        "motor_velocity": -(ratio**2),
        "torque": jm * ratio - ft * ratio**2,
    }
    polys = {"deflection": deflection, "motor_velocity": velocity, "torque": torque}
    start = _tail(d[3:6, :, :-1], ratio, kinv)
    change = _tail(d[6:9, :, :-1], ratio, kinv)
    noise = _noise(bound, ratio, kinv)
    return DampedSeries(polys, beta, start, change, gaps, ratio, noise, np.asarray(times))


def _noise(bound: np.ndarray, ratio: np.ndarray, kinv: np.ndarray) -> np.ndarray:
    """A bound of the round-off of the tails (both ``start`` and ``change``), (S − 1, n, 5)
    non-negative λ-coefficients: the tail of the round-off ``bound`` of orders 3..5
    (:func:`_hermite`) with every term counted positive, and its own products and sums."""
    signs = np.array([-1.0, 1.0, -1.0])[:, None, None, None]  # undo _tail's (−1)^m
    return (1 + 64 * np.finfo(float).eps) * _tail(signs * bound, ratio, kinv)


def damped_values(
    robot: ElasticRobot, trajectory: Trajectory, times: np.ndarray, lam: float
) -> dict[str, np.ndarray]:
    """θ − q, θ̇ and u of the damped model for the motion scaled by λ, at the original
    ``times`` (sorted; the filter's knots among them, :func:`knot_spacing` at λ), (S, n)
    each."""
    derivs = sample_derivatives(trajectory, times)
    return damped_series(robot, derivs, times, knot_spacing(robot, times, lam)).values(lam)


# -- interval enclosures ----------------------------------------------------------------


def enclose(coeffs: np.ndarray, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Enclosure (lo, hi) of polynomials (..., k) in λ ≥ 0 on the cells [a, b], (C, ...):
    term by term (each c_h λʰ is monotone), padded for round-off."""
    shape = (a.size,) + (1,) * (coeffs.ndim - 1)
    lo = np.zeros((a.size, *coeffs.shape[:-1]))
    hi, size = lo.copy(), lo.copy()
    for h in range(coeffs.shape[-1]):
        c = coeffs[..., h]
        if not c.any():
            continue
        x, y = c * (a**h).reshape(shape), c * (b**h).reshape(shape)
        lo += np.minimum(x, y)
        hi += np.maximum(x, y)
        size += np.maximum(np.abs(x), np.abs(y))
    return lo - _PAD * size, hi + _PAD * size


@njit
def _rho_cells(terms, j, a, b, last):  # pragma: no cover
    """ρ of joint ``j`` at samples 0..``last`` on the cells [a, b], (C, last + 1), as
    :func:`_recurrence` says; ``terms`` as :meth:`DampedSeries.terms`.

    Written for speed, the values unchanged: the cells are the inner loop (one recurrence
    per cell, side by side: vectorized), the tails' terms enclosed in a loop of their own
    before the serial step, the λ powers of a fixed count (:data:`_WIDTH`: unrolled), the
    exponentials once per distinct gap (a uniform grid's gaps differ by round-off only)."""
    start, change, noise, gaps, gap_of, ratios = terms
    cells, ratio = a.size, ratios[j]
    pa = np.ones((_WIDTH, cells))
    pb = np.ones((_WIDTH, cells))
    for h in range(1, _WIDTH):
        pa[h] = pa[h - 1] * a
        pb[h] = pb[h - 1] * b
    ea = np.zeros((gaps.size, cells))
    eb = np.zeros((gaps.size, cells))
    for g in range(gaps.size):
        for c in range(cells):
            ea[g, c] = np.exp(-gaps[g] / (a[c] * ratio)) if a[c] * ratio > 0.0 else 0.0
            eb[g, c] = np.exp(-gaps[g] / (b[c] * ratio)) if b[c] * ratio > 0.0 else 0.0
    lo = np.zeros((last + 1, cells))
    hi = np.zeros((last + 1, cells))
    b_lo, b_hi, g_lo, g_hi = np.zeros(cells), np.zeros(cells), np.zeros(cells), np.zeros(cells)
    for k in range(last):
        for c in range(cells):  # B_k and G_k on each cell, term by term
            ba = bb = ga = gb = size_b = size_g = nz = 0.0
            for h in range(_WIDTH):
                nz += noise[k, j, h] * pb[h, c]  # non-negative: largest at b
                u, v = start[k, j, h] * pa[h, c], start[k, j, h] * pb[h, c]
                ba += u if u < v else v
                bb += v if u < v else u
                size_b += max(abs(u), abs(v))
                u, v = change[k, j, h] * pa[h, c], change[k, j, h] * pb[h, c]
                ga += u if u < v else v
                gb += v if u < v else u
                size_g += max(abs(u), abs(v))
            b_lo[c] = ba - (1e-13 * size_b + nz)
            b_hi[c] = bb + (1e-13 * size_b + nz)
            g_lo[c] = ga - (1e-13 * size_g + nz)
            g_hi[c] = gb + (1e-13 * size_g + nz)
        e_a, e_b = ea[gap_of[k]], eb[gap_of[k]]
        for c in range(cells):  # the step, E_k ∈ [E(a), E(b)], 1 − E_k ∈ [fa, fb] ≥ 0
            x, y, ba, bb = lo[k, c], hi[k, c], b_lo[c], b_hi[c]
            fa, fb = 1.0 - e_b[c], 1.0 - e_a[c]
            x = x * (e_a[c] if x >= 0.0 else e_b[c]) + g_lo[c] + ba * (fa if ba >= 0.0 else fb)
            y = y * (e_b[c] if y >= 0.0 else e_a[c]) + g_hi[c] + bb * (fb if bb >= 0.0 else fa)
            lo[k + 1, c] = x
            hi[k + 1, c] = y
    return lo.T, hi.T


@njit
def _recurrence(terms, a, b, need):  # pragma: no cover
    """ρ_{k+1} = E_k ρ_k + G_k + (1 − E_k) B_k on the cells [a, b] in intervals, ρ_0 = 0:
    B (``start``) and G (``change``) enclosed term by term (each c_h λʰ monotone for λ ≥ 0,
    padded by 1e-13 of the terms for round-off), E_k ∈ [E(a), E(b)] ⊂ [0, 1] (increasing
    in λ), both widened by their round-off bound ``noise``; returns (lo, hi) of shape
    (C, S, n), 0 where ``need`` (C, n) is False."""
    pieces, dof, _ = terms[0].shape
    lo = np.zeros((a.size, pieces + 1, dof))
    hi = np.zeros((a.size, pieces + 1, dof))
    for j in range(dof):
        cells = np.flatnonzero(need[:, j])
        r_lo, r_hi = _rho_cells(terms, j, a[cells], b[cells], pieces)
        for i in range(cells.size):
            lo[cells[i], :, j] = r_lo[i]
            hi[cells[i], :, j] = r_hi[i]
    return lo, hi


# -- the certified row sets -------------------------------------------------------------


@dataclass(frozen=True)
class _Table:
    """Every row as poly(λ) + beta λ³ ρ[sample, joint](λ), with its bounds (beta = 0 for
    the quantities without a damper), grouped by joint: rows ``first[j]:first[j + 1]`` are
    joint j's, row i is row ``order[i]`` of :func:`dynscale._rows.stacked_rows`."""

    poly: np.ndarray  # (R, 5)
    beta: np.ndarray  # (R,)
    sample: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    first: np.ndarray  # (n + 1,)
    order: np.ndarray  # (R,)

    @property
    def kernel_args(self) -> tuple:
        """The arrays :func:`_decide` reads."""
        return self.poly, self.beta, self.lower, self.upper, self.sample, self.first

    @property
    def dof(self) -> int:
        """Joints n."""
        return self.first.size - 1


def _table(blocks: list[LimitRows], series: DampedSeries, dof: int) -> _Table:
    """The rows of the blocks in the form of :class:`_Table`."""
    stacked = stacked_rows(blocks)
    polys, betas = [], []
    for blk in blocks:
        name = by_kind(blk.kind).name
        s, n, k = blk.coeffs.shape
        poly = np.zeros((s, n, _WIDTH))
        if name in DAMPED:
            poly[...] = series.polys[name]
            beta = np.broadcast_to(series.beta[name], (s, n))
        else:
            poly[..., :k] = blk.coeffs
            beta = np.zeros((s, n))
        polys.append(poly.reshape(-1, _WIDTH))
        betas.append(beta.ravel())
    order = np.argsort(stacked[5], kind="stable")
    first = np.searchsorted(stacked[5][order], np.arange(dof + 1))
    return _Table(
        np.concatenate(polys)[order],
        np.concatenate(betas)[order],
        stacked[4][order],
        stacked[1][order],
        stacked[2][order],
        first,
        order,
    )


#: A row's status on a cell, one byte: undecided, met or broken (the low two bits), and
#: the side it leaves its bounds on (for naming ends; the bit :data:`_UPPER_BIT`).
_MET, _BROKEN, _STATE, _UPPER_BIT = 1, 2, 3, 4


@dataclass
class _Cells:
    """Decided cells: their ends, and per row its status (``_MET``, ``_BROKEN`` or 0,
    undecided, with the side bit ``_UPPER_BIT``)."""

    a: list[np.ndarray]
    b: list[np.ndarray]
    status: list[np.ndarray]


@njit
def _decide(
    poly, beta, lower, upper, sample, first, terms, a, b, need, status, flags, budget
):  # pragma: no cover
    """One pass of :func:`_refine` on the cells [a, b]: the rows of the joints ``need``
    (C, n) marks that are undecided (``status`` 0 in its low bits) are enclosed and
    classified in place (``status``, (C, R): see :class:`_Cells`), and so are the flags
    (2, C, n) of those joints: some row broken, some row undecided (the other joints keep
    their parent's); returns per cell the widest enclosure of an undecided row of a needed
    joint. ρ is enclosed for as many cells at a time as keep ``budget`` values of each
    bound in memory.

    The enclosures are :func:`enclose`'s and :meth:`DampedSeries.enclose`'s, operation for
    operation: the polynomial part term by term, beta λ³ ρ a product of intervals, each
    padded by 1e-13 of its terms; ρ up to the last undecided sample of the joint."""
    widest = np.zeros(a.size)
    for j in range(need.shape[1]):
        rows = np.arange(first[j], first[j + 1])
        chosen = np.flatnonzero(need[:, j])
        last = 0
        for c in chosen:
            for r in rows:
                if status[c, r] & _STATE == 0 and beta[r] != 0.0:
                    last = max(last, sample[r])
        # ρ of a block of cells at a time: (cells, samples) at once took 5 GB at 20,001
        # samples (D/K = 0.5 s, case I); each cell's recurrence is its own
        block = max(1, budget // (last + 1))
        for lo in range(0, chosen.size, block):
            part = chosen[lo : lo + block]
            r_lo, r_hi = _rho_cells(terms, j, a[part], b[part], last)
            for i in range(part.size):
                c = part[i]
                _classify(
                    poly,
                    beta,
                    lower,
                    upper,
                    sample,
                    rows,
                    a[c],
                    b[c],
                    r_lo[i],
                    r_hi[i],
                    status[c],
                    widest,
                    c,
                )
                flags[0, c, j] = flags[1, c, j] = False
                for r in rows:
                    flags[0, c, j] |= status[c, r] & _STATE == _BROKEN
                    flags[1, c, j] |= status[c, r] & _STATE == 0
    return widest


@njit
def _classify(
    poly, beta, lower, upper, sample, rows, a, b, r_lo, r_hi, status, widest, c
):  # pragma: no cover
    """Enclose the undecided ``rows`` on the cell [a, b] (ρ ``r_lo``, ``r_hi`` by sample),
    set their ``status`` with its side, and widen ``widest[c]`` by those left undecided."""
    qa = np.ones(_WIDTH)
    qb = np.ones(_WIDTH)
    for h in range(1, _WIDTH):  # as numpy's a ** h: a square, then pow
        qa[h] = a * a if h == 2 else math.pow(a, float(h))
        qb[h] = b * b if h == 2 else math.pow(b, float(h))
    lo3, hi3 = math.pow(a, 3.0), math.pow(b, 3.0)
    for r in rows:
        if status[r] & _STATE:
            continue
        lo = hi = size = 0.0
        for h in range(_WIDTH):
            u, v = poly[r, h] * qa[h], poly[r, h] * qb[h]
            lo += min(u, v)
            hi += max(u, v)
            size += max(abs(u), abs(v))
        lo -= _PAD * size
        hi += _PAD * size
        if beta[r] != 0.0:
            k = sample[r]
            t1, t2 = beta[r] * lo3 * r_lo[k], beta[r] * lo3 * r_hi[k]
            t3, t4 = beta[r] * hi3 * r_lo[k], beta[r] * hi3 * r_hi[k]
            t_lo, t_hi = min(t1, t2, t3, t4), max(t1, t2, t3, t4)
            pad = _PAD * max(abs(t_lo), abs(t_hi))
            lo = lo + t_lo - pad
            hi = hi + t_hi + pad
        state = 0
        if lo >= lower[r] and hi <= upper[r]:
            state = _MET
        elif hi < lower[r] or lo > upper[r]:
            state = _BROKEN
        else:
            widest[c] = max(widest[c], hi - lo)
        status[r] = state | (_UPPER_BIT if hi - upper[r] >= lower[r] - lo else 0)


def _refine(table, series, a, b, lam_rtol, cells: _Cells) -> bool:
    """Decide the cells [a, b], cutting the open ones; False when the cell budget ran out
    or some cell's enclosures stopped narrowing before it reached ``lam_rtol``.

    A row certainly met or broken on a cell is so on its parts: only the rows undecided on
    a cut cell, of its open joints, are enclosed again (:func:`_decide`). A cell at 0 is cut
    down to a width of ``lam_rtol`` of the first cells' top."""
    count, floor = 0, lam_rtol * float(b.max(initial=0.0))
    args, terms = table.kernel_args, series.terms
    status = _screened(args, terms, a, b, table.dof)
    need = np.ones((a.size, table.dof), dtype=bool)
    parent = np.full(a.size, np.inf)  # widest enclosure of an undecided row on the parent
    flags = np.zeros((2, *need.shape), dtype=bool)  # per cell and joint: broken, undecided
    finished = True
    while a.size:
        count += a.size
        width = _decide(*args, terms, a, b, need, status, flags, _RHO_VALUES)
        open_joint = flags[1] & ~flags[0]
        split = open_joint.any(axis=1) & (b - a > lam_rtol * np.maximum(b, floor))
        # an enclosure that no longer narrows when its cell is cut is at its round-off
        # floor (the tails' padding; looked for on cells below 1e-6 relative): further cuts
        # cannot decide, the cell stays open
        stalled = split & (width > 0.9 * parent) & (b - a < 1e-6 * b)
        finished = finished and not stalled.any()
        split &= ~stalled
        if count > _MAX_CELLS and split.any():  # the budget is spent: the open cells stay
            finished = False  # as they are (dropped, they would join their neighbours' runs)
            split[:] = False
        keep = ~split
        cells.a.append(a[keep])
        cells.b.append(b[keep])
        cells.status.append(status[keep])
        # each open cell into _SPLIT equal parts (fewer passes than halving, same cells)
        frac = np.arange(_SPLIT + 1) / _SPLIT
        edges = a[split, None] + (b[split] - a[split])[:, None] * frac
        a, b = edges[:, :-1].ravel(), edges[:, 1:].ravel()
        b[_SPLIT - 1 :: _SPLIT] = edges[:, -1]  # the old ends exactly
        status = np.repeat(status[split], _SPLIT, axis=0)
        need = np.repeat(open_joint[split], _SPLIT, axis=0)
        flags = np.repeat(flags[:, split], _SPLIT, axis=1)
        parent = np.repeat(width[split], _SPLIT)
    return finished


def _screened(args: tuple, terms: tuple, a: np.ndarray, b: np.ndarray, dof: int) -> np.ndarray:
    """Status (C, R rounded up to 8; see :class:`_Cells`) of the rows on the cells [a, b]
    as far as the unions of :data:`_SCREEN` neighbouring cells decide them (0 where not): a row met
    or broken on a cell is so, on the same side, on its parts (the enclosures only narrow,
    every operation being monotone), so the cells' own pass encloses the others only."""
    rows = args[0].shape[0]
    status = np.zeros((a.size, -(-rows // 8) * 8), dtype=np.int8)  # 8 rows to a word
    if a.size % _SCREEN or a.size == _SCREEN:
        return status
    wide_a, wide_b = a[::_SCREEN], b[_SCREEN - 1 :: _SCREEN]
    wide = status[: wide_a.size].copy()
    need = np.ones((wide_a.size, dof), dtype=bool)
    flags = np.zeros((2, *need.shape), dtype=bool)
    _decide(*args, terms, wide_a, wide_b, need, wide, flags, _RHO_VALUES)
    return np.repeat(wide, _SCREEN, axis=0)


def _top_broken(cells: _Cells) -> bool:
    """Whether some row is certainly broken on the topmost cell."""
    tops = [float(b.max(initial=-np.inf)) for b in cells.b]
    part = int(np.argmax(tops))
    cell = int(np.argmax(cells.b[part]))
    return bool(np.any(cells.status[part][cell] & _STATE == _BROKEN))


def _row_sets(table: _Table, cells: _Cells, top: float) -> RowSets:
    """Each row's set: the union of the cells where it is certainly met (from inside)."""
    a, b = np.concatenate(cells.a), np.concatenate(cells.b)
    order = np.argsort(a, kind="stable")
    # the cells by λ as (pass, index in its pass): the passes' arrays are not copied
    part = np.repeat(np.arange(len(cells.a)), [x.size for x in cells.a])[order]
    index = np.concatenate([np.arange(x.size) for x in cells.a])[order]
    status = List(cells.status)
    words = List([x.view(np.uint64) for x in cells.status])  # 8 rows to a word
    rows = table.order.size
    runs = _met_runs(status, words, part, index, rows)
    out = RowSets.empty(rows, max(1, int(runs.max(initial=0))))
    sets = (out.lo, out.hi, out.valid, out.lo_side, out.hi_side)
    _fill_runs(status, words, part, index, a[order], b[order], top, sets)
    fields = [getattr(out, name) for name in RowSets.__dataclass_fields__]
    back = [np.empty_like(field) for field in fields]
    for new, field in zip(back, fields, strict=True):
        new[table.order] = field  # back to the order of the rows
    return RowSets(*back)


@njit
def _changed(words, part, index, i):  # pragma: no cover
    """The groups of 8 rows whose status differs between the cells i − 1 and i (by λ; all
    of them at i = 0)."""
    now = words[part[i]][index[i]]
    if i == 0:
        return np.arange(now.size)
    return np.flatnonzero(now != words[part[i - 1]][index[i - 1]])


@njit
def _met_runs(status, words, part, index, rows):  # pragma: no cover
    """Per row, the runs of consecutive cells (by λ) where it is met."""
    runs = np.zeros(rows, dtype=np.int64)
    before = np.zeros(rows, dtype=np.bool_)
    for i in range(part.size):
        now = status[part[i]][index[i]]
        for w in _changed(words, part, index, i):
            for r in range(8 * w, min(8 * w + 8, rows)):
                met = now[r] & _STATE == _MET
                if met and not before[r]:
                    runs[r] += 1
                before[r] = met
    return runs


@njit
def _fill_runs(status, words, part, index, a, b, top, sets):  # pragma: no cover
    """Each row's met runs as its intervals (``sets`` the arrays of
    :class:`~dynscale.feasible.RowSets`), an end named by the side of the row on the cell
    beyond it; a run to the topmost cell is open above (``top``, no bound)."""
    lo, hi, valid, lo_side, hi_side = sets
    rows = lo.shape[0]
    slot = np.zeros(rows, dtype=np.int64)
    before = np.zeros(rows, dtype=np.bool_)
    for i in range(part.size):
        now = status[part[i]][index[i]]
        for w in _changed(words, part, index, i):
            for r in range(8 * w, min(8 * w + 8, rows)):
                met = now[r] & _STATE == _MET
                if met and not before[r]:
                    lo[r, slot[r]] = a[i]
                    valid[r, slot[r]] = True
                    below = _side(status[part[i - 1]][index[i - 1], r]) if i else NO_BOUND
                    lo_side[r, slot[r]] = below
                elif before[r] and not met:
                    hi[r, slot[r]] = b[i - 1]
                    hi_side[r, slot[r]] = _side(now[r])
                    slot[r] += 1
                before[r] = met
    for r in range(rows):
        if before[r]:
            hi[r, slot[r]] = top
            hi_side[r, slot[r]] = NO_BOUND


@njit
def _side(status):  # pragma: no cover
    """The bound a row's status names (UPPER or LOWER)."""
    return UPPER if status & _UPPER_BIT else LOWER


def _start_top(blocks: list[LimitRows], dof: int, lam_unit: float) -> float:
    """Twice the largest finite end of the undamped model's per-joint sets (if none, twice
    ``lam_unit``, the duration: sets, and the knots spaced from this, scale with it)."""
    rows = solved_rows(blocks, lam_unit)
    ends = [e for b in intersect_rows(rows.sets, rows.joint, dof) for e in b.set.finite_ends]
    return 2.0 * max(ends) if ends else 2.0 * lam_unit


@dataclass(frozen=True, eq=False)
class DampedRows:
    """The values of the rows of a damped problem at a λ (``Rows.damped``).

    Attributes
    ----------
    series : DampedSeries
    blocks : list of LimitRows
        The undamped model's blocks, in the order of the rows.
    enclosed : bool
        Whether the λ refinement finished: every end of every set to :data:`LAM_RTOL`, a
        limit certainly broken on the top cell.
    """

    series: DampedSeries
    blocks: list[LimitRows]
    enclosed: bool

    def values(self, lam: float) -> np.ndarray:
        """Every row's value at λ, (R,) in the order of the rows."""
        damped = self.series.values(lam)
        parts = []
        for blk in self.blocks:
            name = by_kind(blk.kind).name
            value = damped[name] if name in DAMPED else polyval(blk.coeffs, lam)
            parts.append(value.ravel())
        return np.concatenate(parts)


def damped_rows(
    blocks: list[LimitRows],
    robot: ElasticRobot,
    trajectory: Trajectory,
    times: np.ndarray,
    lam_unit: float,
    lam_rtol: float = LAM_RTOL,
) -> Rows:
    """The rows of the limit blocks of the damped model with their certified sets (see the
    module text); ``Rows.damped`` says whether the refinement finished (every end to
    ``lam_rtol``, a broken limit on the top cell) and gives the rows' values. ``blocks`` are
    the undamped model's: their coefficients stay in the rows (the damped values are not
    polynomials; their λ⁰ terms, the static values, are the same)."""
    stacked = stacked_rows(blocks)
    top = _start_top(blocks, robot.dof, lam_unit)
    # the knots for λ near the undamped model's largest end (top / 2)
    spacing = knot_spacing(robot, times, 0.5 * top)
    series = damped_series(robot, sample_derivatives(trajectory, times), times, spacing)
    table = _table(blocks, series, robot.dof)
    cells = _Cells([], [], [])
    edges = np.linspace(0.0, top, _START_CELLS + 1)
    done = _refine(table, series, edges[:-1], edges[1:], lam_rtol, cells)
    for _ in range(_DOUBLINGS):
        if not done or _top_broken(cells):
            break
        edges = np.linspace(top, 2.0 * top, _START_CELLS + 1)
        top *= 2.0
        done = _refine(table, series, edges[:-1], edges[1:], lam_rtol, cells)
    done = done and _top_broken(cells)
    return Rows(*stacked, _row_sets(table, cells, top), damped=DampedRows(series, blocks, done))
