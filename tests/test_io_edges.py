"""Issue 8's job-file inputs: each gives one line naming the file and field, never a traceback."""

import subprocess
import sys
from pathlib import Path

import pytest

from dynscale.io import JobFileError
from dynscale.jobs import load_job

CASE1 = """\
[robot]
model = "planar_2r"
gravity = false

[elasticity]
stiffness = 100.0
rotor_inertia = 0.05

[trajectory]
type = "rest_to_rest"
units = "deg"
q0 = [-90, 0]
qf = [30, 60]
duration = 1.0

[limits]
torque = [90, 30]
"""
SPLINE = CASE1.replace(
    'type = "rest_to_rest"\nunits = "deg"\nq0 = [-90, 0]\nqf = [30, 60]\nduration = 1.0',
    'type = "spline"\ntimes = [0, 1]\nwaypoints = [[0, 0], [1, 1]]\ndegree = 5.0',
)

#: (file name, contents, the message after "<file>: ")
CORPUS = [
    (
        "latin1.toml",
        b'description = "caf\xe9"\n' + CASE1.encode(),
        "expected a UTF-8 text file, got byte 0xe9 on line 1",
    ),
    (
        "qf.toml",
        CASE1.replace("qf = [30, 60]", "qf = [1e300, 60]"),
        "trajectory.qf: expected joint positions of magnitude at most 1e+06 rad (m), got 1e+300",
    ),
    ("rtol.toml", "rtol = 10\n" + CASE1, "rtol: expected a relative tolerance in (0, 1)"),
    ("degree.toml", SPLINE, "trajectory.degree: expected 5, 7 or 9 (a C⁴ spline), got a number"),
    (
        "digits.toml",
        "samples = " + "9" * 400 + "\n" + CASE1,
        "samples: expected at most about",
    ),
    (
        "digits_q.toml",
        CASE1.replace("qf = [30, 60]", "qf = [" + "9" * 400 + ", 60]"),
        "trajectory.qf: expected numbers below 1.8e308, got an array holding an integer of 400",
    ),
    (
        "stiff.toml",
        CASE1.replace("stiffness = 100.0", "stiffness = " + "1" * 400),
        "elasticity.stiffness: expected a number below 1.8e308, got an integer of 400 digits",
    ),
    ("samples.toml", "samples = 100000000\n" + CASE1, "samples: expected at most about"),
    (
        "name.toml",
        'name = "../../x"\n' + CASE1,
        "name: expected a name for files without path separators (/ or \\), not empty, '.' or "
        "'..', got '../../x'",
    ),
]


def _write(folder: Path, name: str, text: str | bytes) -> Path:
    path = folder / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize("name,text,message", CORPUS, ids=[c[0] for c in CORPUS])
def test_load_job_gives_one_line_naming_file_and_field(tmp_path, name, text, message):
    path = _write(tmp_path, name, text)
    with pytest.raises(JobFileError) as info:
        load_job(path)
    got = str(info.value)
    assert got.startswith(f"{path}: {message}") and "\n" not in got


def test_sample_memory_message_says_how_much(monkeypatch):
    from dynscale import _checks
    from dynscale.jobs import job_from_dict

    monkeypatch.setattr(_checks, "machine_memory", lambda: 16 * 2**30)  # a 16 GiB machine
    data = {
        "robot": {"model": "planar_2r"},
        "elasticity": {"stiffness": 100.0, "rotor_inertia": 0.05},
        "trajectory": {"type": "rest_to_rest", "q0": [0, 0], "qf": [1, 1], "duration": 1},
        "limits": {"torque": [90, 30]},
        "samples": 10**8,
    }
    with pytest.raises(JobFileError) as info:
        job_from_dict(data)
    msg = str(info.value)
    # 1e8 samples x 2 joints x 1000 bytes = 186 GiB
    assert msg == (
        "samples: expected at most about 8.59e+06 samples for 2 joints (this machine has 16 GiB "
        "of memory), got 1e+08, which would need about 186 GiB"
    )
    job = job_from_dict({**data, "samples": 11})
    with pytest.raises(JobFileError, match=r"which would need about 1\.86e\+03 GiB"):
        job.run(samples=10**9)


def test_cli_exits_2_with_one_line_and_no_traceback(tmp_path):
    for name, text, message in (CORPUS[0], CORPUS[4], CORPUS[-1]):  # a subprocess each: 3
        path = _write(tmp_path, name, text)
        run = subprocess.run(
            [sys.executable, "-m", "dynscale.cli", "scale", str(path)],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert run.returncode == 2, (name, run.stderr)
        assert "Traceback" not in run.stderr and run.stderr.count("\n") == 1, run.stderr
        assert message in run.stderr and str(path) in run.stderr
