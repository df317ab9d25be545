"""Regression corpus: the unusual and bad inputs found by trying dynscale as a new user would.

Each input gives a correct result, or a one-line error with exit status 2 that names the file
and the field (output errors: status 3); never a traceback.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from clirun import run_cli

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _job(tmp_path: Path, example: str, edit) -> Path:
    """A copy of an example job with its text edited, in tmp_path."""
    text = (EXAMPLES / example).read_text(encoding="utf-8")
    path = tmp_path / f"edited_{example}"
    path.write_text(edit(text), encoding="utf-8")
    return path


def _one_line_error(code: int, err: str, *words: str) -> str:
    assert code == 2, f"expected exit 2, got {code}: {err}"
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for word in words:
        assert word in lines[0], f"{word!r} not in {lines[0]!r}"
    return lines[0]


def _sets(path: Path, *extra: str) -> dict:
    code, out, err = run_cli(["scale", str(path), "--json", *extra])
    assert code == 0, err
    case = next(iter(json.loads(out)["cases"].values()))
    return case


def _pairs(text: str) -> list[tuple[float, float]]:
    """Interval ends of a set as printed in JSON (a list of pairs, null = +inf)."""
    return [(lo, np.inf if hi is None else hi) for lo, hi in text]


@pytest.mark.parametrize("example", ["case2.toml", "case3.toml"])
def test_time_unit_law_at_ten_thousand_seconds(tmp_path, example):
    """Λ(cT) = c Λ(T): the same path 10⁴ times slower has 10⁴ times the sets, island included."""
    slow = _job(tmp_path, example, lambda t: t.replace("duration = 1.0", "duration = 10000.0"))
    fast = _sets(EXAMPLES / example)
    slowed = _sets(slow)
    for model in ("elastic", "rigid"):
        a = _pairs(fast[model]["feasible"])
        b = _pairs(slowed[model]["feasible"])
        assert len(a) == len(b), (model, a, b)
        np.testing.assert_allclose(np.array(b), 1e4 * np.array(a), rtol=3e-6)


def test_non_utf8_job_file(tmp_path):
    path = tmp_path / "latin1.toml"
    text = (EXAMPLES / "case1.toml").read_text(encoding="utf-8")
    path.write_bytes(text.replace("N·m", "N\xb7m").encode("latin-1", errors="replace"))
    path.write_bytes(path.read_bytes() + b"\n# caf\xe9\n")
    _one_line_error(*run_cli(["scale", str(path)])[::2], "latin1.toml")


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ("qf = [30, 60]", "qf = [1e300, 60]", "trajectory.qf"),
        ("qf = [30, 60]", "qf = [" + "9" * 400 + ", 60]", "trajectory.qf"),
        ('name = "case1"', 'name = "case1"\nrtol = 10', "rtol"),
        ('name = "case1"', 'name = "../../x"', "name"),
        ('name = "case1"', 'name = "case1"\nsamples = 100000000', "samples"),
    ],
)
def test_job_field_errors_name_the_field(tmp_path, old, new, field):
    path = _job(tmp_path, "case1.toml", lambda t: t.replace(old, new, 1))
    code, _, err = run_cli(["scale", str(path), "--plots", str(tmp_path / "plots")])
    _one_line_error(code, err, path.name, field)
    assert not (tmp_path.parent / "x").exists()


def test_samples_that_do_not_fit_say_how_much_memory(tmp_path):
    path = _job(
        tmp_path, "case1.toml", lambda t: t.replace('name = "case1"', "samples = 100000000")
    )
    line = _one_line_error(*run_cli(["scale", str(path)])[::2], "samples")
    assert "B" in line  # a size: MB, GB or TB


def test_samples_flag_too_large():
    code, _, err = run_cli(["scale", str(EXAMPLES / "case1.toml"), "--samples", "1000000000"])
    _one_line_error(code, err, "samples")


def test_spline_degree_as_float(tmp_path):
    path = tmp_path / "spline.toml"
    path.write_text(
        (EXAMPLES / "case1.toml").read_text(encoding="utf-8").split("[trajectory]")[0]
        + "[trajectory]\ntype = 'spline'\ntimes = [0, 0.5, 1]\n"
        + "waypoints = [[0, 0], [0.5, 0.2], [1, 0.4]]\ndegree = 5.0\n\n"
        + "[limits]\ntorque = [90, 30]\n",
        encoding="utf-8",
    )
    code, _out, err = run_cli(["scale", str(path), "--samples", "21", "--json"])
    if code == 2:
        _one_line_error(code, err, "trajectory.degree")
    else:
        assert code == 0, err


def test_spline_through_identical_waypoints_is_unbounded(tmp_path):
    path = tmp_path / "still.toml"
    path.write_text(
        (EXAMPLES / "case1.toml").read_text(encoding="utf-8").split("[trajectory]")[0]
        + "[trajectory]\ntype = 'spline'\ntimes = [0, 0.5, 1]\n"
        + "waypoints = [[0.3, 0.2], [0.3, 0.2], [0.3, 0.2]]\n\n[limits]\ntorque = [90, 30]\n",
        encoding="utf-8",
    )
    case = _sets(path)
    for model in ("elastic", "rigid"):
        assert case[model]["feasible"] == [[0.0, None]], case[model]["feasible"]
        assert case[model]["lambda_max"] is None


@pytest.mark.parametrize("lam", ["1e300", "-1", "nan", "0", "1e-8"])
def test_verify_refuses_lambdas_it_cannot_check(lam):
    code, _, err = run_cli(["verify", "--case", "I", "--lam", lam])
    _one_line_error(code, err, "lam")


@pytest.mark.parametrize("value", ["0", "-1", "nan"])
def test_optimize_time_limit_must_be_positive(value):
    code, _, err = run_cli(["optimize", "--case", "I", "--time-limit", value])
    _one_line_error(code, err, "time")


def test_optimize_case_three_answers_in_words():
    code, _out, err = run_cli(["optimize", "--case", "III", "--model", "rigid", "--levels", "1"])
    assert code in (0, 1, 2), err
    assert "Traceback" not in err
    if code == 2:
        _one_line_error(code, err)


def test_optimize_unbounded_set_answers_in_words(tmp_path):
    path = _job(
        tmp_path,
        "case1.toml",
        lambda t: t.replace("qf = [30, 60]", "qf = [-90, 0]").replace(
            'models = ["elastic", "rigid"]', 'models = ["rigid"]'
        ),
    )
    code, _out, err = run_cli(["optimize", str(path), "--levels", "1", "--quiet"])
    assert code in (0, 1, 2), err
    assert "Traceback" not in err and "ZeroDivision" not in err


def _cli(*args: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "dynscale.cli", *args],
        capture_output=True,
        text=True,
        timeout=300,
        **kw,
    )


def test_broken_pipe_is_quiet():
    proc = subprocess.Popen(
        [sys.executable, "-m", "dynscale.cli", "paper", "--case", "all", "--samples", "11"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.readline()
    proc.stdout.close()
    err = proc.stderr.read().decode()
    proc.wait(timeout=300)
    assert "Traceback" not in err
    assert proc.returncode in (0, 3), err


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full")
def test_full_output_is_an_output_error():
    with open("/dev/full", "w") as full:
        proc = subprocess.run(
            [sys.executable, "-m", "dynscale.cli", "paper", "--case", "I", "--samples", "11"],
            stdout=full,
            stderr=subprocess.PIPE,
            text=True,
            timeout=300,
        )
    assert proc.returncode == 3, proc.stderr
    assert "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_unwritable_plots_folder_is_an_output_error(tmp_path):
    blocker = tmp_path / "file.txt"
    blocker.write_text("not a folder")
    code, _, err = run_cli(
        ["scale", str(EXAMPLES / "case1.toml"), "--samples", "11", "--plots", str(blocker / "p")]
    )
    assert code == 3, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_report_naming_a_folder(tmp_path):
    code, _, err = run_cli(
        ["scale", str(EXAMPLES / "case1.toml"), "--samples", "11", "--report", str(tmp_path)]
    )
    assert code in (2, 3), err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_zero_dof_robot_is_refused(tmp_path):
    urdf = tmp_path / "rigid_body.urdf"
    urdf.write_text(
        '<robot name="block"><link name="base"><inertial><mass value="1"/>'
        '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link></robot>'
    )
    job = tmp_path / "job.toml"
    job.write_text(
        'name = "block"\n[robot]\nurdf = "rigid_body.urdf"\n[elasticity]\nstiffness = 100\n'
        "rotor_inertia = 0.05\n[trajectory]\ntype = 'rest_to_rest'\nq0 = []\nqf = []\n"
        "duration = 1.0\n[limits]\ntorque = 1\n"
    )
    code, _, err = run_cli(["scale", str(job), "--plots", str(tmp_path / "plots")])
    _one_line_error(code, err, "job.toml")


def test_version():
    code, out, _ = run_cli(["--version"])
    assert code == 0 and out.strip().startswith("dynscale ")


# -- issue 17: absurd sizes, one rule for [U], what a message says ---------------------------


def _case1_run(samples: int) -> float:
    """T/λ_max of case I (the elastic model) at equally spaced samples, s."""
    import dynscale

    case = dynscale.paper_case("I")
    result = dynscale.scale(case.robot, case.trajectory, case.limits, samples=samples)
    return case.trajectory.duration / result.lambda_max


@pytest.mark.parametrize(
    ("extra", "run", "rate"),
    [
        (["--rate", "1e9"], None, 1e9),  # at λ_max
        (["--lam", "1e-6"], 1e6, 1e3),  # a time axis of 7.45 GiB alone
        (["--lam", "1e-300", "--rate", "1"], 1e300, 1.0),
    ],
)
def test_an_export_that_cannot_fit_says_how_much_memory(tmp_path, extra, run, rate):
    """Refused before anything is allocated (today: MemoryError, exit 4), nothing written."""
    target = tmp_path / "motion.csv"
    argv = ["scale", str(EXAMPLES / "case1.toml"), "--samples", "11", "--export", str(target)]
    line = _one_line_error(*run_cli([*argv, *extra])[::2], "--lam, --rate", "GiB of memory")
    run = run or _case1_run(11)
    count = f"{run * rate + 2:.3g} samples (T/λ = {run:.3g} s at {rate:.3g} Hz)"
    assert f"got {count}, which would need about" in line
    assert not target.exists() and list(tmp_path.iterdir()) == []


def test_torque_as_one_value_in_an_array_is_refused_in_a_job_file(tmp_path):
    """One rule with the Python API: one number for all joints is the number itself."""
    text = (EXAMPLES / "case1.toml").read_text(encoding="utf-8")
    assert "torque = [90, 30]" in text
    paths = {}
    for name, value in (("one", "[90]"), ("number", "90"), ("both", "[90, 90]")):
        paths[name] = tmp_path / f"{name}.toml"
        paths[name].write_text(text.replace("torque = [90, 30]", f"torque = {value}"))
    line = _one_line_error(*run_cli(["scale", str(paths["one"]), "--samples", "11"])[::2])
    assert line.endswith(
        "one.toml: limits.torque: expected 1 or 2 positive values (one per joint), got 1 value "
        "in an array; give the number 90 itself for all joints"
    )
    assert _sets(paths["number"], "--samples", "11") == _sets(paths["both"], "--samples", "11")


def test_payload_centre_of_mass_is_x_y_z_not_per_joint(tmp_path):
    path = _job(tmp_path, "case1.toml", lambda t: t + "\n[payload]\nmass = 1.0\ncom = [0.1, 0.0]\n")
    line = _one_line_error(*run_cli(["scale", str(path), "--samples", "11"])[::2], path.name)
    assert line.endswith("payload.com: expected 3 values (x, y, z in m), got 2 values")


def test_yaml_bomb_and_malformed_ros_yaml_are_exit_2(tmp_path):
    """Through the command line: one line naming the job file, the field and the YAML file."""
    bomb = "a: &a [0, 0, 0, 0, 0, 0, 0, 0, 0]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]\n"
    (tmp_path / "bomb.yaml").write_text(bomb)
    (tmp_path / "names.yaml").write_text("joint_names: [1, 2]\npoints: []\n")
    for yaml_file in ("bomb.yaml", "names.yaml"):
        path = tmp_path / f"{yaml_file}.toml"
        path.write_text(
            (EXAMPLES / "case1.toml").read_text(encoding="utf-8").split("[trajectory]")[0]
            + f"[trajectory]\ntype = 'samples'\nfile = '{yaml_file}'\n\n[limits]\ntorque = 90\n",
            encoding="utf-8",
        )
        _one_line_error(
            *run_cli(["scale", str(path)])[::2], path.name, "trajectory.file", yaml_file
        )
