"""Job files: one TOML file that says which robot, trajectory and limits to scale.

A job file names the robot (a URDF, an arm of ``example-robot-data`` or the built-in
``planar_2r``), its joint elasticity, the trajectory (rest-to-rest, constant velocity, a spline
through waypoints, or a file of sampled positions), the limits and the models to compare. The
format is documented field by field in ``examples/README.md``; a minimal file::

    [robot]
    model = "planar_2r"
    gravity = false

    [elasticity]
    stiffness = 100.0        # K, N·m/rad
    rotor_inertia = 0.05     # J, kg·m²

    [trajectory]
    type = "rest_to_rest"
    units = "deg"
    q0 = [-90, 0]
    qf = [30, 60]
    duration = 1.0

    [limits]
    torque = [90, 30]        # |u| ≤ U, N·m

:func:`load_job` reads a file into a :class:`Job`; :func:`job_from_dict` does the same from the
parsed table, and a :class:`Job` can also be built directly from dynscale objects. Every error
names the field, e.g. ``limits.torque: expected 1 or 7 positive values, got [87.0, 87.0]``.

Examples
--------
>>> import numpy as np
>>> import dynscale
>>> from dynscale.io import Job
>>> job = Job(
...     name="case I",
...     robot=dynscale.planar_2r(),
...     trajectory=dynscale.RestToRest(np.radians([-90, 0]), np.radians([30, 60]), 1.0),
...     limits=dynscale.MotorTorque([90.0, 30.0]),
...     samples=51,
... )
>>> result = job.run()
>>> round(result["elastic"].lambda_max, 3), round(result["rigid"].lambda_max, 3)
(2.537, 2.33)
"""

from __future__ import annotations

import difflib
import os
import tomllib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from .._checks import SIGN_WORDS, out_of_sign
from ..certify import scale_certified
from ..intervals import IntervalSet
from ..limits import KINDS, Limit, MotorTorque, PathProfile, TorqueSpeed
from ..limits import UNITS as LIMIT_UNITS
from ..model import ElasticRobot, UnsupportedJointError, kinematic_tree, planar_2r
from ..polynomials import MODELS
from ..robots import (
    BUILTIN_ROBOTS,
    EXAMPLE_ROBOTS,
    example_model,
    last_link,
    split_armature,
    urdf_model,
    with_payload,
)
from ..scaling import ScalingResult, _as_limits, scale
from ..trajectory import (
    PATH_TOLERANCE,
    ConstantVelocity,
    PathRestToRest,
    RestToRest,
    SplineTrajectory,
    Trajectory,
    fit_path,
    fit_samples,
)
from .fields import (
    JobFileError,
    JobFileTypeError,
    check_keys,
    choice,
    fail,
    field_prefix,
    get_table,
    is_number,
    kind_of,
    missing,
    number,
    numbers,
    optional_table,
    per_joint,
    positions,
    show,
    string,
    vector,
)
from .samples import read_samples

__all__ = [
    "TRAJECTORY_TYPES",
    "Job",
    "JobResult",
    "job_from_dict",
    "load_job",
    "run_job",
]

#: Trajectory types of the ``[trajectory]`` table.
TRAJECTORY_TYPES = ("rest_to_rest", "constant_velocity", "spline", "samples", "path")

_TOP_KEYS = (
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
)
_PAYLOAD_KEYS = ("mass", "com", "inertia", "frame")
_ROBOT_KEYS = ("model", "urdf", "locked_joints", "gravity")
_ELASTIC_KEYS = ("stiffness", "rotor_inertia", "link_friction", "motor_friction")
_TRAJ_KEYS = {
    "rest_to_rest": ("type", "units", "q0", "qf", "duration"),
    "constant_velocity": ("type", "units", "q0", "qf", "duration"),
    "spline": ("type", "units", "times", "waypoints", "degree", "rest"),
    "samples": ("type", "units", "file", "topic", "message"),
    "path": ("type", "units", "file", "topic", "message", "duration", "tolerance"),
}


def _as_models(models: object) -> tuple[str, ...]:
    if isinstance(models, str):
        models = ("elastic", "rigid") if models == "both" else (models,)
    if not isinstance(models, (list, tuple)) or not models:
        raise fail(
            "models", "'elastic', 'rigid', 'both' or a list of them", kind_of(models), typ=True
        )
    out = tuple(choice(f"models[{i}]", m, MODELS) for i, m in enumerate(models))
    if len(set(out)) != len(out):
        raise fail("models", "each model once", repr(list(out)))
    return out


@dataclass(frozen=True, eq=False)
class Job:
    """One scaling problem: a robot, a trajectory, limits, and how to solve it.

    Parameters
    ----------
    name : str
        Short name, used for figure files and report titles.
    robot : ElasticRobot
    trajectory : Trajectory
    limits : Limit, sequence of Limit, or array_like (n,)
        As for :func:`dynscale.scale` (an array is |u| ≤ U, N·m).
    samples : int, optional
        Equally spaced samples on [0, T]; None (the default) uses certified scaling.
    models : sequence of {"elastic", "rigid"}, or "both"
        Models to compare, default both.
    rtol : float
        Relative tolerance of certified scaling.
    description : str
    robot_source : str
        Where the robot came from, for reports (e.g. "example-robot-data 'panda'").
    trajectory_source : str
        How the trajectory was given, for reports.
    path : Path, optional
        The job file it was read from.
    positions : PositionBounds, optional
        Joint position limits: a trajectory that leaves them makes every Λ empty.
    """

    name: str
    robot: ElasticRobot
    trajectory: Trajectory
    limits: tuple[Limit, ...]
    samples: int | None = None
    models: tuple[str, ...] = ("elastic", "rigid")
    rtol: float = 1e-6
    description: str = ""
    robot_source: str = ""
    trajectory_source: str = ""
    path: Path | None = None
    positions: PositionBounds | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.robot, ElasticRobot):
            raise JobFileTypeError(
                f"robot: expected an ElasticRobot, got {type(self.robot).__name__}",
                field="robot",
            )
        if not isinstance(self.trajectory, Trajectory):
            raise JobFileTypeError(
                f"trajectory: expected a Trajectory, got {type(self.trajectory).__name__}",
                field="trajectory",
            )
        if self.trajectory.dof != self.robot.dof:
            raise fail(
                "trajectory", f"{self.robot.dof} joints like the robot", f"{self.trajectory.dof}"
            )
        with field_prefix(""):
            limits = _as_limits(self.limits)
        with field_prefix("limits."):
            for lim in limits:
                lim.check(self.robot.dof)
        object.__setattr__(self, "limits", limits)
        object.__setattr__(self, "models", _as_models(self.models))
        if self.samples is not None:
            s = self.samples
            if not isinstance(s, (int, np.integer)) or isinstance(s, bool) or s < 2:
                raise fail("samples", "an integer >= 2", kind_of(s), typ=not is_number(s))
            _check_memory(int(s), self.robot.dof)
            object.__setattr__(self, "samples", int(s))
        rtol = number("rtol", self.rtol, positive=True)
        if not rtol < 1:
            raise fail("rtol", "a relative tolerance in (0, 1), e.g. 1e-6", repr(self.rtol))
        object.__setattr__(self, "rtol", rtol)
        _check_name(self.name)

    def run(self, *, samples: int | None = None) -> JobResult:
        """Solve the job; see :func:`run_job`."""
        return run_job(self, samples=samples)

    def __str__(self) -> str:
        return "\n".join(f"{k}: {v}" for k, v in self.summary())

    def summary(self) -> list[tuple[str, str]]:
        """(label, text) pairs describing the job, for reports."""
        r = self.robot
        gravity = (
            "off"
            if not np.any(r.gravity)
            else ("on, g = (" + ", ".join(f"{x:g}" for x in r.gravity) + ") m/s²")
        )
        traj = self.trajectory_source or type(self.trajectory).__name__
        kinds = [lim.kind for lim in self.limits] + (["position"] if self.positions else [])
        return [
            (
                "robot",
                f"{r.name}"
                + (f" ({self.robot_source})" if self.robot_source else "")
                + f", {r.dof} joints",
            ),
            ("gravity", gravity),
            ("trajectory", f"{traj}, T = {self.trajectory.duration:g} s"),
            ("limits", ", ".join(kinds)),
            ("models", ", ".join(self.models)),
            ("scaling", _mode_text(self.samples, self.rtol)),
        ]


#: Estimated memory of scaling per sample and joint, bytes (measured: Panda, 100k samples).
BYTES_PER_SAMPLE_JOINT = 1000


def _memory() -> int | None:
    """Physical memory of this machine, bytes, when the system says."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):
        return None


def _check_memory(samples: int, dof: int) -> None:
    need = samples * max(dof, 1) * BYTES_PER_SAMPLE_JOINT
    have = _memory()
    if samples > 10**15:
        raise fail("samples", "an integer below 1e15", kind_of(samples))
    if have is not None and need > have:
        most = max(2, have // (max(dof, 1) * BYTES_PER_SAMPLE_JOINT))
        raise fail(
            "samples",
            f"at most about {most:.3g} samples for {dof} joints (this machine has "
            f"{have / 2**30:.3g} GiB of memory)",
            f"{samples:.3g}, which would need about {need / 2**30:.3g} GiB",
        )


def _check_name(name: object) -> None:
    if not isinstance(name, str):
        raise fail("name", "a string", kind_of(name), typ=True)
    if any(sep in name for sep in ("/", "\\", os.sep)) or name in ("", ".", ".."):
        raise fail(
            "name",
            "a name for files without path separators (/ or \\), not empty, '.' or '..'",
            repr(name),
        )


def _mode_text(samples: int | None, rtol: float) -> str:
    if samples is not None:
        return f"{samples} equally spaced samples"
    return f"certified, rtol = {rtol:g}"


@dataclass(frozen=True, eq=False)
class JobResult(Mapping):
    """The results of a job by model: ``result["elastic"]`` is a ScalingResult.

    Attributes
    ----------
    job : Job
    results : dict of str to ScalingResult
    samples : int or None
        Samples used, None for certified scaling.
    certified : bool
        Whether the sets are certified between samples.
    mode : str
        How the sets were computed, in words.
    """

    job: Job
    results: dict[str, ScalingResult]
    samples: int | None
    certified: bool
    mode: str

    def __getitem__(self, model: str) -> ScalingResult:
        return self.results[model]

    def __iter__(self) -> Iterator[str]:
        return iter(self.results)

    def __len__(self) -> int:
        return len(self.results)

    def to_dict(self) -> dict:
        """JSON-ready, in the shape of ``dynscale paper --json`` with one case (the job)."""
        return {
            "samples": self.samples,
            "certified": self.certified,
            "cases": {self.job.name: {m: r.to_dict() for m, r in self.results.items()}},
        }

    def __str__(self) -> str:
        from ..report import job_text

        return job_text(self)

    def __repr__(self) -> str:
        sets = ", ".join(f"{m}: {r.feasible}" for m, r in self.results.items())
        return f"<JobResult {self.job.name!r}: {sets}>"

    def _repr_markdown_(self) -> str:
        from ..report import job_markdown

        return job_markdown(self)


@dataclass(frozen=True, eq=False)
class PositionBounds:
    """Joint position limits lower ≤ q ≤ upper, rad (m); ±inf for an unlimited joint.

    They do not depend on λ (uniform scaling runs the same path): a trajectory that leaves
    them has no feasible scaling. Checked on a dense grid of :attr:`points` times.
    """

    lower: np.ndarray
    upper: np.ndarray
    points: int = 20001

    def __post_init__(self) -> None:
        bad = np.flatnonzero(~(self.lower < self.upper))
        if bad.size:
            j = int(bad[0])
            raise fail(
                "limits.position.lower",
                "values below position.upper",
                f"{self.lower[j]:g} >= {self.upper[j]:g} for joint {j + 1}",
            )

    def first_violation(self, robot: ElasticRobot, trajectory: Trajectory) -> str:
        """ "" when the trajectory stays within the limits, else where it leaves them."""
        t = np.linspace(0.0, trajectory.duration, self.points)
        q = np.asarray(trajectory.derivatives(t)[0], dtype=float)
        over = np.maximum(q - self.upper, self.lower - q)
        if not (over > 0).any():
            return ""
        first = int(np.argmax((over > 0).any(axis=1)))  # the first time outside
        j = int(np.argmax(over[first]))
        i = int(np.argmax(over[:, j]))  # where joint j is farthest out
        above = q[i, j] > self.upper[j]
        side, bound = ("above", self.upper[j]) if above else ("below", self.lower[j])
        return (
            f"joint {j + 1} ({robot.joint_names[j]}) leaves its position limits at "
            f"t = {t[first]:.6g} s and reaches q = {q[i, j]:.6g} at t = {t[i]:.4g} s, {side} "
            f"{bound:.6g} (rad or m); positions do not depend on λ, so no scaling is feasible"
        )


def _outside(result: ScalingResult, why: str) -> ScalingResult:
    """The result with Λ empty because the path leaves the position limits."""
    empty = IntervalSet.empty()
    return replace(
        result,
        feasible=empty,
        per_joint=tuple(empty for _ in result.per_joint),
        ends=(),
        success=False,
        message=why[0].upper() + why[1:] + ".",
    )


def run_job(job: Job, *, samples: int | None = None) -> JobResult:
    """Scale the job's trajectory under each of its models.

    Parameters
    ----------
    job : Job
    samples : int, optional
        Overrides ``job.samples`` (checked as that is). With neither, the sets are certified
        on the whole trajectory (:func:`dynscale.scale_certified`).

    Returns
    -------
    JobResult
    """
    if samples is not None:
        job = replace(job, samples=samples)
    n = job.samples
    results = {}
    for model in job.models:
        if n is None:
            results[model] = scale_certified(
                job.robot, job.trajectory, job.limits, model=model, rtol=job.rtol
            )
        else:
            results[model] = scale(job.robot, job.trajectory, job.limits, samples=n, model=model)
    if job.positions is not None:
        outside = job.positions.first_violation(job.robot, job.trajectory)
        if outside:
            results = {m: _outside(r, outside) for m, r in results.items()}
    certified = n is None and all(r.certified for r in results.values())
    return JobResult(job, results, n, certified, _mode_text(n, job.rtol))


# -- reading -------------------------------------------------------------------------------


def load_job(path: str | Path) -> Job:
    """Read a TOML job file.

    Paths in the file (``robot.urdf``, ``trajectory.file``) are relative to the file's folder.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Job

    Raises
    ------
    JobFileError
        (a ValueError) for an unreadable file or any invalid field; the message starts with
        the file name and names the field. JobFileTypeError (also a TypeError) for a field of
        the wrong type.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> text = '''
    ... [robot]
    ... model = "planar_2r"
    ... gravity = false
    ... [elasticity]
    ... stiffness = 100.0
    ... rotor_inertia = 0.05
    ... [trajectory]
    ... type = "rest_to_rest"
    ... units = "deg"
    ... q0 = [-90, 0]
    ... qf = [30, 60]
    ... duration = 1.0
    ... [limits]
    ... torque = [90, 30]
    ... '''
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = Path(folder, "case1.toml")
    ...     _ = path.write_text(text)
    ...     job = load_job(path)
    >>> job.name, job.robot.name, job.limits[0].kind, job.models, job.samples
    ('case1', 'planar_2r', 'torque', ('elastic', 'rigid'), None)
    """
    path = Path(path)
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
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise JobFileError(f"expected valid TOML, got {e}", path=path) from e
    try:
        job = job_from_dict(data, base=path.parent, name=path.stem)
    except JobFileError as e:
        raise type(e)(e.detail, field=e.field, path=path) from e
    object.__setattr__(job, "path", path)
    return job


def job_from_dict(
    data: Mapping[str, Any], *, base: str | Path | None = None, name: str = "job"
) -> Job:
    """Build a :class:`Job` from a parsed job file (the dict ``tomllib`` returns).

    Parameters
    ----------
    data : mapping
        Tables ``robot``, ``elasticity``, ``trajectory``, ``limits`` and the top-level fields.
    base : str or Path, optional
        Folder that relative paths are read from (default: the working directory).
    name : str
        Name used when ``data`` has none.

    Examples
    --------
    >>> job = job_from_dict({
    ...     "robot": {"model": "planar_2r", "gravity": False},
    ...     "elasticity": {"stiffness": 100.0, "rotor_inertia": 0.05},
    ...     "trajectory": {"type": "rest_to_rest", "units": "deg",
    ...                    "q0": [-90, 0], "qf": [30, 60], "duration": 1.0},
    ...     "limits": {"torque": [90, 30]},
    ...     "samples": 51,
    ... })
    >>> round(job.run()["elastic"].lambda_max, 3)
    2.537
    """
    if not isinstance(data, Mapping):
        raise fail("job", "a table", kind_of(data), typ=True)
    base = Path(base) if base is not None else Path.cwd()
    check_keys(data, "", _TOP_KEYS)
    robot_t = get_table(data, "robot")
    elastic_t = get_table(data, "elasticity")
    traj_t = get_table(data, "trajectory")
    limits_t = get_table(data, "limits")
    robot, source = _robot(robot_t, elastic_t, base)
    payload_t = optional_table(data, "payload")
    if payload_t is not None:
        robot, text = _payload(payload_t, robot)
        source += f", {text}"
    models = _as_models(data.get("models", ["elastic", "rigid"]))
    # sampled data must resolve q⁽⁴⁾ for the elastic model, q̈ for the rigid one (q⁽³⁾ for jerk)
    order = 4 if "elastic" in models else 3 if "jerk" in limits_t else 2
    trajectory, traj_source = _trajectory(traj_t, robot, base, order)
    limits_t = dict(limits_t)
    position = _positions(limits_t.pop("position"), robot) if "position" in limits_t else None
    limits = _limits(limits_t, robot)
    samples = data.get("samples")  # checked by Job
    job_name = string("name", data["name"]) if "name" in data else name
    description = string("description", data.get("description", ""))
    rtol = number("rtol", data.get("rtol", 1e-6), positive=True)
    return Job(
        name=job_name,
        robot=robot,
        trajectory=trajectory,
        limits=limits,
        samples=samples,
        models=models,
        rtol=rtol,
        description=description,
        robot_source=source,
        trajectory_source=traj_source,
        positions=position,
    )


def _robot(table: dict, elastic: dict, base: Path) -> tuple[ElasticRobot, str]:
    check_keys(table, "robot", _ROBOT_KEYS)
    check_keys(elastic, "elasticity", _ELASTIC_KEYS)
    if ("model" in table) == ("urdf" in table):
        raise JobFileError(
            "robot: expected exactly one of robot.model (a built-in or example-robot-data "
            "arm) and robot.urdf (a URDF file), got " + ("both" if "model" in table else "neither"),
            field="robot",
        )
    gravity = table.get("gravity", True)
    if not isinstance(gravity, bool):
        gravity = vector("robot.gravity", gravity, 3) if isinstance(gravity, list) else None
        if gravity is None:
            raise fail(
                "robot.gravity",
                "true, false or [gx, gy, gz] in m/s²",
                kind_of(table["gravity"]),
                typ=True,
            )
    locked: tuple[str, ...] | None = None
    if "locked_joints" in table:
        value = table["locked_joints"]
        if not isinstance(value, list) or not all(isinstance(x, str) for x in value):
            raise fail("robot.locked_joints", "an array of joint names", kind_of(value), typ=True)
        locked = tuple(value)
    if "model" in table:
        name = choice("robot.model", table["model"], (*BUILTIN_ROBOTS, *EXAMPLE_ROBOTS))
        if name == "planar_2r":
            if locked:
                raise fail("robot.locked_joints", "none for planar_2r", repr(list(locked)))
            model = None
            source = "built-in De Luca-Farina arm"
        else:
            with field_prefix("robot."):
                model, source = example_model(name, locked)
    else:
        urdf = base / string("robot.urdf", table["urdf"])
        with field_prefix("robot."):
            model = urdf_model(urdf, locked or ())
        source = f"URDF {urdf.name}"
        name = model.name or urdf.stem
    armature = np.zeros(0)
    if model is not None:
        model, armature = split_armature(model)
    field_name = "robot.urdf" if "urdf" in table else "robot.model"
    try:
        n = 2 if model is None else kinematic_tree(model).dof
    except UnsupportedJointError as e:
        raise JobFileError(f"{field_name}: {e}", field=field_name) from e
    k = _elastic(elastic, "stiffness", n, "positive", "K, N·m/rad")
    j = _rotor_inertia(elastic, n, model, armature)
    fq = per_joint("elasticity.link_friction", elastic.get("link_friction", 0.0), n, "nonnegative")
    ft = per_joint(
        "elasticity.motor_friction", elastic.get("motor_friction", 0.0), n, "nonnegative"
    )
    if model is None:
        robot = planar_2r(
            gravity=True, stiffness=k, rotor_inertia=j, link_friction=fq, motor_friction=ft
        )
        if gravity is False:
            robot = robot.with_gravity(False)
        elif not isinstance(gravity, bool):
            robot = ElasticRobot(robot.model, k, j, fq, ft, gravity, robot.name)
        return robot, source
    with field_prefix("robot: "):
        robot = ElasticRobot.from_model(
            model,
            stiffness=k,
            rotor_inertia=j,
            link_friction=fq,
            motor_friction=ft,
            gravity=gravity,
            name=name,
        )
    return robot, source


def _payload(table: dict, robot: ElasticRobot) -> tuple[ElasticRobot, str]:
    """[payload]: a rigid body fixed to a link (default the last), added to the model."""
    check_keys(table, "payload", _PAYLOAD_KEYS)
    if "mass" not in table:
        raise missing("payload.mass", "kg")
    mass = number("payload.mass", table["mass"], positive=True)
    com = vector("payload.com", table.get("com", [0.0, 0.0, 0.0]), 3)
    inertia = numbers("payload.inertia", table.get("inertia", [0.0, 0.0, 0.0]))
    frame = string("payload.frame", table["frame"]) if "frame" in table else None
    with field_prefix("payload."):
        loaded = with_payload(robot, mass, com=com, inertia=inertia, frame=frame)
    where = frame or last_link(robot.model)
    return loaded, f"payload {mass:g} kg on {where}"


def _elastic(table: dict, key: str, n: int, sign: str, what: str) -> np.ndarray:
    name = f"elasticity.{key}"
    if key not in table:
        raise missing(name, f"{what}: one number for all joints or one per joint")
    return per_joint(name, table[key], n, sign)


def _rotor_inertia(
    table: dict, n: int, model: pin.Model | None, armature: np.ndarray
) -> np.ndarray:
    name = "elasticity.rotor_inertia"
    value = table.get("rotor_inertia")
    if not (isinstance(value, str) and value == "model"):
        return _elastic(table, "rotor_inertia", n, "positive", "J, kg·m², reflected")
    if model is None:
        raise fail(name, "numbers for planar_2r (it has no rotor data)", "'model'")
    j = np.asarray(model.rotorInertia) * np.asarray(model.rotorGearRatio) ** 2
    if not np.any(j) and armature.shape == (n,):
        j = armature
    if j.shape != (n,) or np.any(j <= 0) or not np.isfinite(j).all():
        raise fail(
            name,
            "rotor data in the model (rotorInertia × rotorGearRatio², or armature; > 0)",
            f"{show(j)}; give J per joint in kg·m² instead of 'model'",
        )
    return j


def _units(table: dict, robot: ElasticRobot, name: str) -> np.ndarray:
    """Per-joint factor to radians: deg → rad for revolute joints (prismatic stay in m)."""
    units = choice(f"{name}.units", table.get("units", "rad"), ("rad", "deg"))
    factor = np.ones(robot.dof)
    if units == "deg":
        factor[~robot.tree.prismatic] = np.pi / 180.0
    return factor


def _radians(values: np.ndarray, factor: np.ndarray) -> np.ndarray:
    if np.all(factor == 1.0):
        return values
    return np.where(factor == 1.0, values, np.radians(values))


def _trajectory(
    table: dict, robot: ElasticRobot, base: Path, order: int = 4
) -> tuple[Trajectory, str]:
    """The [trajectory] table; ``order`` is the highest derivative sampled data must resolve."""
    name = "trajectory"
    if "type" not in table:
        raise missing("trajectory.type", "one of " + ", ".join(map(repr, TRAJECTORY_TYPES)))
    kind = choice("trajectory.type", table["type"], TRAJECTORY_TYPES)
    check_keys(table, name, _TRAJ_KEYS[kind])
    factor = _units(table, robot, name)
    n = robot.dof

    def need(key: str, what: str) -> Any:
        if key not in table:
            raise missing(f"trajectory.{key}", what)
        return table[key]

    if kind in ("rest_to_rest", "constant_velocity"):
        q0 = vector("trajectory.q0", need("q0", f"{n} start positions"), n)
        qf = vector("trajectory.qf", need("qf", f"{n} end positions"), n)
        q0 = _radians(positions("trajectory.q0", q0), factor)
        qf = _radians(positions("trajectory.qf", qf), factor)
        duration = number("trajectory.duration", need("duration", "T in seconds"), positive=True)
        cls = RestToRest if kind == "rest_to_rest" else ConstantVelocity
        text = (
            "rest-to-rest (degree-9 timing law)" if kind == "rest_to_rest" else "constant velocity"
        )
        with field_prefix("trajectory."):
            return cls(q0, qf, duration), text
    if kind == "spline":
        return _spline(table, robot, base, factor, need)
    file = base / string("trajectory.file", need("file", "a .csv, .npy, .npz or ROS file"))
    topic = string("trajectory.topic", table["topic"]) if "topic" in table else None
    message = _index("trajectory.message", table.get("message", 0))
    data = read_samples(file, "trajectory.file", topic=topic, message=message)
    times = data.times
    q = positions("trajectory.file", data.in_model_order(robot.joint_names, name="trajectory.file"))
    q = _radians(q, factor)
    if kind == "path":
        return _path(table, times, q, data.source)
    with field_prefix(""):
        traj = fit_samples(times, q, name="trajectory.file", order=order)
    sup = "⁴³²"[4 - order]
    return traj, (
        f"quintic spline fitted to {times.size} samples of {data.source} (its q⁽{sup}⁾ "
        f"changes by {100 * traj.fit_error[order]:.2g} % at half the resolution)"
    )


def _index(name: str, value: object) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or value < 0:
        raise fail(name, "an index >= 0 (0 is the first)", kind_of(value), typ=not is_number(value))
    return value


def _path(table: dict, times: np.ndarray, q: np.ndarray, source: str) -> tuple[Trajectory, str]:
    """type = "path": the samples' geometry, timed anew rest to rest."""
    tol = number("trajectory.tolerance", table.get("tolerance", PATH_TOLERANCE), positive=True)
    with field_prefix(""):
        path = fit_path(q, tolerance=tol, name="trajectory.file")
    own = float(times[-1] - times[0]) if times.size > 1 else 0.0
    if "duration" in table:
        duration = number("trajectory.duration", table["duration"], positive=True)
    elif own > 0 and np.isfinite(own):
        duration = own
    else:
        raise missing("trajectory.duration", "T in seconds (the file has no duration)")
    text = (
        f"path fitted to {q.shape[0]} samples of {source} (largest deviation "
        f"{path.deviation:.2g} rad, tolerance {tol:g}), timed rest to rest (degree-9 law)"
    )
    return PathRestToRest(path, duration), text


def _spline(
    table: dict, robot: ElasticRobot, base: Path, factor: np.ndarray, need: Any
) -> tuple[Trajectory, str]:
    n = robot.dof
    value = need("waypoints", f"one row of {n} per time, or a file of them")
    if isinstance(value, str):
        if "times" in table:
            raise fail(
                "trajectory.times",
                "no times with a waypoints file (its time column gives them)",
                kind_of(table["times"]),
            )
        data = read_samples(base / value, "trajectory.waypoints")
        times = data.times
        pts = data.in_model_order(robot.joint_names, name="trajectory.waypoints")
        where = f" of {data.source}"
    else:
        times = numbers("trajectory.times", need("times", "waypoint times in seconds"))
        if times.ndim != 1 or times.size < 2:
            raise fail("trajectory.times", "an array of at least 2 times", kind_of(table["times"]))
        pts = numbers("trajectory.waypoints", value)
        where = ""
        if pts.ndim != 2 or pts.shape != (times.size, n):
            got = f"shape {pts.shape}" if pts.ndim == 2 else f"{pts.size} values"
            raise fail(
                "trajectory.waypoints",
                f"{times.size} rows (one per time) of {n} values (one per joint)",
                got,
            )
    degree = table.get("degree", 5)
    if isinstance(degree, bool) or not isinstance(degree, int) or degree not in (5, 7, 9):
        raise fail(
            "trajectory.degree",
            "5, 7 or 9 (a C⁴ spline)",
            kind_of(degree) + (" (an integer is expected)" if isinstance(degree, float) else ""),
        )
    rest = table.get("rest", True)
    if not isinstance(rest, bool):
        raise fail("trajectory.rest", "true or false", kind_of(rest), typ=True)
    with field_prefix("trajectory."):
        pts = _radians(positions("trajectory.waypoints", pts), factor)
        traj = SplineTrajectory(times, pts, degree=degree, rest=rest)
    ends = "rest ends" if rest else "not-a-knot ends"
    return traj, f"degree-{degree} spline through {times.size} waypoints{where}, {ends}"


def _urdf_limit(name: str, robot: ElasticRobot, which: str) -> np.ndarray:
    values = np.array(getattr(robot.model, which), dtype=float)
    bad = ~np.isfinite(values) | (values <= 0) | (values > 1e12)
    if bad.any():
        joints = ", ".join(robot.joint_names[i] for i in np.flatnonzero(bad))
        raise fail(
            name,
            f"positive {which} of the URDF for every joint",
            f"none for {joints}; give the values instead of 'urdf'",
        )
    return values


def _profile(name: str, value: dict, dof: int, sign: str) -> PathProfile:
    """A bound along the path: {s = [...], values = [[...], ...]}, linear in s."""
    check_keys(value, name, ("s", "values"))
    for key in ("s", "values"):
        if key not in value:
            raise missing(f"{name}.{key}", "path parameters from 0 to 1 and the bound at each")
    s = numbers(f"{name}.s", value["s"])
    values = numbers(f"{name}.values", value["values"])
    if values.ndim == 2 and values.shape[1] not in (1, dof):
        raise fail(
            f"{name}.values",
            f"rows of 1 or {dof} values (one per joint)",
            f"rows of {values.shape[1]}",
        )
    if out_of_sign(values, sign).any():
        raise fail(f"{name}.values", f"{SIGN_WORDS[sign]} values", show(values))
    try:
        return PathProfile(s, values)
    except ValueError as e:
        raise JobFileError(f"{name}.{e}", field=name) from e


def _bound(
    name: str, value: object, robot: ElasticRobot, which: str, sign: str
) -> np.ndarray | PathProfile:
    if isinstance(value, dict):
        return _profile(name, value, robot.dof, sign)
    if isinstance(value, str):
        if value == "urdf" and which:
            return _urdf_limit(name, robot, which)
        raise fail(name, "numbers" + (" or 'urdf'" if which else ""), kind_of(value), typ=True)
    return per_joint(name, value, robot.dof, sign)


def _positions(value: object, robot: ElasticRobot) -> PositionBounds:
    """limits.position: "urdf", a bound |q| ≤ Q, or {lower = ..., upper = ...}, rad (m)."""
    name = "limits.position"
    n = robot.dof
    if isinstance(value, str):
        if value != "urdf":
            raise fail(name, "numbers, {lower, upper} or 'urdf'", kind_of(value), typ=True)
        lower = np.array(robot.model.lowerPositionLimit, dtype=float)
        upper = np.array(robot.model.upperPositionLimit, dtype=float)
        unlimited = ~(np.isfinite(lower) & np.isfinite(upper)) | (upper - lower > 1e10)
        lower[unlimited], upper[unlimited] = -np.inf, np.inf
        if unlimited.all():
            raise fail(name, "position limits in the URDF", "none; give the values")
        return PositionBounds(lower, upper)
    if isinstance(value, dict):
        check_keys(value, name, ("lower", "upper"))
        for key in ("lower", "upper"):
            if key not in value:
                raise missing(f"{name}.{key}", "rad (m) per joint")
        lower = per_joint(f"{name}.lower", value["lower"], n, "any")
        upper = per_joint(f"{name}.upper", value["upper"], n, "any")
        return PositionBounds(lower, upper)
    bound = per_joint(name, value, n, "positive")
    return PositionBounds(-bound, bound)


def _limits(table: dict, robot: ElasticRobot) -> tuple[Limit, ...]:
    out: list[Limit] = []
    kinds = tuple(KINDS)
    for kind, value in table.items():
        name = f"limits.{kind}"
        if kind not in KINDS:
            hint = difflib.get_close_matches(kind, kinds, n=1)
            extra = f" (did you mean {hint[0]!r}?)" if hint else ""
            raise JobFileError(
                f"{name}: unknown limit kind{extra}; expected one of " + ", ".join(kinds),
                field=name,
            )
        if kind == "torque":
            out.append(_torque(name, value, robot))
        elif kind == "torque_speed":
            if not isinstance(value, dict):
                raise fail(name, "a table {stall = ..., slope = ...}", kind_of(value), typ=True)
            check_keys(value, name, ("stall", "slope"))
            for key in ("stall", "slope"):
                if key not in value:
                    raise missing(f"{name}.{key}", "N·m" if key == "stall" else "N·m·s/rad")
            stall = _bound(f"{name}.stall", value["stall"], robot, "effortLimit", "positive")
            slope = per_joint(f"{name}.slope", value["slope"], robot.dof, "nonnegative")
            out.append(TorqueSpeed(stall, slope))
        else:
            which = "velocityLimit" if kind in ("velocity", "motor_velocity") else None
            if isinstance(value, str) and value == "urdf" and which is None:
                raise fail(
                    name,
                    f"numbers in {LIMIT_UNITS[kind]} (the URDF has no {kind} limits)",
                    "'urdf'",
                )
            out.append(KINDS[kind](_bound(name, value, robot, which or "", "positive")))
    if not out:
        raise JobFileError(
            "limits: expected at least one limit kind (" + ", ".join(kinds) + "), got none",
            field="limits",
        )
    return tuple(out)


def _torque(name: str, value: object, robot: ElasticRobot) -> MotorTorque:
    if isinstance(value, dict) and not {"s", "values"} & value.keys():  # {lower, upper}
        check_keys(value, name, ("lower", "upper"))
        for key in ("lower", "upper"):
            if key not in value:
                raise missing(
                    f"{name}.{key}", "N·m per joint; give a plain value for symmetric limits"
                )
        lower = _bound(f"{name}.lower", value["lower"], robot, "", "any")
        upper = _bound(f"{name}.upper", value["upper"], robot, "", "any")
        return MotorTorque(upper, lower)  # lower < upper: checked by Job (MotorTorque.rows)
    return MotorTorque(_bound(name, value, robot, "effortLimit", "positive"))
