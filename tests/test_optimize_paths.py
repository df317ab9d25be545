"""optimize_timing on planner output read as a path (tests/planners.py), checked by an
independent simulation."""

import numpy as np
import pytest

import dynscale
from dynscale.jobs import job_from_dict
from dynscale.timing import optimize_timing
from planners import chain

pytest.importorskip("casadi")


def _stop_and_go_job(tmp_path):
    """A chain of two S-curve legs that stops at t = 1 s: a fitted path (a PathChain)."""
    legs = [np.array([0.3, -0.2]), np.array([0.9, 0.1]), np.array([1.1, 0.7])]
    t, q = chain(legs, 1.0, 500.0)
    np.savez(tmp_path / "chain.npz", t=t, q=q)
    data = {
        "robot": {"model": "planar_2r", "gravity": True},
        "elasticity": {"stiffness": [100.0, 60.0], "rotor_inertia": 0.05},
        "trajectory": {"type": "path", "file": "chain.npz"},
        "limits": {"torque": [90, 30]},
    }
    return job_from_dict(data, base=tmp_path)


def test_simulation_of_a_fitted_path_resolves_the_paths_own_kinks(tmp_path):
    """The fitted path's knots put kinks in the torque between the law's knots: the
    optimizer's simulation must drive the plant with the feed-forward itself, so that
    its tracking error is the one of a simulation on a far denser grid."""
    job = _stop_and_go_job(tmp_path)
    lims = tuple(job.limits)
    res = optimize_timing(job.robot, job.trajectory, lims, levels=1, initial_intervals=8)
    assert res.certified and res.motion is not None
    # the oracle: verify's own simulation of the motion, 100,001 samples, open loop
    oracle = dynscale.verify(job.robot, res.motion, lims, 1.0, samples=100_001, mode="open")
    assert oracle.tracking_error <= 1e-7
    assert res.tracking_error <= max(10.0 * oracle.tracking_error, 1e-7)
