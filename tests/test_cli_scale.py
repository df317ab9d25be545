"""Tests of ``dynscale scale JOB``: output, JSON, figures, report and exit codes."""

import json
import re
import subprocess
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import pytest

from dynscale.cli import main

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("number,case", [(1, "I"), (2, "II"), (3, "III")])
def test_scale_json_matches_paper_json(capsys, number, case):
    code, out, err = _run(
        capsys, "scale", str(EXAMPLES / f"case{number}.toml"), "--samples", "51", "--json"
    )
    assert code == 0 and err == ""
    mine = json.loads(out)
    code, out, _ = _run(capsys, "paper", "--case", case, "--json")
    paper = json.loads(out)
    assert mine["samples"] == paper["samples"] == 51 and mine["certified"] is False
    assert mine["cases"] == {f"case{number}": paper["cases"][case]}


def test_scale_table(capsys):
    code, out, err = _run(capsys, "scale", str(EXAMPLES / "case2.toml"), "--samples", "51")
    assert code == 0 and err == ""
    assert out.startswith("case2: Section 5, case II")
    assert "scaling: 51 equally spaced samples" in out
    for label in (
        "Λ(joint 1)",
        "Λ(joint 2)",
        "λ_max",
        "λ_min",
        "fastest T/λ_max [s]",
        "slowest T/λ_min [s]",
        "λ_max set by",
        "λ_min set by",
    ):
        assert re.search(rf"^{re.escape(label)} +\| ", out, re.M), label
    head = next(line for line in out.splitlines() if "| elastic" in line)
    assert "| rigid" in head
    # the paper's [0.343, 0.474]; ends round inward (exact upper end 0.47438397)
    assert "[0.343097, 0.474383]" in out
    # as the paper says: the lower end is set by joint 1, the upper end by joint 2
    top = next(line for line in out.splitlines() if line.startswith("λ_max set by"))
    low = next(line for line in out.splitlines() if line.startswith("λ_min set by"))
    assert top.split("|")[1].strip().startswith("torque upper bound of joint 2")
    assert low.split("|")[1].strip().startswith("torque upper bound of joint 1")
    assert "elastic model: the motion as given (T = 1 s, λ = 1) breaks the limits" in out


@pytest.mark.parametrize("number", [1, 2, 3])
def test_every_time_the_table_prints_is_feasible_read_back(capsys, number):
    # The closing line's fastest times were rounded to nearest: Case III's elastic one
    # printed 0.02295 s, below its true 0.0229503 s (a motion that fast breaks a limit).
    args = ("scale", str(EXAMPLES / f"case{number}.toml"), "--samples", "51")
    _, out, _ = _run(capsys, *args)
    _, data, _ = _run(capsys, *args, "--json")
    truth = json.loads(data)["cases"][f"case{number}"]
    line = next(line for line in out.splitlines() if line.startswith("Joint elasticity"))
    printed = [float(x) for x in re.findall(r"([0-9.]+) s", line.split("fastest times")[1])]
    fastest = [truth[m]["fastest_time"] for m in ("elastic", "rigid")]
    assert len(printed) == 2 and all(p >= f for p, f in zip(printed, fastest, strict=True))
    assert printed == pytest.approx(fastest, rel=1e-3)  # 4 digits, rounded up


def test_scale_certified_by_default(capsys):
    code, out, _ = _run(capsys, "scale", str(EXAMPLES / "case1.toml"), "--json")
    data = json.loads(out)
    assert code == 0 and data["certified"] is True and data["samples"] is None
    assert data["cases"]["case1"]["elastic"]["lambda_max"] == pytest.approx(2.53588, abs=1e-5)


def test_scale_samples_in_job_file(capsys, tmp_path):
    text = (
        (EXAMPLES / "case1.toml")
        .read_text()
        .replace('models = ["elastic", "rigid"]', 'models = ["rigid"]\nsamples = 51')
    )
    (tmp_path / "job.toml").write_text(text)
    _, out, _ = _run(capsys, "scale", str(tmp_path / "job.toml"), "--json")
    data = json.loads(out)
    assert data["samples"] == 51 and list(data["cases"]["case1"]) == ["rigid"]


def test_scale_plots_and_report(capsys, tmp_path):
    plots, report = tmp_path / "figs", tmp_path / "out" / "report.md"
    code, out, _ = _run(
        capsys,
        "scale",
        str(EXAMPLES / "case1.toml"),
        "--samples",
        "21",
        "--plots",
        str(plots),
        "--report",
        str(report),
    )
    assert code == 0
    names = sorted(p.name for p in plots.glob("*.png"))
    assert "case1_sets.png" in names and "case1_elastic_lambda_max.png" in names
    assert "case1_elastic_intervals.png" in names and "case1_rigid_intervals.png" in names
    assert f"wrote {len(names)} figures to {plots}" in out and f"wrote {report}" in out
    text = report.read_text()
    assert text.startswith("# dynscale report: case1\n")
    assert "| Λ(joint 2) | `(0, " in text and "### Joints" in text
    links = re.findall(r"!\[Figure \d+\]\(([^)]+)\)", text)
    assert len(links) == len(names)
    for link in links:
        assert (report.parent / link).resolve().is_file(), link


def test_scale_report_without_plots_dir(capsys, tmp_path):
    report = tmp_path / "r.md"
    code, _, _ = _run(
        capsys, "scale", str(EXAMPLES / "case3.toml"), "--samples", "21", "--report", str(report)
    )
    assert code == 0
    assert (tmp_path / "r_figures" / "case3_sets.png").is_file()
    assert "](r_figures/case3_sets.png)" in report.read_text()


@pytest.mark.parametrize("name,dof", [("panda", 7), ("ur5", 6)])
def test_shipped_robot_jobs_write_report_and_figures(capsys, tmp_path, name, dof):
    plots = tmp_path / name
    report = plots / "report.md"
    code, out, err = _run(
        capsys,
        "scale",
        str(EXAMPLES / f"{name}.toml"),
        "--plots",
        str(plots),
        "--report",
        str(report),
    )
    assert code == 0 and err == ""
    assert f"{dof} joints" in out and "scaling: certified" in out
    assert f"Λ(joint {dof})" in out
    text = report.read_text()
    assert "## Figures" in text and "certified: ends settled" in text
    for link in re.findall(r"!\[Figure \d+\]\(([^)]+)\)", text):
        assert (plots / link).is_file()
    assert (plots / f"{name}_elastic_lambda_max.png").is_file()
    assert (plots / f"{name}_torques_compared.png").is_file()


def test_scale_bad_job_file_exit_2(capsys, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(
        (EXAMPLES / "case1.toml")
        .read_text()
        .replace("stiffness = 100.0", "stiffness = [100, 1, 2]")
    )
    code, out, err = _run(capsys, "scale", str(path))
    assert code == 2 and out == ""
    assert err == (
        f"dynscale: error: {path}: elasticity.stiffness: expected 1 or 2 positive "
        "values (one per joint), got 3 values\n"
    )


def test_scale_missing_job_file_exit_2(capsys, tmp_path):
    code, _, err = _run(capsys, "scale", str(tmp_path / "none.toml"))
    assert code == 2 and err.startswith("dynscale: error: ")
    assert "none.toml: expected a readable job file" in err


def test_scale_bad_samples_exit_2(capsys):
    with pytest.raises(SystemExit) as info:
        main(["scale", str(EXAMPLES / "case1.toml"), "--samples", "1"])
    assert info.value.code == 2
    assert "--samples: expected at least 2, got 1" in capsys.readouterr().err


def test_console_script_runs():
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "dynscale.cli",
            "scale",
            str(EXAMPLES / "case1.toml"),
            "--samples",
            "11",
            "--json",
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    assert json.loads(out.stdout)["cases"]["case1"]["elastic"]["feasible"]


@pytest.mark.parametrize("duration", ["1e100", "1e80", "1e-90"])
def test_scale_extreme_duration_exit_2_naming_it(capsys, tmp_path, duration):
    """A job's duration whose T⁻⁴ leaves the float range is bad input naming the duration
    (1e100 printed the rigid set as the elastic one, certified; 1e80 printed (0, ∞))."""
    text = (EXAMPLES / "case1.toml").read_text()
    job = tmp_path / "long.toml"
    job.write_text(re.sub(r"(?m)^duration = .*$", f"duration = {duration}", text))
    code, out, err = _run(capsys, "scale", str(job))
    assert code == 2 and out == ""
    assert "trajectory.duration: expected a duration in [1e-06, 1e+09] s" in err
    assert err.rstrip().endswith(f"got {float(duration):g}") and err.count("\n") == 1
