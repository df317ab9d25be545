"""Planner output generated in the tests (issue 18): TOPP-RA, jerk-limited S-curves, stop-and-go
chains. Shared by tests/test_io_path_planners.py and benchmarks/planner_cases.py."""

import itertools

import numpy as np

WAYPOINTS = np.array([[0.3, -0.2], [0.6, 0.1], [0.7, 0.5], [1.0, 0.7], [1.2, 0.6]])


def s_curve(
    duration: float, rate: float, phases=(1, 1, 1, 2, 1, 1, 1)
) -> tuple[np.ndarray, np.ndarray]:
    """A jerk-limited S-curve of s from 0 to 1 (seven phases, jerk ±j), sampled at ``rate``.

    Jerk +j, 0, −j, 0 (cruise), −j, 0, +j over phases of relative lengths ``phases`` (by
    default T/8, T/8, T/8, T/4, T/8, T/8, T/8): the acceleration is trapezoidal, the jerk
    jumps (a time-optimal planner's output)."""
    t = np.arange(0.0, duration + 0.5 / rate, 1.0 / rate)
    t[-1] = min(t[-1], duration)
    edges = duration * np.r_[0, np.cumsum(phases)] / sum(phases)
    jerk = np.array([1, 0, -1, 0, -1, 0, 1], dtype=float)
    fine = np.linspace(0.0, duration, 80001)
    j = jerk[np.clip(np.searchsorted(edges, fine, side="right") - 1, 0, 6)]
    dt = fine[1] - fine[0]
    a = np.cumsum(j) * dt
    v = np.cumsum(a) * dt
    s = np.cumsum(v) * dt
    return t, np.interp(t, fine, s / s[-1])


def toppra(waypoints: np.ndarray, rate: float = 500.0) -> tuple[np.ndarray, np.ndarray]:
    """TOPP-RA's time-optimal timing (|q̇| ≤ 2, |q̈| ≤ 4) of its spline through the
    waypoints, sampled at ``rate``."""
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    path = ta.SplineInterpolator(np.linspace(0.0, 1.0, len(waypoints)), waypoints)
    n = waypoints.shape[1]
    limits = [
        constraint.JointVelocityConstraint(np.tile([-2.0, 2.0], (n, 1))),
        constraint.JointAccelerationConstraint(np.tile([-4.0, 4.0], (n, 1))),
    ]
    traj = algo.TOPPRA(limits, path, parametrizer="ParametrizeConstAccel").compute_trajectory()
    t = np.arange(0.0, traj.duration, 1.0 / rate)
    t = np.append(t, traj.duration)
    return t, traj(t)


def chain(legs: list[np.ndarray], duration: float, rate: float) -> tuple[np.ndarray, np.ndarray]:
    """Straight legs between the points, each an S-curve from rest to rest (stop and go)."""
    ts, qs = [], []
    for i, (a, b) in enumerate(itertools.pairwise(legs)):
        t, s = s_curve(duration, rate)
        q = a + np.outer(s, b - a)
        if i:
            t, q = t[1:], q[1:]
        ts.append(t + i * duration)
        qs.append(q)
    return np.concatenate(ts), np.vstack(qs)
