"""``dynscale scale --json`` and the text table name things: ends, times, certificate, joints."""

import json
from pathlib import Path

import numpy as np
import pytest

from dynscale.cli import main
from dynscale.jobs import load_job
from dynscale.polynomials import polyval

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _json(capsys, *argv):
    assert main(list(argv)) == 0
    return json.loads(capsys.readouterr().out)


def test_scale_json_ends_times_certificate(capsys):
    path = EXAMPLES / "case2.toml"
    data = _json(capsys, "scale", str(path), "--json")
    job = load_job(path)
    result = job.run()
    for model, res in result.results.items():
        got = data["cases"]["case2"][model]
        assert got["joint_names"] == list(job.robot.joint_names)
        assert got["fastest_time"] == pytest.approx(res.duration / res.lambda_max)
        assert got["slowest_time"] == pytest.approx(res.duration / res.lambda_min)
        cert = got["certificate"]
        assert cert["certified"] is True and cert["rtol"] == pytest.approx(1e-6)
        assert cert["samples"] == res.certificate.samples > 51
        assert {e["end"] for e in got["ends"]} == {"lower", "upper"}
        for e in got["ends"]:
            assert e["joint_name"] == job.robot.joint_names[e["joint"]]
            assert e["lam"] in (got["lambda_min"], got["lambda_max"])
            # physics, not bookkeeping: at the end λ the joint's torque is on its bound there
            k = int(np.flatnonzero(np.isclose(res.times, e["time"], rtol=0, atol=1e-12))[0])
            u = polyval(res.polynomials.torque, e["lam"])[k, e["joint"]]
            bound = job.limits[0].upper[e["joint"]]
            assert abs(u) == pytest.approx(bound, rel=1e-6)
            assert e["kind"] == "torque" and e["bound"] == ("upper" if u > 0 else "lower")


def test_scale_json_uncertified_samples(capsys):
    data = _json(capsys, "scale", str(EXAMPLES / "case1.toml"), "--samples", "21", "--json")
    cert = data["cases"]["case1"]["elastic"]["certificate"]
    assert cert == {
        "certified": False,
        "rtol": 0.0,
        "samples": 21,
        "check_samples": 0,
        "max_violation": 0.0,
    }
    assert data["cases"]["case1"]["elastic"]["slowest_time"] is None  # λ_min = 0: any slower


def test_text_table_names_joints(capsys):
    assert main(["scale", str(EXAMPLES / "ur5.toml"), "--samples", "21"]) == 0
    out = capsys.readouterr().out
    names = load_job(EXAMPLES / "ur5.toml").robot.joint_names
    for i, name in enumerate(names):
        assert f"Λ(joint {i + 1}) {name} " in out
    top = next(line for line in out.splitlines() if line.startswith("λ_max set by"))
    assert "of joint 2 (shoulder_lift_joint) at t =" in top


# -- the whole story: success, message, duration, the path fit, optimize's levels ----------


def _write_job(folder: Path, trajectory: str, limits: str = "torque = [90, 30]") -> Path:
    path = folder / "job.toml"
    path.write_text(
        '[robot]\nmodel = "planar_2r"\ngravity = true\n'
        "[elasticity]\nstiffness = 100.0\nrotor_inertia = 0.05\n"
        f"[trajectory]\n{trajectory}\n[limits]\n{limits}\n"
    )
    return path


def test_scale_json_empty_set_carries_its_reason(capsys, tmp_path):
    # 1 N·m cannot hold the arm against gravity, at any speed: Λ is empty
    path = _write_job(
        tmp_path,
        'type = "rest_to_rest"\nq0 = [0, 0]\nqf = [0.5, 0.5]\nduration = 2.0',
        "torque = [1, 1]",
    )
    data = _json(capsys, "scale", str(path), "--json")
    result = load_job(path).run()
    for model, got in data["cases"]["job"].items():
        res = result.results[model]
        assert not res.success and res.feasible.is_empty  # the oracle: the library's result
        assert got["success"] is False and got["feasible"] == []
        assert got["lambda_max"] is None  # no largest λ: not 0
        assert res.fastest_time == res.slowest_time == np.inf  # no feasible time (was T/∞ = 0)
        assert got["fastest_time"] is None and got["slowest_time"] is None
        assert got["message"] == res.message and "gravity" in got["message"]
        assert got["duration"] == 2.0
    assert data["trajectory"]["duration"] == 2.0 and data["trajectory"]["path_deviation"] is None


def test_scale_json_success_duration_and_path_deviation(capsys, tmp_path):
    t = np.linspace(0.0, 1.5, 301)
    q = np.column_stack([np.sin(t), 0.5 * np.cos(2 * t)])
    rows = "\n".join(f"{a!r},{b!r},{c!r}" for a, (b, c) in zip(t.tolist(), q.tolist(), strict=True))
    (tmp_path / "p.csv").write_text("t,joint1,joint2\n" + rows + "\n")
    path = _write_job(tmp_path, 'type = "path"\nfile = "p.csv"\nduration = 3.0')
    data = _json(capsys, "scale", str(path), "--json")
    job = load_job(path)
    for got in data["cases"]["job"].values():
        assert got["success"] is True and got["lambda_max"] > 0 and got["duration"] == 3.0
        assert got["fastest_time"] == pytest.approx(3.0 / got["lambda_max"])
    traj = data["trajectory"]
    assert traj["duration"] == 3.0 and traj["description"] == job.trajectory_source
    # the fitted path's deviation, within the default tolerance; measured here as each
    # sample's distance to the closest point of the path on a fine grid: at most the
    # deviation at the sample's own parameter, plus half a step of the grid
    fit = job.trajectory.path
    assert traj["path_deviation"] == fit.deviation and 0 < fit.deviation <= 1e-4
    dense = fit.derivatives(np.linspace(0.0, fit.duration, 100001))[0]
    step = float(np.max(np.abs(np.diff(dense, axis=0))))
    gap = [np.min(np.max(np.abs(dense - row), axis=1)) for row in q]
    assert max(gap) <= fit.deviation + step / 2


def test_optimize_json_levels_final_t_and_time_limit(capsys):
    pytest.importorskip("casadi")
    argv = ["optimize", "--case", "I", "--model", "rigid", "--intervals", "4", "--levels", "3"]
    # a time limit no level can meet: the run stops after the first, and says so
    data = _json(capsys, *argv, "--quiet", "--json", "--time-limit", "0.001")
    res = data["rigid"]
    assert res["stopped_by_time_limit"] is True
    assert res["stop"] == "time limit 0.001 s: stopping after level 1"
    (level,) = res["levels"]
    # the NLP's T holds the limits at its points only: the certified T is never shorter
    assert 0 < level["T"] <= level["certified_T"]
    assert res["T"] >= level["certified_T"] * (1 - 1e-12) and res["certified"] is True
    assert main([*argv, "--quiet", "--time-limit", "0.001"]) == 0
    text = capsys.readouterr().out
    assert f"NLP T = {level['T']:.6g} s, certified T = {level['certified_T']:.6g} s" in text
    assert f"final: T = {res['T']:.6g} s" in text
    assert "stopped: time limit 0.001 s: stopping after level 1" in text
    # without a limit all levels run: no stop by the clock
    full = _json(capsys, *argv[:-1], "2", "--quiet", "--json")["rigid"]
    assert full["stopped_by_time_limit"] is False and len(full["levels"]) == 2


def test_text_and_report_say_none_where_an_empty_set_has_no_end(capsys, tmp_path):
    # An empty Λ has no λ_max, λ_min nor times: the table printed 0, ∞, ∞ and ∞ for them
    # (the API's stand-ins), where the JSON says null.
    path = _write_job(
        tmp_path,
        'type = "rest_to_rest"\nq0 = [0, 0]\nqf = [0.5, 0.5]\nduration = 2.0',
        "torque = [1, 1]",
    )
    report = tmp_path / "r.md"
    assert main(["scale", str(path), "--report", str(report)]) == 0
    text = capsys.readouterr().out
    result = load_job(path).run()
    models = list(result.results)
    assert all(r.feasible.is_empty for r in result.results.values())  # the oracle
    labels = ("λ_max", "λ_min", "fastest T/λ_max [s]", "slowest T/λ_min [s]")
    for label in labels:
        line = next(x for x in text.splitlines() if x.startswith(f"{label} "))
        assert [c.strip() for c in line.split("|")[1:]] == ["none"] * len(models), line
        row = next(x for x in report.read_text().splitlines() if x.startswith(f"| {label} |"))
        assert [c.strip() for c in row.split("|")[2:-1]] == ["none"] * len(models), row


def test_every_key_of_scale_json_is_documented(capsys):
    # ends' "vertex" and the drive's "damping" were printed but not in docs/cli.md
    data = _json(capsys, "scale", str(EXAMPLES / "case2.toml"), "--samples", "21", "--json")
    doc = (EXAMPLES.parent / "docs" / "cli.md").read_text()
    record = data["cases"]["case2"]["elastic"]
    keys = {*record, *record["ends"][0], *record["certificate"], *data["trajectory"]}
    keys |= set(data["drive"])
    missing = sorted(k for k in keys if f"`{k}`" not in doc)
    assert missing == []


def test_scale_json_robust_empty_set_has_no_nominal_lambda_max(capsys, tmp_path):
    # The nominal's λ_max of an empty nominal Λ was the API's 0.0, beside a null λ_max
    path = _write_job(
        tmp_path,
        'type = "rest_to_rest"\nq0 = [0, 0]\nqf = [0.5, 0.5]\nduration = 2.0',
        "torque = [1, 30]\n[uncertainty]\nstiffness = [0.8, 1.2]",
    )
    data = _json(capsys, "scale", str(path), "--samples", "11", "--json")
    result = load_job(path).run(samples=11)
    doc = (EXAMPLES.parent / "docs" / "cli.md").read_text()
    for model, got in data["cases"]["job"].items():
        nominal = result.results[model].nominal
        assert nominal is not None and nominal.feasible.is_empty  # the oracle
        assert got["nominal"]["feasible"] == [] and got["nominal"]["lambda_max"] is None
        assert got["lambda_max"] is None
        assert all(f"`{k}`" in doc for k in (*got, *got["uncertainty"], *got["nominal"]))
