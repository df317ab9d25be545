"""The tables of a job file: [robot], [elasticity], [payload], [trajectory] and [limits].

Each ``read_*`` function checks one table and builds dynscale objects from it; messages name
the field (``trajectory.q0: expected 2 values (one per joint), got 3 values``).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from .. import _choices
from .._checks import SIGN_WORDS, joint_text, out_of_sign
from ..compliance import DatasheetFit, fit_datasheet
from ..errors import renamed_fields
from ..limits import KINDS, Limit, MotorTorque, PathProfile, TorqueSpeed
from ..limits import UNITS as LIMIT_UNITS
from ..model import ElasticRobot, UnsupportedJointError, joint_kinds, planar_2r
from ..robots import (
    BUILTIN_ROBOTS,
    EXAMPLE_ROBOTS,
    example_model,
    last_link,
    split_armature,
    urdf_model,
    with_payload,
)
from ..trajectory import (
    DERIVATIVE_TOLERANCE,
    PATH_TOLERANCE,
    ConstantVelocity,
    PathChain,
    PathRestToRest,
    RestToRest,
    SampledPieces,
    SampledTrajectory,
    SplineTrajectory,
    Trajectory,
    check_duration,
    derivative_deviation,
    fit_path,
    fit_samples,
    given_samples,
    path_stops,
)
from ..uncertainty import Uncertainty
from .fields import (
    JobFileError,
    check_keys,
    choice,
    fail,
    field_prefix,
    is_number,
    kind_of,
    missing,
    number,
    numbers,
    per_joint,
    positions,
    show,
    string,
    vector,
)
from .sampled import Samples, check_steps
from .samples import read_samples
from .structure import DATASHEET_KEYS, ELASTIC_KEYS, TRAJECTORY_TYPES

__all__ = [
    "TRAJECTORY_TYPES",
    "PositionBounds",
    "datasheet_fits",
    "read_limits",
    "read_payload",
    "read_positions",
    "read_robot",
    "read_trajectory",
    "read_uncertainty",
    "robot_locked",
]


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
            f"{joint_text(j, robot.joint_names[j])} leaves its position limits at "
            f"t = {t[first]:.6g} s and reaches q = {q[i, j]:.6g} at t = {t[i]:.4g} s, {side} "
            f"{bound:.6g} (rad or m); positions do not depend on λ, so no scaling is feasible"
        )


def robot_locked(table: dict) -> tuple[str, ...]:
    """The joints the [robot] table holds at 0: ``locked_joints``, else the arm's default."""
    if "locked_joints" in table:
        value = table["locked_joints"]
        if not isinstance(value, list) or not all(isinstance(x, str) for x in value):
            raise fail("robot.locked_joints", "an array of joint names", kind_of(value), typ=True)
        return tuple(value)
    model = table.get("model")
    return EXAMPLE_ROBOTS.get(model, ()) if isinstance(model, str) else ()


def read_robot(
    table: dict, elastic: dict, base: Path
) -> tuple[ElasticRobot, str, tuple[DatasheetFit, ...]]:
    """The [robot] and [elasticity] tables, their keys checked by ``check_structure``: the
    robot, words on its source, and the datasheet fits of its springs (() without one)."""
    gravity = table.get("gravity", True)
    if not isinstance(gravity, bool):
        gravity = (
            vector("robot.gravity", gravity, 3, "gx, gy, gz in m/s²")
            if isinstance(gravity, list)
            else None
        )
        if gravity is None:
            raise fail(
                "robot.gravity",
                "true, false or [gx, gy, gz] in m/s²",
                kind_of(table["gravity"]),
                typ=True,
            )
    locked = robot_locked(table)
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
            model = urdf_model(urdf, locked)
        source = f"URDF {urdf.name}"
        name = model.name or urdf.stem
    armature = np.zeros(0)
    if model is not None:
        model, armature = split_armature(model)
    field_name = "robot.urdf" if "urdf" in table else "robot.model"
    try:  # the joints only: the robot checks the bodies (once) when it is built below
        n = 2 if model is None else len(joint_kinds(model))
    except UnsupportedJointError as e:
        raise JobFileError(f"{field_name}: {e}", field=field_name) from e
    if n == 0:  # else the first per-joint field would say "expected 0 values"
        raise fail(
            "robot.locked_joints" if locked else field_name,
            "at least one joint left to move",
            f"all {len(locked)} joints of the model locked" if locked else "a model without joints",
        )
    # Only the TOML types here: the robot checks its parameters (shape, sign) once, and
    # names them as the job file does.
    compliance, fitted, fits = _springs(elastic, n)
    k = None if compliance is not None else _elastic(elastic, "stiffness", "K, N·m/rad")
    source += fitted
    j = _rotor_inertia(elastic, n, model, armature)
    fq = numbers("elasticity.link_friction", elastic.get("link_friction", 0.0))
    ft = numbers("elasticity.motor_friction", elastic.get("motor_friction", 0.0))
    if model is None and compliance is not None:  # the built-in arm's model, K from c1
        model, name = planar_2r().model, "planar_2r"
    coulomb = {
        key: numbers(f"elasticity.{key}", elastic.get(key, 0.0))
        for key in ("link_coulomb", "motor_coulomb")
    }
    # the damper beside the spring (dynscale.damping), N·m·s/rad
    coulomb["damping"] = numbers("elasticity.damping", elastic.get("damping", 0.0))
    if model is None:
        with renamed_fields(ROBOT_FIELDS, error=JobFileError):
            robot = planar_2r(
                gravity=True,
                stiffness=k,
                rotor_inertia=j,
                link_friction=fq,
                motor_friction=ft,
                **coulomb,
            )
            if gravity is False:
                robot = robot.with_gravity(False)
            elif not isinstance(gravity, bool):
                robot = ElasticRobot(
                    robot.model, robot.stiffness, j, fq, ft, gravity, robot.name, **coulomb
                )
        return robot, source, fits
    # the parameters named as in the job file; other errors of the model as the robot's
    with field_prefix("robot: "), renamed_fields(ROBOT_FIELDS, error=JobFileError):
        robot = ElasticRobot.from_model(
            model,
            stiffness=k,
            rotor_inertia=j,
            link_friction=fq,
            motor_friction=ft,
            gravity=gravity,
            name=name,
            compliance=compliance,
            **coulomb,
        )
    return robot, source, fits


def _springs(elastic: dict, n: int) -> tuple[np.ndarray | None, str, tuple[DatasheetFit, ...]]:
    """``elasticity.compliance`` (its TOML types; the robot checks it), or the compliance
    fitted to ``[elasticity.datasheet]``, None for linear springs of ``stiffness``; words
    on the fit for the robot's description; the fits (() without a datasheet)."""
    given = [key for key in ("stiffness", "compliance", "datasheet") if key in elastic]
    if len(given) > 1:
        raise fail(
            "elasticity",
            "one of stiffness, compliance and [elasticity.datasheet]",
            " and ".join(given),
        )
    if "compliance" in elastic:
        return numbers("elasticity.compliance", elastic["compliance"]), "", ()
    fits = datasheet_fits(elastic, n)
    if not fits:
        return None, "", ()
    worst = max(fits, key=lambda f: f.relative_error)
    note = (
        f", springs fitted to the datasheet (deflection within {worst.max_error:.3g} rad, "
        f"{100 * worst.relative_error:.2g} % of the deflection at 2 T2)"
    )
    return np.array([f.coefficients for f in fits]), note, fits


def datasheet_fits(elastic: dict, n: int) -> tuple[DatasheetFit, ...]:
    """The fits of ``[elasticity.datasheet]``, one per joint of ``n``; () without one."""
    if "datasheet" not in elastic:
        return ()
    sheet, name = elastic["datasheet"], "elasticity.datasheet"
    for key in DATASHEET_KEYS:
        if key not in sheet:
            raise missing(f"{name}.{key}", "one number for all joints or one per joint")
    values = {key: per_joint(f"{name}.{key}", sheet[key], n) for key in DATASHEET_KEYS}
    fits = []
    for i in range(n):
        args = {key.lower(): float(values[key][i]) for key in DATASHEET_KEYS}
        try:
            fits.append(fit_datasheet(**args, name=name))
        except ValueError as e:
            raise JobFileError(f"{e} (joint {i + 1})", field=name) from e
    return tuple(fits)


#: The job file's names of the robot's parameters (ElasticRobot's errors name its own).
ROBOT_FIELDS = {
    **{key: f"elasticity.{key}" for key in ELASTIC_KEYS},
    "gravity": "robot.gravity",
}


def read_payload(table: dict, robot: ElasticRobot) -> tuple[ElasticRobot, str]:
    """[payload]: a rigid body fixed to a link (default the last), added to the model (its
    keys checked by ``check_structure``)."""
    if "mass" not in table:
        raise missing("payload.mass", "kg")
    mass = number("payload.mass", table["mass"], positive=True)
    com = vector("payload.com", table.get("com", [0.0, 0.0, 0.0]), 3, "x, y, z in m")
    inertia = numbers("payload.inertia", table.get("inertia", [0.0, 0.0, 0.0]))
    frame = string("payload.frame", table["frame"]) if "frame" in table else None
    with field_prefix("payload."):
        loaded = with_payload(robot, mass, com=com, inertia=inertia, frame=frame)
    where = frame or last_link(robot.model)
    return loaded, f"payload {mass:g} kg on {where}"


def read_uncertainty(table: dict, robot: ElasticRobot) -> Uncertainty:
    """[uncertainty]: factor ranges of K, J, Fθ, Fq and a payload of unknown mass, checked
    against the robot (its keys checked by ``check_structure``)."""
    with field_prefix("uncertainty."):
        box = Uncertainty(**table)
        box.check(robot)
    return box


def _elastic(table: dict, key: str, what: str) -> np.ndarray:
    name = f"elasticity.{key}"
    if key not in table:
        raise missing(name, f"{what}: one number for all joints or one per joint")
    return numbers(name, table[key])


def _rotor_inertia(
    table: dict, n: int, model: pin.Model | None, armature: np.ndarray
) -> np.ndarray:
    name = "elasticity.rotor_inertia"
    value = table.get("rotor_inertia")
    if not (isinstance(value, str) and value == "model"):
        return _elastic(table, "rotor_inertia", "J, kg·m², reflected")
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


def read_trajectory(
    table: dict, robot: ElasticRobot, base: Path, order: int = 4, locked: tuple[str, ...] = ()
) -> tuple[Trajectory, str]:
    """The [trajectory] table; ``order`` is the highest derivative sampled data must resolve.

    Columns of a file for the ``locked`` joints of the robot, or for the names of
    ``trajectory.ignore_joints``, are dropped (the description says which).
    """
    name = "trajectory"
    if "type" not in table:
        raise missing("trajectory.type", "one of " + ", ".join(map(repr, TRAJECTORY_TYPES)))
    kind = table["type"]  # one of TRAJECTORY_TYPES, its keys checked by check_structure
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
    skip = _skipped_joints(table, robot, locked)
    if kind == "spline":
        return _spline(table, robot, base, factor, need, skip)
    file = base / string("trajectory.file", need("file", "a .csv, .npy, .npz or ROS file"))
    topic = string("trajectory.topic", table["topic"]) if "topic" in table else None
    message = _index("trajectory.message", table.get("message", 0))
    data = read_samples(file, "trajectory.file", topic=topic, message=message)
    data, note = _without(data, skip)
    times = data.times
    q = positions("trajectory.file", data.in_model_order(robot.joint_names, name="trajectory.file"))
    q = _radians(q, factor)
    if kind == "path":
        traj, text = _path(table, times, q, data.source, order)
        return traj, text + note
    given = tuple(_radians(d, factor) for d in data.rates_in_model_order(robot.joint_names))
    if len(given) >= order:  # the file gives what the model needs: the data, no fit
        with field_prefix(""):
            exact = given_samples(times, q, *given, name="trajectory.file")
        what = "q̇ and q̈" if len(given) == 2 else "q̇, q̈, q⁽³⁾ and q⁽⁴⁾"
        return exact, (
            f"the {times.size} samples of {data.source} with their own {what} (a polynomial "
            f"of degree {2 * len(given) + 1} between each two)" + note
        )
    try:
        with field_prefix(""):
            traj = fit_samples(times, q, name="trajectory.file", order=order)
    except JobFileError as e:
        hint = data.timing_hint()
        if not hint:
            raise
        raise type(e)(e.detail + hint, field=e.field) from e
    sup = "⁴³²"[4 - order]
    text = (
        f"quintic spline fitted to {times.size} samples of {data.source} (its q⁽{sup}⁾ "
        f"changes by {100 * traj.fit_error[order]:.2g} % at half the resolution"
    )
    if isinstance(traj, SampledPieces):  # C³, q⁽⁴⁾ steps between pieces
        at = ", ".join(f"{x:.4g}" for x in traj.steps)
        text = text.replace("quintic spline", f"{len(traj.pieces)} quintic splines") + (
            f"; in pieces between the steps of q⁽⁴⁾ at t = {at} s, where the motor torque steps"
        )
    if given:
        text += _given_deviation(traj, data, np.stack(given))
    return traj, text + ")" + note


def _given_deviation(
    traj: SampledTrajectory | SampledPieces, data: Samples, given: np.ndarray
) -> str:
    """The fit's deviation from the file's q̇ and q̈, in words; refused above the tolerance."""
    dev = derivative_deviation(traj, traj.times, given)
    if dev.max() > DERIVATIVE_TOLERANCE:
        k = int(np.argmax(dev))
        raise fail(
            "trajectory.file",
            f"a fit whose q̇ and q̈ are within {DERIVATIVE_TOLERANCE:g} of the file's (of "
            "their peak)",
            f"{('q̇', 'q̈')[k]} off by {dev[k]:.3g} of its peak in {data.source}: "
            "the positions do not follow from the velocities and accelerations, or they are "
            "too coarse",
        )
    return f"; its q̇ and q̈ within {dev[0]:.2g} and {dev[1]:.2g} of the file's"


def _skipped_joints(table: dict, robot: ElasticRobot, locked: tuple[str, ...]) -> dict[str, str]:
    """The joint names a file may carry that the model does not move, with the reason: the
    locked joints and ``trajectory.ignore_joints`` (never a joint of the model)."""
    value = table.get("ignore_joints", [])
    name = "trajectory.ignore_joints"
    if not isinstance(value, list) or not all(isinstance(x, str) for x in value):
        raise fail(name, "an array of joint names", kind_of(value), typ=True)
    moving = [j for j in value if j in robot.joint_names]
    if moving:
        raise fail(
            name,
            "joints the model does not move",
            ", ".join(map(repr, moving)) + ", a joint of the model",
        )
    return {**dict.fromkeys(value, "ignore_joints"), **dict.fromkeys(locked, "locked")}


def _without(data: Samples, skip: dict[str, str]) -> tuple[Samples, str]:
    """The samples without the skipped joints' columns, and the note that says so."""
    data, dropped = data.without(skip)
    if not dropped:
        return data, ""
    why = ", ".join(f"{j} ({skip[j]})" for j in dropped)
    return data, f"; dropped joints the model does not move: {why}"


def _index(name: str, value: object) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or value < 0:
        raise fail(name, "an index >= 0 (0 is the first)", kind_of(value), typ=not is_number(value))
    return value


def _path(
    table: dict, times: np.ndarray, q: np.ndarray, source: str, order: int
) -> tuple[Trajectory, str]:
    """type = "path": the samples' geometry, timed anew rest to rest (split where it stops
    or reverses: each segment rest to rest, one after the other)."""
    tol = number("trajectory.tolerance", table.get("tolerance", PATH_TOLERANCE), positive=True)
    blend = number("trajectory.blend", table["blend"], positive=True) if "blend" in table else None
    own = float(times[-1] - times[0]) if times.size > 1 else 0.0
    if "duration" in table:
        duration = number("trajectory.duration", table["duration"], positive=True)
    elif own > 0 and np.isfinite(own):
        duration = own
    else:
        raise missing("trajectory.duration", "T in seconds (the file has no duration)")
    t = times - times[0]
    bounds = np.r_[0, _stops(q, t if own > 0 else None), q.shape[0] - 1]
    # repeated times (a sample written twice): fit_path drops the repeated points, and is
    # given no times, which it would refuse; they only say where a break is
    increasing = bool(own > 0 and np.all(np.diff(t) > 0))
    pieces = []
    for i, (lo, hi) in enumerate(itertools.pairwise(bounds)):
        label = "trajectory.file" + (
            f" (segment {i + 1}, samples {lo + 1}-{hi + 1})" if bounds.size > 2 else ""
        )
        with field_prefix(""):
            pieces.append(
                fit_path(
                    q[lo : hi + 1],
                    tolerance=tol,
                    blend=blend,
                    order=order,
                    times=t[lo : hi + 1] if increasing else None,
                    name=label,
                )
            )
    # each segment takes its share of the file's time (of the path's length without times,
    # or when a segment's samples share one time)
    share = np.diff(t[bounds])
    if not (own > 0 and np.all(share > 0)):
        share = np.array([p.length for p in pieces])
    durations = duration * share / share.sum()
    for i, d in enumerate(durations):  # a segment's share, named as the user's duration
        with field_prefix(""):
            check_duration(d, name=f"trajectory.duration (segment {i + 1} of {durations.size})")
    timed = [PathRestToRest(p, d) for p, d in zip(pieces, durations, strict=True)]
    text = (
        f"path fitted to {q.shape[0]} samples of {source} (largest deviation "
        f"{max(p.deviation for p in pieces):.2g} rad, tolerance {tol:g}"
    )
    if own > 0:
        text += _repeats(t)
    breaks = [b for p in pieces for b in p.breaks]
    if breaks:
        text += f"; {len(breaks)} break(s) blended within {blend:g}, first at {breaks[0].where()}"
    rough = max(p.roughness for p in pieces)
    if rough > 1.01:
        text += (
            f"; noisy samples: their polyline is {100 * (rough - 1):.3g} % longer than the "
            "arc length used"
        )
    checked = min(p.checked for p in pieces)
    if checked < order - 1:
        text += "; too few or noisy samples to look for " + (
            "breaks beyond corners" if checked else "breaks"
        )
    if len(timed) == 1:
        return timed[0], text + "), timed rest to rest (degree-9 law)"
    where = ", ".join(f"{x:.4g}" for x in t[bounds[1:-1]])
    return PathChain(tuple(timed)), text + (
        f"), split where it stops or reverses (t = {where} s) into {len(timed)} segments, "
        "each timed rest to rest (degree-9 law)"
    )


def _repeats(t: np.ndarray) -> str:
    """Words on the samples that repeat the time before them ("" for none)."""
    repeats = np.flatnonzero(np.diff(t) == 0)
    if not repeats.size:
        return ""
    return (
        f"; {repeats.size} sample(s) repeat the time before them (first at t = "
        f"{t[repeats[0]]:.4g} s), used for the geometry only"
    )


def _stops(q: np.ndarray, t: np.ndarray | None) -> np.ndarray:
    """:func:`path_stops` of the samples, its rests found from the samples of distinct
    times (it looks for rests only in strictly increasing times; the files' times never
    decrease, but a repeated sample repeats its time)."""
    if t is None:
        return path_stops(q)
    first = np.flatnonzero(np.r_[True, np.diff(t) > 0])  # the first sample of each time
    return first[path_stops(q[first], t[first])]


def _spline(
    table: dict,
    robot: ElasticRobot,
    base: Path,
    factor: np.ndarray,
    need: Any,
    skip: dict[str, str],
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
        data, note = _without(read_samples(base / value, "trajectory.waypoints"), skip)
        times = _waypoint_times(data)
        pts = data.in_model_order(robot.joint_names, name="trajectory.waypoints")
        where = f" of {data.source}{note}"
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


def _waypoint_times(data: Samples) -> np.ndarray:
    """The times of a waypoints file: at least 2, strictly increasing (the spline's check
    would name trajectory.times, a field the job does not give with a file)."""
    t = data.times
    name = "trajectory.waypoints"
    if t.size < 2:
        raise fail(name, "at least 2 waypoints", f"{t.size} in {data.source}")
    check_steps(name, t, data.source, strict=True, what="waypoints")  # the reader: no decrease
    return t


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


def read_positions(value: object, robot: ElasticRobot) -> PositionBounds:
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


def read_limits(table: dict, robot: ElasticRobot) -> tuple[Limit, ...]:
    out: list[Limit] = []
    kinds = tuple(KINDS)
    for kind, value in table.items():
        name = f"limits.{kind}"
        if kind not in KINDS:
            raise JobFileError(
                f"{name}: unknown limit kind{_choices.did_you_mean(kind, kinds)}; expected one of "
                + ", ".join(kinds),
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
