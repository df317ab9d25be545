"""Certified feasible sets hold between samples: checked on an independent grid.

The check grid is uniform and 100× denser than the certified grid; the torques on it come
from the sympy Lagrange oracle, not from dynscale's Newton-Euler or λ-polynomials.
"""

from __future__ import annotations

import numpy as np
import pytest

import dynscale as ds
from dynscale.trajectory import scale_derivatives
from oracles.planar2r import inverse_dynamics_jets


def oracle_torque(case, lam, times):
    """Motor torque of the 2R arm along the motion scaled by lam, from the oracle."""
    robot = case.robot
    d = scale_derivatives(case.trajectory.derivatives(times), lam)
    tau, grav = inverse_dynamics_jets(d, gravity=bool(np.any(robot.gravity)))
    tl = tau + grav
    fq, ft, jm, k = (
        robot.link_friction,
        robot.motor_friction,
        robot.rotor_inertia,
        robot.stiffness,
    )
    tl[0] += fq * d[1]
    tl[1] += fq * d[2]
    tl[2] += fq * d[3]
    return tl[0] + jm * d[2] + ft * d[1] + jm / k * tl[2] + ft / k * tl[1]


def max_ratio(case, lam, samples):
    times = np.linspace(0, case.trajectory.duration, samples)
    return float(np.max(np.abs(oracle_torque(case, lam, times)) / case.limits.upper))


@pytest.mark.parametrize("name", ["I", "II"])
def test_certified_set_holds_on_a_100x_denser_grid(name):
    case = ds.paper_case(name)
    result = ds.scale_certified(case.robot, case.trajectory, case.limits)
    assert result.certified and result.tolerance == 1e-6
    check = 100 * result.certificate.samples
    ends = [x for pair in result.feasible for x in pair if 0 < x < np.inf]
    assert ends
    for lam in ends:
        assert max_ratio(case, lam, check) <= 1 + 1e-6
    # tight: a slightly larger (smaller) λ at the top (bottom) end breaks a limit
    assert max_ratio(case, result.lambda_max * (1 + 1e-5), check) > 1
    if result.lambda_min > 0:
        assert max_ratio(case, result.lambda_min * (1 - 1e-5), check) > 1


def test_certified_case_values():
    """The certified sets, to the tolerance, and their relation to the 51-sample ones."""
    one = ds.paper_case("I")
    cert_i = ds.scale_certified(one.robot, one.trajectory, one.limits)
    assert cert_i.lambda_max == pytest.approx(2.535882, rel=2e-6)
    two = ds.paper_case("II")
    cert_ii = ds.scale_certified(two.robot, two.trajectory, two.limits)
    sampled = ds.scale(two.robot, two.trajectory, two.limits, samples=51)
    assert cert_ii.lambda_min == pytest.approx(0.346384, rel=2e-6)
    assert cert_ii.lambda_max == pytest.approx(0.472436, rel=2e-6)
    # the 51-sample set is larger at both ends and breaks the limits between samples
    assert sampled.lambda_min < cert_ii.lambda_min and sampled.lambda_max > cert_ii.lambda_max
    assert max_ratio(two, sampled.lambda_min, 20001) > 1.0005
    assert max_ratio(two, sampled.lambda_max, 20001) > 1.0005


def test_certificate_history_and_plain_sampling():
    case = ds.paper_case("II")
    result = ds.scale_certified(case.robot, case.trajectory, case.limits, rtol=1e-8)
    assert result.certified
    sizes = [n for n, _ in result.certificate.history]
    assert sizes == sorted(sizes) and sizes[0] == 51
    assert result.certificate.check_samples == 16 * (result.certificate.samples - 1) + 1
    assert result.certificate.max_violation <= 1e-8
    plain = ds.scale(case.robot, case.trajectory, case.limits)
    assert not plain.certified and plain.tolerance == 0.0


def test_certified_island_case_iii():
    case = ds.paper_case("III")
    result = ds.scale_certified(case.robot, case.trajectory, case.limits)
    assert result.certified
    assert len(result.per_joint[0]) == 2  # the island survives certification


def test_empty_set_is_certified_and_explained():
    case = ds.paper_case("II")
    result = ds.scale_certified(case.robot, case.trajectory, [1.0, 1.0])
    assert result.certified and not result.success and result.feasible.is_empty
    assert "joint 1" in result.message and "gravity" in result.message
    assert result.fastest_time == result.slowest_time == np.inf  # no feasible duration


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"rtol": 0.0}, "rtol: expected a number in"),
        ({"rtol": 2.0}, "rtol: expected a number in"),
        ({"initial_samples": 1}, "initial_samples: expected an int >= 2"),
    ],
)
def test_bad_certify_arguments(kwargs, match):
    case = ds.paper_case("I")
    with pytest.raises(ValueError, match=match):
        ds.scale_certified(case.robot, case.trajectory, case.limits, **kwargs)


def test_hole_between_samples_is_found():
    """A limit active only in a narrow band of the path cuts a hole into Λ that 51 samples
    miss; certification must find it (checked against the oracle on a dense grid)."""
    case = ds.paper_case("I")

    def upper(s):
        band = np.abs(np.asarray(s) - 0.59) < 0.006
        return np.stack([np.full_like(s, 300.0), np.where(band, 7.0, 1e4)], axis=-1)

    limit = ds.MotorTorque(upper)
    sampled = ds.scale(case.robot, case.trajectory, [limit])
    result = ds.scale_certified(case.robot, case.trajectory, [limit])
    assert len(sampled.feasible) == 1 and len(result.feasible) == 2 and result.certified
    (_, hi1), (lo2, hi2) = result.feasible
    times = np.linspace(0, 1, 100001)
    bounds = upper(times)
    for lam in (0.5 * hi1, np.sqrt(hi1 * lo2), 0.5 * (lo2 + hi2)):
        ratio = np.max(np.abs(oracle_torque(case, lam, times)) / bounds)
        assert (ratio <= 1 + 1e-6) == (lam in result.feasible)


def test_unbounded_set_is_certified():
    case = ds.paper_case("I")
    result = ds.scale_certified(case.robot, case.trajectory, [ds.Deflection(0.1)], model="rigid")
    assert result.certified and str(result.feasible) == "(0, ∞)"


@pytest.mark.parametrize("lower", [-3.0, -1.0, -0.3])
def test_asymmetric_certified_end_passes_verify(lower):
    """Certification and verify measure an excess against the bound on the side reached."""
    case = ds.paper_case("I")
    limit = ds.MotorTorque(upper=[2000.0, 2000.0], lower=[-2000.0, lower])
    result = ds.scale_certified(case.robot, case.trajectory, [limit])
    check = ds.verify(case.robot, case.trajectory, [limit], result.lambda_max, samples=20001)
    assert result.certified and check.within_limits
    assert check.max_ratio == pytest.approx(1.0, abs=1e-6)


def test_rigid_certified_ends_match_a_dense_grid():
    for name in ("I", "II"):
        case = ds.paper_case(name)
        result = ds.scale_certified(case.robot, case.trajectory, case.limits, model="rigid")
        dense = ds.scale(
            case.robot,
            case.trajectory,
            case.limits,
            model="rigid",
            samples=np.linspace(0, 1, 100 * result.certificate.samples),
        )
        assert result.feasible.isclose(dense.feasible, rtol=1e-6)


@pytest.mark.parametrize(("name", "pieces"), [("II", 1), ("III", 2)])
def test_certified_sets_scale_with_the_time_unit(name, pieces):
    """The same path 1e4 times slower: every set, island and per-joint ones included, is
    1e4 times as large (issue 8: a rule on raw coefficient sizes lost A3, A4 at T = 1e4)."""
    case = ds.paper_case(name)
    traj = case.trajectory
    slow = type(traj)(traj.q0, traj.qf, 1e4 * traj.duration)
    for model in ("elastic", "rigid"):
        a = ds.scale_certified(case.robot, traj, case.limits, model=model)
        b = ds.scale_certified(case.robot, slow, case.limits, model=model)
        assert a.certified and b.certified
        assert len(a.feasible) == len(b.feasible) == (pieces if model == "elastic" else 1)
        scaled = ds.IntervalSet(1e4 * a.feasible.lo, 1e4 * a.feasible.hi)
        assert b.feasible.isclose(scaled, rtol=1e-12), (a.feasible, b.feasible)
        for pa, pb in zip(a.per_joint, b.per_joint, strict=True):
            assert pb.isclose(ds.IntervalSet(1e4 * pa.lo, 1e4 * pa.hi), rtol=1e-12)


def test_lam_unit_makes_row_sets_proportional():
    """solve_rows judges round-off with λ in units of lam_unit: c_h k^-h gives k times the set."""
    from dynscale.feasible import solve_rows

    c = np.array([[10.0, 0.3, -2.0, 0.0, 1e-12], [-9.0, 0.0, 4.0, 1e-7, -2e-12]])
    for k in (1e-3, 1e4, 1e5):
        powers = k ** -np.arange(5.0)
        a = solve_rows(c, -12.0, 12.0)
        b = solve_rows(c * powers, -12.0, 12.0, lam_unit=k)
        for r in range(2):
            want = ds.IntervalSet(k * a.row(r).lo, k * a.row(r).hi)
            assert b.row(r).isclose(want, rtol=1e-12), (k, a.row(r), b.row(r))
        # Without the unit the rule on raw sizes drops the quartic terms at large k.
        if k >= 1e4:
            assert not solve_rows(c * powers, -12.0, 12.0).row(0).isclose(b.row(0))


@pytest.mark.parametrize("name", ["I", "II", "III"])
def test_certified_per_joint_sets_hold_between_samples(name):
    """Each Λ(joint) of a certified run holds on a grid 100× denser (oracle torques of that
    joint), and is not slack: just beyond each finite end that joint's limit breaks."""
    case = ds.paper_case(name)
    result = ds.scale_certified(case.robot, case.trajectory, case.limits)
    assert result.certified
    times = np.linspace(0, case.trajectory.duration, 100 * result.times.size)
    upper = case.limits.upper
    for i, s in enumerate(result.per_joint):
        for lam in s.finite_ends:
            ratio = np.abs(oracle_torque(case, lam, times)[:, i]) / upper[i]
            assert ratio.max() <= 1 + 1e-6, (i, lam, ratio.max())
            outside = [x for x in (lam * (1 - 1e-4), lam * (1 + 1e-4)) if x not in s]
            for x in outside:
                ratio = np.abs(oracle_torque(case, x, times)[:, i]) / upper[i]
                assert ratio.max() > 1, (i, lam, x)


def test_initial_samples_beyond_memory_are_refused():
    """An initial grid whose dense check would not fit in memory is bad input, refused
    before anything is allocated (10**10 was a MemoryError, 5e7 the OOM killer)."""
    c = ds.paper_case("I")
    with pytest.raises(ds.InputError, match=r"^initial_samples: expected at most about .*"):
        ds.scale_certified(
            c.robot, c.trajectory, c.limits, initial_samples=10**12, max_samples=10**12
        )


def test_max_samples_is_capped_at_what_fits_in_memory(monkeypatch):
    """A max_samples beyond memory is capped: the refinement gives up there, saying so."""
    import dynscale.certify as certify

    c = ds.paper_case("I")
    each = certify.DENSITY * 1000 * c.robot.dof  # bytes of one sample and its dense check
    monkeypatch.setattr(certify, "machine_memory", lambda: 52 * each, raising=False)
    result = ds.scale_certified(c.robot, c.trajectory, c.limits, max_samples=10**12)
    assert not result.certified
    assert "beyond max_samples or what fits in memory (52)" in result.certificate.message
