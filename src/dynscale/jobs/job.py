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
>>> from dynscale.jobs import Job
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

import os
import weakref
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, cast

import numpy as np

from .._checks import finite_or_none
from .._problem import as_limits, check_sample_count, is_trajectory, sample_count
from ..certify import scale_certified
from ..errors import InputError
from ..intervals import IntervalSet
from ..io.drives import drive_json, drive_summary
from ..io.fields import (
    JobFileError,
    JobFileTypeError,
    choice,
    fail,
    field_prefix,
    file_path,
    get_table,
    kind_of,
    number,
    optional_table,
    string,
)
from ..io.structure import check_structure, read_job_file
from ..io.tables import (
    PositionBounds,
    read_limits,
    read_payload,
    read_positions,
    read_robot,
    read_trajectory,
    read_uncertainty,
    robot_locked,
)
from ..limits import Limit
from ..model import ElasticRobot
from ..polynomials import MODELS, Model
from ..result_text import comparison, markdown_table, result_table, verdict
from ..scaling import ScalingResult, scale
from ..trajectory import PathChain, PathRestToRest, PathSpline, Trajectory, fit_path
from ..uncertainty import Uncertainty

__all__ = [
    "BlendSensitivity",
    "Job",
    "JobResult",
    "as_models",
    "job_from_dict",
    "load_job",
    "run_job",
]


def as_models(models: object) -> tuple[str, ...]:
    """The models of a job: a model's name, a list of them, or "both" (every one of
    :data:`~dynscale.polynomials.MODELS`, also the default), each at most once."""
    if isinstance(models, str):
        models = MODELS if models == "both" else (models,)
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
    uncertainty : Uncertainty, optional
        A parameter box: every Λ is then the robust one (see :func:`dynscale.scale`).
    datasheet : tuple of DatasheetFit
        Per joint, the fit of ``[elasticity.datasheet]`` the springs' compliance is (empty
        when the compliance or the stiffness was given): results record it.
    """

    name: str
    robot: ElasticRobot
    trajectory: Trajectory
    limits: tuple[Limit, ...]
    samples: int | None = None
    models: tuple[str, ...] = MODELS
    rtol: float = 1e-6
    description: str = ""
    robot_source: str = ""
    trajectory_source: str = ""
    path: Path | None = None
    positions: PositionBounds | None = None
    uncertainty: Uncertainty | None = None
    datasheet: tuple = ()

    def __post_init__(self) -> None:
        if not isinstance(self.robot, ElasticRobot):
            raise JobFileTypeError(
                f"robot: expected an ElasticRobot, got {type(self.robot).__name__}",
                field="robot",
            )
        if not is_trajectory(self.trajectory):
            raise JobFileTypeError(
                f"trajectory: expected a Trajectory, got {type(self.trajectory).__name__}",
                field="trajectory",
            )
        if self.trajectory.dof != self.robot.dof:
            raise fail(
                "trajectory", f"{self.robot.dof} joints like the robot", f"{self.trajectory.dof}"
            )
        with field_prefix(""):
            limits = as_limits(self.limits)
        with field_prefix("limits."):
            for lim in limits:
                lim.check(self.robot.dof)
        object.__setattr__(self, "limits", limits)
        object.__setattr__(self, "models", as_models(self.models))
        if self.samples is not None:
            with field_prefix(""):
                count = sample_count(self.samples)
                check_sample_count(count, self.robot.dof)
            object.__setattr__(self, "samples", count)
        rtol = number("rtol", self.rtol, positive=True)
        if not rtol < 1:
            raise fail("rtol", "a relative tolerance in (0, 1), e.g. 1e-6", repr(self.rtol))
        object.__setattr__(self, "rtol", rtol)
        _check_name(self.name)
        if self.uncertainty is not None:
            if not isinstance(self.uncertainty, Uncertainty):
                got = kind_of(self.uncertainty)
                raise fail("uncertainty", "a dynscale.Uncertainty", got, typ=True)
            with field_prefix("uncertainty."):
                _check_fit(self.uncertainty, self.robot)

    def leaves_positions(self) -> str:
        """Where the trajectory leaves ``limits.position`` ("" when it stays within, or the
        job has none). Positions do not depend on the timing: then no scaling or timing of
        the path is feasible, whatever the other limits say."""
        if self.positions is None:
            return ""
        return self.positions.first_violation(self.robot, self.trajectory)

    def run(self, *, samples: int | None = None, keep_rows: bool = True) -> JobResult:
        """Solve the job; see :func:`run_job`."""
        return run_job(self, samples=samples, keep_rows=keep_rows)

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
            *([("uncertainty", str(self.uncertainty))] if self.uncertainty is not None else []),
            *drive_summary(r, self.datasheet),
            ("scaling", _mode_text(self.samples, self.rtol)),
        ]


#: Per robot, the uncertainty boxes found to fit it. A job made again from a checked one
#: (``dataclasses.replace`` with other models or samples: a sweep runs each model of a task
#: so) keeps them, and checking one again (a payload box's robot built with its link
#: inertias checked) would cost each copy of the job as much again. Weak: a robot's entry
#: goes with it. (A limit keeps the joint counts it fits itself, see ``Limit.check``.)
_FITTING: weakref.WeakKeyDictionary[ElasticRobot, weakref.WeakSet] = weakref.WeakKeyDictionary()


def _check_fit(box: Uncertainty, robot: ElasticRobot) -> None:
    """Check that ``box`` fits ``robot``, once per pair (both are frozen)."""
    fitting = _FITTING.setdefault(robot, weakref.WeakSet())
    if box not in fitting:
        box.check(robot)
        fitting.add(box)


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


#: Relative change of λ_max between a path's blend and a tenth of it above which to warn.
BLEND_WARNING = 0.01


@dataclass(frozen=True)
class BlendSensitivity:
    """How Λ of a path job moves with the blend that rounds its breaks.

    Attributes
    ----------
    blend : float
        The stated blend, rad.
    at_blend, at_tenth : dict of str to float
        λ_max per model at the blend and at a tenth of it (NaN where not computed).
    note : str
        Why the tenth was not computed ("" when it was).
    """

    blend: float
    at_blend: dict[str, float]
    at_tenth: dict[str, float]
    note: str = ""

    def change(self, model: str) -> float:
        """|λ_max(blend / 10) − λ_max(blend)| / λ_max(blend) for the model."""
        a, b = self.at_blend[model], self.at_tenth[model]
        return abs(b - a) / a if a > 0 else float("inf") if b != a else 0.0

    @property
    def warn(self) -> bool:
        """Whether some model's λ_max changes by more than 1 % (or could not be checked)."""
        return bool(self.note) or any(self.change(m) > BLEND_WARNING for m in self.at_blend)

    def lines(self) -> list[str]:
        """The sensitivity in words, one line per model, with a warning line if needed."""
        out = []
        for m in self.at_blend:
            a, b = self.at_blend[m], self.at_tenth[m]
            tenth = f"{b:.6g}" if np.isfinite(b) else "-"
            out.append(
                f"{m}: λ_max {a:.6g} with the path's breaks blended within {self.blend:g} rad, "
                f"{tenth} within {self.blend / 10:g} rad"
            )
        if self.note:
            out.append(f"warning: the blend's effect was not checked: {self.note}")
        elif self.warn:
            worst = max(self.change(m) for m in self.at_blend)
            out.append(
                f"warning: λ_max changes by {100 * worst:.3g} % with a tenth of the blend: the "
                "answer depends on the blend (trajectory.blend)"
            )
        return out

    def to_dict(self) -> dict:
        """JSON-ready."""
        num = finite_or_none
        return {
            "blend": self.blend,
            "lambda_max": {m: num(v) for m, v in self.at_blend.items()},
            "lambda_max_at_tenth": {m: num(v) for m, v in self.at_tenth.items()},
            "change": {m: num(self.change(m)) for m in self.at_blend} if not self.note else {},
            "warning": self.warn,
            "note": self.note,
        }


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
    blend : BlendSensitivity or None
        For a path whose breaks were blended, how λ_max moves with the blend.
    segments : tuple of dict
        For a path split where it stops or reverses, each segment's ``start`` and ``end``
        (s) and ``lambda_max`` per model; the whole motion's Λ is their intersection.
    success : bool
        Every model's feasible set is non-empty (property).
    message : str
        Each model's message, ``"elastic: ...; rigid: ..."`` (property).
    """

    job: Job
    results: dict[str, ScalingResult]
    samples: int | None
    certified: bool
    mode: str
    blend: BlendSensitivity | None = None
    segments: tuple[dict, ...] = ()

    @property
    def scaling(self) -> str:
        """How the sets were computed, in words: the mode, and for a certified run each
        model whose certificate was not reached, with its reason (its set is then given
        from inside, not certified)."""
        missed = [
            f"{m}: not certified ({r.certificate.message})"
            for m, r in self.results.items()
            if self.samples is None and r.certificate is not None and not r.certificate.certified
        ]
        return "; ".join([self.mode, *missed])

    @property
    def success(self) -> bool:
        """Every model's result succeeded (its feasible set is non-empty)."""
        return all(r.success for r in self.results.values())

    @property
    def message(self) -> str:
        """Each model's message, prefixed by the model."""
        return "; ".join(f"{m}: {r.message}" for m, r in self.results.items())

    def __getitem__(self, model: str) -> ScalingResult:
        return self.results[model]

    def __iter__(self) -> Iterator[str]:
        return iter(self.results)

    def __len__(self) -> int:
        return len(self.results)

    def to_dict(self) -> dict:
        """JSON-ready, in the shape of ``dynscale paper --json`` with one case (the job)."""
        out: dict[str, Any] = {
            "samples": self.samples,
            "certified": self.certified,
            "cases": {self.job.name: {m: r.to_dict() for m, r in self.results.items()}},
            "drive": drive_json(self.job.robot, self.job.datasheet),
        }
        if self.blend is not None:
            out["path_blend"] = self.blend.to_dict()
        if self.segments:
            out["segments"] = list(self.segments)
        return out

    def __str__(self) -> str:
        """The terminal report: the job, the table of sets per model, the verdicts."""
        job = self.job
        lines = [job.name + (f": {job.description}" if job.description else "")]
        if job.path is not None:
            lines.append(f"  file: {job.path}")
        lines += [f"  {label}: {text}" for label, text in job.summary()[:-1]]
        lines += [f"  scaling: {self.scaling}", ""]
        lines += [result_table(dict(self.results), None, job.robot.joint_names), ""]
        lines += [verdict(m, r) for m, r in self.results.items()]
        compared = comparison(self.results)
        if compared:
            lines.append(compared)
        return "\n".join(lines + self._path_lines())

    def __repr__(self) -> str:
        sets = ", ".join(f"{m}: {r.feasible}" for m, r in self.results.items())
        return f"<JobResult {self.job.name!r}: {sets}>"

    def _repr_markdown_(self) -> str:
        """A short Markdown summary, as Jupyter shows it."""
        job = self.job
        lines = [
            f"**dynscale job `{job.name}`**" + (f": {job.description}" if job.description else ""),
            "",
        ]
        lines += [f"- {label}: {text}" for label, text in job.summary()[:-1]]
        table = markdown_table(self.results, None, job.robot.joint_names)
        lines += [f"- scaling: {self.scaling}", "", table, ""]
        lines += [f"- {verdict(m, r)}" for m, r in self.results.items()]
        compared = comparison(self.results)
        if compared:
            lines.append(f"- {compared}")
        lines += [f"- {line}" for line in self._path_lines()]
        return "\n".join(lines)

    def _path_lines(self) -> list[str]:
        """A path job's blend sensitivity and segments, one line each ([] for other jobs)."""
        lines = self.blend.lines() if self.blend is not None else []
        for i, seg in enumerate(self.segments):
            ends = ", ".join(f"{m} λ_max {v:.6g}" for m, v in seg["lambda_max"].items())
            lines.append(f"segment {i + 1} (t = {seg['start']:.4g}-{seg['end']:.4g} s): {ends}")
        return lines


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


def run_job(job: Job, *, samples: int | None = None, keep_rows: bool = True) -> JobResult:
    """Scale the job's trajectory under each of its models.

    Parameters
    ----------
    job : Job
    samples : int, optional
        Overrides ``job.samples`` (checked as that is). With neither, the sets are certified
        on the whole trajectory (:func:`dynscale.scale_certified`).
    keep_rows : bool, optional
        False keeps each model's :meth:`~dynscale.scaling.ScalingResult.summary` only, made
        before the next model is scaled: enough for the text, the table and the JSON, not
        for figures, reports or exports, and the memory of one model's scaling at a time.

    Returns
    -------
    JobResult
    """
    if samples is not None:
        job = replace(job, samples=samples)
    n = job.samples
    results = _scale_all(job, job.trajectory, keep_rows)
    outside = job.leaves_positions()
    if outside:
        results = {m: _outside(r, outside) for m, r in results.items()}
    certified = n is None and all(r.certified for r in results.values())
    blend = _blend_sensitivity(job, results)
    segments = _segments(job)
    return JobResult(job, results, n, certified, _mode_text(n, job.rtol), blend, segments)


def _scale_all(
    job: Job, trajectory: Trajectory, keep_rows: bool = True
) -> dict[str, ScalingResult]:
    """The job's scaling of ``trajectory`` under each of its models (their summaries
    without ``keep_rows``)."""
    results = {}
    for model in job.models:
        if job.samples is None:
            results[model] = scale_certified(
                job.robot,
                trajectory,
                job.limits,
                model=model,
                rtol=job.rtol,
                uncertainty=job.uncertainty,
            )
        else:
            results[model] = scale(
                job.robot,
                trajectory,
                job.limits,
                samples=job.samples,
                model=cast(Model, model),
                uncertainty=job.uncertainty,
            )
        if not keep_rows:  # dropped before the next model is scaled
            results[model] = results[model].summary()
    return results


def _timed_paths(traj: Trajectory) -> list[PathRestToRest]:
    """The paths timed rest to rest that make the trajectory (one, or a chain's)."""
    parts = traj.segments if isinstance(traj, PathChain) else (traj,)
    return [p for p in parts if isinstance(p, PathRestToRest) and isinstance(p.path, PathSpline)]


def _blend_sensitivity(job: Job, results: dict[str, ScalingResult]) -> BlendSensitivity | None:
    """λ_max of a path with blended breaks, at its blend and at a tenth of it."""
    timed = _timed_paths(job.trajectory)
    paths = [cast(PathSpline, p.path) for p in timed]
    blended = [p for p in paths if p.blend is not None and p.breaks]
    if not blended:
        return None
    blend = cast(float, blended[0].blend)
    at = {m: r.lambda_max for m, r in results.items()}
    try:
        again = [
            replace(
                p,
                path=fit_path(x.positions, tolerance=x.tolerance, blend=blend / 10, order=x.order),
            )
            for p, x in zip(timed, paths, strict=True)
        ]
    except InputError as e:
        return BlendSensitivity(blend, at, dict.fromkeys(at, np.nan), str(e))
    traj = PathChain(tuple(again)) if isinstance(job.trajectory, PathChain) else again[0]
    tenth = _scale_all(job, traj)
    return BlendSensitivity(blend, at, {m: r.lambda_max for m, r in tenth.items()})


def _segments(job: Job) -> tuple[dict, ...]:
    """For a path split where it stops or reverses: each segment's times and λ_max."""
    traj = job.trajectory
    if not isinstance(traj, PathChain):
        return ()
    out = []
    for start, seg in zip(traj.starts, traj.segments, strict=True):
        results = _scale_all(job, seg)
        out.append(
            {
                "start": float(start),
                "end": float(start + seg.duration),
                "lambda_max": {m: float(r.lambda_max) for m, r in results.items()},
            }
        )
    return tuple(out)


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
    path = file_path("path", path, "a job file")
    data = read_job_file(path)
    try:
        return job_from_dict(data, base=path.parent, name=path.stem, path=path)
    except JobFileError as e:
        raise type(e)(e.detail, field=e.field, path=path) from e


def job_from_dict(
    data: Mapping[str, Any],
    *,
    base: str | Path | None = None,
    name: str = "job",
    path: Path | None = None,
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
    path : Path, optional
        The job file ``data`` was read from (:attr:`Job.path`, for reports).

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
    check_structure(data)
    base = Path(base) if base is not None else Path.cwd()
    robot_t = get_table(data, "robot")
    elastic_t = get_table(data, "elasticity")
    traj_t = get_table(data, "trajectory")
    limits_t = get_table(data, "limits")
    robot, source, fits = read_robot(robot_t, elastic_t, base)
    payload_t = optional_table(data, "payload")
    if payload_t is not None:
        robot, text = read_payload(payload_t, robot)
        source += f", {text}"
    models = as_models(data.get("models", MODELS))
    # sampled data must resolve q⁽⁴⁾ for the elastic model, q̈ for the rigid one (q⁽³⁾ for jerk)
    order = 4 if "elastic" in models else 3 if "jerk" in limits_t else 2
    trajectory, traj_source = read_trajectory(traj_t, robot, base, order, robot_locked(robot_t))
    limits_t = dict(limits_t)
    position = read_positions(limits_t.pop("position"), robot) if "position" in limits_t else None
    limits = read_limits(limits_t, robot)
    samples = data.get("samples")  # checked by Job
    job_name = string("name", data["name"]) if "name" in data else name
    description = string("description", data.get("description", ""))
    rtol = number("rtol", data.get("rtol", 1e-6), positive=True)
    uncertainty_t = optional_table(data, "uncertainty")
    uncertainty = None if uncertainty_t is None else read_uncertainty(uncertainty_t, robot)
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
        path=path,
        positions=position,
        uncertainty=uncertainty,
        datasheet=fits,
    )
