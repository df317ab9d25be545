"""The problem's check that the λ-coefficients are finite (dynscale._problem), and its shortcut.

Each piece of samples is checked coefficient by coefficient unless its derivatives, jets and
the robot's parameters bound every coefficient far below overflow.
"""

from __future__ import annotations

import numpy as np
import pytest

import dynscale._problem as problem
from dynscale import RestToRest, planar_2r, scale
from dynscale.errors import InputError

TRAJ = RestToRest(np.radians([-90, 0]), np.radians([30, 60]), 1.0)


@pytest.fixture
def checks(monkeypatch):
    """The pieces checked coefficient by coefficient, as (start, stop) samples."""
    seen = []
    check = problem.check_finite

    def counted(poly, duration, rows=slice(None)):
        seen.append((rows.start, rows.stop))
        check(poly, duration, rows)

    monkeypatch.setattr(problem, "check_finite", counted)
    return seen


def test_overflowing_coefficients_are_refused(checks):
    # J K⁻¹ = 1e350 overflows although every derivative and jet is finite.
    robot = planar_2r(rotor_inertia=1e250, stiffness=1e-100)
    with pytest.raises(InputError, match=r"torque overflowing \(duration 1 s"):
        scale(robot, TRAJ, [90.0, 30.0], samples=11)
    assert checks == [(0, 8192)]


def test_moderate_coefficients_skip_the_check(checks):
    result = scale(planar_2r(), TRAJ, [90.0, 30.0], samples=20_000)
    assert checks == [] and np.isfinite(result.polynomials.torque).all()


def test_large_finite_coefficients_are_checked_and_kept(checks):
    # J = 1e150: the bound 4 F³ M overflows, so both pieces are checked; all is finite.
    result = scale(planar_2r(rotor_inertia=1e150), TRAJ, [1e160, 1e160], samples=10_000)
    assert checks == [(0, 8192), (8192, 16384)]
    torque = result.polynomials.torque
    assert np.isfinite(torque).all() and np.abs(torque).max() > 1e150
