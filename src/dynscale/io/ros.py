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

from .fields import JobFileError, fail, kind_of
from .samples import Samples, check_names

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
    path = Path(path)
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


def _duration(name: str, value: Any, where: str) -> float:
    """Seconds of a builtin_interfaces/Duration, as a dict (YAML) or a message object."""
    get = value.get if isinstance(value, Mapping) else lambda k: getattr(value, k, None)
    sec = get("sec") if get("sec") is not None else get("secs")
    nsec = get("nanosec") if get("nanosec") is not None else get("nsecs")
    if sec is None and nsec is None:
        raise fail(name, "time_from_start with sec and nanosec", f"{kind_of(value)} {where}")
    try:
        return float(sec or 0) + 1e-9 * float(nsec or 0)
    except (TypeError, ValueError) as e:
        raise fail(name, "time_from_start in numbers", f"{kind_of(value)} {where}") from e


def _field(msg: Any, key: str) -> Any:
    return msg.get(key) if isinstance(msg, Mapping) else getattr(msg, key, None)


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
    names = tuple(str(j) for j in names)
    if len(points) == 0:
        raise fail(name, "trajectory points", f"none in {source}")
    times = np.empty(len(points))
    q = np.empty((len(points), len(names)))
    for i, point in enumerate(points):
        where = f"at point {i} of {source}"
        times[i] = _duration(name, _field(point, "time_from_start"), where)
        pos = _field(point, "positions")
        try:
            row = np.asarray(pos, dtype=float)
        except (TypeError, ValueError) as e:
            raise fail(name, "numbers as positions", f"{kind_of(pos)} {where}") from e
        if row.shape != (len(names),):
            raise fail(
                name,
                f"{len(names)} positions per point (one per joint name)",
                f"{row.size} {where}",
            )
        q[i] = row
    return Samples(times, q, check_names(name, names, source), source)


def _read_yaml(path: Path, name: str, message: int) -> Samples:
    try:
        import yaml
    except ImportError as e:
        raise JobFileError(
            f"{name}: reading {path.name} needs PyYAML (pip install 'dynscale[ros]')", field=name
        ) from e
    try:
        with path.open(encoding="utf-8") as f:
            # libyaml's parser where PyYAML has it: 6 times faster than the pure-Python one
            loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
            docs = [d for d in yaml.load_all(f, Loader=loader) if d is not None]
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as e:
        first = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise fail(name, "a readable YAML file", f"{path.name} ({first})") from e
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
            for i, (conn, _, raw) in enumerate(reader.messages(connections=conns)):
                if i == message:
                    msg = reader.deserialize(raw, conn.msgtype)
                    return _from_message(msg, name, f"{path.name}, {chosen}, message {message}")
            count = i + 1 if conns else 0
    except JobFileError:
        raise
    except Exception as e:  # rosbags raises its own error classes for unreadable bags
        raise fail(name, "a readable ROS bag", f"{path.name} ({e})") from e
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
