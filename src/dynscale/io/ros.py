"""ROS trajectories without ROS: JointTrajectory messages from YAML and from bags.

Reads ``trajectory_msgs/msg/JointTrajectory`` (or the ``joint_trajectory`` of MoveIt's
``moveit_msgs/msg/RobotTrajectory``): the joint names, and ``time_from_start`` and
``positions`` of every point, and their ``velocities`` and ``accelerations`` where every
point gives them. A JointTrajectoryPoint has no jerk or snap: dynscale's exports give them
in a jerk message, a JointTrajectory of the same joints and times whose ``header.frame_id``
is :data:`JERK_FRAME`, positions the jerk q⁽³⁾ and velocities the snap q⁽⁴⁾: in a YAML file
the document right after the message, in a bag the message of the same index on the topic
``<topic>/jerk`` (:data:`JERK_SUFFIX`; not counted as a trajectory topic of its own).

- YAML, as ``ros2 topic echo`` (or ``rostopic echo``) prints it: one or more documents
  separated by ``---``; ``message`` selects one (default 0). Needs PyYAML.
- Bags, with the pure-Python ``rosbags`` library: ROS 1 ``.bag``, ROS 2 folders (sqlite3
  ``.db3`` or ``.mcap``) and bare ``.mcap`` files; ``topic`` selects the topic (default: the
  only topic of one of these types) and ``message`` the message on it (default 0).

Examples
--------
>>> import tempfile
>>> from pathlib import Path
>>> text = '''
... joint_names: [joint2, joint1]
... points:
... - positions: [0.0, 1.0]
...   time_from_start: {sec: 0, nanosec: 0}
... - positions: [0.5, 2.0]
...   time_from_start: {sec: 0, nanosec: 500000000}
... '''
>>> with tempfile.TemporaryDirectory() as folder:
...     path = Path(folder, "traj.yaml")
...     _ = path.write_text(text)
...     samples = read_ros(path)
>>> samples.joint_names, samples.times.tolist()
(('joint2', 'joint1'), [0.0, 0.5])
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .fields import JobFileError, fail, file_path, is_number, kind_of
from .ros_yaml import LIST_FIELDS, PointTable, fast_messages
from .sampled import Samples, check_names, from_first

__all__ = ["JERK_FRAME", "JERK_SUFFIX", "TRAJECTORY_MSG_TYPES", "read_ros"]

#: Message types whose trajectories are read.
TRAJECTORY_MSG_TYPES = ("trajectory_msgs/msg/JointTrajectory", "moveit_msgs/msg/RobotTrajectory")
#: ``header.frame_id`` of a jerk message (see the module docstring).
JERK_FRAME = "dynscale/jerk"
#: A bag's topic of the jerk message of a trajectory topic: the trajectory's topic + this.
JERK_SUFFIX = "/jerk"


def read_ros(
    path: str | Path, name: str = "samples", *, topic: str | None = None, message: int = 0
) -> Samples:
    """Read one JointTrajectory (or RobotTrajectory) message from a YAML file or a bag.

    Parameters
    ----------
    path : str or Path
        ``.yaml``/``.yml``, ``.bag``, ``.mcap``, a ROS 2 bag folder, or the ``.db3`` in one.
    name : str
        Field name for messages.
    topic : str, optional
        Bags only: the topic; default the only trajectory topic of the bag.
    message : int
        Index of the message (YAML document, or message on the topic), from 0.

    Returns
    -------
    Samples
    """
    path = file_path(name, path, "a ROS file")
    if not path.exists():
        raise fail(name, "a readable ROS file", f"{str(path)!r}, which does not exist")
    if isinstance(message, bool) or not isinstance(message, int) or message < 0:
        raise fail(_sibling(name, "message"), "an index >= 0", kind_of(message))
    if path.suffix.lower() in (".yaml", ".yml"):
        if topic is not None:
            raise fail(_sibling(name, "topic"), "no topic for a YAML file", repr(topic))
        return _read_yaml(path, name, message)
    return _read_bag(path, name, topic, message)


def _sibling(name: str, key: str) -> str:
    """The field next to ``name``: trajectory.file -> trajectory.topic."""
    head, dot, _ = name.rpartition(".")
    return f"{head}.{key}" if dot else key


def _field(msg: Any, key: str) -> Any:
    return msg.get(key) if isinstance(msg, Mapping) else getattr(msg, key, None)


def _is_message(value: Any) -> bool:
    """A YAML mapping or a deserialized message object (not a number, string or list)."""
    return isinstance(value, Mapping) or hasattr(value, "__dataclass_fields__")


#: Largest |time_from_start| read, ns (an int64 of nanoseconds, as ROS stores it).
_MAX_NS = 2**63


def _nanoseconds(name: str, value: Any, where: str) -> int | float:
    """Nanoseconds of a builtin_interfaces/Duration (sec and nanosec; ROS 1: secs, nsecs),
    an exact int when both are integers."""
    if not _is_message(value):
        raise fail(name, "time_from_start with sec and nanosec", f"{kind_of(value)} {where}")
    sec = _field(value, "sec") if _field(value, "sec") is not None else _field(value, "secs")
    nsec = (
        _field(value, "nanosec") if _field(value, "nanosec") is not None else _field(value, "nsecs")
    )
    if sec is None and nsec is None:
        raise fail(name, "time_from_start with sec and nanosec", f"neither {where}")
    parts = [0 if x is None else int(x) if isinstance(x, np.integer) else x for x in (sec, nsec)]
    for part in parts:
        if not is_number(part):
            raise fail(name, "time_from_start in numbers", f"{kind_of(part)} {where}")
    if all(isinstance(x, int) for x in parts):
        ns: int | float = int(parts[0]) * 10**9 + int(parts[1])
    else:
        try:
            ns = float(parts[0]) * 1e9 + float(parts[1])
        except OverflowError:  # an integer beyond a double, beside a float
            ns = float("inf")
    if not abs(ns) < _MAX_NS:  # also NaN
        raise fail(name, "time_from_start below 2^63 ns (292 years)", f"{sec!r} s {where}")
    return ns


def _seconds(ns: int | float) -> float:
    """Seconds of nanoseconds, as sec + 1e-9 nanosec (the rounding of ROS's own tools)."""
    if isinstance(ns, float):
        return ns * 1e-9
    sec, nsec = divmod(ns, 10**9)
    return float(sec) + 1e-9 * float(nsec)


def _joint_names(name: str, names: Any, source: str) -> tuple[str, ...]:
    """joint_names: a list of strings (a bare string is no list of names)."""
    if isinstance(names, str | bytes) or not isinstance(names, Sequence | np.ndarray):
        raise fail(name, "joint_names as a list of strings", f"{kind_of(names)} in {source}")
    for k, joint in enumerate(names):
        if not isinstance(joint, str):
            raise fail(
                name, "joint names as strings", f"{kind_of(joint)} at joint_names[{k}] of {source}"
            )
    return check_names(name, list(names), source)


def _positions(name: str, pos: Any, count: int, where: str, what: str = "positions") -> np.ndarray:
    """The ``what`` of a point: ``count`` numbers (no null, strings or booleans)."""
    if isinstance(pos, np.ndarray) and pos.dtype.kind in "fiu":
        row = pos.astype(float)
    elif isinstance(pos, list | tuple) and all(is_number(x) for x in pos):
        try:
            row = np.array(pos, dtype=float)
        except OverflowError:  # an integer beyond a double
            raise fail(name, f"{what} below 1.8e308", f"a larger integer {where}") from None
    else:
        bad = next((x for x in pos if not is_number(x)), None) if isinstance(pos, list) else None
        got = kind_of(pos) if bad is None else f"an array holding {kind_of(bad)}"
        raise fail(name, f"{what} as {count} numbers (one per joint name)", f"{got} {where}")
    if row.shape != (count,):
        raise fail(name, f"{count} {what} per point (one per joint name)", f"{row.size} {where}")
    return row


def _from_message(msg: Any, name: str, source: str, jerk: Any = None) -> Samples:
    """Samples of a JointTrajectory or RobotTrajectory (dict or deserialized message), with
    q⁽³⁾ and q⁽⁴⁾ of its ``jerk`` message where it has one and gives q̇ and q̈."""
    inner = _field(msg, "joint_trajectory")
    if inner is not None:
        msg = inner
    names = _field(msg, "joint_names")
    points = _field(msg, "points")
    if names is None or points is None:
        raise fail(
            name,
            "a JointTrajectory (joint_names, points) or RobotTrajectory message",
            f"fields {sorted(msg) if isinstance(msg, Mapping) else type(msg).__name__} in {source}",
        )
    joints = _joint_names(name, names, source)
    points = _table_of(points)
    if isinstance(points, PointTable):
        return _from_table(points, joints, name, source, jerk)
    if isinstance(points, str | bytes) or not isinstance(points, Sequence):
        raise fail(name, "points as a list of points", f"{kind_of(points)} in {source}")
    if len(points) == 0:
        raise fail(name, "trajectory points", f"none in {source}")
    stamps: list[int | float] = []
    q = np.empty((len(points), len(joints)))
    for i, point in enumerate(points):
        where = f"at points[{i}] of {source}"
        if not _is_message(point):
            raise fail(
                name, "a point with positions and time_from_start", f"{kind_of(point)} {where}"
            )
        at = f"at points[{i}].%s of {source}"
        stamps.append(_nanoseconds(name, _field(point, "time_from_start"), at % "time_from_start"))
        q[i] = _positions(name, _field(point, "positions"), len(joints), at % "positions")
    given = _derivatives(name, points, len(joints), source)
    if jerk is not None and given:
        given += _jerks(name, jerk, joints, stamps, source)
    exact = None
    if all(isinstance(ns, int) for ns in stamps):  # nanoseconds since the first, exactly
        exact = np.array([_seconds(ns - stamps[0]) for ns in stamps])
    times = np.array([_seconds(ns) for ns in stamps])
    return from_first(name, times, q, joints, source, exact=exact, rates=given)


def _table_of(points: Any) -> Any:
    """Deserialized points (a bag's) as a :class:`PointTable` when they are regular: integer
    times, and each list field a float array of one size for every point; else as they are
    (read point by point, with the messages for what is wrong)."""
    if isinstance(points, PointTable) or not isinstance(points, list) or not points:
        return points
    if isinstance(points[0], Mapping) or not hasattr(points[0], "time_from_start"):
        return points
    try:
        times = [p.time_from_start for p in points]
        sec = np.array([d.sec for d in times])
        nanosec = np.array([d.nanosec for d in times])
        fields = {key: [getattr(p, key) for p in points] for key in LIST_FIELDS}
    except AttributeError:
        return points
    if sec.dtype.kind not in "iu" or nanosec.dtype.kind not in "iu":
        return points
    for rows in fields.values():
        if not all(isinstance(r, np.ndarray) and r.dtype.kind == "f" for r in rows):
            return points
        if len({r.size for r in rows}) != 1:
            return points
    stamps = sec.astype(np.int64) * 10**9 + nanosec.astype(np.int64)
    return PointTable(stamps, {key: np.array(rows, dtype=float) for key, rows in fields.items()})


def _seconds_of(ns: np.ndarray) -> np.ndarray:
    """:func:`_seconds` of an array of int64 nanoseconds."""
    sec, nsec = np.divmod(ns, 10**9)
    return sec.astype(float) + 1e-9 * nsec.astype(float)


def _table_field(
    table: PointTable, key: str, count: int, name: str, where: str
) -> np.ndarray | None:
    """A list field of a :class:`PointTable`: (P, count), or None where the points give
    none (an empty list); refused for another number a point."""
    values = table.fields.get(key)
    if values is None or (values.shape[1] == 0 and key != "positions"):
        return None
    if values.shape[1] != count:
        raise fail(
            name,
            f"{count} {key} per point (one per joint name)",
            f"{values.shape[1]} at points[0].{key} of {where}",
        )
    return values


def _from_table(
    table: PointTable, joints: tuple[str, ...], name: str, source: str, jerk: Any
) -> Samples:
    """:func:`_from_message` of points read as a :class:`PointTable` (the same checks)."""
    n = len(joints)
    q = _table_field(table, "positions", n, name, source)
    if q is None:
        raise fail(
            name, f"positions as {n} numbers (one per joint name)", f"None at points[0] of {source}"
        )
    rates = [_table_field(table, key, n, name, source) for key in LIST_FIELDS[1:3]]
    given = [r for r in rates if r is not None] if all(r is not None for r in rates) else []
    if jerk is not None and given:
        given += _jerks(name, jerk, joints, table.stamps.tolist(), source)
    stamps = table.stamps
    return from_first(
        name,
        _seconds_of(stamps),
        q,
        joints,
        source,
        exact=_seconds_of(stamps - stamps[0]),
        rates=given,
    )


def is_jerk(msg: Any) -> bool:
    """Whether a message is a jerk message (its ``header.frame_id`` is :data:`JERK_FRAME`)."""
    header = _field(msg, "header") if _is_message(msg) else None
    return header is not None and _field(header, "frame_id") == JERK_FRAME


def _jerks(
    name: str, msg: Any, joints: tuple[str, ...], stamps: list[int | float], source: str
) -> list[np.ndarray]:
    """q⁽³⁾ and q⁽⁴⁾ of a jerk message: its positions and velocities, at the same joints and
    times as the trajectory's points (refused if not)."""
    where = f"the jerk message of {source}"
    names = _field(msg, "joint_names")
    points = _field(msg, "points")
    if names is None or points is None or _joint_names(name, names, where) != joints:
        raise fail(name, "a jerk message of the trajectory's joints", f"other joints in {where}")
    points = _table_of(points)
    if isinstance(points, PointTable):
        if points.stamps.tolist() != list(stamps):
            raise fail(name, "the times of the trajectory's points", f"others in {where}")
        jerks, snaps = (_table_field(points, k, len(joints), name, where) for k in LIST_FIELDS[:2])
        if jerks is None or snaps is None:
            raise fail(name, "jerks and snaps for every point", f"none in {where}")
        return [jerks, snaps]
    if isinstance(points, str | bytes) or not isinstance(points, Sequence):
        raise fail(name, "points as a list of points", f"{kind_of(points)} in {where}")
    if len(points) != len(stamps):
        raise fail(name, f"{len(stamps)} points (the trajectory's)", f"{len(points)} in {where}")
    for i, point in enumerate(points):
        at = f"at points[{i}].time_from_start of {where}"
        ns = _nanoseconds(name, _field(point, "time_from_start"), at)
        if ns != stamps[i]:
            raise fail(name, "the times of the trajectory's points", f"{ns} ns {at}")
    out = []
    for key in ("positions", "velocities"):
        rows = [
            _positions(name, _field(p, key), len(joints), f"at points[{i}].{key} of {where}", key)
            for i, p in enumerate(points)
        ]
        out.append(np.array(rows))
    return out


def _derivatives(name: str, points: Sequence[Any], count: int, source: str) -> list[np.ndarray]:
    """``velocities`` and ``accelerations`` of the points, where every point gives both in
    full (an empty list, as MoveIt writes for "not given", means none)."""
    out = []
    for key in ("velocities", "accelerations"):
        values = [_field(point, key) for point in points]
        if any(v is None or (hasattr(v, "__len__") and len(v) == 0) for v in values):
            return []
        rows = [
            _positions(name, v, count, f"at points[{i}].{key} of {source}", key)
            for i, v in enumerate(values)
        ]
        out.append(np.array(rows))
    return out


def _first_alias(yaml: Any, text: str, loader: type) -> Any:
    """The first alias event (``*name``) of a YAML text, found by parsing alone, or None.

    A message needs no alias, and a 1 kB file of nested aliases ("billion laughs") expands to
    gigabytes once its lists are built: the events are scanned before anything is built.
    """
    for event in yaml.parse(text, Loader=loader):
        if isinstance(event, yaml.AliasEvent):
            return event
    return None


def _read_yaml(path: Path, name: str, message: int) -> Samples:
    try:
        import yaml
    except ImportError as e:
        raise JobFileError(
            f"{name}: reading {path.name} needs PyYAML (pip install 'dynscale[ros]')", field=name
        ) from e
    try:
        text = path.read_text(encoding="utf-8-sig")
        # the one layout of ros2 topic echo and dynscale's export, read at once, else PyYAML
        # (libyaml's parser where it has it: 6 times faster than the pure-Python one)
        fast = fast_messages(text)
        loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
        alias = None if fast is not None or "*" not in text else _first_alias(yaml, text, loader)
        docs: list[Any] = []
        if fast is not None:
            docs = fast
        elif alias is None:
            docs = [d for d in yaml.load_all(text, Loader=loader) if d is not None]
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as e:
        first = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise fail(name, "a readable YAML file", f"{path.name} ({first})") from e
    if alias is not None:
        raise fail(
            name,
            "YAML without aliases (a message needs none; nested ones expand without bound)",
            f"the alias *{alias.anchor} on line {alias.start_mark.line + 1} of {path.name}",
        )
    # a jerk message belongs to the message before it: no message of its own
    messages: list[Any] = []
    jerks: dict[int, Any] = {}
    for doc in docs:
        if is_jerk(doc) and messages and len(messages) - 1 not in jerks:
            jerks[len(messages) - 1] = doc
        else:
            messages.append(doc)
    if not messages:
        raise fail(
            name, "a JointTrajectory or RobotTrajectory message", f"an empty file {path.name}"
        )
    if message >= len(messages):
        raise fail(
            _sibling(name, "message"),
            f"an index below {len(messages)} (the messages in {path.name})",
            str(message),
        )
    doc = messages[message]
    if not isinstance(doc, Mapping):
        raise fail(name, "a message (a YAML mapping)", f"{kind_of(doc)} in {path.name}")
    source = path.name if len(messages) == 1 else f"{path.name}, message {message}"
    return _from_message(doc, name, source, jerks.get(message))


def _bag_path(path: Path) -> Path:
    """What rosbags opens: a ROS 2 bag is a folder (its .db3 names it), an .mcap may be bare."""
    if path.suffix.lower() == ".db3":
        return path.parent
    return path


def _read_bag(path: Path, name: str, topic: str | None, message: int) -> Samples:
    try:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore
    except ImportError as e:
        raise JobFileError(
            f"{name}: reading {path.name} needs rosbags (pip install 'dynscale[ros]')", field=name
        ) from e
    bag = _bag_path(path)
    store = get_typestore(Stores.ROS2_HUMBLE)
    try:
        with AnyReader([bag], default_typestore=store) as reader:
            conns = [c for c in reader.connections if c.msgtype in TRAJECTORY_MSG_TYPES]
            found = {c.topic for c in conns}
            # a jerk topic beside its trajectory's is part of it, no trajectory of its own
            topics = sorted(t for t in found if t.removesuffix(JERK_SUFFIX) not in found - {t})
            every = sorted({c.topic for c in reader.connections})
            chosen = _topic(_sibling(name, "topic"), topic, topics, every)
            msg = _nth(reader, [c for c in conns if c.topic == chosen], message)
            if not isinstance(msg, int):
                jerk = _nth(reader, [c for c in conns if c.topic == chosen + JERK_SUFFIX], message)
                source = f"{path.name}, {chosen}, message {message}"
                return _from_message(msg, name, source, None if isinstance(jerk, int) else jerk)
            count = msg
    except JobFileError:
        raise
    except Exception as e:  # rosbags raises its own error classes for unreadable bags
        raise fail(name, "a readable ROS bag", f"{path.name} ({e})") from e
    if count == 0:
        raise fail(name, f"a trajectory message on {chosen}", f"none in {path.name}")
    raise fail(
        _sibling(name, "message"),
        f"an index below {count} (the messages on {chosen})",
        str(message),
    )


def _nth(reader: Any, conns: list, message: int) -> Any:
    """The deserialized message of index ``message`` on the connections, or (when there are
    fewer) the number of messages there."""
    if not conns:  # rosbags reads every connection for none
        return 0
    count = 0
    for conn, _, raw in reader.messages(connections=conns):
        if count == message:
            return reader.deserialize(raw, conn.msgtype)
        count += 1
    return count


def _topic(name: str, topic: str | None, found: Sequence[str], every: Sequence[str]) -> str:
    if topic is None:
        if len(found) == 1:
            return found[0]
        got = (
            "topics " + ", ".join(found)
            if found
            else "no JointTrajectory or RobotTrajectory topic (topics: "
            + (", ".join(every) or "none")
            + ")"
        )
        raise fail(name, f"one trajectory topic in the bag (or give {name})", got)
    if topic not in found:
        raise fail(
            name,
            "a JointTrajectory or RobotTrajectory topic of the bag ("
            + (", ".join(found) or "none")
            + ")",
            repr(topic),
        )
    return topic
