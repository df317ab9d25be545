"""Samples mean what they say (issue 18, item 4): a file's own q̇ and q̈ are used, and a fit
that replaces them says by how much and is refused beyond DERIVATIVE_TOLERANCE."""

import json
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest
import tomli_w
from hypothesis import given, settings
from hypothesis import strategies as st

import dynscale
from dynscale.io import JobFileError, read_samples
from dynscale.jobs import job_from_dict
from dynscale.trajectory import (
    DERIVATIVE_TOLERANCE,
    ORDER,
    RATE_TOLERANCE,
    given_samples,
    rate_deviation,
)

LIMITS = [90.0, 30.0]
START, MOVE = np.array([-1.2, 0.3]), np.array([1.9, -1.4])


def _s_curve(duration: float, rate: float) -> tuple[np.ndarray, np.ndarray]:
    """A Ruckig-like jerk-limited S-curve of s from 0 to 1: jerk +j, 0, −j, 0, −j, 0, +j over
    phases of 1, 1, 1, 2, 1, 1, 1 eighths of T, integrated exactly phase by phase.

    Returns the times and (3, samples) s, ṡ, s̈: s̈ is continuous with corners (a
    trapezoid), its corners fall between the samples."""
    edges = duration * np.array([0, 1, 2, 3, 5, 6, 7, 8]) / 8
    jerk = np.array([1, 0, -1, 0, -1, 0, 1], dtype=float)
    t = np.arange(0.0, duration, 1.0 / rate)
    t = np.append(t, duration)
    phase = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, 6)
    state = [np.zeros(3)]  # s, ṡ, s̈ at each phase's start

    def after(p, v, a, j, x):  # s, ṡ, s̈ a time x into a phase of jerk j
        s = p + v * x + a * x**2 / 2 + j * x**3 / 6
        return np.stack([s, v + a * x + j * x**2 / 2, a + j * x])

    for k in range(7):
        state.append(after(*state[-1], jerk[k], edges[k + 1] - edges[k]))
    p, v, a = np.array(state)[phase].T
    s = after(p, v, a, jerk[phase], t - edges[phase])
    return t, s / state[-1][0]


def _write_csv(path, t: np.ndarray, s: np.ndarray) -> None:
    """q = START + MOVE s, with its q̇ and q̈, in dynscale's export columns."""
    q, dq, ddq = (START * (k == 0) + MOVE * s[k][:, None] for k in range(3))
    header = "t,joint1,joint2,dq:joint1,dq:joint2,ddq:joint1,ddq:joint2"
    np.savetxt(path, np.column_stack([t, q, dq, ddq]), delimiter=",", header=header, comments="")


def _job(file: str, models: list[str]) -> dict:
    return {
        "robot": {"model": "planar_2r", "gravity": True},
        "elasticity": {"stiffness": [100.0, 60.0], "rotor_inertia": 0.05},
        "trajectory": {"type": "samples", "file": file},
        "limits": {"torque": LIMITS},
        "models": models,
    }


def _scale_json(tmp_path, job: dict) -> dict:
    path = tmp_path / "job.toml"
    path.write_text(tomli_w.dumps(job))
    proc = subprocess.run(
        [sys.executable, "-m", "dynscale.cli", "scale", str(path), "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def _rigid_ratio(robot, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
    """Oracle: max |u|/U per sample, u = RNEA(q, q̇, q̈) + J q̈ (the rigid motor torque,
    rotor inertia J), from Pinocchio on the robot's model."""
    model = pin.Model(robot.model)
    model.gravity.linear = robot.gravity
    data = model.createData()
    u = np.array([pin.rnea(model, data, *row) for row in zip(q, dq, ddq, strict=True)])
    u += robot.rotor_inertia * ddq
    return np.abs(u / LIMITS).max(axis=1)


def test_the_s_curve_helper_is_a_jerk_limited_motion():
    t, s = _s_curve(2.0, 1000.0)
    assert s[0, 0] == 0 and s[0, -1] == pytest.approx(1.0, abs=1e-15)
    assert abs(s[1, -1]) < 1e-12 and abs(s[2, -1]) < 1e-12
    # ṡ is the derivative of s, s̈ of ṡ (central differences, a 1 ms step: off by h² j / 6
    # = 1.07e-6 on the cubic pieces, by h j / 4 = 1.6e-3 where a corner is a sample)
    np.testing.assert_allclose(np.gradient(s[0], t)[1:-1], s[1, 1:-1], atol=1.1e-6)
    np.testing.assert_allclose(np.gradient(s[1], t)[1:-1], s[2, 1:-1], atol=1.7e-3)
    jerk = np.diff(s[2]) / np.diff(t)
    assert np.unique(np.round(jerk / jerk.max(), 6)).size <= 5  # ±j, 0 and the corner steps


def test_rigid_job_certifies_the_samples_own_acceleration(tmp_path):
    """At the printed λ_max no sample exceeds its limit, by Pinocchio at the samples' own q,
    λ q̇, λ² q̈; and λ_max is no loose bound: the samples come within 2e-3 of a limit (the
    binding point may lie between two samples, where the quintic rounds a corner of q̈)."""
    t, s = _s_curve(1.9, 150.0)
    _write_csv(tmp_path / "scurve.csv", t, s)
    data = _scale_json(tmp_path, _job("scurve.csv", ["rigid"]))
    assert data["certified"] is True
    lam = data["cases"]["job"]["rigid"]["lambda_max"]
    read = read_samples(tmp_path / "scurve.csv")
    robot = job_from_dict(_job("scurve.csv", ["rigid"]), base=tmp_path).robot
    ratio = _rigid_ratio(robot, read.positions, lam * read.velocities, lam**2 * read.accelerations)
    assert 1 - 2e-3 <= ratio.max() <= 1 + 1e-9  # measured 0.99967 at λ_max = 6.47661


def test_the_trajectory_line_says_the_samples_are_used(tmp_path):
    t, s = _s_curve(1.9, 200.0)
    _write_csv(tmp_path / "scurve.csv", t, s)
    job = job_from_dict(_job("scurve.csv", ["rigid"]), base=tmp_path)
    assert isinstance(job.trajectory, dynscale.trajectory.GivenSamples)
    assert "with their own q̇ and q̈" in job.trajectory_source


def _smooth(tmp_path, name: str, ddq_factor: float = 1.0) -> str:
    """A rest-to-rest motion's q, q̇, q̈ at 500 Hz, q̈ scaled by ``ddq_factor``."""
    traj = dynscale.RestToRest(START, START + MOVE, 2.0)
    t = np.linspace(0.0, 2.0, 1001)
    d = traj.derivatives(t)
    header = "t,joint1,joint2,dq:joint1,dq:joint2,ddq:joint1,ddq:joint2"
    rows = np.column_stack([t, d[0], d[1], ddq_factor * d[2]])
    np.savetxt(tmp_path / name, rows, delimiter=",", header=header, comments="")
    return name


def test_elastic_fit_reports_its_deviation_from_the_given_derivatives(tmp_path):
    job = job_from_dict(_job(_smooth(tmp_path, "r2r.csv"), ["elastic"]), base=tmp_path)
    text = job.trajectory_source
    assert "its q̇ and q̈ within" in text
    # the numbers printed are the fit's own deviation, recomputed here
    traj = job.trajectory
    d = dynscale.RestToRest(START, START + MOVE, 2.0).derivatives(traj.times)
    dev = np.abs(traj.derivatives(traj.times)[2] - d[2]).max() / np.abs(d[2]).max()
    assert f"and {dev:.2g} of the file's" in text
    assert dev < DERIVATIVE_TOLERANCE


def test_elastic_fit_refuses_derivatives_the_positions_do_not_have(tmp_path):
    file = _smooth(tmp_path, "wrong.csv", ddq_factor=1.01)
    with pytest.raises(JobFileError) as info:
        job_from_dict(_job(file, ["elastic"]), base=tmp_path)
    msg = str(info.value)
    assert msg.startswith("trajectory.file: expected a fit whose q̇ and q̈ are within 0.001")
    assert "got q̈ off by 0.0099" in msg


@settings(max_examples=30, deadline=None)
@given(
    coef=st.lists(st.floats(-2.0, 2.0), min_size=8, max_size=8),
    steps=st.lists(st.floats(0.01, 0.2), min_size=11, max_size=30),
    at=st.lists(st.floats(0.0, 1.0), min_size=1, max_size=20),
)
def test_given_samples_reproduce_polynomials_of_their_degree(coef, steps, at):
    """Oracle: numpy's polynomial derivatives. With q̇ ... q⁽⁴⁾ given, every derivative of a
    degree-7 polynomial is exact between the samples; with q̇, q̈, those up to q̈ of a quintic."""
    t = np.concatenate([[0.0], np.cumsum(steps)])
    x = np.array(at) * t[-1]
    for r, degree in ((4, 7), (2, 5)):
        poly = np.polynomial.Polynomial(coef[: degree + 1])
        values = [poly.deriv(k)(t)[:, None] if k else poly(t)[:, None] for k in range(r + 1)]
        traj = given_samples(t, *values)
        got = traj.derivatives(x)
        top = ORDER if r == 4 else 2
        for k in range(top + 1):
            want = poly.deriv(k)(x) if k else poly(x)
            scale = max(1.0, float(np.abs(poly.deriv(k)(t) if k else poly(t)).max()))
            np.testing.assert_allclose(got[k, :, 0], want, rtol=0, atol=1e-8 * scale)


def test_readers_give_the_exported_derivatives(tmp_path):
    """Every format gives back the motion's own q̇, q̈, q⁽³⁾ and q⁽⁴⁾ (ROS: from the jerk
    message), exactly."""
    pytest.importorskip("rosbags")
    from dynscale.io.export import write_motion

    traj = dynscale.RestToRest(START, START + MOVE, 1.0)
    motion = dynscale.scale(dynscale.planar_2r(), traj, LIMITS).motion(1.5, rate=200.0)
    want = (motion.dq, motion.ddq, motion.d3q, motion.d4q)
    for name, count in (("m.csv", 4), ("m.npz", 4), ("m.yaml", 4), ("m.mcap", 4), ("m.db3", 4)):
        written = write_motion(motion, tmp_path / name)
        read = read_samples(written)
        assert len(read.rates) == count, name
        for got, exact in zip(read.rates, want, strict=False):
            np.testing.assert_array_equal(got, exact)


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("0,0,0,nan,0,0,0\n", "expected finite velocities, got nan at sample 2"),
        ("0,0,0,0,0,inf,0\n", "expected finite accelerations, got inf at sample 2"),
    ],
)
def test_non_finite_derivatives_are_refused(tmp_path, body, message):
    header = "t,joint1,joint2,dq:joint1,dq:joint2,ddq:joint1,ddq:joint2\n"
    rows = "".join(f"{k / 10},0,0,0,0,0,0\n" for k in range(2, 14))
    first = "0,0,0,0,0,0,0\n"
    (tmp_path / "bad.csv").write_text(header + first + "0.1," + body[2:] + rows)
    with pytest.raises(JobFileError) as info:
        read_samples(tmp_path / "bad.csv", "trajectory.file")
    assert str(info.value).startswith("trajectory.file: " + message)


@pytest.mark.parametrize(
    ("factor", "models", "got"),
    [
        (180 / np.pi, ["rigid"], "off by 56.3 for joint "),  # q̇ in deg/s beside q in rad
        (0.0, ["rigid"], "off by 1 for joint 1"),  # rates left at 0
        (1e-3, ["rigid"], "off by 999 for joint 1"),  # q̇ per millisecond
    ],
)
def test_rates_that_do_not_follow_the_positions_are_refused(tmp_path, factor, models, got):
    """A file's own q̇ and q̈ are used as they are for the rigid model: unchecked, velocities
    in deg/s gave λ_max 0.0128 and zeros 0.0967 for a true 2.33 (the elastic model's fit
    refused the same file). Now the rates must integrate to the positions' steps."""
    traj = dynscale.RestToRest(START, START + MOVE, 2.0)
    t = np.linspace(0.0, 2.0, 401)
    d = traj.derivatives(t)
    header = "t,joint1,joint2,dq:joint1,dq:joint2,ddq:joint1,ddq:joint2"
    rows = np.column_stack([t, d[0], factor * d[1], factor * d[2]])
    np.savetxt(tmp_path / "bad.csv", rows, delimiter=",", header=header, comments="")
    with pytest.raises(JobFileError) as info:
        job_from_dict(_job("bad.csv", models), base=tmp_path)
    msg = str(info.value)
    assert msg.startswith(
        "trajectory.file: expected velocities that integrate to the steps of the positions"
    )
    assert got in msg and "(most near t = " in msg


@settings(max_examples=25, deadline=None)
@given(
    unit=st.sampled_from([1e-3, 1.0, 60.0, 1e3]),
    samples=st.integers(21, 400),
    four=st.booleans(),
)
def test_the_rate_check_passes_exact_rates_in_any_time_unit(unit, samples, four):
    """Exact rates of a degree-9 rest-to-rest move pass from 21 samples on, and the deviation
    does not change with the time unit (times × c, q⁽ᵏ⁾ / cᵏ); 2 % wrong accelerations move
    the check of q̇'s steps by more than 1 % (there it refuses gross errors only, 10 %)."""
    traj = dynscale.RestToRest(START, START + MOVE, 2.0)
    t = np.linspace(0.0, 2.0, samples)
    d = traj.derivatives(t)[: 5 if four else 3]
    base = rate_deviation(t, tuple(d))[0]
    scaled = rate_deviation(unit * t, tuple(d[k] / unit**k for k in range(d.shape[0])))[0]
    np.testing.assert_allclose(scaled, base, rtol=1e-6, atol=1e-12)
    assert base.max() <= RATE_TOLERANCE
    given_samples(unit * t, *(d[k] / unit**k for k in range(d.shape[0])))  # accepted
    if four:
        wrong = d.copy()
        wrong[2] *= 1.02
        assert rate_deviation(t, tuple(wrong))[0][1] > 0.01


def _trapezoid(rate: float, ramp: float) -> tuple[np.ndarray, np.ndarray]:
    """A trapezoidal velocity profile of s over 1 s (constant acceleration for ``ramp`` s,
    cruise, constant deceleration; the switches between samples), as a bang-coast-bang or
    TOPP-RA planner gives it: times and (3, samples) s, ṡ, s̈, exact."""
    t = np.append(np.arange(0.0, 1.0, 1.0 / rate), 1.0)
    t1 = ramp + 0.37 / rate
    t2 = 1.0 - t1
    s = np.where(t < t1, t**2 / 2, t1**2 / 2 + t1 * (t - t1))
    s = np.where(t > t2, t1**2 + t1 * (t2 - t1) - (1.0 - t) ** 2 / 2, s)
    ds = np.where(t < t1, t, np.where(t > t2, 1.0 - t, t1))
    dds = np.where(t < t1, 1.0, np.where(t > t2, -1.0, 0.0))
    return t, np.stack([s, ds, dds]) / s[-1]


@pytest.mark.parametrize(
    ("rate", "ramp", "decimals"),
    [(50.0, 1 / 3, None), (1000.0, 1 / 3, None), (1000.0, 0.005, None), (1000.0, 0.05, 6)],
)
def test_planner_output_passes_the_rate_check(tmp_path, rate, ramp, decimals):
    """Steps of q̈ between the samples miss the rule locally (5 ms ramps at 1 kHz: 1.7e-2 of
    the largest step), as do positions rounded to 6 decimals (5e-3): the factor fitted over
    every sample stays near 1, and the rigid job uses the file's own rates."""
    t, s = _trapezoid(rate, ramp)
    q = START + MOVE * s[0][:, None]
    if decimals is not None:
        q = np.round(q, decimals)
    dev = rate_deviation(t, (q, MOVE * s[1][:, None], MOVE * s[2][:, None]))[0]
    assert dev[0] < 0.2 * RATE_TOLERANCE
    _write_csv(tmp_path / "trap.csv", t, s)
    job = job_from_dict(_job("trap.csv", ["rigid"]), base=tmp_path)
    assert isinstance(job.trajectory, dynscale.trajectory.GivenSamples)


def test_a_jerk_limited_s_curve_with_four_rates_passes_the_rate_check():
    """Its q⁽³⁾ steps between samples (and q⁽⁴⁾ is 0 but there): the steps of q̈ against
    q⁽³⁾ missed by 0.4 of the largest; fitted over every sample, the factor is near 1."""
    t, s = _s_curve(1.9, 500.0)
    jerk = np.gradient(s[2], t)  # piecewise constant: exact but next to its steps
    values = [MOVE * x[:, None] for x in (*s, jerk, 0 * jerk)]
    dev = rate_deviation(t, tuple(values))[0]
    assert dev.max() < RATE_TOLERANCE
    given_samples(t, *values)


@pytest.mark.parametrize("size", [1e-160, 1e-40, 1.0, 1e40, 1e150])
def test_the_rate_check_does_not_depend_on_the_motions_size(size):
    # its sums of squares underflowed for a move of 1e-160 rad (found by the property test
    # above): rates exactly those of the positions were refused as "off by 1"
    t = np.linspace(0.0, 1.375, 12)
    values = [
        size * np.polyval(np.polyder([1.0, -2.0, 0.5, 0, 0, 0], k), t)[:, None] for k in range(5)
    ]
    dev, _ = dynscale.trajectory.rate_deviation(t, tuple(values))
    ref, _ = dynscale.trajectory.rate_deviation(t, tuple(v / size for v in values))
    np.testing.assert_allclose(dev, ref, rtol=1e-9, atol=1e-15)
    given_samples(t, *values)  # accepted, as the same motion of 1 rad is
