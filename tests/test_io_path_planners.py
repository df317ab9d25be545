"""type = "path" on planner output generated here: TOPP-RA, jerk-limited S-curves, a
stop-and-go chain, a reversing path, a 10 Hz MoveIt-style message and noisy samples."""

import itertools
import json
import re

import numpy as np
import pytest

import dynscale
from clirun import run_cli
from dynscale.io import JobFileError
from dynscale.jobs import job_from_dict
from dynscale.trajectory import PathChain, fit_path, path_stops

ELASTIC = {"stiffness": [100.0, 60.0], "rotor_inertia": 0.05}


def _job(file: str, models=("elastic", "rigid"), **extra) -> dict:
    return {
        "robot": {"model": "planar_2r", "gravity": True},
        "elasticity": ELASTIC,
        "trajectory": {"type": "path", "file": file, **extra},
        "limits": {"torque": [90, 30]},
        "samples": 41,
        "models": list(models),
    }


def _s_curve(duration: float, rate: float) -> tuple[np.ndarray, np.ndarray]:
    """A jerk-limited S-curve of s from 0 to 1 (seven phases, jerk ±j), sampled at ``rate``.

    Jerk +j, 0, −j, 0 (cruise), −j, 0, +j over phases of T/8, T/8, T/8, T/4, T/8, T/8, T/8:
    the acceleration is trapezoidal, the jerk jumps (a time-optimal planner's output)."""
    t = np.arange(0.0, duration + 0.5 / rate, 1.0 / rate)
    t[-1] = min(t[-1], duration)
    edges = duration * np.array([0, 1, 2, 3, 5, 6, 7, 8]) / 8
    jerk = np.array([1, 0, -1, 0, -1, 0, 1], dtype=float)
    fine = np.linspace(0.0, duration, 80001)
    j = jerk[np.clip(np.searchsorted(edges, fine, side="right") - 1, 0, 6)]
    dt = fine[1] - fine[0]
    a = np.cumsum(j) * dt
    v = np.cumsum(a) * dt
    s = np.cumsum(v) * dt
    return t, np.interp(t, fine, s / s[-1])


def _write(tmp_path, name: str, t: np.ndarray, q: np.ndarray) -> str:
    np.savez(tmp_path / name, t=t, q=q)
    return name


def _toppra(waypoints: np.ndarray, rate: float = 500.0) -> tuple[np.ndarray, np.ndarray]:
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


WAYPOINTS = np.array([[0.3, -0.2], [0.6, 0.1], [0.7, 0.5], [1.0, 0.7], [1.2, 0.6]])


def test_toppra_path_through_5_waypoints_is_refused_for_elastic_with_the_place(tmp_path):
    """TOPP-RA's path is a not-a-knot cubic spline: q''' jumps at the middle waypoint."""
    t, q = _toppra(WAYPOINTS)
    file = _write(tmp_path, "toppra.npz", t, q)
    with pytest.raises(JobFileError) as info:
        job_from_dict(_job(file), base=tmp_path)
    msg = str(info.value)
    assert "trajectory.file: expected a path whose geometry is C³" in msg
    at = re.search(r"at sample (\d+) \(t = ([0-9.]+) s, s = ([0-9.]+)\)", msg)
    assert at, msg
    # the oracle: where the samples pass the middle waypoint
    middle = int(np.argmin(np.linalg.norm(q - WAYPOINTS[2], axis=1)))
    assert abs(int(at.group(1)) - 1 - middle) <= 0.03 * t.size
    assert float(at.group(2)) == pytest.approx(t[middle], abs=0.03 * t[-1])
    assert "blend" in msg and "nan" not in msg and "inf" not in msg
    # the rigid model needs only C¹: the same path is accepted for a rigid-only job
    rigid = job_from_dict(_job(file, models=("rigid",)), base=tmp_path)
    assert rigid.run()["rigid"].lambda_max > 0


def test_blend_is_explicit_and_its_sensitivity_reported(tmp_path, capsys):
    t, q = _toppra(WAYPOINTS)
    file = _write(tmp_path, "toppra.npz", t, q)
    job = job_from_dict(_job(file, blend=1e-3), base=tmp_path)
    path = job.trajectory.path
    assert path.blend == 1e-3 and path.breaks
    assert "blended within 0.001" in job.trajectory_source
    # within the blend of every sample and of the polyline between them
    assert path.deviation <= 1e-3
    result = job.run()
    sens = result.blend
    assert sens is not None and sens.blend == 1e-3
    # the oracle: the same job with blend 1e-4 gives λ_max at the tenth
    tenth = job_from_dict(_job(file, blend=1e-4), base=tmp_path).run()
    for m in ("elastic", "rigid"):
        assert sens.at_blend[m] == result[m].lambda_max
        assert sens.at_tenth[m] == pytest.approx(tenth[m].lambda_max, rel=1e-9)
    text = str(result)
    assert "with the path's breaks blended within 0.001 rad" in text
    moved = any(sens.change(m) > 0.01 for m in sens.at_blend)
    assert ("warning: λ_max changes by" in text) == moved
    data = result.to_dict()["path_blend"]
    assert data["blend"] == 1e-3 and set(data["lambda_max_at_tenth"]) == {"elastic", "rigid"}
    # and in the CLI's JSON
    toml = tmp_path / "job.toml"
    toml.write_text(
        '[robot]\nmodel = "planar_2r"\ngravity = true\n[elasticity]\nstiffness = [100.0, 60.0]\n'
        'rotor_inertia = 0.05\n[trajectory]\ntype = "path"\nfile = "toppra.npz"\nblend = 1e-3\n'
        "[limits]\ntorque = [90, 30]\n",
        encoding="utf-8",
    )
    code, out, err = run_cli(["scale", str(toml), "--json", "--samples", "41"])
    assert code == 0, err
    got = json.loads(out)["path_blend"]
    assert got["lambda_max"]["elastic"] == pytest.approx(sens.at_blend["elastic"], rel=1e-9)


def _chain(legs: list[np.ndarray], duration: float, rate: float) -> tuple[np.ndarray, np.ndarray]:
    """Straight legs between the points, each an S-curve from rest to rest (stop and go)."""
    ts, qs = [], []
    for i, (a, b) in enumerate(itertools.pairwise(legs)):
        t, s = _s_curve(duration, rate)
        q = a + np.outer(s, b - a)
        if i:
            t, q = t[1:], q[1:]
        ts.append(t + i * duration)
        qs.append(q)
    return np.concatenate(ts), np.vstack(qs)


def _legs_oracle(job, legs, durations) -> dict:
    """λ_max per model of the legs as RestToRest (a straight leg timed rest to rest) on
    81 samples each, and the whole motion's: the intersection of the legs' Λ (all of the
    form (0, λ_max]) on 41 samples each, the whole chain's 81."""

    def lam(ref, n, m):
        return dynscale.scale(job.robot, ref, [90, 30], samples=n, model=m).lambda_max

    refs = [
        dynscale.RestToRest(a, b, d)
        for (a, b), d in zip(itertools.pairwise(legs), durations, strict=True)
    ]
    models = ("elastic", "rigid")
    per = [{m: lam(r, 81, m) for m in models} for r in refs]
    return {"legs": per, "whole": {m: min(lam(r, 41, m) for r in refs) for m in models}}


@pytest.mark.parametrize(
    "legs",
    [
        [np.array([0.3, -0.2]), np.array([0.9, 0.1]), np.array([1.1, 0.7])],  # stop and go
        [np.array([0.3, -0.2]), np.array([0.9, 0.4]), np.array([0.48, -0.02])],  # reversing
    ],
    ids=["stop-and-go", "reversing"],
)
def test_stops_and_reversals_split_the_path_into_segments(tmp_path, legs, capsys):
    """A chain of S-curve legs that stop (or turn back) at t = 1 s: split there, each leg
    timed rest to rest, Λ per segment and as a whole (the intersection)."""
    t, q = _chain(legs, 1.0, 500.0)
    data = {**_job(_write(tmp_path, "chain.npz", t, q)), "samples": 81}  # 41 per leg
    job = job_from_dict(data, base=tmp_path)
    assert isinstance(job.trajectory, PathChain) and len(job.trajectory.segments) == 2
    assert "split where it stops or reverses (t = 1 s) into 2 segments" in job.trajectory_source
    result = job.run()
    want = _legs_oracle(job, legs, [1.0, 1.0])
    for m in ("elastic", "rigid"):
        assert result[m].lambda_max == pytest.approx(want["whole"][m], rel=1e-6)
        for seg, leg in zip(result.segments, want["legs"], strict=True):
            assert seg["lambda_max"][m] == pytest.approx(leg[m], rel=1e-6)
    assert [(s["start"], s["end"]) for s in result.segments] == [(0.0, 1.0), (1.0, 2.0)]
    text = str(result)
    assert "segment 2 (t = 1-2 s): elastic λ_max" in text and "nan" not in text
    assert "- segment 2 (t = 1-2 s): elastic λ_max" in result._repr_markdown_()
    assert result.to_dict()["segments"][1]["end"] == 2.0
    # without the times (fit_path alone) a reversal is still found from the geometry
    if "reversing" in str(legs):
        assert path_stops(q).tolist() == [500]


@pytest.mark.parametrize("tol", [1e-6, 1e-8])
def test_tight_tolerances_never_give_nan_or_inf_in_a_message(tol):
    """Tight tolerances on stop-and-go, reversing and noisy paths: a clear refusal."""
    a, b, c = np.array([0.3, -0.2]), np.array([0.9, 0.1]), np.array([1.1, 0.7])
    u = np.linspace(0, 1, 300)
    noisy = np.column_stack([np.sin(2 * u), u]) + 1e-5 * np.random.default_rng(3).standard_normal(
        (300, 2)
    )
    for q in (_chain([a, b, c], 1.0, 200.0)[1], _chain([a, b, a], 1.0, 200.0)[1], noisy):
        for order in (4, 2):
            try:
                path = fit_path(q, tolerance=tol, order=order)
            except dynscale.InputError as e:
                msg = str(e)
                assert "nan" not in msg and " inf " not in msg and "deviation of inf" not in msg
                assert msg.startswith("path: expected ")
            else:
                assert np.isfinite(path.deviation) and path.deviation <= tol


def test_noise_below_the_tolerance_does_not_set_the_answer(tmp_path):
    """10⁵ samples with 1e-5 rad noise: the chord lengths are mostly noise (the fit with
    them gave λ_max 0.0899 / 0.720 instead of 6.748 / 5.951), but the arc length is taken
    along a decimated polyline: λ_max within 0.1 % of the clean path's (0.01 % measured)."""
    n = 100_000
    t = np.linspace(0.0, 2.0, n)
    u = 0.5 - 0.5 * np.cos(np.pi * t / 2.0)  # the planner's own timing, dropped
    clean = np.column_stack([0.3 + 0.8 * u + 0.1 * np.sin(3 * u), -0.2 + 0.8 * u**2])
    noisy = clean + 1e-5 * np.random.default_rng(5).standard_normal(clean.shape)
    results = {}
    for label, q in (("clean", clean), ("noisy", noisy)):
        file = _write(tmp_path, f"{label}.npz", t, q)
        job = job_from_dict(_job(file), base=tmp_path)
        results[label] = (job, job.run())
    job, noisy_result = results["noisy"]
    assert job.trajectory.path.roughness > 1.05  # the noise is detected ...
    assert "noisy samples: their polyline is" in job.trajectory_source  # ... and said
    assert results["clean"][0].trajectory.path.roughness < 1.001
    for m in ("elastic", "rigid"):
        want = results["clean"][1][m].lambda_max
        assert noisy_result[m].lambda_max == pytest.approx(want, rel=1e-3)


def _trapezoid(t: np.ndarray, ramp: float) -> np.ndarray:
    """Path parameter u from 0 to 1 over t with a trapezoidal velocity (ramps of ``ramp``)."""
    total = t[-1]
    vmax = 1.0 / (total - ramp)
    up, down = 0.5 * vmax / ramp * t**2, 1.0 - 0.5 * vmax / ramp * (total - t) ** 2
    return np.where(t < ramp, up, np.where(t > total - ramp, down, vmax * (t - 0.5 * ramp)))


def _moveit_message(kind: str) -> tuple[np.ndarray, np.ndarray, object]:
    """44 points of a 7-DoF arm at 10 Hz, timed by a trapezoidal velocity profile, and the
    smooth path itself: a quintic in the path parameter, or sines (a path the fit with the
    knots of issue 18 followed at the samples but left by 8.3 rad between them)."""
    t = np.arange(44) / 10.0
    if kind == "quintic":
        coef = np.random.default_rng(11).uniform(-1.0, 1.0, (6, 7))

        def path(u):
            return np.polynomial.polynomial.polyval(np.asarray(u), coef).T
    else:
        a, w, p = np.random.default_rng(5).uniform(0.3, 1.0, (3, 7))

        def path(u):
            return a * np.sin(3 * w * np.asarray(u)[..., None] + p)

    return t, path(_trapezoid(t, 0.25 * t[-1])), path


@pytest.mark.parametrize("kind", ["quintic", "sines"])
def test_moveit_10hz_fit_stays_on_the_path_between_samples(kind):
    from scipy.spatial import cKDTree

    t, q, path = _moveit_message(kind)
    tree = cKDTree(path(np.linspace(0.0, 1.0, 200_001)))
    try:
        fit = fit_path(q, tolerance=2e-3, times=t)
    except dynscale.InputError as e:  # a clear refusal is allowed, never a swing
        assert kind == "sines"  # the quintic is fitted (within 3.4e-4 of the path)
        assert re.search(r"got a largest deviation of [0-9.e-]+ rad near s = ", str(e))
        return
    assert kind == "quintic"
    # the oracle: the distance of the fitted curve from the analytic path, brute force
    off, _ = tree.query(fit.derivatives(np.linspace(0.0, 1.0, 20_001))[0])
    assert off.max() <= 2e-3
    assert fit.deviation <= 2e-3


def test_blend_field_is_checked(tmp_path):
    t, q = _chain([np.array([0.3, -0.2]), np.array([0.9, 0.1])], 1.0, 200.0)
    file = _write(tmp_path, "leg.npz", t, q)
    for bad in (-1e-3, 0, "1e-3"):
        with pytest.raises(JobFileError, match=r"^trajectory\.blend: expected"):
            job_from_dict(_job(file, blend=bad), base=tmp_path)
    samples = {**_job(file), "trajectory": {"type": "samples", "file": file, "blend": 1e-3}}
    with pytest.raises(JobFileError, match="blend"):
        job_from_dict(samples, base=tmp_path)
