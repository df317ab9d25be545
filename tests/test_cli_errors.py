"""Exit statuses of the command line, run as a subprocess: output errors (3), bad input (2),
internal errors (4), never a traceback."""

import contextlib
import importlib
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import uuid
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
CASE1 = str(EXAMPLES / "case1.toml")


def _env(**extra: str) -> dict:
    env = dict(os.environ)
    env.pop("DYNSCALE_DEBUG", None)
    env["MPLBACKEND"] = "Agg"
    env.update(extra)
    return env


def _run(*argv: str, stdout=subprocess.PIPE, env=None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "dynscale.cli", *argv],
        stdout=stdout,
        stderr=subprocess.PIPE,
        text=True,
        env=env or _env(),
        timeout=300,
    )


def _one_line_error(proc: subprocess.CompletedProcess, status: int) -> str:
    assert proc.returncode == status, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("dynscale: error: "), proc.stderr
    return lines[0]


@pytest.fixture
def blocker(tmp_path) -> Path:
    """A regular file: any path under it cannot be made, even by root."""
    path = tmp_path / "file.txt"
    path.write_text("not a folder\n")
    return path


# -- standard output ------------------------------------------------------------------------


def test_broken_pipe_is_exit_3():
    read, write = os.pipe()
    os.close(read)  # the reader is gone before the first line is written
    try:
        proc = _run("paper", "--case", "I", stdout=write)
    finally:
        os.close(write)
    line = _one_line_error(proc, 3)
    assert "standard output" in line and "broken pipe" in line


def test_broken_pipe_through_head():
    cmd = f"{sys.executable} -m dynscale.cli paper | head -c 10 >/dev/null"
    proc = subprocess.run(
        ["bash", "-o", "pipefail", "-c", cmd], capture_output=True, text=True, env=_env()
    )
    assert "Traceback" not in proc.stderr
    assert proc.returncode in (0, 3)  # 0 when everything fitted into the pipe before it closed


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
@pytest.mark.parametrize(
    "argv", [("paper", "--case", "I"), ("--help",), ("--version",), ("scale", "--help")]
)
def test_full_stdout_is_exit_3(argv):
    with open("/dev/full", "w") as full:
        proc = _run(*argv, stdout=full)
    line = _one_line_error(proc, 3)
    assert line == "dynscale: error: standard output: cannot write: No space left on device"


def test_version():
    from dynscale import __version__

    proc = _run("--version")
    assert proc.returncode == 0 and proc.stdout == f"dynscale {__version__}\n"


# -- files ----------------------------------------------------------------------------------


@pytest.mark.parametrize("option", ["--plots", "--report"])
def test_unwritable_folder_is_exit_3(blocker, option):
    target = blocker / "sub" / ("r.md" if option == "--report" else "figs")
    proc = _run("scale", CASE1, "--samples", "11", option, str(target))
    line = _one_line_error(proc, 3)
    assert str(blocker / "sub") in line and "Not a directory" in line
    assert proc.stdout == ""  # nothing printed before the failure
    assert blocker.read_text() == "not a folder\n"


def test_write_error_under_proc_is_exit_3():
    proc = _run("scale", CASE1, "--samples", "11", "--plots", "/proc/dynscale-test")
    _one_line_error(proc, 3)


def test_report_naming_a_folder_is_exit_3(tmp_path):
    proc = _run("scale", CASE1, "--samples", "11", "--report", str(tmp_path))
    line = _one_line_error(proc, 3)
    assert "is a folder" in line and str(tmp_path) in line
    assert list(tmp_path.iterdir()) == []


def test_report_under_a_file_is_refused_before_the_figures_are_written(blocker, tmp_path):
    # The figures of --plots were written, and then the report failed
    from clirun import run_cli

    figures = tmp_path / "figs"
    report = blocker / "r.md"
    argv = ["scale", CASE1, "--samples", "11", "--plots", str(figures), "--report", str(report)]
    code, out, err = run_cli(argv)
    assert code == 3 and out == ""
    assert err.startswith(f"dynscale: error: {blocker}: ") and "is a file" in err
    assert not figures.exists()


@pytest.mark.parametrize(
    ("argv", "work"),
    [
        (["verify", "--case", "I", "--lam", "1", "--samples", "201"], "verification.verify"),
        (["paper", "--case", "I", "--samples", "51"], "scaling.scale"),
    ],
)
def test_plots_under_a_file_are_refused_before_the_work(blocker, monkeypatch, argv, work):
    # verify simulated and paper scaled both models, then the figures failed (exit 3)
    from clirun import run_cli

    calls = []
    monkeypatch.setattr(f"dynscale.{work}", lambda *a, **k: calls.append(a))
    code, out, err = run_cli([*argv, "--plots", str(blocker / "figs")])
    assert code == 3 and out == "" and calls == []
    assert err.startswith(f"dynscale: error: {blocker}") and "is a file" in err


def test_missing_folders_are_made(tmp_path):
    report = tmp_path / "a" / "b" / "r.md"
    proc = _run("scale", CASE1, "--samples", "11", "--report", str(report))
    assert proc.returncode == 0, proc.stderr
    assert report.read_text().startswith("# dynscale report: case1")
    assert (tmp_path / "a" / "b" / "r_figures" / "case1_sets.png").is_file()
    # no temporary files left behind
    assert not [p for p in tmp_path.rglob(".*") if p.suffix == ".tmp"]


def test_verify_plots_unwritable_is_exit_3_not_ok(blocker):
    proc = _run("verify", "--case", "I", "--lam", "1", "--samples", "201", "--plots", str(blocker))
    line = _one_line_error(proc, 3)
    assert "OK" not in proc.stdout and proc.stdout == ""
    assert str(blocker) in line


def test_optimize_csv_folder_unwritable_is_exit_3(blocker):
    pytest.importorskip("casadi")
    proc = _run(
        "optimize",
        "--case",
        "I",
        "--intervals",
        "4",
        "--levels",
        "1",
        "--model",
        "rigid",
        "--quiet",
        "--csv",
        str(blocker / "csv"),
    )
    _one_line_error(proc, 3)


@pytest.mark.parametrize("quiet", [False, True])
def test_quiet_silences_the_simulation_progress(blocker, monkeypatch, quiet):
    """With the progress delay at 0 the optimizer's simulation prints progress at once,
    unless --quiet: then stderr holds only the one error line (it failed under load)."""
    pytest.importorskip("casadi")
    from clirun import run_cli

    # the module dynscale.simulation (dynscale.simulate is the function)
    monkeypatch.setattr(importlib.import_module("dynscale.simulation"), "_PROGRESS_AFTER", 0.0)
    argv = ["optimize", "--case", "I", "--intervals", "4", "--levels", "1", "--model", "rigid"]
    code, out, err = run_cli([*argv, *(["--quiet"] if quiet else []), "--csv", str(blocker / "c")])
    assert code == 3 and out == ""
    lines = err.splitlines()
    assert lines[-1].startswith("dynscale: error: ") and str(blocker) in lines[-1]
    progress = [line for line in lines if line.startswith("simulate: ")]
    if quiet:
        assert lines == lines[-1:], err
    else:  # the test can fail: without --quiet the progress is there
        assert progress and progress[-1].startswith("simulate: done"), err


def _tmpfs(size: str) -> Path | None:
    """A small tmpfs mount (root only), or None where mounting is not allowed."""
    if not shutil.which("mount") or os.geteuid() != 0:
        return None
    where = Path(tempfile.gettempdir()) / f"dynscale-full-{uuid.uuid4().hex[:8]}"
    where.mkdir()
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(where)], capture_output=True
    )
    if done.returncode != 0:
        where.rmdir()
        return None
    return where


def test_full_disk_is_exit_3_and_leaves_no_partial_file():
    where = _tmpfs("48k")
    if where is None:
        pytest.skip("cannot mount a small tmpfs here")
    try:
        report = where / "r.md"
        proc = _run("scale", CASE1, "--samples", "21", "--report", str(report))
        line = _one_line_error(proc, 3)
        assert "No space left on device" in line
        assert not report.exists()
        files = list(where.rglob("*"))
        assert all(p.is_dir() or p.stat().st_size > 0 for p in files)
        assert not [p for p in files if p.name.endswith(".tmp")]
    finally:
        with contextlib.suppress(OSError):
            subprocess.run(["umount", str(where)], check=False)
            where.rmdir()


def test_job_name_cannot_leave_the_plots_folder(tmp_path):
    text = (EXAMPLES / "case1.toml").read_text().replace('name = "case1"', 'name = "../../x"')
    job = tmp_path / "deep" / "er" / "job.toml"
    job.parent.mkdir(parents=True)
    job.write_text(text)
    plots = tmp_path / "deep" / "er" / "figs"
    proc = _run("scale", str(job), "--samples", "11", "--plots", str(plots))
    assert proc.returncode == 2, proc.stderr
    _one_line_error(proc, 2)
    assert "../../x" in proc.stderr
    assert not list(tmp_path.rglob("*.png"))


# -- input and internal errors -----------------------------------------------------------------


def test_zero_dof_robot_is_refused(tmp_path):
    (tmp_path / "r.urdf").write_text(
        '<robot name="zero"><link name="base"><inertial><mass value="1"/>'
        '<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>'
    )
    (tmp_path / "job.toml").write_text(
        'name = "zero"\n[robot]\nurdf = "r.urdf"\n[elasticity]\nstiffness = 100.0\n'
        'rotor_inertia = 0.05\n[trajectory]\ntype = "rest_to_rest"\nq0 = []\nqf = []\n'
        "duration = 1.0\n[limits]\ntorque = []\n"
    )
    proc = _run("scale", str(tmp_path / "job.toml"), "--plots", str(tmp_path / "p"))
    line = _one_line_error(proc, 2)
    assert "job.toml" in line and ("joint" in line or "dof" in line.lower())
    assert not (tmp_path / "p").exists()


_BOOM = (
    "import sys, dynscale.scaling as s\n"
    "def boom(*a, **k):\n"
    "    raise ValueError('a bug, not bad input')\n"
    "s.scale = boom\n"
    "from dynscale.cli import main\n"
    "sys.exit(main(sys.argv[1:]))\n"
)


def _run_boom(*argv: str, env=None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", _BOOM, *argv],
        capture_output=True,
        text=True,
        env=env or _env(),
        timeout=120,
    )


def test_unexpected_value_error_is_internal_exit_4():
    proc = _run_boom("paper", "--case", "I")
    line = _one_line_error(proc, 4)
    assert "internal error" in line and "ValueError: a bug, not bad input" in line
    assert "report" in line and "--debug" in line


@pytest.mark.parametrize("how", ["flag", "env"])
def test_internal_error_traceback_on_request(how):
    if how == "flag":
        proc = _run_boom("--debug", "paper", "--case", "I")
    else:
        proc = _run_boom("paper", "--case", "I", env=_env(DYNSCALE_DEBUG="1"))
    assert proc.returncode == 4
    assert "Traceback" in proc.stderr and "a bug, not bad input" in proc.stderr


def test_bad_input_is_exit_2_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text((EXAMPLES / "case1.toml").read_text().replace("duration = 1.0", "duration = -1"))
    line = _one_line_error(_run("scale", str(bad)), 2)
    assert "bad.toml" in line and "duration" in line


@pytest.mark.skipif(not hasattr(signal, "SIGTERM") or os.name != "posix", reason="POSIX signals")
def test_sigterm_during_an_export_leaves_no_temporary_file(tmp_path):
    """SIGTERM (a job scheduler's, or `kill`) mid-write: the hidden temporary file of the
    atomic write is removed, as on Ctrl-C, and the exit status is 143 (128 + 15)."""
    target = tmp_path / "motion.csv"
    export = ["--export", str(target), "--rate", "2e6"]  # 8e5 rows, 200 MB: seconds to write
    proc = subprocess.Popen(
        [sys.executable, "-m", "dynscale.cli", "scale", CASE1, "--samples", "11", *export],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=_env(),
    )
    try:
        while not list(tmp_path.glob(".motion.csv.*.tmp")):  # the write has begun
            assert proc.poll() is None, "the export ended before it could be interrupted"
            time.sleep(0.02)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 143, err
    lines = err.strip().splitlines()  # the long export's notice, then the one error
    assert lines[0].startswith("export: ") and lines[1:] == ["dynscale: error: terminated"]
    assert list(tmp_path.iterdir()) == []  # no temporary file, no half-written target
