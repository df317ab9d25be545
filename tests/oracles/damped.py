"""Brute-force oracle of visco-elastic joints: the damper's filter integrated numerically.

Independent of dynscale's jets, Hermite pieces, exponential recurrence and interval
enclosures: at one λ, the spring torque τ_L = τ + g + Fq q̇ of the scaled motion comes from
the closed-form sympy model of the 2R arm (tests/oracles/planar2r.py) on a fine grid, is
interpolated there by a quintic spline, and K δ + D δ̇ = τ_L is integrated in the scaled time
by scipy's DOP853 (Radau where the filter is stiff, D / K below 1e-3 of the motion's time)
from the library's stated initial state δ(0) = (τ_L − c τ̇_L + c² τ̈_L) / K, c = D / K
(dynscale.damping). Then at the samples::

    δ̇ = (τ_L − K δ) / D,  δ̈ = (τ̇_L − K δ̇) / D,  θ̇ = q̇ + δ̇,  u = τ_L + J (q̈ + δ̈) + Fθ θ̇
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import make_interp_spline

from .drives import sympy_jets

FINE = 1201  # points of the grid on which τ_L is interpolated


def _spring(robot, trajectory, t: np.ndarray, lam: float) -> np.ndarray:
    """τ_L and its first two derivatives in the scaled time at original times t, (3, S, n)."""
    d = np.asarray(trajectory.derivatives(t)) * lam ** np.arange(5)[:, None, None]
    jets = sympy_jets(robot, trajectory, t, lam)
    fq = robot.link_friction
    return np.stack([jets[0] + fq * d[1], jets[1] + fq * d[2], jets[2] + fq * d[3]])


def damped_values(robot, trajectory, times: np.ndarray, lam: float) -> dict[str, np.ndarray]:
    """δ, θ̇ and u (S, n) at the original ``times`` of the motion scaled by λ."""
    k, damper = robot.stiffness, robot.damping
    jm, ft = robot.rotor_inertia, robot.motor_friction
    fine = np.linspace(0.0, trajectory.duration, FINE)
    spring = make_interp_spline(fine / lam, _spring(robot, trajectory, fine, lam)[0], k=5)
    c = damper / k
    start = _spring(robot, trajectory, np.zeros(1), lam)[:, 0]
    delta0 = (start[0] - c * start[1] + c * c * start[2]) / k

    def rhs(t, x):
        return (spring(t) - k * x) / damper

    end = trajectory.duration / lam
    stiff = float(np.min(c)) < 1e-3 * end  # a fast filter: implicit steps
    sol = solve_ivp(
        rhs,
        (0.0, end),
        delta0,
        method="Radau" if stiff else "DOP853",
        t_eval=np.clip(times / lam, 0.0, end),
        rtol=1e-11,
        atol=1e-14,
        **({"jac": lambda t, x: np.diag(-k / damper)} if stiff else {}),
    )
    delta = sol.y.T
    at = _spring(robot, trajectory, times, lam)
    d = np.asarray(trajectory.derivatives(times)) * lam ** np.arange(5)[:, None, None]
    rate = (at[0] - k * delta) / damper
    accel = (at[1] - k * rate) / damper
    velocity = d[1] + rate
    torque = at[0] + jm * (d[2] + accel) + ft * velocity
    return {"deflection": delta, "motor_velocity": velocity, "torque": torque}


def margin(robot, trajectory, times, lam, torque) -> float:
    """min over the samples and joints of 1 − |u| / U: ≥ 0 where |u| ≤ U holds."""
    u = damped_values(robot, trajectory, times, lam)["torque"]
    return float(np.min(1.0 - np.abs(u) / np.asarray(torque, dtype=float)))
