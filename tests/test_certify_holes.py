"""A hole of Λ that opens only between the dense points, inside a set whose ends all hold.

One elastic joint without gravity or friction, q = a sin(ωt + φ): the motor torque of the
motion scaled by λ is, in closed form (Spong's model, τ_L = M q̈),

    u(λ, t) = (M + J) q̈ λ² + (J M / K) q⁽⁴⁾ λ⁴ = a ω² λ² sin(ωt + φ) ((J M / K) ω² λ² − (M + J)),

whose magnitude peaks in λ at λ* = √(K (M + J) / (2 J M)) / ω with |u| = a K (M + J)² / (4 J M)
where |sin| = 1. A limit U = that peak / (1 + e) is exceeded only around λ* and only near
those times: a hole in Λ, of relative depth e, that no sample sees unless it falls within
√(2e)/ω of such a time. The oracle is this formula, not dynscale's jets or polynomials.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import dynscale as ds

M, J, K = 0.1, 0.05, 100.0  # link inertia, rotor inertia (kg·m²), stiffness (N·m/rad)
RTOL = 1e-6


def _robot() -> ds.ElasticRobot:
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "joint1")
    inertia = pin.Inertia(1.0, np.zeros(3), M * np.eye(3))
    model.appendBodyToJoint(joint, inertia, pin.SE3.Identity())
    return ds.ElasticRobot.from_model(model, stiffness=K, rotor_inertia=J, gravity=False)


class _Harmonic:
    """q(t) = a sin(ωt + φ) on [0, T], one joint."""

    dof = 1

    def __init__(self, amplitude: float, omega: float, phase: float, duration: float):
        self.a, self.w, self.phi, self.duration = amplitude, omega, phase, duration

    def derivatives(self, t):
        t = np.asarray(t, dtype=float)
        arg = self.w * t + self.phi
        out = [self.a * self.w**k * np.sin(arg + k * np.pi / 2) for k in range(5)]
        return np.array(out)[..., None]


def _oracle_ratio(traj: _Harmonic, lam: float, upper: float) -> float:
    """Largest |u| / U over a fine grid, from the closed form."""
    d = traj.derivatives(np.linspace(0.0, traj.duration, 400_001))[..., 0]
    u = (M + J) * d[2] * lam**2 + J * M / K * d[4] * lam**4
    return float(np.max(np.abs(u)) / upper)


def _case(periods: int, depth: float, offset: float):
    """The harmonic motion, its limits and λ*: the torque peaks at times half a dense step
    (``offset`` of T) past multiples of T / (2 periods), the grids' phase at every peak."""
    duration, amplitude = 1.0, 0.05
    omega = 2 * np.pi * periods / duration
    first_peak = duration / (4 * periods) + offset
    traj = _Harmonic(amplitude, omega, np.pi / 2 - omega * first_peak, duration)
    lam_star = np.sqrt(K * (M + J) / (2 * J * M)) / omega
    upper = amplitude * K * (M + J) ** 2 / (4 * J * M) / (1 + depth)
    # a link-velocity limit sets the upper end away from the torque's peaks
    limits = [ds.MotorTorque([upper]), ds.Velocity([1.3 * lam_star * amplitude * omega])]
    return traj, limits, lam_star, upper


def test_hole_inside_a_set_that_no_grid_shows_is_found():
    traj, limits, lam_star, upper = _case(periods=4, depth=1e-4, offset=0.000625)
    result = ds.scale_certified(_robot(), traj, limits, rtol=RTOL)
    assert result.certified
    assert _oracle_ratio(traj, lam_star, upper) > 1 + 50 * RTOL  # the hole is real
    assert lam_star not in result.feasible
    assert len(result.feasible) == 2
    (_, hi1), (lo2, _) = result.feasible
    # the hole's ends, against the oracle: met just outside the hole, exceeded just inside
    for end, inward in ((hi1, 1 + 1e-4), (lo2, 1 - 1e-4)):
        assert _oracle_ratio(traj, end, upper) <= 1 + RTOL
        assert _oracle_ratio(traj, end * inward, upper) > 1 + RTOL


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    periods=st.integers(2, 6),
    depth=st.floats(2e-5, 1e-3),
    offset=st.floats(0.0, 0.00125),
)
def test_certified_lambda_at_the_torque_peak_meets_the_limit(periods, depth, offset):
    """Whatever the phase of the peaks against the grids: λ* is in a certified Λ only if
    the limit holds there within rtol."""
    traj, limits, lam_star, upper = _case(periods, depth, offset)
    result = ds.scale_certified(_robot(), traj, limits, rtol=RTOL)
    assert result.certified
    if lam_star in result.feasible:
        assert _oracle_ratio(traj, lam_star, upper) <= 1 + RTOL
