"""Independent oracles for the tutorial notebooks: motor torques from Pinocchio's RNEA.

dynscale computes the motor torque as a polynomial in λ from its own Taylor-mode Newton-Euler
recursion. These functions compute the same torque the long way, for checking: Pinocchio's
``rnea`` at every time, and the first two time derivatives of the spring torque by finite
differences. They use only q, q̇, q̈ of the motion, never dynscale's jets or polynomials.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

_OFFSETS = np.arange(-2, 3)  # a 5-point stencil, shifted inward at the ends of the motion


@dataclass(frozen=True)
class Scaled:
    """A trajectory run λ times faster: q̃(τ) = q(λ τ), so q̃⁽ʰ⁾(τ) = λʰ q⁽ʰ⁾(λ τ)."""

    trajectory: object
    lam: float

    @property
    def duration(self) -> float:
        return self.trajectory.duration / self.lam

    def derivatives(self, tau: np.ndarray) -> np.ndarray:
        d = self.trajectory.derivatives(self.lam * np.asarray(tau, dtype=float))
        return d * self.lam ** np.arange(len(d))[:, None, None]


def link_torque(robot, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
    """M(q) q̈ + c(q, q̇) + Fq q̇ + g(q) at every sample, shape (S, n), by Pinocchio's rnea."""
    model = robot.model.copy()
    model.gravity = pin.Motion(np.asarray(robot.gravity, dtype=float), np.zeros(3))
    data = model.createData()
    rows = [pin.rnea(model, data, a, b, c).copy() for a, b, c in zip(q, dq, ddq, strict=True)]
    return np.array(rows) + robot.link_friction * dq


def _time_derivatives(f, t: np.ndarray, duration: float, h: float) -> tuple[np.ndarray, ...]:
    """f(t), f'(t), f''(t) for f: times (S,) -> (S, n), from 5-point stencils inside [0, T]."""
    shift = np.clip(np.ceil((2 * h - t) / h), 0, 2) - np.clip(
        np.ceil((t + 2 * h - duration) / h), 0, 2
    )
    values = np.stack([f(np.clip(t + (k + shift) * h, 0.0, duration)) for k in _OFFSETS])
    value, first, second = (np.empty_like(values[0]) for _ in range(3))
    for s in np.unique(shift):
        at = shift == s
        powers = np.vander(_OFFSETS + s, increasing=True).T  # powers[k, j] = offset_j ** k
        w0, w1, w2 = np.linalg.solve(powers, np.eye(5)[:, :3] * [1.0, 1.0, 2.0]).T
        value[at] = np.tensordot(w0, values[:, at], axes=1)
        first[at] = np.tensordot(w1, values[:, at], axes=1) / h
        second[at] = np.tensordot(w2, values[:, at], axes=1) / h**2
    return value, first, second


def motor_quantities(robot, motion, t: np.ndarray, *, model: str = "elastic"):
    """Motor torque u and motor velocity θ̇ needed to follow ``motion`` at times t.

    ``motion`` has ``duration`` and ``derivatives(t)`` (q, q̇, q̈, ... of shape (>= 3, S, n)),
    like a dynscale trajectory. Elastic (Spong's reduced model): the spring torque
    τ_s = K (θ − q) equals the link torque, so θ = q + K⁻¹ τ_s and u = J θ̈ + Fθ θ̇ + τ_s.
    Rigid (K → ∞): θ = q and u = τ_s + J q̈ + Fθ q̇. Returns two arrays (S, n): N·m, rad/s.
    """
    t = np.asarray(t, dtype=float)
    q, dq, ddq = motion.derivatives(t)[:3]
    if model == "rigid":
        spring = link_torque(robot, q, dq, ddq)
        return spring + robot.rotor_inertia * ddq + robot.motor_friction * dq, dq

    def spring_at(times: np.ndarray) -> np.ndarray:
        return link_torque(robot, *motion.derivatives(times)[:3])

    spring, dspring, ddspring = _time_derivatives(
        spring_at, t, motion.duration, h=2e-4 * motion.duration
    )
    dtheta = dq + dspring / robot.stiffness
    ddtheta = ddq + ddspring / robot.stiffness
    u = robot.rotor_inertia * ddtheta + robot.motor_friction * dtheta + spring
    return u, dtheta


def motor_torque(robot, motion, t: np.ndarray, *, model: str = "elastic") -> np.ndarray:
    """Motor torque u of :func:`motor_quantities`, shape (S, n), N·m."""
    return motor_quantities(robot, motion, t, model=model)[0]


def lambda_max_by_grid(feasible, start: float, stop: float, *, step: float) -> float:
    """λ_max of a feasible set (0, λ_max] by grid search; ``feasible(lam) -> bool``.

    Walks a grid of 100 steps from ``start`` (feasible) towards ``stop`` up to the first λ
    that is not feasible, then a 100 times finer grid from the last feasible λ, until the
    step is at most ``step``. The result is within ``step`` below the true λ_max.
    """
    lo, width = float(start), (float(stop) - float(start)) / 100
    while True:
        for lam in lo + width * np.arange(1, 101):
            if not feasible(lam):
                break
            lo = lam
        if width <= step:
            return lo
        width /= 100


def torque_feasible(robot, trajectory, upper, t, *, model: str = "elastic"):
    """``feasible(lam)``: |u| ≤ upper at the original times t of the λ-times-faster motion."""

    def feasible(lam: float) -> bool:
        u = motor_torque(robot, Scaled(trajectory, lam), t / lam, model=model)
        return bool(np.all(np.abs(u) <= upper))

    return feasible
