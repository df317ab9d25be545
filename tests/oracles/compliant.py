"""Oracles for nonlinear joint springs, δ = φ(τ) = c1 τ + c3 τ³ + c5 τ⁵, written with sympy
independently of dynscale's λ-coefficients.

At a sample time t_k the motion scaled by λ is q_λ(s) = q(t_k + λ s); the spring torque
τ_L(s), the motor position θ(s) = q_λ(s) + φ(τ_L(s)) and the motor torque
u = τ_L + J θ'' + Fθ θ' at s = 0 are formed as expressions of s and differentiated by sympy
(the chain rule through φ is sympy's, not dynscale's formulas); the result, a polynomial in
λ, has its real roots found by mpmath at 30 digits, and Λ is assembled from them with exact
evaluations between consecutive roots.

* :func:`pendulum_rows`: a 1-DoF pendulum, τ_L = I q̈ + m g0 l cos q + Fq q̇ in full (the
  motion's Taylor polynomial of degree 4 about t_k put into cos);
* :func:`planar_2r_rows`: the 2R arm, τ_L(s) from the Lagrangian jets of
  :mod:`oracles.planar2r` (τ's derivatives scale with λ^(k+2), g's with λ^k).
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from . import planar2r

__all__ = ["LAM", "feasible_set", "pendulum_rows", "planar_2r_rows"]

LAM = sp.Symbol("lam", positive=True)
_S = sp.Symbol("s")
_DIGITS = 30


def _r(x: float) -> sp.Rational:
    return sp.Rational(float(x))


def _motor(q1: float, q2: float, spring: sp.Expr, c, jm, ft) -> sp.Expr:
    """u at s = 0 of the spring torque ``spring`` (an expression of s): θ = q_λ + φ(τ_L)."""
    c1, c3, c5 = (_r(x) for x in c)
    phi = c1 * spring + c3 * spring**3 + c5 * spring**5
    d1 = sp.diff(phi, _S).subs(_S, 0)
    d2 = sp.diff(phi, _S, 2).subs(_S, 0)
    theta1 = LAM * _r(q1) + d1
    theta2 = LAM**2 * _r(q2) + d2
    return sp.expand(spring.subs(_S, 0) + _r(jm) * theta2 + _r(ft) * theta1)


def pendulum_rows(
    derivs: np.ndarray, *, mass: float, length: float, inertia: float, g0: float, c, jm, fq, ft
) -> list[sp.Poly]:
    """u(λ) at each sample of a pendulum (link along x at q = 0, gravity −y): ``derivs``
    (5, S) are q and its first four derivatives; ``inertia`` is about the centre of mass."""
    out = []
    for k in range(derivs.shape[1]):
        d = [_r(derivs[h, k]) for h in range(5)]
        q = sum(d[h] * (LAM * _S) ** h / sp.factorial(h) for h in range(5))
        spring = (_r(inertia) + _r(mass) * _r(length) ** 2) * sp.diff(q, _S, 2)
        spring += _r(mass) * _r(g0) * _r(length) * sp.cos(q) + _r(fq) * sp.diff(q, _S)
        u = _motor(derivs[1, k], derivs[2, k], spring, c, jm, ft)
        out.append(sp.Poly(sp.N(u, 40), LAM))
    return out


def planar_2r_rows(derivs: np.ndarray, *, gravity: bool, c, jm, fq, ft) -> list[list[sp.Poly]]:
    """u(λ) of each joint at each sample of the 2R arm: [sample][joint]; ``derivs`` (5, S, 2)."""
    tau, grav = planar2r.inverse_dynamics_jets(derivs, gravity=gravity)
    out = []
    for k in range(derivs.shape[1]):
        row = []
        for j in range(2):
            terms = [
                LAM ** (h + 2) * _r(tau[h, k, j])
                + LAM**h * _r(grav[h, k, j])
                + LAM ** (h + 1) * _r(fq[j]) * _r(derivs[h + 1, k, j])
                for h in range(3)
            ]
            spring = terms[0] + terms[1] * _S + terms[2] * _S**2 / 2
            u = _motor(derivs[1, k, j], derivs[2, k, j], spring, c[j], jm[j], ft[j])
            row.append(sp.Poly(u, LAM))
        out.append(row)
    return out


def _positive_roots(poly: sp.Poly) -> list[sp.Float]:
    if poly.degree() <= 0:
        return []
    roots = poly.nroots(n=_DIGITS, maxsteps=500)
    tiny = sp.Float(10) ** (-_DIGITS + 8)
    return [sp.re(r) for r in roots if abs(sp.im(r)) <= tiny * max(1, abs(r)) and sp.re(r) > 0]


def feasible_set(rows: list[tuple[sp.Poly, float, float]]) -> list[tuple[float, float]]:
    """{λ > 0 : lower ≤ p(λ) ≤ upper for every row (p, lower, upper)} as closed intervals
    (an interval from 0 is open there; ``inf`` for unbounded), from the rows' roots."""
    cand = []
    for p, lo, hi in rows:
        for b in (lo, hi):
            if np.isfinite(b):
                cand += _positive_roots(p - _r(b))
    cand = sorted(set(cand))

    def feasible(x) -> bool:
        return all(lo <= p.eval(x) <= hi for p, lo, hi in rows)

    edges = [sp.Integer(0), *cand]
    gaps = []
    for i, left in enumerate(edges):
        right = edges[i + 1] if i + 1 < len(edges) else None
        probe = (left + right) / 2 if right is not None else 2 * left + 1
        gaps.append(feasible(sp.Float(probe, _DIGITS)))
    out, start = [], None
    for i, ok in enumerate(gaps):
        if ok and start is None:
            start = float(edges[i])
        if not ok and start is not None:
            out.append((start, float(edges[i])))
            start = None
    if start is not None:
        out.append((start, float("inf")))
    return out
