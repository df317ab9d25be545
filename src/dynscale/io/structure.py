"""The structure of a job file, checked before any numerical library loads.

:func:`read_job_file` reads and parses the TOML; :func:`check_structure` checks its tables
and keys, ``robot.model`` and ``trajectory.type`` (what a mistyped file gets wrong). Both
import the standard library and :mod:`dynscale.io.fields` only, so that ``dynscale scale``
reports such an error before numpy, Pinocchio or numba load (about 0.1 s instead of 2 s);
:func:`dynscale.jobs.job_from_dict` runs the same check, then reads the values.

Examples
--------
>>> tables = {"elasticity": {}, "trajectory": {}, "limits": {}}
>>> check_structure({"robot": {"model": "pand"}, **tables})
Traceback (most recent call last):
...
dynscale.io.fields.JobFileError: robot.model: expected one of 'planar_2r', 'panda', 'ur3', \
'ur5', 'ur10', 'xarm7', 'talos_arm', got 'pand' (did you mean 'panda'?)
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..robot_names import BUILTIN_ROBOTS, EXAMPLE_ROBOTS
from .fields import JobFileError, check_keys, choice, fail, get_table, kind_of, optional_table

__all__ = [
    "DATASHEET_KEYS",
    "ELASTIC_KEYS",
    "PAYLOAD_KEYS",
    "ROBOT_KEYS",
    "TOP_KEYS",
    "TRAJECTORY_KEYS",
    "TRAJECTORY_TYPES",
    "UNCERTAINTY_KEYS",
    "check_job_file",
    "check_structure",
    "read_job_file",
]

#: Fields of the top level of a job file.
TOP_KEYS = (
    "name",
    "description",
    "samples",
    "models",
    "rtol",
    "robot",
    "elasticity",
    "trajectory",
    "limits",
    "payload",
    "uncertainty",
)
#: Fields of [robot], [elasticity] and [payload].
ROBOT_KEYS = ("model", "urdf", "locked_joints", "gravity")
ELASTIC_KEYS = (
    "stiffness",
    "rotor_inertia",
    "link_friction",
    "motor_friction",
    "compliance",
    "datasheet",
    "link_coulomb",
    "motor_coulomb",
    "damping",
)
#: Fields of [elasticity.datasheet]: a harmonic drive's stiffness segments.
DATASHEET_KEYS = ("K1", "K2", "K3", "T1", "T2")
PAYLOAD_KEYS = ("mass", "com", "inertia", "frame")
#: Fields of [uncertainty]: the factor ranges and the payload of unknown mass.
UNCERTAINTY_KEYS = (
    "stiffness",
    "rotor_inertia",
    "motor_friction",
    "link_friction",
    "payload_mass",
    "payload_com",
    "payload_inertia",
    "payload_frame",
)
#: Trajectory types of the ``[trajectory]`` table, and the fields of each.
TRAJECTORY_TYPES = ("rest_to_rest", "constant_velocity", "spline", "samples", "path")
TRAJECTORY_KEYS: dict[str, tuple[str, ...]] = {
    "rest_to_rest": ("type", "units", "q0", "qf", "duration"),
    "constant_velocity": ("type", "units", "q0", "qf", "duration"),
    "spline": ("type", "units", "times", "waypoints", "degree", "rest", "ignore_joints"),
    "samples": ("type", "units", "file", "topic", "message", "ignore_joints"),
    "path": (
        "type",
        "units",
        "file",
        "topic",
        "message",
        "duration",
        "tolerance",
        "blend",
        "ignore_joints",
    ),
}


def read_job_file(path: Path) -> dict[str, Any]:
    """The parsed TOML of a job file; errors name the file (``JobFileError`` with ``path``)."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise JobFileError(f"expected a readable job file, got {e.strerror or e}", path=path) from e
    except UnicodeDecodeError as e:
        line = e.object[: e.start].count(b"\n") + 1
        raise JobFileError(
            f"expected a UTF-8 text file, got byte 0x{e.object[e.start]:02x} on line {line}",
            path=path,
        ) from e
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise JobFileError(f"expected valid TOML, got {e}", path=path) from e


def check_structure(data: Mapping[str, Any]) -> None:
    """Refuse unknown tables and fields, a missing table, and a ``robot.model`` or
    ``trajectory.type`` that is not one of the names (each message names the field)."""
    if not isinstance(data, Mapping):
        raise fail("job", "a table", kind_of(data), typ=True)
    check_keys(data, "", TOP_KEYS)
    robot, elastic, trajectory = (get_table(data, k) for k in ("robot", "elasticity", "trajectory"))
    get_table(data, "limits")
    payload = optional_table(data, "payload")
    check_keys(robot, "robot", ROBOT_KEYS)
    check_keys(elastic, "elasticity", ELASTIC_KEYS)
    datasheet = optional_table(elastic, "datasheet", "elasticity.datasheet")
    if datasheet is not None:
        check_keys(datasheet, "elasticity.datasheet", DATASHEET_KEYS)
    if ("model" in robot) == ("urdf" in robot):
        raise JobFileError(
            "robot: expected exactly one of robot.model (a built-in or example-robot-data "
            "arm) and robot.urdf (a URDF file), got " + ("both" if "model" in robot else "neither"),
            field="robot",
        )
    if "model" in robot:
        choice("robot.model", robot["model"], (*BUILTIN_ROBOTS, *EXAMPLE_ROBOTS))
    if payload is not None:
        check_keys(payload, "payload", PAYLOAD_KEYS)
    uncertainty = optional_table(data, "uncertainty")
    if uncertainty is not None:
        check_keys(uncertainty, "uncertainty", UNCERTAINTY_KEYS)
    if "type" in trajectory:
        kind = choice("trajectory.type", trajectory["type"], TRAJECTORY_TYPES)
        check_keys(trajectory, "trajectory", TRAJECTORY_KEYS[kind])


def check_job_file(path: str | Path) -> None:
    """The structure of the job file at ``path`` (:func:`check_structure`), the message
    starting with the file name."""
    path = Path(path)
    data = read_job_file(path)
    try:
        check_structure(data)
    except JobFileError as e:
        raise type(e)(e.detail, field=e.field, path=path) from e
