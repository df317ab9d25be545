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
>>> from dynscale.jobfile import Job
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

import csv
import difflib
import tomllib
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from scipy.interpolate import BSpline, make_interp_spline, make_lsq_spline

from ._checks import SIGN_WORDS, out_of_sign
from .certify import scale_certified
from .errors import InputError
from .limits import KINDS, Limit, MotorTorque, PathProfile, TorqueSpeed
from .limits import UNITS as LIMIT_UNITS
from .model import (
    ElasticRobot,
    UnsupportedJointError,
    _lock,
    check_urdf,
    kinematic_tree,
    planar_2r,
    quiet_output,
)
from .polynomials import MODELS
from .scaling import ScalingResult, _as_limits, scale
from .trajectory import (
    ConstantVelocity,
    RestToRest,
    SampledTrajectory,
    SplineTrajectory,
    Trajectory,
)

__all__ = [
    "EXAMPLE_ROBOTS",
    "TRAJECTORY_TYPES",
    "Job",
    "JobFileError",
    "JobFileTypeError",
    "JobResult",
    "SampledTrajectory",
    "fit_samples",
    "job_from_dict",
    "load_job",
    "run_job",
]

#: Arms of ``example-robot-data`` a job file can name, with the joints locked at 0 on load.
EXAMPLE_ROBOTS: dict[str, tuple[str, ...]] = {
    "panda": ("panda_finger_joint1", "panda_finger_joint2"),
    "ur3": (),
    "ur5": (),
    "ur10": (),
    "xarm7": (),
    "talos_arm": ("gripper_left_joint",),
}
BUILTIN_ROBOTS = ("planar_2r",)

#: Trajectory types of the ``[trajectory]`` table.
TRAJECTORY_TYPES = ("rest_to_rest", "constant_velocity", "spline", "samples")

#: Largest estimated relative error of q⁽⁴⁾ accepted from a fit of sampled positions.
FIT_TOLERANCE = 0.1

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
)
_ROBOT_KEYS = ("model", "urdf", "locked_joints", "gravity")
_ELASTIC_KEYS = ("stiffness", "rotor_inertia", "link_friction", "motor_friction")
_TRAJ_KEYS = {
    "rest_to_rest": ("type", "units", "q0", "qf", "duration"),
    "constant_velocity": ("type", "units", "q0", "qf", "duration"),
    "spline": ("type", "units", "times", "waypoints", "degree", "rest"),
    "samples": ("type", "units", "file"),
}


# -- errors --------------------------------------------------------------------------------


class JobFileError(InputError):
    """A job file that cannot be used; the message names the field, ``field: expected X, got Y``.

    Attributes
    ----------
    field : str or None
        Dotted name of the field, e.g. ``"limits.torque"``.
    path : Path or None
        The job file, when read from a file.
    """

    def __init__(self, message: str, *, field: str | None = None, path: Path | None = None):
        self.field = field
        self.path = path
        self.detail = message
        super().__init__(f"{path}: {message}" if path is not None else message)


class JobFileTypeError(JobFileError, TypeError):
    """A field of the wrong type, e.g. a string where numbers are expected."""


def _kind(value: object) -> str:
    """The TOML type of a value, for messages."""
    if isinstance(value, bool):
        return f"a boolean ({str(value).lower()})"
    if isinstance(value, (int, float)):
        return f"a number ({value!r})"
    if isinstance(value, str):
        return f"a string ({value!r})"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return f"an array of {len(value)}"
    return type(value).__name__


def _fail(name: str, expected: str, got: str, *, typ: bool = False) -> JobFileError:
    cls = JobFileTypeError if typ else JobFileError
    return cls(f"{name}: expected {expected}, got {got}", field=name)


def _check_keys(table: Mapping[str, Any], name: str, allowed: Sequence[str]) -> None:
    for key in table:
        if key not in allowed:
            where = f"{name}.{key}" if name else key
            hint = difflib.get_close_matches(key, allowed, n=1)
            extra = f" (did you mean {hint[0]!r}?)" if hint else ""
            raise JobFileError(
                f"{where}: unknown field{extra}; expected one of {', '.join(allowed)}",
                field=where,
            )


def _table(data: Mapping[str, Any], key: str, *, required: bool = True) -> dict | None:
    if key not in data:
        if required:
            raise JobFileError(f"[{key}]: missing required table", field=key)
        return None
    value = data[key]
    if not isinstance(value, dict):
        raise _fail(key, "a table", _kind(value), typ=True)
    return value


def _missing(name: str, what: str) -> JobFileError:
    return JobFileError(f"{name}: missing required field ({what})", field=name)


def _is_number(x: object) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _number(name: str, value: object, *, positive: bool = False) -> float:
    if not _is_number(value):
        raise _fail(name, "a number", _kind(value), typ=True)
    x = float(value)
    if not np.isfinite(x) or (positive and x <= 0):
        raise _fail(name, "a positive number" if positive else "a finite number", repr(value))
    return x


def _show(arr: np.ndarray) -> str:
    return "[" + ", ".join(f"{x:g}" for x in np.ravel(arr)) + "]"


def _numbers(name: str, value: object) -> np.ndarray:
    """A number or an array of numbers (no booleans or strings) as a float array."""
    if isinstance(value, (np.ndarray, tuple)):
        value = np.asarray(value).tolist()
    if _is_number(value):
        return np.array(float(value))
    if isinstance(value, list):
        if all(_is_number(x) for x in value):
            return np.array(value, dtype=float)
        if all(isinstance(x, list) for x in value):
            rows = [_numbers(f"{name}[{i}]", x) for i, x in enumerate(value)]
            if len({r.shape for r in rows}) > 1:
                raise _fail(name, "rows of equal length", str([r.size for r in rows]))
            return np.array(rows)
        bad = next(x for x in value if not _is_number(x))
        raise _fail(name, "an array of numbers", f"an array holding {_kind(bad)}", typ=True)
    raise _fail(name, "a number or an array of numbers", _kind(value), typ=True)


def _per_joint(name: str, value: object, dof: int, sign: str = "positive") -> np.ndarray:
    """One number for all joints or one per joint; sign "positive", "nonnegative" or "any"."""
    arr = _numbers(name, value)
    what = SIGN_WORDS[sign]
    if arr.ndim == 0:
        arr = np.full(dof, float(arr))
    if arr.shape != (dof,):
        got = f"{arr.size} values" if arr.ndim == 1 else f"an array of shape {arr.shape}"
        raise _fail(name, f"1 or {dof} {what} values (one per joint)", got)
    if out_of_sign(arr, sign).any():
        raise _fail(name, f"{dof} {what} values", _show(arr))
    return arr


def _vector(name: str, value: object, dof: int) -> np.ndarray:
    arr = _numbers(name, value)
    if arr.shape != (dof,):
        got = f"{arr.size} values" if arr.ndim <= 1 else f"an array of shape {arr.shape}"
        raise _fail(name, f"{dof} values (one per joint)", got)
    if not np.isfinite(arr).all():
        raise _fail(name, "finite values", _show(arr))
    return arr


def _string(name: str, value: object) -> str:
    if not isinstance(value, str):
        raise _fail(name, "a string", _kind(value), typ=True)
    return value


def _choice(name: str, value: object, options: Sequence[str]) -> str:
    value = _string(name, value)
    if value not in options:
        hint = difflib.get_close_matches(value, options, n=1)
        extra = f" (did you mean {hint[0]!r}?)" if hint else ""
        raise _fail(name, "one of " + ", ".join(map(repr, options)), f"{value!r}{extra}")
    return value


class _prefix:
    """Re-raise ValueError/TypeError of the library as JobFileError with a field prefix."""

    def __init__(self, prefix: str):
        self.prefix = prefix

    def __enter__(self) -> None:
        return None

    def __exit__(self, typ, exc, tb) -> bool:
        if exc is None or isinstance(exc, JobFileError):
            return False
        if isinstance(exc, (ValueError, TypeError)):
            cls = JobFileTypeError if isinstance(exc, TypeError) else JobFileError
            text = f"{self.prefix}{exc}"
            head = text.split(":", 1)[0]  # the field the message names, e.g. limits.torque.lower
            name = head if head and " " not in head else self.prefix.rstrip(": .") or None
            raise cls(text, field=name) from exc
        return False


# -- sampled trajectories ------------------------------------------------------------------


_DEGREE = 5
_MAX_KNOTS = 400


def _fit(t: np.ndarray, q: np.ndarray, stride: int) -> BSpline:
    """Interpolating quintic spline (stride 1) or least-squares one with a knot every stride."""
    if stride == 1:
        return make_interp_spline(t, q, k=_DEGREE)
    inner = t[stride:-1:stride]
    if inner.size and t[-1] - inner[-1] < 0.5 * (t[stride] - t[0]):
        inner = inner[:-1]
    knots = np.r_[[t[0]] * (_DEGREE + 1), inner, [t[-1]] * (_DEGREE + 1)]
    return make_lsq_spline(t, q, knots, k=_DEGREE)


def fit_samples(
    times: object, positions: object, *, tolerance: float = FIT_TOLERANCE, name: str = "samples"
) -> SampledTrajectory:
    """Fit a C⁴ quintic spline to sampled positions, refusing samples that cannot give q⁽⁴⁾.

    Up to 400 samples are interpolated; more are fitted by least squares with a knot every
    few samples. The fit is compared with one at half the resolution (every other sample, or
    every other knot): where the fourth derivatives differ by more than ``tolerance`` of their
    largest magnitude, the samples are too coarse, too noisy or not smooth enough (e.g. a
    trapezoidal velocity profile, whose q⁽³⁾ jumps) and are refused.

    Parameters
    ----------
    times : array_like, shape (m,)
        Strictly increasing sample times, s.
    positions : array_like, shape (m, dof)
        Joint positions at the times, rad (m for prismatic joints).
    tolerance : float
        Largest accepted estimated relative error of q⁽⁴⁾.
    name : str
        Name used in error messages.

    Returns
    -------
    SampledTrajectory

    Raises
    ------
    JobFileError
        For fewer than 12 samples, times that do not increase, non-finite values, or samples
        that do not resolve the fourth derivative.

    Examples
    --------
    >>> import numpy as np
    >>> from dynscale import RestToRest
    >>> t = np.linspace(0.0, 2.0, 201)
    >>> q = RestToRest([0.0, -0.5], [1.2, 0.7], 2.0).derivatives(t)[0]
    >>> traj = fit_samples(t, q)
    >>> traj.dof, traj.duration, bool(traj.fit_error[4] < 0.1)
    (2, 2.0, True)
    """
    t = np.asarray(times, dtype=float)
    q = np.asarray(positions, dtype=float)
    if q.ndim == 1:
        q = q[:, None]
    if t.ndim != 1 or q.ndim != 2 or q.shape[0] != t.size:
        raise _fail(
            name,
            "a time column and one column per joint",
            f"times of shape {t.shape} and positions of shape {q.shape}",
        )
    need = 2 * (_DEGREE + 1)
    if t.size < need:
        raise _fail(
            name, f"at least {need} samples for a C⁴ (quintic) spline fit", f"{t.size} samples"
        )
    if not (np.isfinite(t).all() and np.isfinite(q).all()):
        row = int(np.argmax(~(np.isfinite(t) & np.isfinite(q).all(axis=1))))
        raise _fail(name, "finite times and positions", f"a non-finite value in sample {row + 1}")
    steps = np.diff(t)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0))
        raise _fail(
            name,
            "strictly increasing times",
            f"t = {t[i]:g} s then {t[i + 1]:g} s at samples {i + 1} and {i + 2}",
        )
    t = t - t[0]
    m = t.size
    stride = max(1, int(np.ceil(m / _MAX_KNOTS)))
    if stride == 1:
        fine = _fit(t, q, 1)
        idx = np.arange(0, m, 2)
        if idx[-1] != m - 1:
            idx = np.append(idx, m - 1)
        coarse = _fit(t[idx], q[idx], 1)
    else:
        fine, coarse = _fit(t, q, stride), _fit(t, q, 2 * stride)
    x = np.linspace(0.0, t[-1], max(2001, 4 * min(m, 5000)))
    err = np.empty(5)
    worst = (0, 0.0)
    for d in range(5):
        a, b = fine(x, nu=d), coarse(x, nu=d)
        scale_d = float(np.max(np.abs(a)))
        diff = np.abs(a - b)
        err[d] = float(diff.max()) / scale_d if scale_d > 0 else 0.0
        if d == 4:
            j = int(np.argmax(diff.max(axis=0)))
            worst = (j, float(x[int(np.argmax(diff[:, j]))]))
    if err[4] > tolerance:
        joint, at = worst
        raise JobFileError(
            f"{name}: expected samples that resolve the 4th derivative, got a fit whose q⁽⁴⁾ "
            f"changes by {100 * err[4]:.3g} % of its peak (joint {joint + 1} near "
            f"t = {at:.4g} s) between all {m} samples and half of them (at most "
            f"{100 * tolerance:g} % accepted): the samples are too coarse, noisy or not "
            "smooth (C⁴); give finer samples of a smooth motion, or waypoints for a spline",
            field=name,
        )
    return SampledTrajectory(t, q, fine, err)


def _read_samples(path: Path, name: str) -> tuple[np.ndarray, np.ndarray]:
    """(times, positions) from a CSV, .npy or .npz file."""
    if not path.is_file():
        raise _fail(name, "a readable file of samples", f"{str(path)!r}, which does not exist")
    suffix = path.suffix.lower()
    try:
        if suffix == ".npy":
            arr = np.load(path, allow_pickle=False)
            if arr.ndim != 2 or arr.shape[1] < 2:
                raise _fail(
                    name,
                    "an array of shape (samples, 1 + joints): time, then joints",
                    f"shape {arr.shape}",
                )
            return arr[:, 0].astype(float), arr[:, 1:].astype(float)
        if suffix == ".npz":
            with np.load(path, allow_pickle=False) as data:
                keys = set(data.files)
                tkey = next((k for k in ("t", "time", "times") if k in keys), None)
                if tkey is None or "q" not in keys:
                    raise _fail(
                        name,
                        "arrays 't' (times) and 'q' (positions) in the .npz",
                        f"arrays {sorted(keys)}",
                    )
                return data[tkey].astype(float), data["q"].astype(float)
        if suffix in (".csv", ".txt"):
            return _read_csv(path, name)
    except JobFileError:
        raise
    except (OSError, ValueError, TypeError) as e:
        raise _fail(name, "a readable file of samples", f"{str(path)!r} ({e})") from e
    raise _fail(name, "a .csv, .npy or .npz file", f"{str(path)!r}")


def _read_csv(path: Path, name: str) -> tuple[np.ndarray, np.ndarray]:
    rows: list[list[float]] = []
    width = None
    with path.open(newline="", encoding="utf-8") as f:
        for lineno, row in enumerate(csv.reader(f), start=1):
            cells = [c.strip() for c in row]
            if not cells or not any(cells) or cells[0].startswith("#"):
                continue
            try:
                values = [float(c) for c in cells]
            except ValueError:
                if not rows and width is None:  # the header line
                    width = len(cells)
                    continue
                raise _fail(
                    name, "numbers in every column", f"{row!r} on line {lineno} of {path.name}"
                ) from None
            if width is None:
                width = len(values)
            if len(values) != width:
                raise _fail(
                    name,
                    f"{width} columns on every line",
                    f"{len(values)} on line {lineno} of {path.name}",
                )
            rows.append(values)
    if not rows:
        raise _fail(name, "samples in the CSV file", f"no data lines in {path.name}")
    arr = np.array(rows)
    if arr.shape[1] < 2:
        raise _fail(name, "a time column and one column per joint", "1 column")
    return arr[:, 0], arr[:, 1:]


# -- the job -------------------------------------------------------------------------------


def _as_models(models: object) -> tuple[str, ...]:
    if isinstance(models, str):
        models = ("elastic", "rigid") if models == "both" else (models,)
    if not isinstance(models, (list, tuple)) or not models:
        raise _fail(
            "models", "'elastic', 'rigid', 'both' or a list of them", _kind(models), typ=True
        )
    out = tuple(_choice(f"models[{i}]", m, MODELS) for i, m in enumerate(models))
    if len(set(out)) != len(out):
        raise _fail("models", "each model once", repr(list(out)))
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
            raise _fail(
                "trajectory", f"{self.robot.dof} joints like the robot", f"{self.trajectory.dof}"
            )
        with _prefix(""):
            limits = _as_limits(self.limits)
        with _prefix("limits."):
            for lim in limits:
                lim.check(self.robot.dof)
        object.__setattr__(self, "limits", limits)
        object.__setattr__(self, "models", _as_models(self.models))
        if self.samples is not None:
            s = self.samples
            if not isinstance(s, (int, np.integer)) or isinstance(s, bool) or s < 2:
                raise _fail("samples", "an integer >= 2", _kind(s), typ=not _is_number(s))
            object.__setattr__(self, "samples", int(s))
        object.__setattr__(self, "rtol", _number("rtol", self.rtol, positive=True))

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
        return [
            (
                "robot",
                f"{r.name}"
                + (f" ({self.robot_source})" if self.robot_source else "")
                + f", {r.dof} joints",
            ),
            ("gravity", gravity),
            ("trajectory", f"{traj}, T = {self.trajectory.duration:g} s"),
            ("limits", ", ".join(lim.kind for lim in self.limits)),
            ("models", ", ".join(self.models)),
            ("scaling", _mode_text(self.samples, self.rtol)),
        ]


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
        from .report import job_text

        return job_text(self)

    def __repr__(self) -> str:
        sets = ", ".join(f"{m}: {r.feasible}" for m, r in self.results.items())
        return f"<JobResult {self.job.name!r}: {sets}>"

    def _repr_markdown_(self) -> str:
        from .report import job_markdown

        return job_markdown(self)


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
        raise _fail("job", "a table", _kind(data), typ=True)
    base = Path(base) if base is not None else Path.cwd()
    _check_keys(data, "", _TOP_KEYS)
    robot_t = _table(data, "robot")
    elastic_t = _table(data, "elasticity")
    traj_t = _table(data, "trajectory")
    limits_t = _table(data, "limits")
    robot, source = _robot(robot_t, elastic_t, base)
    trajectory, traj_source = _trajectory(traj_t, robot, base)
    limits = _limits(limits_t, robot)
    samples = data.get("samples")  # checked by Job
    models = data.get("models", ["elastic", "rigid"])
    job_name = _string("name", data["name"]) if "name" in data else name
    description = _string("description", data.get("description", ""))
    rtol = _number("rtol", data.get("rtol", 1e-6), positive=True)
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
    )


def _robot(table: dict, elastic: dict, base: Path) -> tuple[ElasticRobot, str]:
    _check_keys(table, "robot", _ROBOT_KEYS)
    _check_keys(elastic, "elasticity", _ELASTIC_KEYS)
    if ("model" in table) == ("urdf" in table):
        raise JobFileError(
            "robot: expected exactly one of robot.model (a built-in or example-robot-data "
            "arm) and robot.urdf (a URDF file), got " + ("both" if "model" in table else "neither"),
            field="robot",
        )
    gravity = table.get("gravity", True)
    if not isinstance(gravity, bool):
        gravity = _vector("robot.gravity", gravity, 3) if isinstance(gravity, list) else None
        if gravity is None:
            raise _fail(
                "robot.gravity",
                "true, false or [gx, gy, gz] in m/s²",
                _kind(table["gravity"]),
                typ=True,
            )
    locked: tuple[str, ...] | None = None
    if "locked_joints" in table:
        value = table["locked_joints"]
        if not isinstance(value, list) or not all(isinstance(x, str) for x in value):
            raise _fail("robot.locked_joints", "an array of joint names", _kind(value), typ=True)
        locked = tuple(value)
    if "model" in table:
        name = _choice("robot.model", table["model"], (*BUILTIN_ROBOTS, *EXAMPLE_ROBOTS))
        if name == "planar_2r":
            if locked:
                raise _fail("robot.locked_joints", "none for planar_2r", repr(list(locked)))
            model = None
            source = "built-in De Luca-Farina arm"
        else:
            model, source = _example_robot(name, locked)
    else:
        urdf = base / _string("robot.urdf", table["urdf"])
        if not urdf.is_file():
            raise _fail(
                "robot.urdf", "a readable URDF file", f"{str(urdf)!r}, which does not exist"
            )
        with _prefix("robot."):
            check_urdf(urdf, locked_joints=locked or ())
        try:
            with quiet_output():
                model = pin.buildModelFromUrdf(str(urdf))
        except (RuntimeError, ValueError) as e:
            raise _fail(
                "robot.urdf", "a URDF file Pinocchio can parse", f"{str(urdf)!r}: {e}"
            ) from e
        with _prefix("robot."):
            model = _lock(model, locked or ())
        source = f"URDF {urdf.name}"
        name = model.name or urdf.stem
    armature = np.zeros(0)
    if model is not None:
        model, armature = _split_armature(model)
    field_name = "robot.urdf" if "urdf" in table else "robot.model"
    try:
        n = 2 if model is None else kinematic_tree(model).dof
    except UnsupportedJointError as e:
        raise JobFileError(f"{field_name}: {e}", field=field_name) from e
    k = _elastic(elastic, "stiffness", n, "positive", "K, N·m/rad")
    j = _rotor_inertia(elastic, n, model, armature)
    fq = _per_joint("elasticity.link_friction", elastic.get("link_friction", 0.0), n, "nonnegative")
    ft = _per_joint(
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
    with _prefix("robot: "):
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


def _example_robot(name: str, locked: tuple[str, ...] | None) -> tuple[pin.Model, str]:
    try:
        import example_robot_data as erd
    except ImportError as e:
        raise JobFileError(
            f"robot.model: {name!r} needs the example-robot-data-loaders package "
            "(pip install 'dynscale[robots]'), which is not installed",
            field="robot.model",
        ) from e
    try:
        model = erd.load(name).model
    except Exception as e:  # any loader failure means a robot the user cannot have
        raise _fail("robot.model", "an arm example-robot-data can load", f"{name!r} ({e})") from e
    lock = EXAMPLE_ROBOTS[name] if locked is None else locked
    with _prefix("robot."):
        model = _lock(model, lock)
    source = f"example-robot-data {name!r}"
    if lock:
        source += ", locked: " + ", ".join(lock)
    return model, source


def _split_armature(model: pin.Model) -> tuple[pin.Model, np.ndarray]:
    """The model without armature, and the armature it had.

    Pinocchio's armature is a rotor inertia added rigidly to M(q); in the elastic model the
    rotor sits behind the spring, its inertia is J on the motor side, so it must leave M(q).
    """
    armature = np.array(model.armature, dtype=float)
    if not np.any(armature):
        return model, armature
    model = model.copy()
    model.armature = np.zeros_like(armature)
    return model, armature


def _elastic(table: dict, key: str, n: int, sign: str, what: str) -> np.ndarray:
    name = f"elasticity.{key}"
    if key not in table:
        raise _missing(name, f"{what}: one number for all joints or one per joint")
    return _per_joint(name, table[key], n, sign)


def _rotor_inertia(
    table: dict, n: int, model: pin.Model | None, armature: np.ndarray
) -> np.ndarray:
    name = "elasticity.rotor_inertia"
    value = table.get("rotor_inertia")
    if not (isinstance(value, str) and value == "model"):
        return _elastic(table, "rotor_inertia", n, "positive", "J, kg·m², reflected")
    if model is None:
        raise _fail(name, "numbers for planar_2r (it has no rotor data)", "'model'")
    j = np.asarray(model.rotorInertia) * np.asarray(model.rotorGearRatio) ** 2
    if not np.any(j) and armature.shape == (n,):
        j = armature
    if j.shape != (n,) or np.any(j <= 0) or not np.isfinite(j).all():
        raise _fail(
            name,
            "rotor data in the model (rotorInertia × rotorGearRatio², or armature; > 0)",
            f"{_show(j)}; give J per joint in kg·m² instead of 'model'",
        )
    return j


def _units(table: dict, robot: ElasticRobot, name: str) -> np.ndarray:
    """Per-joint factor to radians: deg → rad for revolute joints (prismatic stay in m)."""
    units = _choice(f"{name}.units", table.get("units", "rad"), ("rad", "deg"))
    factor = np.ones(robot.dof)
    if units == "deg":
        factor[~robot.tree.prismatic] = np.pi / 180.0
    return factor


def _radians(values: np.ndarray, factor: np.ndarray) -> np.ndarray:
    if np.all(factor == 1.0):
        return values
    return np.where(factor == 1.0, values, np.radians(values))


def _trajectory(table: dict, robot: ElasticRobot, base: Path) -> tuple[Trajectory, str]:
    name = "trajectory"
    if "type" not in table:
        raise _missing("trajectory.type", "one of " + ", ".join(map(repr, TRAJECTORY_TYPES)))
    kind = _choice("trajectory.type", table["type"], TRAJECTORY_TYPES)
    _check_keys(table, name, _TRAJ_KEYS[kind])
    factor = _units(table, robot, name)
    n = robot.dof

    def need(key: str, what: str) -> Any:
        if key not in table:
            raise _missing(f"trajectory.{key}", what)
        return table[key]

    if kind in ("rest_to_rest", "constant_velocity"):
        q0 = _radians(_vector("trajectory.q0", need("q0", f"{n} start positions"), n), factor)
        qf = _radians(_vector("trajectory.qf", need("qf", f"{n} end positions"), n), factor)
        duration = _number("trajectory.duration", need("duration", "T in seconds"), positive=True)
        cls = RestToRest if kind == "rest_to_rest" else ConstantVelocity
        text = (
            "rest-to-rest (degree-9 timing law)" if kind == "rest_to_rest" else "constant velocity"
        )
        return cls(q0, qf, duration), text
    if kind == "spline":
        times = _numbers("trajectory.times", need("times", "waypoint times in seconds"))
        if times.ndim != 1 or times.size < 2:
            raise _fail("trajectory.times", "an array of at least 2 times", _kind(table["times"]))
        pts = _numbers("trajectory.waypoints", need("waypoints", f"one row of {n} per time"))
        if pts.ndim != 2 or pts.shape != (times.size, n):
            got = f"shape {pts.shape}" if pts.ndim == 2 else f"{pts.size} values"
            raise _fail(
                "trajectory.waypoints",
                f"{times.size} rows (one per time) of {n} values (one per joint)",
                got,
            )
        degree = table.get("degree", 5)
        if degree not in (5, 7, 9) or isinstance(degree, bool):
            raise _fail("trajectory.degree", "5, 7 or 9 (a C⁴ spline)", _kind(degree))
        rest = table.get("rest", True)
        if not isinstance(rest, bool):
            raise _fail("trajectory.rest", "true or false", _kind(rest), typ=True)
        with _prefix("trajectory."):
            traj = SplineTrajectory(times, pts * factor, degree=degree, rest=rest)
        ends = "rest ends" if rest else "not-a-knot ends"
        return traj, f"degree-{degree} spline through {times.size} waypoints, {ends}"
    file = base / _string("trajectory.file", need("file", "a .csv, .npy or .npz file"))
    times, q = _read_samples(file, "trajectory.file")
    if q.ndim != 2 or q.shape[1] != n:
        raise _fail(
            "trajectory.file",
            f"{n} joint columns after the time column",
            f"{q.shape[1] if q.ndim == 2 else 1} in {file.name}",
        )
    traj = fit_samples(times, _radians(q, factor), name="trajectory.file")
    return traj, (
        f"quintic spline fitted to {times.size} samples of {file.name} (its q⁽⁴⁾ "
        f"changes by {100 * traj.fit_error[4]:.2g} % at half the resolution)"
    )


def _urdf_limit(name: str, robot: ElasticRobot, which: str) -> np.ndarray:
    values = np.array(getattr(robot.model, which), dtype=float)
    bad = ~np.isfinite(values) | (values <= 0) | (values > 1e12)
    if bad.any():
        joints = ", ".join(robot.joint_names[i] for i in np.flatnonzero(bad))
        raise _fail(
            name,
            f"positive {which} of the URDF for every joint",
            f"none for {joints}; give the values instead of 'urdf'",
        )
    return values


def _profile(name: str, value: dict, dof: int, sign: str) -> PathProfile:
    """A bound along the path: {s = [...], values = [[...], ...]}, linear in s."""
    _check_keys(value, name, ("s", "values"))
    for key in ("s", "values"):
        if key not in value:
            raise _missing(f"{name}.{key}", "path parameters from 0 to 1 and the bound at each")
    s = _numbers(f"{name}.s", value["s"])
    values = _numbers(f"{name}.values", value["values"])
    if values.ndim == 2 and values.shape[1] not in (1, dof):
        raise _fail(
            f"{name}.values",
            f"rows of 1 or {dof} values (one per joint)",
            f"rows of {values.shape[1]}",
        )
    if out_of_sign(values, sign).any():
        raise _fail(f"{name}.values", f"{SIGN_WORDS[sign]} values", _show(values))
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
        raise _fail(name, "numbers" + (" or 'urdf'" if which else ""), _kind(value), typ=True)
    return _per_joint(name, value, robot.dof, sign)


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
                raise _fail(name, "a table {stall = ..., slope = ...}", _kind(value), typ=True)
            _check_keys(value, name, ("stall", "slope"))
            for key in ("stall", "slope"):
                if key not in value:
                    raise _missing(f"{name}.{key}", "N·m" if key == "stall" else "N·m·s/rad")
            stall = _bound(f"{name}.stall", value["stall"], robot, "effortLimit", "positive")
            slope = _per_joint(f"{name}.slope", value["slope"], robot.dof, "nonnegative")
            out.append(TorqueSpeed(stall, slope))
        else:
            which = "velocityLimit" if kind in ("velocity", "motor_velocity") else None
            if isinstance(value, str) and value == "urdf" and which is None:
                raise _fail(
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
        _check_keys(value, name, ("lower", "upper"))
        for key in ("lower", "upper"):
            if key not in value:
                raise _missing(
                    f"{name}.{key}", "N·m per joint; give a plain value for symmetric limits"
                )
        lower = _bound(f"{name}.lower", value["lower"], robot, "", "any")
        upper = _bound(f"{name}.upper", value["upper"], robot, "", "any")
        return MotorTorque(upper, lower)  # lower < upper: checked by Job (MotorTorque.rows)
    return MotorTorque(_bound(name, value, robot, "effortLimit", "positive"))
