"""Writers of a :class:`~dynscale.motion.Motion`: CSV, NPZ, ROS YAML and ROS 2 bags.

The format is chosen by the file's extension (:data:`FORMATS`):

``.csv``
    A header row ``t,<joint>...,dq:<joint>...,ddq:...,d3q:...,d4q:...,theta:...,dtheta:...,
    u:...,spring_torque:...`` (a bare joint name is a position column), then one row per
    sample. The jerk ``d3q`` and snap ``d4q`` let the file, read back as samples, give the
    elastic model the motion exactly (no fit).
``.npz``
    Arrays ``t`` (S,), ``q``, ``dq``, ``ddq``, ``d3q``, ``d4q``, ``theta``, ``dtheta``,
    ``u``, ``spring_torque`` (S, n) and ``joint_names`` (n,); given the robot (``drive``),
    its drive model too: ``compliance`` (n, 3), ``link_coulomb`` and ``motor_coulomb`` (n,)
    (:mod:`dynscale.io.drives`), as the commands' exports do.
``.yaml``, ``.yml``
    One ``trajectory_msgs/msg/JointTrajectory`` as ``ros2 topic echo`` prints it: positions,
    velocities, accelerations and effort = u (the feed-forward motor torque) per point;
    then, as a second message (after ``---``), the jerk message: a JointTrajectory of the
    same joints and times whose ``header.frame_id`` is :data:`JERK_FRAME` and whose
    positions are the jerk q⁽³⁾ and velocities the snap q⁽⁴⁾ (a JointTrajectoryPoint has
    no field for them; the elastic model's motor torque needs them, so that the file read
    back gives the motion exactly, as the CSV's ``d3q`` and ``d4q`` columns do).
``.mcap``, ``.db3``
    A ROS 2 bag folder (MCAP or SQLite storage, written with ``rosbags``) holding that one
    message on :data:`TOPIC`, its jerk message on :data:`JERK_TOPIC`, and the motor side on
    :data:`MOTOR_TOPIC`: one
    ``sensor_msgs/msg/JointState`` per sample (position θ, velocity θ̇, effort u, stamped
    with its time from the start, and recorded at that offset). ``out/motion.mcap`` writes
    the folder ``out/motion/`` with ``motion.mcap`` and ``metadata.yaml``, as ``ros2 bag
    record -s mcap -o out/motion`` would; ``out/motion.db3`` writes ``out/motion_db3/``, so
    that the two storages of one name never share (and replace) a folder.

Every writer is atomic: it writes a temporary file (or folder) beside the target and renames
it into place, so a failed write leaves any earlier file untouched. A target that cannot be
written raises :class:`~dynscale.errors.OutputError`.
"""

from __future__ import annotations

import csv
import os
import shutil
import sqlite3
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._checks import is_real
from .._files import atomic_path, check_parent, make_parent, output_error, temporary_beside
from ..errors import InputError, OutputError
from ..motion import (
    DEFAULT_RATE,
    MOTION_ARRAYS,
    READ_BACK_TOLERANCE,
    Motion,
    check_motion_size,
    scaled_motion,
)
from ..polynomials import MODELS
from ..scaling import ScalingResult
from .ros import JERK_FRAME, JERK_SUFFIX

__all__ = [
    "FORMATS",
    "JERK_TOPIC",
    "MOTOR_TOPIC",
    "TOPIC",
    "WRITE_BYTES",
    "ExportOptions",
    "bag_folder",
    "check_export",
    "check_target",
    "check_timing_targets",
    "check_writable",
    "csv_header",
    "export_plan",
    "export_scaled",
    "export_timings",
    "joint_trajectory",
    "write_motion",
]

#: Topic of the one JointTrajectory message of an exported bag.
TOPIC = "/dynscale/joint_trajectory"
MSGTYPE = "trajectory_msgs/msg/JointTrajectory"
#: Topic of the motor side of an exported bag: θ, θ̇ and u, one JointState per sample.
MOTOR_TOPIC = f"{TOPIC}/motor"
MOTOR_MSGTYPE = "sensor_msgs/msg/JointState"
#: Topic of the jerk message of an exported bag (see the module docstring).
JERK_TOPIC = f"{TOPIC}{JERK_SUFFIX}"


def csv_header(joint_names: tuple[str, ...] | list[str]) -> list[str]:
    """Column names of an exported CSV: ``t``, positions, then ``<quantity>:<joint>``.

    Examples
    --------
    >>> csv_header(["a", "b"])[:5]
    ['t', 'a', 'b', 'dq:a', 'dq:b']
    """
    names = ["t", *joint_names]
    for quantity in MOTION_ARRAYS[1:]:
        names += [f"{quantity}:{j}" for j in joint_names]
    return names


def _columns(motion: Motion) -> np.ndarray:
    """(S, 1 + 9 n): time, then the quantities of :data:`MOTION_ARRAYS` joint by joint."""
    return np.column_stack([motion.time, *(getattr(motion, k) for k in MOTION_ARRAYS)])


def _duration(seconds: float) -> dict[str, int]:
    """builtin_interfaces/Duration of a time, rounded to the nanosecond."""
    sec, nanosec = divmod(round(seconds * 1e9), 10**9)
    return {"sec": int(sec), "nanosec": int(nanosec)}


def joint_trajectory(motion: Motion, *, jerk: bool = False) -> dict:
    """The motion as a JointTrajectory message, in the shape ``ros2 topic echo`` prints.

    ``header.stamp`` is 0 (start on receipt); ``effort`` is the feed-forward motor torque u.
    ``jerk``: the jerk message instead (positions q⁽³⁾, velocities q⁽⁴⁾, ``header.frame_id``
    :data:`JERK_FRAME`).
    """
    values = (motion.d3q, motion.d4q) if jerk else (motion.q, motion.dq, motion.ddq, motion.u)
    keys = ("positions", "velocities", "accelerations", "effort")
    points: list[dict[str, Any]] = [
        {key: [] for key in keys}
        | {key: v[k].tolist() for key, v in zip(keys, values, strict=False)}
        | {"time_from_start": _duration(float(motion.time[k]))}
        for k in range(motion.time.size)
    ]
    return {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": JERK_FRAME if jerk else ""},
        "joint_names": list(motion.joint_names),
        "points": points,
    }


#: Rows of a CSV written at a time: less memory than one list of all rows, and a signal
#: (Ctrl-C, SIGTERM) is handled between chunks rather than after the whole file.
_CSV_CHUNK = 10_000


def _write_csv(motion: Motion, path: Path) -> None:
    columns = _columns(motion)
    with path.open("x", newline="", encoding="utf-8") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(csv_header(motion.joint_names))
        for start in range(0, len(columns), _CSV_CHUNK):
            # floats as repr: they read back exactly
            writer.writerows(columns[start : start + _CSV_CHUNK].tolist())


def _write_npz(motion: Motion, path: Path, drive: dict | None = None) -> None:
    arrays = {k: getattr(motion, k) for k in MOTION_ARRAYS} | (drive or {})
    with path.open("xb") as f:
        np.savez(f, t=motion.time, joint_names=np.array(motion.joint_names, dtype=str), **arrays)


def _write_yaml(motion: Motion, path: Path) -> None:
    import yaml

    dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
    with path.open("x", encoding="utf-8") as f:
        yaml.dump_all(
            [joint_trajectory(motion), joint_trajectory(motion, jerk=True)],
            f,
            Dumper=dumper,
            sort_keys=False,
            default_flow_style=False,
        )


_FILE_WRITERS: dict[str, Callable[[Motion, Path], None]] = {
    ".csv": _write_csv,
    ".npz": _write_npz,
    ".yaml": _write_yaml,
    ".yml": _write_yaml,
}
_BAG_STORAGE = {".mcap": "MCAP", ".db3": "SQLITE3"}

#: Extensions :func:`write_motion` knows.
FORMATS = (*_FILE_WRITERS, *_BAG_STORAGE)

#: Memory of computing and writing a motion, bytes per sample and joint, by format (measured
#: for the 2R arm with 7 quantities: CSV 412, NPZ 216, YAML 4175, bag 625; a YAML point is a
#: dict of lists; CSV and NPZ now write 9, 9/7 as much).
WRITE_BYTES = {".csv": 800, ".npz": 400, ".yaml": 6000, ".yml": 6000, ".mcap": 900, ".db3": 900}


def _message(motion: Motion, typestore, *, jerk: bool = False) -> object:
    """The JointTrajectory (``jerk``: its jerk message) as a rosbags message object."""
    types = typestore.types
    header_t, time_t = types["std_msgs/msg/Header"], types["builtin_interfaces/msg/Time"]
    point_t = types["trajectory_msgs/msg/JointTrajectoryPoint"]
    duration_t = types["builtin_interfaces/msg/Duration"]
    values = (motion.d3q, motion.d4q) if jerk else (motion.q, motion.dq, motion.ddq, motion.u)
    keys = ("positions", "velocities", "accelerations", "effort")
    none = np.empty(0)
    points = [
        point_t(
            **{key: none for key in keys}
            | {key: np.ascontiguousarray(v[k]) for key, v in zip(keys, values, strict=False)},
            time_from_start=duration_t(**_duration(float(motion.time[k]))),
        )
        for k in range(motion.time.size)
    ]
    return types[MSGTYPE](
        header=header_t(stamp=time_t(sec=0, nanosec=0), frame_id=JERK_FRAME if jerk else ""),
        joint_names=list(motion.joint_names),
        points=points,
    )


def bag_folder(path: str | Path) -> Path:
    """The folder a bag export to ``path`` writes: ``out/run.mcap`` → ``out/run/`` (as
    ``ros2 bag record -s mcap -o out/run``), ``out/run.db3`` → ``out/run_db3/``.

    Examples
    --------
    >>> bag_folder("out/run.mcap").as_posix(), bag_folder("out/run.db3").as_posix()
    ('out/run', 'out/run_db3')
    """
    path = Path(path)
    stem = path.with_suffix("")
    return stem if path.suffix.lower() == ".mcap" else stem.with_name(f"{stem.name}_db3")


def _motor_states(motion: Motion, typestore):
    """(offset ns, serialized JointState) of each sample: the motor side θ, θ̇, u."""
    types = typestore.types
    header_t, time_t = types["std_msgs/msg/Header"], types["builtin_interfaces/msg/Time"]
    state_t, names = types[MOTOR_MSGTYPE], list(motion.joint_names)
    for k in range(motion.time.size):
        stamp = _duration(float(motion.time[k]))
        msg = state_t(
            header=header_t(stamp=time_t(**stamp), frame_id=""),
            name=names,
            position=np.ascontiguousarray(motion.theta[k]),
            velocity=np.ascontiguousarray(motion.dtheta[k]),
            effort=np.ascontiguousarray(motion.u[k]),
        )
        offset = stamp["sec"] * 10**9 + stamp["nanosec"]
        yield offset, typestore.serialize_cdr(msg, MOTOR_MSGTYPE)


def _move_in(bag: Path, folder: Path) -> None:
    """Rename the finished ``bag`` to ``folder``, replacing an earlier bag there.

    A folder cannot be renamed over another, so the earlier one is moved aside first; when
    the bag then cannot be moved in, the earlier one is moved back (a failed write leaves
    it untouched, as for every writer).
    """
    old = temporary_beside(folder)
    if folder.exists():
        os.replace(folder, old)
    try:
        os.replace(bag, folder)
    except OSError as e:
        if old.exists():
            try:
                os.replace(old, folder)
            except OSError:
                raise OutputError(
                    f"{folder}: cannot write: {e.strerror or e}; the earlier bag is kept in {old}"
                ) from e
        raise
    shutil.rmtree(old, ignore_errors=True)


def _write_bag(motion: Motion, path: Path) -> Path:
    """The bag folder of ``path`` (:func:`bag_folder`), replacing an earlier bag there."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    check_writable(path)
    folder = bag_folder(path)
    make_parent(folder)
    try:
        staging = temporary_beside(folder)
        staging.mkdir()
    except OSError as e:
        raise output_error(folder, e) from e
    typestore = get_typestore(Stores.LATEST)
    plugin = getattr(StoragePlugin, _BAG_STORAGE[path.suffix.lower()])
    try:
        # rosbags names the storage file after the bag folder: build it under its final name.
        bag = staging / folder.name
        with Writer(bag, version=Writer.VERSION_LATEST, storage_plugin=plugin) as writer:
            conn = writer.add_connection(TOPIC, MSGTYPE, typestore=typestore)
            jerk = writer.add_connection(JERK_TOPIC, MSGTYPE, typestore=typestore)
            motor = writer.add_connection(MOTOR_TOPIC, MOTOR_MSGTYPE, typestore=typestore)
            start = time.time_ns()
            for c, of_jerk in ((conn, False), (jerk, True)):
                msg = _message(motion, typestore, jerk=of_jerk)
                writer.write(c, start, typestore.serialize_cdr(msg, MSGTYPE))
            for offset, state in _motor_states(motion, typestore):  # played back in time
                writer.write(motor, start + offset, state)
        _move_in(bag, folder)
    except OutputError:  # an OSError that names the folder already
        raise
    except OSError as e:
        raise output_error(folder, e) from e
    except sqlite3.Error as e:  # SQLite storage reports a full disk as its own error
        raise OutputError(f"{folder}: cannot write: {e}") from e
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return folder


def write_motion(motion: Motion, path: str | Path, *, drive: Any = None) -> Path:
    """Write a motion in the format of the file's extension (see the module docstring).

    Parameters
    ----------
    motion : Motion
        From :func:`dynscale.motion.scaled_motion`, :meth:`dynscale.ScalingResult.motion` or
        :func:`dynscale.motion.motion_from_derivatives`.
    path : str or Path
        Target file; its folder is created if missing. For a bag, the folder of
        :func:`bag_folder`.
    drive : ElasticRobot, optional
        The robot of the motion: an ``.npz`` records its drive model.

    Returns
    -------
    Path
        What was written: the file, or the bag folder.

    Raises
    ------
    InputError
        For an extension not in :data:`FORMATS`.
    OutputError
        When the target cannot be written.

    Examples
    --------
    >>> import numpy as np, tempfile, pathlib
    >>> from dynscale import RestToRest, planar_2r, scale
    >>> traj = RestToRest(np.radians([-90, 0]), np.radians([30, 60]), 1.0)
    >>> motion = scale(planar_2r(), traj, [90.0, 30.0]).motion(2.0, rate=100.0)
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> write_motion(motion, folder / "motion.npz").name
    'motion.npz'
    >>> sorted(np.load(folder / "motion.npz").files)[:3]
    ['d3q', 'd4q', 'ddq']
    """
    if not isinstance(motion, Motion):
        raise InputError(f"motion: expected a Motion, got {type(motion).__name__}")
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in _BAG_STORAGE:
        return _write_bag(motion, path)
    if suffix not in _FILE_WRITERS:
        raise InputError(
            f"export: expected a file ending in {', '.join(FORMATS)}, got {str(path)!r}"
        )
    with atomic_path(path) as tmp:
        if suffix == ".npz" and drive is not None:
            from .drives import drive_arrays

            _write_npz(motion, tmp, drive_arrays(drive))
        else:
            _FILE_WRITERS[suffix](motion, tmp)
    return path


# -- command line --------------------------------------------------------------------------
# What `dynscale scale --export` and `dynscale optimize --export` do, kept here so that the
# command line only reads its options into an ExportOptions and calls these. Messages name
# the options' fields ("lam: ...", with ``field``); the command line names its flags.


@dataclass(frozen=True)
class ExportOptions:
    """A motion to write: where, at which λ, of which model, at which sample rate.

    Attributes
    ----------
    path : Path
        The file; its extension names the format (:data:`FORMATS`).
    lam : {"max", "min"} or float
        λ of a scaled motion: an end of Λ or a number (optimized motions run at 1).
    model : str, optional
        The model whose motion is written (default: elastic if there is one).
    rate : float, optional
        Samples per second, default :data:`dynscale.motion.DEFAULT_RATE`.
    """

    path: Path
    lam: str | float = "max"
    model: str | None = None
    rate: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "path", check_target(self.path))
        lam = self.lam
        if isinstance(lam, str):
            if lam not in ("max", "min"):
                raise InputError(f"lam: expected 'max', 'min' or a number > 0, got {lam!r}")
        elif not is_real(lam):
            raise InputError(f"lam: expected 'max', 'min' or a number > 0, got {lam!r}")
        elif not (np.isfinite(lam) and lam > 0):
            raise InputError(f"lam: expected 'max', 'min' or a finite number > 0, got {lam!r}")
        if self.model is not None and self.model not in MODELS:
            raise InputError(f"model: expected one of {', '.join(MODELS)}, got {self.model!r}")
        rate = self.rate
        if rate is not None and not (is_real(rate) and np.isfinite(rate) and rate > 0):
            raise InputError(f"rate: expected a finite number > 0 (per second), got {rate!r}")


def check_target(path: str | Path) -> Path:
    """``path`` if its extension names a format of :data:`FORMATS` (InputError if not)."""
    path = Path(path)
    if path.suffix.lower() not in FORMATS:
        raise InputError(
            f"path: expected a file ending in {', '.join(FORMATS)}, got {str(path)!r}",
            field="path",
        )
    return path


def check_export(options: ExportOptions, job) -> None:
    """Refuse, before any scaling is computed, what the export could not do: a model the
    job does not scale, a target that cannot be written (a folder, a file in the way of its
    folder, a folder that is not a bag), a motion at a given λ that would not fit in
    memory (``max``/``min`` are checked by :func:`export_plan` once known)."""
    if options.model is not None and options.model not in job.models:
        raise InputError(
            f"model: expected one of the job's models ({', '.join(job.models)}), "
            f"got {options.model!r}",
            field="model",
        )
    check_writable(options.path)
    if not isinstance(options.lam, str):
        _check_size(options, job.trajectory.duration, options.lam, job.robot.dof)


def check_writable(path: Path) -> None:
    """Refuse (OutputError) a target :func:`write_motion` could not write, writing nothing."""
    if path.suffix.lower() in _BAG_STORAGE:
        folder = bag_folder(path)
        check_parent(folder)
        if folder.exists() and not (folder / "metadata.yaml").is_file():
            raise OutputError(
                f"{folder}: cannot write the bag folder: it exists and is not a ROS 2 bag "
                "(no metadata.yaml), not overwriting it"
            )
        return
    if path.is_dir():
        raise OutputError(f"{path}: cannot write: it is a folder, expected a file name")
    check_parent(path)


def _check_size(
    options: ExportOptions, duration: float, lam: float, dof: int, name: str = "lam, rate"
) -> None:
    """The size check of :func:`dynscale.motion.check_motion_size` at the cost of the format."""
    each = WRITE_BYTES[options.path.suffix.lower()]
    rate = options.rate or DEFAULT_RATE
    check_motion_size(duration, lam, rate, dof, each=each, name=name)


def _chosen_lam(spec: str | float, result: ScalingResult) -> float:
    """λ of ``lam``: a number, or an end of Λ that is finite and positive."""
    if not isinstance(spec, str):
        return float(spec)
    if not result.success:
        raise InputError(
            f"lam: the {result.model} model has no feasible scaling (Λ is empty), so no "
            f"λ_{spec}; give a number to export a scaling anyway",
            field="lam",
        )
    lam = result.lambda_max if spec == "max" else result.lambda_min
    if not (np.isfinite(lam) and lam > 0):
        why = "Λ is unbounded above" if spec == "max" else "Λ reaches down to 0"
        raise InputError(
            f"lam: λ_{spec} of the {result.model} model is {lam:g} ({why}); give a number",
            field="lam",
        )
    return float(lam)


def _info(path: Path, motion: Motion, feasible: bool | None = None) -> dict:
    out = {
        "path": str(path),
        "model": motion.model,
        "lam": motion.lam,
        "rate": motion.rate,
        "samples": int(motion.time.size),
        "duration": motion.duration,
    }
    if feasible is not None:
        out["feasible"] = feasible
    return out


#: Samples from which an export says on standard error what it computes and writes (a
#: 2R motion of 200,000 samples took 21 s, silent).
LONG_EXPORT = 100_000


def export_plan(options: ExportOptions, job, results) -> tuple[str, float]:
    """The model and λ :func:`export_scaled` writes, checked (the model scaled, λ an end of
    Λ that exists or a number, the motion within memory): a caller that writes other files
    first (figures, a report) asks this before them, so that a refused export writes none.
    """
    model = options.model or ("elastic" if "elastic" in results else next(iter(results)))
    if model not in results:
        raise InputError(
            f"model: expected one of the job's models ({', '.join(results)}), got {model!r}",
            field="model",
        )
    lam = _chosen_lam(options.lam, results[model])
    _check_size(options, job.trajectory.duration, lam, job.robot.dof)
    return model, lam


def export_scaled(options: ExportOptions, job, results) -> dict:
    """The job's motion at ``options.lam``, written to ``options.path``.

    Returns what was written (path, model, λ, rate, samples, duration, whether λ ∈ Λ). A λ
    outside Λ is exported with a warning on standard error.
    """
    model, lam = export_plan(options, job, results)
    result = results[model]
    rate = options.rate or DEFAULT_RATE
    samples = job.trajectory.duration / lam * rate
    if samples >= LONG_EXPORT:  # seconds of work: say what it is doing
        print(
            f"export: {samples:,.0f} samples of the {model} model's motion at {rate:g} Hz "
            f"(λ = {lam:.6g}) to {options.path}",
            file=sys.stderr,
            flush=True,
        )
    motion = scaled_motion(
        job.robot,
        job.trajectory,
        lam,
        model=model,
        rate=rate,
        tolerance=READ_BACK_TOLERANCE,  # the file, read back, is the motion
    )
    feasible = lam in result.feasible
    if not feasible:
        print(
            f"dynscale: warning: λ = {lam:g} is outside Λ = {result.feasible} of the {model} "
            "model: the exported motion breaks a limit",
            file=sys.stderr,
        )
    return _info(write_motion(motion, options.path, drive=job.robot), motion, feasible)


def _targets(path: Path, models: list[str]) -> dict[str, Path]:
    """One file per model: FILE itself for one model, FILE_<model>.<ext> for several."""
    if len(models) == 1:
        return {models[0]: path}
    return {m: path.with_name(f"{path.stem}_{m}{path.suffix}") for m in models}


def _timing_files(
    targets: Sequence[ExportOptions], models: list[str]
) -> list[tuple[str, Path, ExportOptions]]:
    """(model, file, options) of every file :func:`export_timings` writes for ``models``."""
    files: list[tuple[str, Path, ExportOptions]] = []
    for options in targets:
        if options.model is None:
            files += [(m, path, options) for m, path in _targets(options.path, models).items()]
        elif options.model in models:
            files.append((options.model, options.path, options))
    return files


def check_timing_targets(targets: Sequence[ExportOptions], models: Sequence[str]) -> None:
    """Refuse (OutputError), before any timing is optimized, a file :func:`export_timings`
    could not write when every model of ``models`` has a motion (a folder, a file in the way
    of its folder, a folder that is not a bag), writing nothing."""
    for _, path, _ in _timing_files(targets, list(models)):
        check_writable(path)


def export_timings(targets: Sequence[ExportOptions], results) -> dict:
    """The optimized motion of every model that has one, written to each target.

    A target without a ``model`` gets every model's motion: as its ``path`` when one model
    has a motion, else as ``<stem>_<model><suffix>`` beside it; a target that names a model
    gets that model's only. Returns what was written by model (its first target).
    """
    done = {m: r for m, r in results.items() if r.motion is not None}
    files = _timing_files(targets, list(done))
    for model, path, options in files:  # every file checked before any is written
        check_writable(path)
        motion = done[model].motion
        _check_size(options, motion.duration, 1.0, done[model].robot.dof, name="rate")
    out: dict[str, dict] = {}
    for model, path, options in files:
        res = done[model]
        rate = options.rate or DEFAULT_RATE
        motion = scaled_motion(
            res.robot, res.motion, 1.0, model=model, rate=rate, tolerance=READ_BACK_TOLERANCE
        )
        out.setdefault(model, _info(write_motion(motion, path, drive=res.robot), motion))
    return out
