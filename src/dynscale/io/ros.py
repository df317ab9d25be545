"""ROS trajectories without ROS: JointTrajectory messages from YAML and from bags.

Reads ``trajectory_msgs/msg/JointTrajectory`` (or the ``joint_trajectory`` of MoveIt's
``moveit_msgs/msg/RobotTrajectory``): the joint names, and ``time_from_start`` and
``positions`` of every point.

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
from .sampled import Samples, check_names, from_first

__all__ = ["TRAJECTORY_MSG_TYPES", "read_ros"]

#: Message types whose trajectories are read.
TRAJECTORY_MSG_TYPES = ("trajectory_msgs/msg/JointTrajectory", "moveit_msgs/msg/RobotTrajectory")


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


def _from_message(msg: Any, name: str, source: str) -> Samples:
    """Samples of a JointTrajectory or RobotTrajectory (dict or deserialized message)."""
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
    exact = None
    if all(isinstance(ns, int) for ns in stamps):  # nanoseconds since the first, exactly
        exact = np.array([_seconds(ns - stamps[0]) for ns in stamps])
    times = np.array([_seconds(ns) for ns in stamps])
    return from_first(name, times, q, joints, source, exact=exact, rates=given)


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
        # libyaml's parser where PyYAML has it: 6 times faster than the pure-Python one
        loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
        alias = _first_alias(yaml, text, loader)
        docs = [] if alias else [d for d in yaml.load_all(text, Loader=loader) if d is not None]
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as e:
        first = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise fail(name, "a readable YAML file", f"{path.name} ({first})") from e
    if alias is not None:
        raise fail(
            name,
            "YAML without aliases (a message needs none; nested ones expand without bound)",
            f"the alias *{alias.anchor} on line {alias.start_mark.line + 1} of {path.name}",
        )
    if not docs:
        raise fail(
            name, "a JointTrajectory or RobotTrajectory message", f"an empty file {path.name}"
        )
    if message >= len(docs):
        raise fail(
            _sibling(name, "message"),
            f"an index below {len(docs)} (the messages in {path.name})",
            str(message),
        )
    doc = docs[message]
    if not isinstance(doc, Mapping):
        raise fail(name, "a message (a YAML mapping)", f"{kind_of(doc)} in {path.name}")
    source = path.name if len(docs) == 1 else f"{path.name}, message {message}"
    return _from_message(doc, name, source)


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
            topics = sorted({c.topic for c in conns})
            every = sorted({c.topic for c in reader.connections})
            chosen = _topic(_sibling(name, "topic"), topic, topics, every)
            conns = [c for c in conns if c.topic == chosen]
            count = 0
            for conn, _, raw in reader.messages(connections=conns):
                if count == message:
                    msg = reader.deserialize(raw, conn.msgtype)
                    return _from_message(msg, name, f"{path.name}, {chosen}, message {message}")
                count += 1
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
