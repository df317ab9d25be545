"""Readers of sampled joint positions: CSV, .npy, .npz and ROS (YAML, bags) files.

File conventions (shared with the writers of :mod:`dynscale.io`):

- CSV: an optional header ``t,<joint name>,...``; a bare joint name is a position column,
  columns ``dq:<joint name>`` and ``ddq:<joint name>`` are the joint's velocity and
  acceleration (read when every joint has one), other ``<quantity>:<joint name>`` columns
  (quantity one of :data:`DERIVED_COLUMNS`) are ignored, any other name is refused as an
  unknown joint. Without a header the columns after the time are the model's joints in order.
- NPZ: arrays ``t`` (samples,), ``q`` (samples, joints), optionally ``dq`` and ``ddq``
  (like ``q``) and ``joint_names`` (joints,) of str (or of UTF-8 bytes, dtype "S").
- NPY: one array (samples, 1 + joints), time first, joints in model order.
- ROS: see :mod:`dynscale.io.ros`.

Times are counted from the first sample: absolute timestamps (UNIX times such as 1.7e9 s)
are read as the time since the first one, subtracted exactly where the file holds exact
values (decimal text in a CSV, integer seconds and nanoseconds in ROS). A CSV may start with
the UTF-8 byte order mark that spreadsheets write.

Examples
--------
>>> import tempfile
>>> from pathlib import Path
>>> with tempfile.TemporaryDirectory() as folder:
...     path = Path(folder, "s.csv")
...     _ = path.write_text("t,b,dq:a,a\\n0,1,0,3\\n1,2,0,4\\n")
...     samples = read_samples(path)
>>> samples.joint_names
('b', 'a')
>>> samples.in_model_order(("a", "b")).tolist()
[[3.0, 1.0], [4.0, 2.0]]
"""

from __future__ import annotations

import csv
from decimal import Decimal, InvalidOperation
from pathlib import Path

import numpy as np

from .fields import JobFileError, fail, file_path
from .ros import read_ros
from .sampled import RATES, Samples, check_names, from_first

__all__ = ["DERIVED_COLUMNS", "ROS_SUFFIXES", "TIME_NAMES", "read_samples"]

#: Quantities of ``<quantity>:<joint>`` columns that are no positions (writers add them):
#: the arrays of :data:`dynscale.motion.MOTION_ARRAYS` but q (a test checks it; not imported,
#: so that reading samples does not load the dynamics). Velocities and accelerations are read.
DERIVED_COLUMNS = ("dq", "ddq", "d3q", "d4q", "theta", "dtheta", "u", "spring_torque")
#: Names accepted for the time column of a CSV header and the time array of an .npz.
TIME_NAMES = ("t", "time", "times")
#: Suffixes read by :mod:`dynscale.io.ros` (a ROS 2 bag may also be a folder).
ROS_SUFFIXES = (".yaml", ".yml", ".bag", ".db3", ".mcap")


def read_samples(
    path: str | Path,
    name: str = "samples",
    *,
    topic: str | None = None,
    message: int = 0,
) -> Samples:
    """Read sampled joint positions from a .csv, .txt, .npy, .npz or ROS file.

    Parameters
    ----------
    path : str or Path
    name : str
        Field name for messages, e.g. ``"trajectory.file"``.
    topic, message : optional
        For ROS bags: the topic (default: the only trajectory topic) and the message index.

    Returns
    -------
    Samples

    Raises
    ------
    JobFileError
        For a missing or unreadable file, or one that breaks the conventions above.
    """
    path = file_path(name, path, "a file of samples")
    suffix = path.suffix.lower()
    if suffix in ROS_SUFFIXES or path.is_dir():
        return read_ros(path, name, topic=topic, message=message)
    if topic is not None or message != 0:
        head = name.rpartition(".")[0]
        field = f"{head}.topic" if topic is not None else f"{head}.message"
        raise fail(
            field.lstrip("."),
            "it only for ROS files (.yaml, .bag, .db3, .mcap, a ROS 2 bag folder)",
            f"{path.name}",
        )
    if not path.is_file():
        raise fail(name, "a readable file of samples", f"{str(path)!r}, which does not exist")
    try:
        if suffix == ".npy":
            return _read_npy(path, name)
        if suffix == ".npz":
            return _read_npz(path, name)
        if suffix in (".csv", ".txt"):
            return _read_csv(path, name)
    except JobFileError:
        raise
    except (OSError, ValueError, TypeError, UnicodeDecodeError) as e:
        raise fail(name, "a readable file of samples", f"{str(path)!r} ({e})") from e
    raise fail(
        name,
        "a .csv, .npy or .npz file",
        f"{str(path)!r} (or a ROS file: .yaml, .bag, .db3, .mcap, or a ROS 2 bag folder)",
    )


def _read_npy(path: Path, name: str) -> Samples:
    arr = np.load(path, allow_pickle=False)
    if arr.ndim != 2 or arr.shape[1] < 2:
        raise fail(
            name,
            "an array of shape (samples, 1 + joints): time, then joints",
            f"shape {arr.shape}",
        )
    return from_first(name, arr[:, 0], arr[:, 1:], None, path.name)


def _read_npz(path: Path, name: str) -> Samples:
    with np.load(path, allow_pickle=False) as data:
        keys = set(data.files)
        tkey = next((k for k in TIME_NAMES if k in keys), None)
        if tkey is None or "q" not in keys:
            raise fail(
                name,
                "arrays 't' (times) and 'q' (positions) in the .npz",
                f"arrays {sorted(keys)}",
            )
        t, q = data[tkey].astype(float), data["q"].astype(float)
        count = next((k for k, r in enumerate(RATES) if r not in keys), len(RATES))
        rates = [data[r].astype(float) for r in RATES[:count]]
        names = None
        if "joint_names" in keys:
            raw = data["joint_names"]
            if raw.dtype.kind not in "US" or raw.ndim != 1:
                raise fail(
                    name,
                    "joint_names as a 1-D array of strings in the .npz",
                    f"dtype {raw.dtype} and shape {raw.shape}",
                )
            names = check_names(name, _texts(name, raw, path), path.name)
            if q.ndim != 2 or q.shape[1] != len(names):
                raise fail(
                    name,
                    f"q with one column per joint name ({len(names)})",
                    f"q of shape {q.shape} in {path.name}",
                )
    return from_first(name, t, q, names, path.name, rates=rates)


def _texts(name: str, raw: np.ndarray, path: Path) -> list[str]:
    """The joint names of an .npz as str: bytes (``dtype="S"``, as Python 2 and some
    writers store text) decoded as UTF-8, not shown as ``"b'joint1'"``."""
    if raw.dtype.kind == "U":
        return [str(x) for x in raw]
    out = []
    for x in raw:
        try:
            out.append(bytes(x).decode("utf-8"))
        except UnicodeDecodeError as e:
            raise fail(
                name, "joint_names as UTF-8 text in the .npz", f"{bytes(x)!r} in {path.name}"
            ) from e
    return out


#: A CSV header: the position columns, their joint names, and the columns of the rates it
#: gives for every joint (dq, ddq, ...: as far as every joint has one), in that joint order.
Header = tuple[list[int], tuple[str, ...], list[list[int]]]


def _header(name: str, cells: list[str], path: Path, lineno: int) -> Header:
    """The position columns of a CSV header, their joint names and derivative columns."""
    where = f"on line {lineno} of {path.name}"
    numeric = [c for c in cells if _is_float(c)]
    if numeric or cells[0].lower() not in TIME_NAMES:
        raise fail(
            name,
            "a header of names 't,<joint name>,...' (or no header)",
            f"{','.join(cells)!r} {where}",
        )
    columns, names = [], []
    derivs: dict[str, dict[str, int]] = {r: {} for r in RATES}
    for i, cell in enumerate(cells[1:], start=1):
        quantity, sep, joint = cell.partition(":")
        if sep and quantity in DERIVED_COLUMNS:
            if quantity in derivs:
                derivs[quantity][joint] = i
            continue
        columns.append(i)
        names.append(cell)
    if not names:
        raise fail(name, "at least one joint position column", f"none in the header {where}")
    joints = check_names(name, names, path.name)
    rates = []
    for found in derivs.values():
        if not set(joints) <= found.keys():
            break
        rates.append([found[j] for j in joints])
    return columns, joints, rates


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _since_first(cells: list[str]) -> np.ndarray | None:
    """Times since the first from their decimal text, exactly (a float of 1.7e9 keeps only
    2.4e-7 s); None where the text is no plain decimal (e.g. "nan")."""
    try:
        values = [Decimal(c) for c in cells]
    except InvalidOperation:
        return None
    if not all(v.is_finite() for v in values):
        return None
    first = values[0]
    return np.array([float(v - first) for v in values])


def _read_csv(path: Path, name: str) -> Samples:
    fast = _plain_csv(path, name)
    if fast is not None:
        return fast
    rows: list[list[float]] = []
    stamps: list[str] = []  # the time column as written
    width = None
    header: Header | None = None
    # utf-8-sig: the byte order mark a spreadsheet writes first is no part of the header
    with path.open(newline="", encoding="utf-8-sig") as f:
        for lineno, row in enumerate(csv.reader(f), start=1):
            cells = [c.strip() for c in row]
            if not cells or not any(cells) or cells[0].startswith("#"):
                continue
            try:
                values = [float(c) for c in cells]
            except ValueError:
                if not rows and width is None:  # the header line
                    width = len(cells)
                    header = _header(name, cells, path, lineno)
                    continue
                raise fail(
                    name, "numbers in every column", f"{row!r} on line {lineno} of {path.name}"
                ) from None
            if width is None:
                width = len(values)
            if len(values) != width:
                raise fail(
                    name,
                    f"{width} columns on every line",
                    f"{len(values)} on line {lineno} of {path.name}",
                )
            rows.append(values)
            stamps.append(cells[0])
    if not rows:
        raise fail(name, "samples in the CSV file", f"no data lines in {path.name}")
    return _csv_samples(np.array(rows), stamps, header, path, name)


def _plain_csv(path: Path, name: str) -> Samples | None:
    """A plain CSV file (no quotes, one width) parsed by numpy's C reader, 30 times faster
    than the line-by-line reading; None for anything else, which that reading then reads or
    refuses with the line that is wrong."""
    try:
        text = path.read_text(encoding="utf-8-sig")  # as the line-by-line reading
    except (OSError, UnicodeDecodeError):
        return None
    if '"' in text:
        return None
    every = text.splitlines()
    # the lines the line-by-line reading skips: blank, empty cells only, comments
    lines = [ln for ln in every if ln.replace(",", "").strip() and not ln.lstrip().startswith("#")]
    if not lines:
        return None
    header = None
    cells = [c.strip() for c in lines[0].split(",")]
    if not all(_is_float(c) for c in cells):
        header = _header(name, cells, path, every.index(lines[0]) + 1)
        lines = lines[1:]
        if not lines:
            return None
    try:
        arr = np.loadtxt(lines, delimiter=",", dtype=float, ndmin=2, comments=None)
    except ValueError:
        return None
    if arr.shape[1] != len(cells):
        return None
    # the time column as written, for times counted exactly from the first
    stamps = [ln.split(",", 1)[0].strip() for ln in lines] if arr[0, 0] != 0 else []
    return _csv_samples(arr, stamps, header, path, name)


def _csv_samples(
    arr: np.ndarray,
    stamps: list[str],
    header: Header | None,
    path: Path,
    name: str,
) -> Samples:
    """The samples of a CSV file's rows (samples, columns), its time column as written
    (needed only when it does not start at 0) and its header (with q̇ and q̈ where it names
    them for every joint)."""
    if arr.shape[1] < 2:
        raise fail(name, "a time column and one column per joint", "1 column")
    exact = _since_first(stamps) if arr[0, 0] != 0 else None
    if header is None:
        return from_first(name, arr[:, 0], arr[:, 1:], None, path.name, exact=exact)
    columns, names, rates = header
    given = [arr[:, c] for c in rates]
    return from_first(name, arr[:, 0], arr[:, columns], names, path.name, exact=exact, rates=given)
