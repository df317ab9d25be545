"""Fuzzing the command line with job files, URDFs, sample files and sweep files, valid and
mutated.

Every run must end in one of two ways: exit 0 with a result (JSON with finite numbers), or exit 2
with one line on stderr that names the file and the field. Never a traceback (exit 4 is an
internal error), never a file left half-written.
"""

from __future__ import annotations

import json
import math
import shutil
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from clirun import run_cli

# Base jobs: small, fast (the 2R arm, few samples), each exercising one trajectory type.
BASE_ELASTICITY = {"stiffness": [100.0, 100.0], "rotor_inertia": 0.05}
BASES: dict[str, dict] = {
    "rest_to_rest": {
        "name": "fuzz",
        "robot": {"model": "planar_2r", "gravity": False},
        "elasticity": BASE_ELASTICITY,
        "trajectory": {
            "type": "rest_to_rest",
            "units": "deg",
            "q0": [-90, 0],
            "qf": [30, 60],
            "duration": 1.0,
        },
        "limits": {"torque": [90, 30]},
    },
    "spline": {
        "name": "fuzz",
        "robot": {"model": "planar_2r", "gravity": True},
        "elasticity": {**BASE_ELASTICITY, "link_friction": 0.1, "motor_friction": 0.1},
        "trajectory": {
            "type": "spline",
            "units": "rad",
            "times": [0.0, 0.7, 1.5, 2.0],
            "waypoints": [[0.0, 0.0], [0.5, -0.3], [1.0, 0.4], [1.2, 0.5]],
        },
        "limits": {"torque": [120, 60], "motor_velocity": 20.0},
    },
    "constant_velocity": {
        "name": "fuzz",
        "robot": {"model": "planar_2r", "gravity": False},
        "elasticity": BASE_ELASTICITY,
        "trajectory": {
            "type": "constant_velocity",
            "q0": [0.0, 0.0],
            "qf": [1.0, 2.0],
            "duration": 1.0,
        },
        "limits": {"torque": [90, 30]},
    },
    "samples": {
        "name": "fuzz",
        "robot": {"urdf": "arm.urdf", "gravity": True},
        "elasticity": BASE_ELASTICITY,
        "trajectory": {"type": "samples", "file": "samples.csv"},
        "limits": {"torque": [150, 80]},
    },
}

HEALTH = HealthCheck.function_scoped_fixture

# Values a user can write in a field by mistake or on purpose.
WEIRD = [
    -1,
    0,
    0.0,
    -0.0,
    1e300,
    -1e300,
    10**400,
    2**63,
    "nan",
    "inf",
    "abc",
    "../../x",
    "",
    "é∂",
    True,
    [],
    [1],
    [1, 2, 3],
    [[1, 2], [3, 4]],
    [1, "a"],
    [1e300, 60],
    [-5, 5],
    {},
    {"x": 1},
    {"s": [0, 1], "values": [[1, 1], [2, 2]]},
    5.0,
    5,
    1e-300,
]


def _urdf_text() -> str:
    return (resources.files("dynscale") / "data" / "planar_2r.urdf").read_text()


def _write_support_files(folder: Path) -> None:
    (folder / "arm.urdf").write_text(_urdf_text())
    t = np.linspace(0.0, 1.0, 401)
    s = 126 * t**5 - 420 * t**6 + 540 * t**7 - 315 * t**8 + 70 * t**9
    q = np.stack([-1.5 + 2.0 * s, 1.0 * s], axis=1)
    lines = ["t,joint1,joint2"] + [
        f"{a:.17g},{b:.17g},{c:.17g}" for a, b, c in zip(t, *q.T, strict=True)
    ]
    (folder / "samples.csv").write_text("\n".join(lines) + "\n")


def _leaves(table: dict, prefix: str = "") -> list[str]:
    out = []
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.extend(_leaves(value, name + "."))
        else:
            out.append(name)
    return out


def _set(table: dict, dotted: str, value: object) -> None:
    *head, last = dotted.split(".")
    for key in head:
        table = table[key]
    if value is _DELETE:
        del table[last]
    else:
        table[last] = value


_DELETE = object()


def _finite_numbers(obj: object) -> bool:
    if isinstance(obj, float):
        return not math.isnan(obj)
    if isinstance(obj, dict):
        return all(_finite_numbers(v) for v in obj.values())
    if isinstance(obj, list):
        return all(_finite_numbers(v) for v in obj)
    return True


def check_run(folder: Path, job: dict, field: str | None, *, report: bool = False) -> int:
    """Write ``job``, run ``dynscale scale`` on it and check the outcome's contract."""
    path = folder / "job.toml"
    path.write_text(tomli_w.dumps(job))
    report_path = folder / "out" / "report.md"
    argv = ["scale", str(path), "--samples", "11", "--json"]
    if report:
        report_path.parent.mkdir(exist_ok=True)
        report_path.unlink(missing_ok=True)
        argv += ["--report", str(report_path)]
    code, out, err = run_cli(argv)
    assert code in (0, 2), f"exit {code} for {field}:\n{err}"
    if code == 0:
        data = json.loads(out)
        assert _finite_numbers(data), f"NaN in the result for {field}"
        if report:
            assert report_path.stat().st_size > 0
        return 0
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, f"expected one line for {field}, got:\n{err}"
    assert "Traceback" not in err
    assert "job.toml" in lines[0], f"the file is not named: {lines[0]}"
    if field is not None:
        top = field.split(".")[0]
        assert top in lines[0] or field in lines[0], f"{field} is not named: {lines[0]}"
    if report:
        assert not report_path.exists(), "a report was written for a refused job"
    return 2


@pytest.mark.parametrize("base", sorted(BASES))
def test_valid_bases_run(tmp_path, base):
    _write_support_files(tmp_path)
    assert check_run(tmp_path, BASES[base], None, report=True) == 0


def _mutations():
    return st.sampled_from(sorted(BASES)).flatmap(
        lambda base: st.tuples(
            st.just(base),
            st.sampled_from(_leaves(BASES[base])),
            st.sampled_from([*WEIRD, _DELETE]),
        )
    )


def _mutated(folder: Path, case: tuple) -> None:
    base, field, value = case
    _write_support_files(folder)
    job = json.loads(json.dumps(BASES[base]))
    _set(job, field, value)
    check_run(folder, job, field)


# The fast suite replays a fixed set of cases (derandomized: CI cannot flake); the slow suite
# explores new ones.
@settings(
    max_examples=150,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(case=_mutations())
def test_mutated_job_fields(tmp_path, case):
    _mutated(tmp_path, case)


@pytest.mark.slow
@settings(
    max_examples=2000,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(case=_mutations())
def test_mutated_job_fields_many(tmp_path, case):
    _mutated(tmp_path, case)


@settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(
    table=st.sampled_from(["robot", "elasticity", "trajectory", "limits", "payload", "spam"]),
    key=st.sampled_from(["spam", "stifness", "qf0", "torque_limit", "type"]),
    value=st.sampled_from(WEIRD),
)
def test_unknown_or_misplaced_keys(tmp_path, table, key, value):
    _misplaced(tmp_path, table, key, value)


@pytest.mark.slow
@settings(
    max_examples=1000, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    table=st.sampled_from(["robot", "elasticity", "trajectory", "limits", "payload", "spam"]),
    key=st.sampled_from(["spam", "stifness", "qf0", "torque_limit", "type"]),
    value=st.sampled_from(WEIRD),
)
def test_unknown_or_misplaced_keys_many(tmp_path, table, key, value):
    _misplaced(tmp_path, table, key, value)


def _misplaced(tmp_path: Path, table: str, key: str, value: object) -> None:
    _write_support_files(tmp_path)
    job = json.loads(json.dumps(BASES["rest_to_rest"]))
    job.setdefault(table, {})
    if not isinstance(job[table], dict):
        return
    job[table][key] = value
    check_run(tmp_path, job, table)


URDF_MUTATIONS = [
    ('<mass value="1.0"/>', '<mass value="-1.0"/>', "mass"),
    ('<mass value="1.0"/>', '<mass value="nan"/>', "mass"),
    ('ixx="', 'ixx="-', "inertia"),
    ('<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>', "axis"),
]


@pytest.mark.parametrize(("old", "new", "what"), URDF_MUTATIONS)
def test_mutated_urdf(tmp_path, old, new, what):
    _write_support_files(tmp_path)
    text = _urdf_text()
    if old not in text:
        pytest.skip(f"the bundled URDF has no {old!r}")
    (tmp_path / "arm.urdf").write_text(text.replace(old, new, 1))
    code = check_run(tmp_path, BASES["samples"], "robot")
    assert code == 2


@settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(
    row=st.integers(min_value=1, max_value=400),
    cell=st.sampled_from(["", "x", "nan", "inf", "1e400", "1,2"]),
    column=st.integers(min_value=0, max_value=2),
)
def test_mutated_sample_file(tmp_path, row, cell, column):
    _mutated_samples(tmp_path, row, cell, column)


@pytest.mark.slow
@settings(
    max_examples=600, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    row=st.integers(min_value=1, max_value=400),
    cell=st.sampled_from(["", "x", "nan", "inf", "1e400", "1,2"]),
    column=st.integers(min_value=0, max_value=2),
)
def test_mutated_sample_file_many(tmp_path, row, cell, column):
    _mutated_samples(tmp_path, row, cell, column)


def _mutated_samples(tmp_path: Path, row: int, cell: str, column: int) -> None:
    _write_support_files(tmp_path)
    lines = (tmp_path / "samples.csv").read_text().splitlines()
    cells = lines[row].split(",")
    cells[column] = cell
    lines[row] = ",".join(cells)
    (tmp_path / "samples.csv").write_text("\n".join(lines) + "\n")
    check_run(tmp_path, BASES["samples"], "trajectory")


# -- ROS YAML: a JointTrajectory message, valid and mutated (issue 17) -----------------------

ROS_JOB = {
    "name": "fuzz",
    "robot": {"model": "planar_2r", "gravity": True},
    "elasticity": BASE_ELASTICITY,
    "trajectory": {"type": "samples", "file": "traj.yaml"},
    "limits": {"torque": [150, 80]},
}


def _ros_message() -> dict:
    """The samples of :func:`_write_support_files` at 200 Hz as ``ros2 topic echo`` prints."""
    ns = np.arange(201) * 5_000_000
    t = ns * 1e-9
    s = 126 * t**5 - 420 * t**6 + 540 * t**7 - 315 * t**8 + 70 * t**9
    q = np.stack([-1.5 + 2.0 * s, 1.0 * s], axis=1)
    points = [
        {
            "positions": row.tolist(),
            "velocities": [],
            "time_from_start": {"sec": int(n // 10**9), "nanosec": int(n % 10**9)},
        }
        for n, row in zip(ns, q, strict=True)
    ]
    return {"header": {"frame_id": ""}, "joint_names": ["joint1", "joint2"], "points": points}


# Where a mutation lands: (path of keys and indices), the leaf or branch replaced or deleted.
ROS_PLACES = [
    ("joint_names",),
    ("joint_names", 0),
    ("joint_names", 1),
    ("points",),
    ("points", 0),
    ("points", 100),
    ("points", 200),
    ("points", 7, "positions"),
    ("points", 7, "positions", 1),
    ("points", 0, "time_from_start"),
    ("points", 50, "time_from_start", "sec"),
    ("points", 50, "time_from_start", "nanosec"),
    ("header",),
]

ROS_WEIRD = [*WEIRD, None, -(2**70), "joint1", ["joint1", "joint1"], {"sec": 1, "nanosec": -1}]


def _yaml_text(message: dict) -> str:
    yaml = pytest.importorskip("yaml")
    return yaml.safe_dump(message, sort_keys=False)


def _mutated_ros(folder: Path, place: tuple, value: object, cut: int | None) -> None:
    message = _ros_message()
    *head, last = place
    parent: object = message
    for key in head:
        parent = parent[key]  # type: ignore[index]
    if value is _DELETE:
        del parent[last]  # type: ignore[attr-defined]
    else:
        parent[last] = value  # type: ignore[index]
    text = _yaml_text(message)
    if cut is not None:  # a file cut short, as by a full disk or a killed writer
        text = text[: cut % (len(text) + 1)]
    (folder / "traj.yaml").write_text(text)
    check_run(folder, ROS_JOB, "trajectory")


def test_valid_ros_yaml_runs(tmp_path):
    (tmp_path / "traj.yaml").write_text(_yaml_text(_ros_message()))
    assert check_run(tmp_path, ROS_JOB, None) == 0


_ROS_CASES = st.tuples(
    st.sampled_from(ROS_PLACES),
    st.sampled_from([*ROS_WEIRD, _DELETE]),
    st.one_of(st.none(), st.integers(min_value=0, max_value=10**6)),
)


@settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(case=_ROS_CASES)
def test_mutated_ros_yaml(tmp_path, case):
    _mutated_ros(tmp_path, *case)


@pytest.mark.slow
@settings(
    max_examples=600, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(case=_ROS_CASES)
def test_mutated_ros_yaml_many(tmp_path, case):
    _mutated_ros(tmp_path, *case)


@settings(
    max_examples=20,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(
    junk=st.sampled_from(["*a", "&a [*a]", "!!python/object:os.system x", "\t", "{", "\x00", "- "]),
    line=st.integers(min_value=0, max_value=3000),
)
def test_ros_yaml_with_junk_lines(tmp_path, junk, line):
    """Aliases, tags, tabs and stray brackets: exit 0 or one line naming the file, never a
    traceback (and never a Python object built from a tag)."""
    lines = _yaml_text(_ros_message()).splitlines()
    lines.insert(line % (len(lines) + 1), junk)
    (tmp_path / "traj.yaml").write_text("\n".join(lines) + "\n")
    check_run(tmp_path, ROS_JOB, "trajectory")


# -- the Python API: every bad argument is an InputError (ValueError or TypeError) ----------


@pytest.fixture(scope="module")
def api_case():
    import dynscale

    case = dynscale.paper_case("I")
    return case, dynscale.scale(case.robot, case.trajectory, case.limits, samples=11)


API_WEIRD = [*WEIRD, None, np.nan, np.inf, -np.inf, 10**12, np.int64(7), np.True_, "elastic"]


def _call_api(case, result, surface: str, a: object, b: object) -> None:
    """Call one public function with weird arguments: it answers, or raises InputError."""
    import dynscale
    from dynscale.errors import InputError
    from dynscale.io import read_samples
    from dynscale.jobs import load_job

    calls = {
        "scale.samples": lambda: dynscale.scale(
            case.robot, case.trajectory, case.limits, samples=a
        ),
        "scale.limits": lambda: dynscale.scale(case.robot, case.trajectory, a, samples=11),
        "scale.model": lambda: dynscale.scale(
            case.robot, case.trajectory, case.limits, samples=11, model=a
        ),
        "MotorTorque": lambda: dynscale.scale(
            case.robot, case.trajectory, dynscale.MotorTorque(a, b), samples=11
        ),
        "RestToRest": lambda: dynscale.RestToRest(a, [0.0, 0.0], b),
        "motion": lambda: result.motion(a, rate=b),
        "load_job": lambda: load_job(a),  # type: ignore[arg-type]
        "read_samples": lambda: read_samples(a),  # type: ignore[arg-type]
    }
    try:
        calls[surface]()
    except InputError:
        pass  # a ValueError or TypeError naming the argument


API_SURFACES = [
    "scale.samples",
    "scale.limits",
    "scale.model",
    "MotorTorque",
    "RestToRest",
    "motion",
    "load_job",
    "read_samples",
]


@settings(max_examples=150, deadline=None, derandomize=True)
@given(
    surface=st.sampled_from(API_SURFACES),
    a=st.sampled_from(API_WEIRD),
    b=st.sampled_from(API_WEIRD),
)
def test_python_api_refuses_bad_arguments_as_input_errors(api_case, surface, a, b):
    _call_api(*api_case, surface, a, b)


@pytest.mark.slow
@settings(max_examples=2000, deadline=None)
@given(
    surface=st.sampled_from(API_SURFACES),
    a=st.sampled_from(API_WEIRD),
    b=st.sampled_from(API_WEIRD),
)
def test_python_api_refuses_bad_arguments_many(api_case, surface, a, b):
    _call_api(*api_case, surface, a, b)


# -- sweep files -------------------------------------------------------------------------------

#: A small valid sweep of the rest-to-rest base: 2 tasks of the rigid model at 11 samples.
SWEEP: dict = {
    "name": "fuzz_sweep",
    "base": "job.toml",
    "samples": 11,
    "models": ["rigid"],
    "vary": {"trajectory.duration": [0.8, 1.0], "limits.torque": {"factor": [1.0]}},
}
#: Where a sweep file is mutated: its settings, its axes, a new axis (never ``optimize``,
#: whose true is minutes of work, not an input error).
SWEEP_FIELDS = [
    "base",
    "samples",
    "models",
    "combine",
    "random",
    "trajectories",
    "target_time",
    "name",
    "vary",
    "vary.trajectory.duration",
    "vary.limits.torque",
    "vary.limits.torque.factor",
    "vary.elasticity.stiffness",
    "vary.samples",
]
# Values only a sweep file has: ranges, factors, random tables, huge counts.
SWEEP_WEIRD = [
    {"start": 1, "stop": 2, "num": 10**12},
    {"start": 1, "stop": 2, "num": 3, "scale": "log"},
    {"start": 0, "stop": 2, "num": 3, "scale": "log"},
    {"start": "a", "stop": 2, "num": 3},
    {"start": [1, 2], "stop": [3], "num": 2},
    {"factor": "x"},
    {"factor": [0.5, -1]},
    {"factor": {"start": 0.5, "stop": 2, "num": 2}},
    {"n": 0},
    {"n": 3, "seed": -1},
    {"n": 10**10},
    [[]],
    [True, 1],
    "motions/*.csv",
    "/",
]


def check_sweep(folder: Path, sweep: dict, field: str) -> int:
    """Write ``sweep``, run ``dynscale sweep`` in-process; exit 0 or 1 with a table, or 2 with
    one line naming the sweep file."""
    _write_support_files(folder)
    (folder / "job.toml").write_text(tomli_w.dumps(BASES["rest_to_rest"]))
    path = folder / "sweep.toml"
    try:
        path.write_text(tomli_w.dumps(sweep))
    except (TypeError, ValueError):  # not TOML (e.g. a list of mixed types): nothing to run
        return -1
    out = folder / "out"
    shutil.rmtree(out, ignore_errors=True)
    code, _, err = run_cli(["sweep", str(path), "--workers", "0", "--out", str(out), "--quiet"])
    assert code in (0, 1, 2), f"exit {code} for {field}:\n{err}"
    if code in (0, 1):
        table = pd.read_parquet(out)
        assert len(table) >= 1 and set(table["status"]) <= {"ok", "empty", "error"}
        return code
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in err, f"expected one line for {field}:\n{err}"
    assert "sweep.toml" in lines[0], f"the file is not named: {lines[0]}"
    assert not any(out.glob("part-*.parquet")), "results written for a refused sweep"
    return 2


def _sweep_mutations():
    return st.tuples(
        st.sampled_from(SWEEP_FIELDS), st.sampled_from([*WEIRD, *SWEEP_WEIRD, _DELETE])
    )


def _mutated_sweep(folder: Path, case: tuple) -> None:
    field, value = case
    sweep = json.loads(json.dumps(SWEEP))
    head, _, axis = field.partition(".")
    if head == "vary" and axis:  # a dotted axis name is one key of [vary]
        axes = sweep["vary"]
        if axis.endswith(".factor"):
            axes[axis.removesuffix(".factor")] = {} if value is _DELETE else {"factor": value}
        elif value is _DELETE:
            axes.pop(axis, None)
        else:
            axes[axis] = value
    elif value is _DELETE:
        sweep.pop(field, None)
    else:
        sweep[field] = value
    check_sweep(folder, sweep, field)


def test_valid_sweep_runs(tmp_path):
    assert check_sweep(tmp_path, SWEEP, "") == 0


@settings(max_examples=80, deadline=None, derandomize=True, suppress_health_check=[HEALTH])
@given(case=_sweep_mutations())
def test_mutated_sweep_fields(tmp_path, case):
    _mutated_sweep(tmp_path, case)


@pytest.mark.slow
@settings(max_examples=600, deadline=None, suppress_health_check=[HEALTH])
@given(case=_sweep_mutations())
def test_mutated_sweep_fields_many(tmp_path, case):
    _mutated_sweep(tmp_path, case)
