"""Brute-force oracle of the drive model with Coulomb friction: direct inverse dynamics at one λ.

Independent of dynscale's jets, λ-polynomials and row solver: the motion scaled by λ is
differentiated directly (q̃⁽ʰ⁾ = λʰ q⁽ʰ⁾), the link torque and its first time derivative come
from Pinocchio (``rnea`` and ``computeRNEADerivatives``: dτ/dt = ∂τ/∂q q̇ + ∂τ/∂v q̈ + M q⁽³⁾)
or from the closed-form sympy model of the 2R arm, and the second derivative (Pinocchio) from
central differences of the first in time. Then, in the scaled time::

    τ_L = τ + g + Fq q̇ + Fc,q sign(q̇)          θ̇ = q̇ + τ̇_L / K,  θ̈ = q̈ + τ̈_L / K
    u = τ_L + J θ̈ + Fθ θ̇ + Fc,θ sign(θ̇)        (rigid: u = τ_L + J q̈ + Fθ q̇ + Fc,θ sign(q̇))

where a velocity that is zero (at rest) takes both signs: the limits must hold for both.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .planar2r import inverse_dynamics_jets

REST = 1e-12  # a velocity at most this fraction of its joint's largest is zero


def _scaled(derivs: np.ndarray, lam: float) -> np.ndarray:
    return derivs * lam ** np.arange(5)[:, None, None]


def pinocchio_jets(robot, trajectory, times: np.ndarray, lam: float) -> np.ndarray:
    """(τ + g, its first and second derivative in the scaled time) at the original times t,
    shape (3, S, n), from Pinocchio (central differences for the second)."""
    model = robot.model.copy()
    model.gravity = pin.Motion(np.asarray(robot.gravity, dtype=float), np.zeros(3))
    data = model.createData()

    def first(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = _scaled(np.asarray(trajectory.derivatives(t)), lam)
        tau, dtau = [], []
        for q, v, a, j in zip(d[0], d[1], d[2], d[3], strict=True):
            tau.append(pin.rnea(model, data, q, v, a).copy())
            pin.computeRNEADerivatives(model, data, q, v, a)
            mass = np.triu(data.M) + np.triu(data.M, 1).T
            dtau.append(data.dtau_dq @ v + data.dtau_dv @ a + mass @ j)
        return np.array(tau), np.array(dtau)

    h = 1e-4 * trajectory.duration
    tau, dtau = first(times)
    inner = np.clip(times, 2 * h, trajectory.duration - 2 * h)  # one-sided at the ends
    plus, minus = first(inner + h)[1], first(inner - h)[1]
    centre = first(inner)[1]
    slope = (plus - minus) / (2 * h)
    curv = (plus - 2 * centre + minus) / h**2
    ddtau = lam * (slope + curv * (times - inner)[:, None])  # d/dτ = λ d/dt
    return np.stack([tau, dtau, ddtau])


def sympy_jets(robot, trajectory, times: np.ndarray, lam: float) -> np.ndarray:
    """The same from the closed-form Lagrangian 2R model (exact derivatives)."""
    d = _scaled(np.asarray(trajectory.derivatives(times)), lam)
    tau, grav = inverse_dynamics_jets(d, gravity=bool(np.any(robot.gravity)))
    return tau + grav


def drive_values(robot, trajectory, times, lam, *, model="elastic", jets=pinocchio_jets):
    """Every candidate (u, τ_L, θ̇) of the drive at the samples: a list of triples, each
    (S, n), one per choice of the static friction values where a velocity is zero."""
    d = _scaled(np.asarray(trajectory.derivatives(times)), lam)
    jt = jets(robot, trajectory, times, lam)
    k, jm = robot.stiffness, robot.rotor_inertia
    fq, ft, cq, ct = (
        robot.link_friction,
        robot.motor_friction,
        robot.link_coulomb,
        robot.motor_coulomb,
    )
    qd = d[1]
    link_rest = np.abs(qd) <= REST * np.abs(qd).max(axis=0)
    out = []
    for s_link in (1.0, -1.0):
        sig_l = np.where(link_rest, s_link, np.sign(qd))
        tl = jt[0] + fq * qd + cq * sig_l
        if model == "rigid":
            dth, ddth = qd, d[2]
        else:
            dth = qd + (jt[1] + fq * d[2]) / k
            ddth = d[2] + (jt[2] + fq * d[3]) / k
        motor_rest = np.abs(dth) <= REST * max(float(np.abs(dth).max()), 1e-300)
        for s_motor in (1.0, -1.0):
            sig_m = np.where(motor_rest, s_motor, np.sign(dth))
            if model == "rigid":
                sig_m = sig_l
            u = tl + jm * ddth + ft * dth + ct * sig_m
            out.append((u, tl, dth))
    return out


def margin(
    robot,
    trajectory,
    times,
    lam,
    torque,
    *,
    model="elastic",
    jets=pinocchio_jets,
    transmission=None,
    torque_speed=None,
) -> float:
    """Smallest relative margin of |u| ≤ torque (and |τ_L| ≤ transmission, |u| ≤ stall − slope
    |θ̇| for ``torque_speed`` = (stall, slope)) over the samples and the static friction
    values: ≥ 0 exactly when λ is feasible."""
    worst = np.inf
    for u, tl, dth in drive_values(robot, trajectory, times, lam, model=model, jets=jets):
        worst = min(worst, float(np.min(1.0 - np.abs(u) / torque)))
        if torque_speed is not None:  # |u| ≤ stall − slope |θ̇|
            stall, slope = torque_speed
            worst = min(worst, float(np.min(1.0 - (np.abs(u) + slope * np.abs(dth)) / stall)))
        if transmission is not None:
            worst = min(worst, float(np.min(1.0 - np.abs(tl) / transmission)))
    return worst


def motor_velocity(robot, trajectory, times, lam, *, jets=pinocchio_jets) -> np.ndarray:
    """θ̇ of the elastic model at the samples, (S, n)."""
    d = _scaled(np.asarray(trajectory.derivatives(times)), lam)
    jt = jets(robot, trajectory, times, lam)
    return d[1] + (jt[1] + robot.link_friction * d[2]) / robot.stiffness
