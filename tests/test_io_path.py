"""type = "path": a planner's samples as a geometric path, timed anew rest to rest."""

import re
import tomllib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import dynscale
from dynscale.io import JobFileError
from dynscale.jobs import job_from_dict, load_job
from dynscale.trajectory import PathRestToRest, fit_path, path_stops

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
Q0, QF = np.array([0.3, -0.2]), np.array([1.1, 0.6])


def _job(file: str, **extra) -> dict:
    return {
        "robot": {"model": "planar_2r", "gravity": True},
        "elasticity": {"stiffness": [100.0, 60.0], "rotor_inertia": 0.05},
        "trajectory": {"type": "path", "file": file, **extra},
        "limits": {"torque": [90, 30]},
        "samples": 41,
    }


def _bang_bang(t: np.ndarray, duration: float) -> np.ndarray:
    """Bang-bang timing (acceleration jumps) of s from 0 to 1 over the duration."""
    half = 0.5 * duration
    a = 1.0 / half**2
    return np.where(t < half, 0.5 * a * t**2, 1.0 - 0.5 * a * (duration - t) ** 2)


def test_straight_line_path_is_timed_exactly_rest_to_rest(tmp_path):
    """Samples of a straight line, bang-bang timed (a planner's output): as a path it is
    q0 + (qf − q0) s, so timed rest to rest it is RestToRest(q0, qf, T): the same sets."""
    t = np.linspace(0.0, 1.5, 751)  # 500 Hz
    q = Q0 + np.outer(_bang_bang(t, 1.5), QF - Q0)
    np.savez(tmp_path / "line.npz", t=t, q=q)
    job = job_from_dict(_job("line.npz"), base=tmp_path)
    assert job.trajectory.duration == pytest.approx(1.5)  # the file's own duration
    ref = dynscale.RestToRest(Q0, QF, 1.5)
    grid = np.linspace(0.0, 1.5, 61)
    mine, want = job.trajectory.derivatives(grid), ref.derivatives(grid)
    for k in range(5):
        scale = np.abs(want[k]).max() + 1e-12
        assert np.abs(mine[k] - want[k]).max() <= 1e-6 * scale, k
    result = job.run()
    for model in ("elastic", "rigid"):
        exact = dynscale.scale(job.robot, ref, [90, 30], samples=41, model=model)
        assert result[model].lambda_max == pytest.approx(exact.lambda_max, rel=1e-6)
    # the same samples as timed samples are refused, saying why and what to do
    data = {**_job("line.npz"), "trajectory": {"type": "samples", "file": "line.npz"}}
    with pytest.raises(JobFileError) as info:
        job_from_dict(data, base=tmp_path)
    msg = str(info.value)
    at = re.search(r"jumps in acceleration at t = ([0-9.]+) s:", msg)
    assert at and float(at.group(1)) == pytest.approx(0.75, abs=0.003)  # where it switches
    assert "this looks like a time-optimal planner's output" in msg and 'type = "path"' in msg


def _quintic_line(samples: int) -> np.ndarray:
    u = np.linspace(0.0, 1.0, samples)
    return Q0 + np.outer(10 * u**3 - 15 * u**4 + 6 * u**5, QF - Q0)


@pytest.mark.parametrize("samples", [500, 1000, 2000])
@pytest.mark.parametrize("noise", ["round 8", "round 9", 1e-9, 1e-8, 1e-7])
def test_a_straight_line_rounded_or_noisy_is_no_corner(samples, noise):
    # Rounded to 8 decimals (5e-9 rad) or with noise of 1e-9 rad, a straight line was
    # refused as "a corner, reversal or jump in curvature": its fits' q⁽³⁾ and q⁽⁴⁾ at 64
    # knot intervals are the noise's alone.
    q = _quintic_line(samples)
    if isinstance(noise, str):
        q = np.round(q, int(noise.split()[1]))
    else:
        q = q + np.random.default_rng(samples).normal(0.0, noise, q.shape)
    path = fit_path(q)
    s = np.linspace(0.0, 1.0, 201)
    line = Q0 + np.outer(s, QF - Q0)  # arc length along a line: q0 + (qf − q0) s
    assert np.abs(path.derivatives(s)[0] - line).max() <= 1e-4  # within its tolerance
    assert path.checked == 3 and not path.breaks  # judged to q⁽³⁾, no break


@pytest.mark.parametrize("noise", [0.0, 1e-9, 1e-8, 1e-7])
@pytest.mark.parametrize("kind", ["corner", "jump in q3"])
def test_a_corner_or_a_jump_in_q3_is_still_found_under_noise(kind, noise):
    u = np.linspace(0.0, 1.0, 500)
    if kind == "corner":
        q = np.c_[np.minimum(u, 0.5), np.maximum(u - 0.5, 0.0)]
    else:  # q⁽³⁾ jumps by 6 at u = 0.5
        q = np.c_[u, np.maximum(u - 0.5, 0.0) ** 3]
    q = q + np.random.default_rng(1).normal(0.0, noise, q.shape) if noise else q
    with pytest.raises(dynscale.InputError, match="corner, reversal or jump in curvature"):
        fit_path(q)


def test_duration_field_sets_the_timing(tmp_path):
    t = np.linspace(0.0, 1.5, 751)
    q = Q0 + np.outer(_bang_bang(t, 1.5), QF - Q0)
    np.savez(tmp_path / "line.npz", t=t, q=q)
    slow = job_from_dict(_job("line.npz", duration=3.0), base=tmp_path).run()
    fast = job_from_dict(_job("line.npz"), base=tmp_path).run()
    # a path timed twice as slowly scales twice as far (gravity off: exactly; on: both sets
    # are those of RestToRest, checked against it)
    ref = dynscale.RestToRest(Q0, QF, 3.0)
    exact = dynscale.scale(slow.job.robot, ref, [90, 30], samples=41)
    assert slow["elastic"].lambda_max == pytest.approx(exact.lambda_max, rel=1e-6)
    assert slow["elastic"].lambda_max > fast["elastic"].lambda_max


def test_fit_path_meets_its_tolerance_and_reports_the_deviation():
    rng = np.random.default_rng(1)
    u = np.sort(np.r_[0.0, rng.uniform(0, 1, 400), 1.0])  # uneven samples, repeated ends
    q = np.column_stack([np.sin(3 * u), np.cos(2 * u), u**3])
    q = np.vstack([q[:1], q[:1], q, q[-1:]])  # a planner rests at the ends
    for tol in (1e-3, 1e-4, 1e-6):
        path = fit_path(q, tolerance=tol)
        assert path.deviation <= tol
        # the reported deviation is at least the largest one at the samples it kept
        at = np.abs(path.derivatives(path.times)[0] - path.positions).max()
        assert at <= path.deviation <= tol
    # normalized arc length: the path's speed |q'(s)| is its length, everywhere
    speed = np.linalg.norm(path.derivatives(np.linspace(0, 1, 101))[1], axis=1)
    np.testing.assert_allclose(speed, path.length, rtol=1e-3)
    assert path.times[0] == 0.0 and path.times[-1] == 1.0


def test_repeated_end_sample_where_cumsum_and_sum_round_differently():
    """The chord lengths' cumsum and sum round differently (numpy's sum is pairwise, its
    SIMD width machine-dependent): a repeated last sample once got s = 1.0000000000000002
    and the fit was refused. Paths are searched until their steps show that rounding."""
    rng = np.random.default_rng(7)
    found = 0
    for _ in range(200):
        u = np.sort(np.r_[0.0, rng.uniform(0, 1, 300), 1.0])
        q = np.column_stack([np.sin(3 * u), np.cos(2 * u), u**3])
        q = np.vstack([q, q[-1:]])
        steps = np.linalg.norm(np.diff(q, axis=0), axis=1)
        if np.cumsum(steps)[-1] == steps.sum():
            continue
        found += 1
        path = fit_path(q, tolerance=1e-3)
        assert path.times[-1] == 1.0 and np.all(np.diff(path.times) >= 0)
        assert path.deviation <= 1e-3
        if found == 3:
            break
    assert found == 3  # the rounding this test is about did occur


@st.composite
def _smooth_paths(draw):
    """A smooth random path in 2-3 joints, 100-300 uneven samples, with repeated samples."""
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    dof = draw(st.integers(2, 3))
    u = np.sort(np.r_[0.0, rng.uniform(0, 1, draw(st.integers(100, 300))), 1.0])
    a, w, p = rng.uniform(0.2, 1.0, (3, dof))
    q = a * np.sin(w * 3 * u[:, None] + p) + u[:, None] * rng.uniform(0.5, 1.5, dof)
    reps = [0, q.shape[0] - 1, *rng.integers(1, q.shape[0] - 1, draw(st.integers(0, 3)))]
    where = draw(st.sets(st.sampled_from(reps), min_size=1))
    for i in sorted(where, reverse=True):
        q = np.insert(q, i, q[i], axis=0)
    return q


@settings(
    max_examples=30, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(_smooth_paths())
def test_smooth_paths_with_repeated_samples_always_fit(q):
    # order 2: the fit itself, not the elastic check of breaks (sparse uneven samples of a
    # smooth path can look like one; see test_breaks_*)
    path = fit_path(q, tolerance=1e-3, order=2)
    assert path.deviation <= 1e-3
    assert path.times[0] == 0.0 and path.times[-1] == 1.0
    assert np.isfinite(path.derivatives(np.linspace(0, 1, 51))).all()


def test_fit_path_errors():
    with pytest.raises(dynscale.InputError, match="path: expected samples of a path that moves"):
        fit_path(np.ones((50, 2)))
    corner = np.r_[np.linspace(0, 1, 100), np.ones(100)]
    q = np.column_stack([corner, np.r_[np.zeros(100), np.linspace(0, 1, 100)]])
    with pytest.raises(dynscale.InputError, match="got a corner, reversal or jump") as info:
        fit_path(q)
    at = re.search(r"at sample (\d+) \(s = ([0-9.]+)\)", str(info.value))
    assert at and abs(int(at.group(1)) - 100) <= 5
    assert float(at.group(2)) == pytest.approx(0.5, abs=0.03)
    # noise above the tolerance: no spline fits, and the message says how far it got
    u = np.linspace(0, 1, 400)
    noise = 1e-3 * np.random.default_rng(0).standard_normal((400, 2))
    noisy = np.column_stack([np.sin(2 * u), u]) + noise
    with pytest.raises(dynscale.InputError, match=r"largest deviation of [0-9.e-]+ rad near s ="):
        fit_path(noisy, tolerance=1e-5, order=2)


def test_a_two_sample_path_file_is_refused_naming_the_file(tmp_path):
    # path_stops took the peak speed of no speeds (over 2 steps of 1) and crashed before
    # fit_path could count the samples
    (tmp_path / "two.csv").write_text("t,joint1,joint2\n0,0,0\n1,1,1\n")
    assert path_stops([[0.0, 0.0], [1.0, 1.0]], [0.0, 1.0]).tolist() == []
    with pytest.raises(JobFileError) as info:
        job_from_dict(_job("two.csv"), base=tmp_path)
    assert str(info.value) == (
        "trajectory.file: expected at least 12 samples for a C⁴ (quintic) spline fit, got 2 samples"
    )


def _csv(path: Path, t: np.ndarray, q: np.ndarray) -> None:
    rows = [f"{float(a)!r},{float(b)!r},{float(c)!r}" for a, (b, c) in zip(t, q, strict=True)]
    path.write_text("t,joint1,joint2\n" + "\n".join(rows) + "\n")


def test_a_repeated_sample_is_dropped_as_a_repeated_point(tmp_path):
    """A sample written twice, its time included: the times of a path give only its
    duration, and fit_path drops the repeated point, so it is the path without the copy."""
    t = np.linspace(0.0, 1.2, 121)
    q = _quintic_line(121)
    _csv(tmp_path / "once.csv", t, q)
    _csv(tmp_path / "twice.csv", np.insert(t, 60, t[60]), np.insert(q, 60, q[60], axis=0))
    once = job_from_dict(_job("once.csv"), base=tmp_path)
    twice = job_from_dict(_job("twice.csv"), base=tmp_path)
    assert twice.trajectory.duration == pytest.approx(1.2, rel=1e-15)
    grid = np.linspace(0.0, 1.2, 61)
    np.testing.assert_allclose(
        twice.trajectory.derivatives(grid), once.trajectory.derivatives(grid), rtol=0, atol=1e-9
    )
    assert "1 sample(s) repeat the time before them (first at t = 0.6 s)" in (
        twice.trajectory_source
    )
    # a rest inside the path is still found from the times (here a corner at rest)
    rest = np.r_[q, np.repeat(q[-1:], 20, axis=0), q[-1] + np.outer(q[1:] - q[0], [0.6, -1.0])]
    at = np.arange(rest.shape[0]) * 0.01
    _csv(tmp_path / "rest.csv", np.insert(at, 30, at[30]), np.insert(rest, 30, rest[30], axis=0))
    split = job_from_dict(_job("rest.csv"), base=tmp_path).trajectory_source
    found = re.search(r"split where it stops or reverses \(t = ([0-9.]+) s\) into 2", split)
    assert found and 1.2 <= float(found.group(1)) <= 1.4  # at the rest
    # times that go back are still refused, saying where
    _csv(tmp_path / "back.csv", np.r_[t[:60], t[59] - 0.005, t[61:]], q)
    with pytest.raises(JobFileError) as info:
        job_from_dict(_job("back.csv"), base=tmp_path)
    assert str(info.value).startswith(
        "trajectory.file: expected times that never decrease, got t = 0.59 s then 0.585 s "
        "at samples 60 and 61 of back.csv"
    )


def test_path_rest_to_rest_derivatives_by_finite_differences():
    u = np.linspace(0, 1, 300)
    path = fit_path(np.column_stack([np.sin(2 * u), u**2]))
    traj = PathRestToRest(path, 2.0)
    t = np.linspace(0.2, 1.8, 9)
    h = 1e-4
    d = traj.derivatives(t)
    for k in range(4):
        fd = (traj.derivatives(t + h)[k] - traj.derivatives(t - h)[k]) / (2 * h)
        # q⁽⁴⁾ of a quintic spline has kinks at knots: its difference quotient is O(h) there
        rtol = 1e-4 if k < 3 else 3e-3
        np.testing.assert_allclose(fd, d[k + 1], rtol=rtol, atol=1e-5 * np.abs(d[k + 1]).max())
    rest = traj.derivatives([0.0, 2.0])
    assert np.abs(rest[1:]).max() < 1e-9  # at rest, derivatives 1-4 zero at both ends


def test_panda_toppra_path_acceptance():
    """The shipped TOPP-RA Panda trajectory (500 Hz): certified Λ for both models as a path;
    refused as timed samples with the planner hint."""
    job = load_job(EXAMPLES / "panda_path.toml")
    assert "largest deviation" in job.trajectory_source
    assert job.trajectory.path.deviation <= 1e-4
    result = job.run()
    assert result.certified
    for model in ("elastic", "rigid"):
        r = result[model]
        assert r.success and r.certificate.certified and 0.5 < r.lambda_max < 5.0
    data = tomllib.loads((EXAMPLES / "panda_path.toml").read_text())
    data["trajectory"] = {"type": "samples", "file": "panda_toppra.csv"}
    with pytest.raises(JobFileError) as info:
        job_from_dict(data, base=EXAMPLES)
    msg = str(info.value)
    assert "jumps in acceleration at t = " in msg and 'type = "path"' in msg
    assert "time-optimal planner's output" in msg


@pytest.mark.slow
def test_panda_toppra_path_gets_an_optimized_elastic_timing(tmp_path):
    """dynscale optimize on the path job: a certified elastic timing, faster than uniform."""
    import subprocess
    import sys

    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "dynscale.cli",
            "optimize",
            str(EXAMPLES / "panda_path.toml"),
            "--model",
            "elastic",
            "--levels",
            "2",
            "--quiet",
        ],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert run.returncode == 0, run.stderr
    assert "certified True" in run.stdout and "shorter than the uniform optimum" in run.stdout


def test_a_segment_too_short_is_refused_naming_the_duration_it_shares(tmp_path):
    # a path that goes out and back is two segments, each timed over its share of the
    # duration: a share below the trajectories' least duration was refused as "duration:"
    t = np.linspace(0.0, 2.0, 801)
    there = _bang_bang(np.minimum(t, 2.0 - t), 1.0)
    np.savez(tmp_path / "back.npz", t=t, q=Q0 + np.outer(there, QF - Q0))
    assert job_from_dict(_job("back.npz"), base=tmp_path).trajectory.duration == 2.0
    with pytest.raises(JobFileError) as info:
        job_from_dict(_job("back.npz", duration=1.5e-6), base=tmp_path)
    msg = str(info.value)
    assert msg.startswith("trajectory.duration (segment 1 of 2): expected a duration in [1e-06")
    assert "got 7.5e-07" in msg
