"""Samples that are C³ with finite steps in q⁽⁴⁾ (issue 18): fitted in pieces between the
steps, exact on each, accepted for both models (the motor torque steps there)."""

import re

import numpy as np
import pytest
from numpy.polynomial import Polynomial

import dynscale
from dynscale.jobs import job_from_dict
from dynscale.trajectory import SampledPieces, check_times, fit_samples

DURATION = 1.0
SNAP = (1.0, -1.0, -1.0, 1.0)  # q⁽⁴⁾ over the quarters: it steps at T/4 and 3T/4
START, MOVE = np.array([0.3, -0.2]), np.array([60.0, 40.0])


def _phases() -> list[Polynomial]:
    """The profile p(t), a quartic in each quarter, p ... p⁽³⁾ continuous (integrated
    exactly, each quarter from the end values of the one before)."""
    out, ends = [], [0.0, 0.0, 0.0, 0.0]  # p, p', p'', p''' at the quarter's start
    h = DURATION / 4
    for snap in SNAP:
        poly = Polynomial([snap])
        for k in (3, 2, 1, 0):  # integrate: the constant is the derivative's start value
            poly = poly.integ(k=[ends[k]])
        out.append(poly)
        ends = [float(poly.deriv(k)(h)) for k in range(4)]
    return out


class SnapSteps:
    """q = START + MOVE p(t): C³, q⁽⁴⁾ = ± MOVE stepping at T/4 and 3T/4 (the oracle)."""

    duration = DURATION
    dof = 2

    def derivatives(self, t):
        t = check_times(t, DURATION)
        h = DURATION / 4
        which = np.minimum((t / h).astype(int), 3)
        out = np.zeros((5, t.size, 2))
        for i, poly in enumerate(_phases()):
            here = which == i
            for k in range(5):
                out[k, here] = np.outer(poly.deriv(k)(t[here] - i * h), MOVE)
        out[0] += START
        return out


def _csv(path, rate: float) -> None:
    t = np.linspace(0.0, DURATION, int(DURATION * rate) + 1)
    q = SnapSteps().derivatives(t)[0]
    rows = "\n".join(",".join(map(repr, row)) for row in np.column_stack([t, q]).tolist())
    path.write_text("t,joint1,joint2\n" + rows + "\n")


def test_positions_with_steps_in_snap_are_fitted_in_pieces(tmp_path):
    t = np.linspace(0.0, DURATION, 1001)
    q = SnapSteps().derivatives(t)[0]
    traj = fit_samples(t, q)
    assert isinstance(traj, SampledPieces) and len(traj.pieces) == 3
    # the steps are found between the samples around T/4 and 3T/4
    np.testing.assert_allclose(traj.steps, [0.25, 0.75], atol=2e-3)
    # each piece is exact on its own samples, and q⁽⁴⁾ is the oracle's away from the steps
    x = np.linspace(0.0, DURATION, 4001)
    away = np.min(np.abs(x[:, None] - np.array([0.25, 0.75])), axis=1) > 0.01
    got, want = traj.derivatives(x), SnapSteps().derivatives(x)
    for k in range(5):
        peak = np.abs(want[k]).max()
        assert np.abs(got[k][away] - want[k][away]).max() <= 1e-3 * peak, k


@pytest.mark.parametrize("model", ["elastic", "rigid"])
def test_job_on_those_samples_gives_the_oracles_lambda_max(tmp_path, model):
    _csv(tmp_path / "snap.csv", 1000.0)
    job = job_from_dict(
        {
            "robot": {"model": "planar_2r", "gravity": True},
            "elasticity": {"stiffness": [100.0, 60.0], "rotor_inertia": 0.05},
            "trajectory": {"type": "samples", "file": "snap.csv"},
            "limits": {"torque": [90.0, 30.0]},
            "models": [model],
        },
        base=tmp_path,
    )
    found = re.search(
        r"in pieces between the steps of q⁽⁴⁾ at t = ([0-9.]+), ([0-9.]+) s", job.trajectory_source
    )
    if model == "rigid":  # q̈ is all it needs: one spline resolves it, no pieces
        assert found is None and "quintic spline fitted to 1001" in job.trajectory_source
    else:
        assert found and np.allclose([float(x) for x in found.groups()], [0.25, 0.75], atol=1e-3)
    got = job.run()[model].lambda_max
    want = dynscale.scale_certified(job.robot, SnapSteps(), [90.0, 30.0], model=model)
    assert got == pytest.approx(want.lambda_max, rel=1e-3)
