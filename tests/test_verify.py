"""verify(): tracking by simulation plus every limit on a dense grid, and its command line."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

import dynscale
from dynscale.cli import main
from dynscale.verification import limit_ratio


@pytest.fixture(scope="module")
def dense_i(case_i):
    case, _ = case_i
    return dynscale.scale(
        case.robot, case.trajectory, case.limits, samples=np.linspace(0.0, 1.0, 20001)
    )


@pytest.fixture(scope="module")
def broken_i(case_i):
    """Case I 1 % faster than its λ_max."""
    case, result = case_i
    return dynscale.verify(
        case.robot, case.trajectory, case.limits, 1.01 * result.lambda_max, samples=5001
    )


def test_limit_ratio() -> None:
    lower = np.array([-90.0, -90.0, -2.0, 1.0, 1.0])
    upper = np.array([90.0, 90.0, 8.0, 3.0, 3.0])
    value = np.array([-45.0, 99.0, -3.0, 0.0, 2.5])
    assert limit_ratio(value, lower, upper).tolist() == pytest.approx([0.5, 1.1, 1.5, 2.0, 0.5])


def test_dense_lambda_max_holds(case_i, dense_i) -> None:
    """The λ_max of a 20001-sample scale() holds on a different, denser grid within 1e-6."""
    case, result = case_i
    lam = dense_i.lambda_max
    assert lam < result.lambda_max
    check = dynscale.verify(case.robot, case.trajectory, case.limits, lam, samples=30001)
    assert check.ok, str(check)
    assert check.tracking_error <= 1e-8
    assert check.max_ratio <= 1.0 + 1e-6
    assert check.ratios["torque"][1] >= 1.0 - 1e-6  # joint 2 is at its limit
    assert check.ratios["torque"][0] < 0.95
    assert check.violations == ()


def test_51_sample_lambda_max_overshoots_between_samples(case_i) -> None:
    """The paper's 51 samples miss the peak of joint 2's torque by about 0.04 %."""
    case, result = case_i
    check = dynscale.verify(
        case.robot, case.trajectory, case.limits, result.lambda_max, samples=5001
    )
    assert check.tracks and not check.within_limits and not check.ok
    assert 1.0 + 1e-6 < check.max_ratio < 1.001
    (v,) = check.violations
    assert (v.kind, v.joint, v.side) == ("torque", 1, "upper")
    assert v.excess == pytest.approx(30.0 * (v.ratio - 1.0), rel=1e-9)


def test_faster_than_lambda_max_reports_the_broken_limit(case_i, broken_i) -> None:
    _, result = case_i
    end = result.ends[-1]
    lam = 1.01 * result.lambda_max
    check = broken_i
    assert check.tracks and check.tracking_error <= 1e-8
    assert not check.ok
    v = check.violations[0]
    # The limit that sets λ_max in scale() is the one broken: same kind, joint and bound,
    # near the same point of the path.
    assert (v.kind, v.joint, v.side) == (end.kind, end.joint, end.bound) == ("torque", 1, "upper")
    assert abs(v.original_time - end.time) <= 0.02
    assert v.time == pytest.approx(v.original_time / lam, rel=1e-12)
    assert v.first_time < v.time < v.last_time
    # u − U at the worst point, against the quantity recomputed at that time.
    u = check.simulation.torque[:, 1]
    assert v.value == pytest.approx(u.max(), rel=1e-12)
    assert v.bound == 30.0 and v.excess == pytest.approx(u.max() - 30.0, rel=1e-9)
    # The worst point of the dense grid is at least as bad as the 51-sample point that set
    # λ_max; the torque there grows slower than λ² (A4 and A2 partly cancel), ≈ 1.7 %.
    at_end = result.scaled_torque(lam)[end.sample, 1] / 30.0
    assert at_end <= v.ratio < 1.03
    assert v.ratio > 1.01
    assert "torque upper bound of joint 2 broken" in str(check)


def test_to_dict_is_json(broken_i) -> None:
    data = json.loads(json.dumps(broken_i.to_dict()))
    assert data["ok"] is False and data["tracks"] is True
    assert data["violations"][0]["joint"] == 2
    assert data["ratios"]["torque"][1] == pytest.approx(broken_i.max_ratio)


def test_other_limit_kinds_against_independent_values(case_i) -> None:
    """Velocity from the trajectory itself; deflection and motor velocity from the simulation."""
    case, _ = case_i
    lam = 2.0
    limits = [
        dynscale.MotorTorque(upper=[80.0, 25.0], lower=[-60.0, -40.0]),
        dynscale.Velocity([2.0, 3.0]),
        dynscale.Deflection(0.2),
        dynscale.MotorVelocity(4.0),
        dynscale.TorqueSpeed(stall=[100.0, 40.0], slope=[1.0, 0.5]),
    ]
    check = dynscale.verify(case.robot, case.trajectory, limits, lam, samples=4001)
    sim = check.simulation
    assert set(check.ratios) == {
        "torque",
        "velocity",
        "deflection",
        "motor_velocity",
        "torque_speed",
    }
    assert check.tracks
    qdot = lam * case.trajectory.derivatives(sim.original_times)[1]
    assert check.ratios["velocity"] == pytest.approx(
        np.abs(qdot).max(axis=0) / [2.0, 3.0], rel=1e-12
    )
    assert check.ratios["deflection"] == pytest.approx(
        np.abs(sim.theta - sim.q).max(axis=0) / 0.2, rel=1e-6
    )
    assert check.ratios["motor_velocity"] == pytest.approx(
        np.abs(sim.dtheta).max(axis=0) / 4.0, rel=1e-6
    )
    u = sim.torque
    asym = np.where(u >= 0, u / [80.0, 25.0], u / [-60.0, -40.0]).max(axis=0)
    assert check.ratios["torque"] == pytest.approx(asym, rel=1e-12)
    envelope = (np.abs(u) + [1.0, 0.5] * np.abs(sim.dtheta)) / [100.0, 40.0]
    assert check.ratios["torque_speed"] == pytest.approx(envelope.max(axis=0), rel=1e-6)
    assert check.ok == (check.max_ratio <= 1.0 + 1e-6)


def test_rigid_model(case_i) -> None:
    case, _ = case_i
    rigid = dynscale.scale(
        case.robot,
        case.trajectory,
        case.limits,
        model="rigid",
        samples=np.linspace(0.0, 1.0, 20001),
    )
    check = dynscale.verify(
        case.robot, case.trajectory, case.limits, rigid.lambda_max, model="rigid", samples=3001
    )
    assert check.ok and check.model == "rigid"
    assert check.max_ratio == pytest.approx(1.0, abs=1e-6)


def test_case_ii_gravity_lower_end() -> None:
    """Below λ_min gravity plus the slower dynamics break joint 1 (the lower end of Λ)."""
    case = dynscale.paper_case("II")
    result = dynscale.scale(case.robot, case.trajectory, case.limits)
    check = dynscale.verify(
        case.robot, case.trajectory, case.limits, 0.97 * result.lambda_min, samples=2001
    )
    assert check.tracks and not check.within_limits
    assert check.violations[0].joint == 0


# -- command line ------------------------------------------------------------------------------


def test_cli_verify_ok_json(capsys) -> None:
    assert main(["verify", "--case", "I", "--lam", "2.0", "--samples", "2001", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["problem"] == "case_I" and data["ok"] and data["lam"] == 2.0
    assert data["samples"] == 2001 and data["tracking_error"] <= 1e-8


def test_cli_verify_broken_limit_exit_1(capsys, tmp_path) -> None:
    argv = ["verify", "--case", "I", "--lam", "2.6", "--samples", "2001", "--plots", str(tmp_path)]
    assert main(argv) == 1
    out = capsys.readouterr().out
    assert "FAILED" in out and "torque upper bound of joint 2 broken" in out
    files = sorted(p.name for p in tmp_path.iterdir())
    assert files == ["verify_case_I_elastic_torque.png", "verify_case_I_elastic_tracking.png"]
    assert all((tmp_path / f).stat().st_size > 10_000 for f in files)


def test_cli_verify_rigid(capsys) -> None:
    assert (
        main(["verify", "--case", "III", "--lam", "1", "--model", "rigid", "--samples", "501"]) == 0
    )
    assert "rigid model at λ = 1" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--case", "I", "--lam", "0"], "--lam: expected a positive number, got 0.0"),
        (["--case", "I", "--lam", "nan"], "--lam: expected a positive number"),
        (["--case", "I", "--lam", "2", "--samples", "5"], "--samples: expected at least 11"),
        (["--case", "I", "--lam", "2", "--rtol", "-1"], "--rtol: expected a positive number"),
        (
            ["--case", "I", "--lam", "2", "--ode-tolerance", "0"],
            "--ode-tolerance: expected a positive number, got 0.0",
        ),
        (
            ["--case", "I", "--lam", "2", "--tracking-tolerance", "-1"],
            "--tracking-tolerance: expected a positive number, got -1.0",
        ),
    ],
)
def test_cli_verify_bad_values_exit_2(capsys, argv, message) -> None:
    """Bad values are named by their flag, not by the argument of dynscale.verify."""
    assert main(["verify", *argv]) == 2
    assert capsys.readouterr().err.startswith(f"dynscale: error: {message}")


def test_cli_verify_job_and_case_exit_2(capsys) -> None:
    job = Path(__file__).parents[1] / "examples" / "case1.toml"
    assert main(["verify", str(job), "--case", "I", "--lam", "2"]) == 2
    err = capsys.readouterr().err
    assert err == "dynscale: error: verify: expected a JOB file or --case, got both\n"


def test_cli_verify_neither_exit_2(capsys) -> None:
    assert main(["verify", "--lam", "2"]) == 2
    assert "verify: expected a JOB file or --case I|II|III, got neither" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--case", "IV", "--lam", "2"], "invalid choice: 'IV'"),
        (["--case", "I"], "the following arguments are required: --lam"),
        (["--case", "I", "--lam", "fast"], "invalid float value: 'fast'"),
        (["--case", "I", "--lam", "2", "--model", "flexible"], "invalid choice: 'flexible'"),
    ],
)
def test_cli_verify_bad_arguments_exit_2(capsys, argv, message) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["verify", *argv])
    assert exc.value.code == 2
    assert message in capsys.readouterr().err


def test_figures_draw_the_verification(broken_i) -> None:
    from matplotlib.figure import Figure

    from dynscale.plots import plot_limits, plot_tracking

    sim = broken_i.simulation
    ax = Figure().add_subplot()
    drawn = plot_tracking(broken_i, ax=ax)
    assert drawn.ax is ax and len(ax.get_lines()) == 3  # 2 joints + tolerance
    floor = np.finfo(float).eps * max(1.0, np.max(np.abs(sim.q_desired)))  # round-off of q
    for j, line in enumerate(drawn.errors):
        np.testing.assert_array_equal(line.get_xdata(), sim.times)
        np.testing.assert_array_equal(
            line.get_ydata(), np.maximum(np.abs(sim.q[:, j] - sim.q_desired[:, j]), floor)
        )
    assert drawn.tolerance.get_ydata()[0] == 1e-6

    drawn = plot_limits(broken_i)  # a new figure
    assert drawn.ax.figure is not None and len(drawn.ax.get_lines()) == 7
    case = dynscale.paper_case("I")
    for j in range(2):
        (u,), (hi,), (lo,) = drawn.values[j], drawn.upper[j], drawn.lower[j]
        np.testing.assert_array_equal(u.get_ydata(), sim.torque[:, j])
        np.testing.assert_array_equal(hi.get_ydata(), [case.limits.upper[j]] * sim.times.size)
        np.testing.assert_array_equal(lo.get_ydata(), [-case.limits.upper[j]] * sim.times.size)
    # The breach: joint 2 above its 30 N·m, at the worst grid point of its torque.
    (mark,) = drawn.breaches
    k = int(np.argmax(sim.torque[:, 1]))
    assert mark.get_xdata()[0] == sim.times[k] and mark.get_ydata()[0] == sim.torque[k, 1]
    assert sim.torque[k, 1] > 30.0


def test_plot_limits_without_the_kind_draws_the_torque(broken_i) -> None:
    from dynscale.plots import plot_limits

    drawn = plot_limits(broken_i, "jerk")
    assert drawn.lower == [[], []] and drawn.upper == [[], []] and drawn.breaches == []
    for j in range(2):
        (u,) = drawn.values[j]
        np.testing.assert_array_equal(u.get_ydata(), broken_i.simulation.torque[:, j])


def test_verification_figures(broken_i, tmp_path) -> None:
    from dynscale.plots import verification_figures

    files = verification_figures(broken_i, tmp_path / "new", stem="x")
    assert [f.name for f in files] == ["x_tracking.png", "x_torque.png"]
    assert all(f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for f in files)


def test_verify_does_not_import_matplotlib() -> None:
    import subprocess
    import sys

    code = "import sys, dynscale.verification; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_certified_lambda_max_of_case_i_verifies() -> None:
    """Issue acceptance: at the certified λ_max the links track and every limit holds."""
    case = dynscale.paper_case("I")
    lam = dynscale.scale_certified(case.robot, case.trajectory, case.limits).lambda_max
    check = dynscale.verify(case.robot, case.trajectory, case.limits, lam)
    assert check.ok and check.tracking_error <= 1e-8
    assert 1 - 1e-6 <= check.max_ratio <= 1 + 1e-6
    broken = dynscale.verify(case.robot, case.trajectory, case.limits, 1.01 * lam)
    assert not broken.ok
    assert {(v.kind, v.joint, v.side) for v in broken.violations} == {("torque", 1, "upper")}


def test_cli_verify_job_file(capsys) -> None:
    job = str(Path(__file__).resolve().parents[1] / "examples" / "case1.toml")
    assert main(["verify", job, "--lam", "2.6", "--samples", "2001"]) == 1
    assert "torque upper bound of joint 2 broken" in capsys.readouterr().out
    assert main(["verify", "--lam", "2.0"]) == 2
    assert "expected a JOB file or --case" in capsys.readouterr().err


# -- closed loop, divergence, λ at the edges (issue 8, item 6) ---------------------------------


def test_auto_mode_runs_closed_loop_under_gravity(paper_ii) -> None:
    result = dynscale.scale_certified(paper_ii.robot, paper_ii.trajectory, paper_ii.limits)
    check = dynscale.verify(
        paper_ii.robot, paper_ii.trajectory, paper_ii.limits, result.lambda_max, samples=2001
    )
    assert check.mode == "closed" and check.open_loop is None
    assert check.ok and check.success and not check.diverged
    assert check.tracking_error <= 1e-8 and 0.0 < check.feedback_ratio < 1e-9
    assert check.message.startswith("Every limit holds within 1 + 1e-06 and the links track")
    assert "closed loop, feedback" in check.message
    data = json.loads(json.dumps(check.to_dict()))
    assert data["success"] is True and data["mode"] == "closed"
    assert data["message"] == check.message and data["simulation"]["feedback"] == "closed"
    assert np.allclose(data["simulation"]["gains"], [[25.0, 25.0], [5**0.5, 5**0.5]], rtol=1e-15)


def test_open_loop_divergence_is_said_in_words(paper_ii) -> None:
    """20 s of Case II (λ = 0.05) within generous limits: open loop the arm falls, and verify
    says so; closed loop (auto) it tracks."""
    limits = [dynscale.MotorTorque([500.0, 500.0])]
    check = dynscale.verify(
        paper_ii.robot, paper_ii.trajectory, limits, 0.05, samples=501, mode="open"
    )
    assert check.within_limits and not check.tracks and not check.success
    assert check.mode == "open" and check.diverged
    assert check.message.startswith("The open-loop simulation diverged: ")
    assert "unstable (without feedback, as an arm under gravity is)" in check.message
    assert "open-loop simulation diverged" in str(check)
    auto = dynscale.verify(paper_ii.robot, paper_ii.trajectory, limits, 0.05, samples=501)
    assert auto.success and auto.mode == "closed" and auto.tracking_error <= 1e-8


def test_auto_mode_switches_to_closed_loop_when_open_loop_diverges(case_i, monkeypatch) -> None:
    """No gravity: auto runs open loop first; when that run diverges it runs closed loop."""
    from test_simulate import _failing_solve_ivp

    case, result = case_i
    _failing_solve_ivp(monkeypatch, 0.5)
    check = dynscale.verify(
        case.robot, case.trajectory, case.limits, result.lambda_max, samples=101
    )
    assert check.open_loop is not None and check.open_loop.feedback == "open"
    assert check.mode == "closed" and check.simulation.feedback == "closed"
    assert "the integration stopped at τ" in check.open_loop.divergence
    assert check.message.startswith("The open-loop simulation diverged (the integration stopped")
    assert "so it was run closed loop" in check.message
    assert not check.success


def test_broken_limit_message(broken_i) -> None:
    assert broken_i.mode == "open" and broken_i.open_loop is None  # no gravity: open loop
    assert not broken_i.success
    assert broken_i.message.startswith("Torque upper bound of joint 2 broken (ratio 1.01")
    assert broken_i.message.endswith("the links track (open loop)")


@pytest.mark.parametrize(
    ("lam", "message"),
    [
        (1e-8, "--lam: expected λ ≥ 2.8"),
        (1e300, "--lam: expected a λ at which the scaled motion is finite, got 1e+300"),
    ],
)
def test_cli_verify_extreme_lambda_one_line_exit_2(capsys, lam, message) -> None:
    assert main(["verify", "--case", "I", "--lam", str(lam), "--samples", "201"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"dynscale: error: {message}")


def test_cli_verify_lam_max_takes_the_exact_certified_end(capsys) -> None:
    case = dynscale.paper_case("I")
    end = dynscale.scale_certified(case.robot, case.trajectory, case.limits).lambda_max
    assert main(["verify", "--case", "I", "--lam", "max", "--samples", "2001", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["lam"] == end and data["ok"]
    assert main(["verify", "--case", "I", "--lam", "max", "--samples", "2001"]) == 0
    assert f"elastic model at λ = {end!r} (" in capsys.readouterr().out


def test_cli_verify_lam_min(capsys) -> None:
    case = dynscale.paper_case("II")
    low = dynscale.scale_certified(case.robot, case.trajectory, case.limits).lambda_min
    assert main(["verify", "--case", "II", "--lam", "min", "--samples", "2001", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["lam"] == low and data["ok"] and data["mode"] == "closed"
    # Case I's set is open at 0: no least λ.
    assert main(["verify", "--case", "I", "--lam", "min"]) == 2
    err = capsys.readouterr().err
    assert err == (
        "dynscale: error: --lam min: expected a certified feasible set with a positive lower "
        "end, got (0, 2.53588]; give λ as a number\n"
    )


def test_cli_verify_mode_open_reports_the_divergence(capsys) -> None:
    argv = ["verify", "--case", "II", "--lam", "0.05", "--samples", "501", "--mode", "open"]
    assert main(argv) == 1
    out = capsys.readouterr().out
    assert "open-loop simulation diverged" in out and "(open loop)" in out
    argv[-1] = "closed"
    main([*argv, "--json"])
    data = json.loads(capsys.readouterr().out)
    assert data["mode"] == "closed" and data["tracking_error"] <= 1e-8


@pytest.mark.slow
def test_panda_long_spline_under_gravity_verifies_closed_loop() -> None:
    """A 7-DoF arm under gravity on a 10 s, 9-waypoint spline at its certified λ_max: open
    loop the error grows exponentially (σ ≈ 4.5/s) past the tolerance, closed loop it tracks
    with a feedback torque ~1e-7 of the feed-forward."""
    erd = pytest.importorskip("example_robot_data")
    import pinocchio as pin

    panda = erd.load("panda").model
    fingers = [panda.getJointId(n) for n in ("panda_finger_joint1", "panda_finger_joint2")]
    model = pin.buildReducedModel(panda, fingers, pin.neutral(panda))
    robot = dynscale.ElasticRobot.from_model(
        model, stiffness=[12000.0] * 4 + [3000.0] * 3, rotor_inertia=[0.35] * 4 + [0.06] * 3
    )
    rng = np.random.default_rng(3)
    q0 = np.radians([0.0, 0.0, 0.0, -90.0, 0.0, 90.0, 45.0])
    pts = q0 + np.cumsum(rng.uniform(-0.3, 0.3, (9, 7)), axis=0)
    pts[0] = q0
    traj = dynscale.SplineTrajectory(np.linspace(0.0, 10.0, 9), pts)
    limits = [dynscale.MotorTorque(robot.effort_limit)]
    lam = dynscale.scale_certified(robot, traj, limits).lambda_max
    closed = dynscale.verify(robot, traj, limits, lam, samples=4001)
    assert closed.mode == "closed" and closed.success, closed.message
    assert closed.tracking_error <= 1e-8 and closed.feedback_ratio < 1e-5
    assert 1.0 - 1e-4 < closed.max_ratio <= 1.0 + 1e-6
    opened = dynscale.verify(robot, traj, limits, lam, samples=4001, mode="open")
    assert opened.within_limits and not opened.tracks and opened.diverged
    assert opened.simulation.instability == pytest.approx(4.45, rel=0.05)
    assert "open-loop motion is unstable" in opened.message


def test_violation_names_the_joint(broken_i) -> None:
    v = broken_i.violations[0]
    assert (v.joint, v.joint_name) == (1, "joint2")  # the model's name of joint index 1
    assert v.to_dict()["joint_name"] == "joint2"
    named = replace(v, joint_name="elbow")
    assert "torque upper bound of joint 2 (elbow) broken at τ" in named.describe()


def test_old_ode_tolerance_keyword_still_works(case_i) -> None:
    case, _ = case_i
    new = dynscale.verify(case.robot, case.trajectory, case.limits, 2.0, samples=201)
    with pytest.warns(DeprecationWarning, match="integration_tolerance"):
        old = dynscale.verify(
            case.robot, case.trajectory, case.limits, 2.0, samples=201, integration_tolerance=1e-12
        )
    np.testing.assert_array_equal(old.simulation.q, new.simulation.q)
    looser = dynscale.verify(
        case.robot, case.trajectory, case.limits, 2.0, samples=201, ode_tolerance=1e-6
    )
    assert looser.simulation.nfev < new.simulation.nfev  # the tolerance reaches the integrator


def test_cli_verify_ode_tolerance_reaches_the_integrator(capsys) -> None:
    nfev = []
    for extra in ([], ["--ode-tolerance", "1e-9"]):  # at 1e-6 LSODA's links are 2e-6 off
        argv = ["verify", "--case", "I", "--lam", "2", "--samples", "201", "--json", *extra]
        assert main(argv) == 0
        nfev.append(json.loads(capsys.readouterr().out)["simulation"]["nfev"])
    assert nfev[1] < nfev[0]


def test_too_many_samples_for_memory_is_refused(case_i) -> None:
    """A count whose grid would not fit in memory is refused as scale refuses it, before
    anything is allocated (it was a MemoryError in numpy)."""
    case, _ = case_i
    with pytest.raises(
        dynscale.InputError, match=r"^samples: expected at most about .* got 1e\+12"
    ):
        dynscale.verify(case.robot, case.trajectory, case.limits, 2.0, samples=10**12)
    with pytest.raises(dynscale.InputError, match=r"^samples: expected at most about "):
        dynscale.simulate(case.robot, case.trajectory, 2.0, samples=10**12)


def test_cli_verify_too_many_samples_exit_2(capsys) -> None:
    argv = ["verify", "--case", "I", "--lam", "2", "--samples", str(10**12)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "samples: expected at most about " in err and "got 1e+12" in err
    assert "internal error" not in err and "MemoryError" not in err


CASE1 = Path(__file__).resolve().parents[1] / "examples" / "case1.toml"


def _with_positions(tmp_path: Path, bound: float) -> Path:
    """examples/case1.toml with limits.position = ±bound rad on both joints."""
    text = CASE1.read_text().replace("[limits]", f"[limits]\nposition = {bound}")
    path = tmp_path / "case1_positions.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("command", [["verify", "--lam", "1.0"], ["verify", "--lam", "max"]])
def test_cli_verify_checks_the_position_limits(capsys, tmp_path, command) -> None:
    # Case I starts at q1 = -90°: a bound of 1 rad is left at t = 0, at any λ.
    assert main([*command, str(_with_positions(tmp_path, 1.0)), "--json", "--quiet"]) == 1
    out = json.loads(capsys.readouterr().out)
    assert out["ok"] is False
    assert "joint 1 leaves its position limits at t = 0 s" in out["message"]
    assert f"q = {np.radians(-90.0):.6g}" in out["message"]
    # within a bound of 2 rad (|q| ≤ 90°), the same job verifies
    assert main(["verify", "--lam", "1.0", str(_with_positions(tmp_path, 2.0)), "--quiet"]) == 0


def test_cli_optimize_checks_the_position_limits(capsys, tmp_path) -> None:
    job = _with_positions(tmp_path, 1.0)
    assert main(["optimize", str(job), "--json", "--quiet"]) == 1
    out = json.loads(capsys.readouterr().out)
    assert out["success"] is False
    assert f"q = {np.radians(-90.0):.6g}" in out["message"]
