"""Readers of sampled joint positions: CSV, .npy, .npz and ROS (YAML, bags) files.

File conventions (shared with the writers of :mod:`dynscale.io`):

- CSV: an optional header ``t,<joint name>,...``; a bare joint name is a position column,
  columns ``dq:<joint name>`` and ``ddq:<joint name>`` are the joint's velocity and
  acceleration (read when every joint has one), other ``<quantity>:<joint name>`` columns
  (quantity one of :data:`DERIVED_COLUMNS`) are ignored, any other name is refused as an
  unknown joint. Without a header the columns after the time are the model's joints in order.
- NPZ: arrays ``t`` (samples,), ``q`` (samples, joints), optionally ``dq`` and ``ddq``
  (like ``q``) and ``joint_names`` (joints,) of str.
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
from collections.abc import Collection, Sequence
from dataclasses import dataclass, replace
from decimal import Decimal, InvalidOperation
from pathlib import Path

import numpy as np

from .fields import JobFileError, fail, file_path

__all__ = [
    "DERIVED_COLUMNS",
    "ROS_SUFFIXES",
    "TIME_NAMES",
    "Samples",
    "check_names",
    "from_first",
    "read_samples",
]

#: Quantities of ``<quantity>:<joint>`` columns that are no positions (writers add them):
#: the arrays of :data:`dynscale.motion.MOTION_ARRAYS` but q (a test checks it; not imported,
#: so that reading samples does not load the dynamics). Velocities and accelerations are read.
DERIVED_COLUMNS = ("dq", "ddq", "d3q", "d4q", "theta", "dtheta", "u", "spring_torque")
#: Names accepted for the time column of a CSV header and the time array of an .npz.
TIME_NAMES = ("t", "time", "times")
#: Suffixes read by :mod:`dynscale.io.ros` (a ROS 2 bag may also be a folder).
ROS_SUFFIXES = (".yaml", ".yml", ".bag", ".db3", ".mcap")


@dataclass(frozen=True, eq=False)
class Samples:
    """Sampled joint positions as read from a file, in the file's joint order.

    Attributes
    ----------
    times : ndarray, shape (samples,)
        s, from 0: the time since the first sample, finite and never decreasing.
    positions : ndarray, shape (samples, joints)
        In the file's units and joint order.
    joint_names : tuple of str, or None
        The file's joint names, None when the file names none.
    source : str
        The file (and topic, message) they came from, for messages.
    offset : float
        The first time in the file, s, which ``times`` are counted from.
    rates : tuple of ndarray
        The time derivatives q̇, q̈ (and q⁽³⁾, q⁽⁴⁾) like ``positions``, as far as the file
        gives them for every joint (dynscale's own CSV and NPZ exports: all four; ROS
        ``velocities`` and ``accelerations``: two); () when it gives fewer than two.
    """

    times: np.ndarray
    positions: np.ndarray
    joint_names: tuple[str, ...] | None
    source: str
    offset: float = 0.0
    rates: tuple[np.ndarray, ...] = ()

    @property
    def velocities(self) -> np.ndarray | None:
        """q̇ as given by the file, or None."""
        return self.rates[0] if self.rates else None

    @property
    def accelerations(self) -> np.ndarray | None:
        """q̈ as given by the file, or None."""
        return self.rates[1] if self.rates else None

    def rates_in_model_order(
        self, names: Sequence[str], *, name: str = "samples"
    ) -> tuple[np.ndarray, ...]:
        """:attr:`rates` as columns in the order of the model's joint ``names`` (as
        :meth:`in_model_order`)."""
        return tuple(
            replace(self, positions=d).in_model_order(names, name=name) for d in self.rates
        )

    def timing_hint(self) -> str:
        """Why a fit may see noise in times of a large offset (absolute timestamps), or "".

        As 64-bit floats, times near 1.7e9 s (UNIX times) resolve 2.4e-7 s: jitter of 5e-5
        of a 5 ms step, enough to drown the fourth derivative. Exact text or integer
        nanoseconds keep it; floats do not, so the hint is given from 1e-8 of the step on.
        """
        steps = np.diff(self.times)
        step = float(steps[steps > 0].min()) if (steps > 0).any() else 0.0
        rounding = float(np.spacing(abs(self.offset)))
        if step == 0.0 or rounding <= 1e-8 * step:
            return ""
        return (
            f" (the times of {self.source} start at {self.offset:.10g} s, absolute "
            f"timestamps: stored as 64-bit floats they resolve only {rounding:.2g} s, "
            f"{rounding / step:.2g} of the {step:.3g} s step; write the time since the first "
            "sample, or exact decimals or nanoseconds)"
        )

    def in_model_order(self, names: Sequence[str], *, name: str = "samples") -> np.ndarray:
        """Positions as columns in the order of the model's joint ``names``.

        Named columns are matched by name in any order; unknown and missing names are
        refused, naming them. Unnamed columns must be the model's joints in order.
        """
        n = len(names)
        q = self.positions
        if self.joint_names is None:
            if q.ndim != 2 or q.shape[1] != n:
                got = q.shape[1] if q.ndim == 2 else 1
                raise fail(
                    name, f"{n} joint columns after the time column", f"{got} in {self.source}"
                )
            return q
        unknown = [j for j in self.joint_names if j not in names]
        if unknown:
            raise fail(
                name,
                "joint names of the model (" + ", ".join(names) + ")",
                "unknown joint " + ", ".join(map(repr, unknown)) + f" in {self.source}",
            )
        lacking = [j for j in names if j not in self.joint_names]
        if lacking:
            raise fail(
                name,
                "a column for every joint of the model",
                "none for " + ", ".join(map(repr, lacking)) + f" in {self.source}",
            )
        order = [self.joint_names.index(j) for j in names]
        return q[:, order]

    def without(self, joints: Collection[str]) -> tuple[Samples, tuple[str, ...]]:
        """These samples without the columns of ``joints``, and the names dropped (in the
        file's order); unnamed columns are kept."""
        if self.joint_names is None:
            return self, ()
        keep = [i for i, j in enumerate(self.joint_names) if j not in joints]
        if len(keep) == len(self.joint_names):
            return self, ()
        dropped = tuple(j for j in self.joint_names if j in joints)
        names = tuple(self.joint_names[i] for i in keep)
        rates = tuple(d[:, keep] for d in self.rates)
        return replace(
            self, positions=self.positions[:, keep], joint_names=names, rates=rates
        ), dropped


def from_first(
    name: str,
    times: np.ndarray,
    positions: np.ndarray,
    names: tuple[str, ...] | None,
    source: str,
    *,
    exact: np.ndarray | None = None,
    rates: Sequence[np.ndarray] = (),
) -> Samples:
    """:class:`Samples` with the times checked (a 1-D array, finite, never decreasing) and
    counted from the first; ``exact`` are those times since the first, computed
    exactly (from text or integers) by the reader, when it could. ``rates`` are the first
    time derivatives the file gives, checked like the positions; an even number of them is
    kept (2 or 4: a Hermite interpolation of odd degree matches them at both ends)."""
    t = np.asarray(times, dtype=float)
    q = np.asarray(positions, dtype=float)  # its shape is checked by the fit
    if t.ndim != 1 or t.size == 0:
        raise fail(name, "one time per sample", f"times of shape {t.shape} in {source}")
    bad = ~np.isfinite(t)
    if bad.any():
        i = int(np.argmax(bad))
        raise fail(name, "finite times", f"t = {t[i]} at sample {i + 1} of {source}")
    back = np.diff(t) < 0
    if back.any():
        i = int(np.argmax(back))
        raise fail(
            name,
            "times that never decrease",
            f"t = {t[i]:.10g} s then {t[i + 1]:.10g} s at samples {i + 1} and {i + 2} of {source}",
        )
    since = exact if exact is not None else t - t[0]
    kept = list(rates)[: 2 * (min(len(rates), 4) // 2)]
    given = tuple(_like(name, d, q, RATE_NAMES[k], source) for k, d in enumerate(kept))
    return Samples(since, q, names, source, float(t[0]), given)


#: The time derivatives a file may give, in order, as its CSV columns and NPZ arrays name them.
RATES = ("dq", "ddq", "d3q", "d4q")
RATE_NAMES = ("velocities", "accelerations", "jerks", "snaps")


def _like(name: str, values: np.ndarray, q: np.ndarray, what: str, source: str) -> np.ndarray:
    """Derivatives of the positions ``q``: finite, one per position."""
    arr = np.asarray(values, dtype=float)
    if arr.shape != q.shape:
        raise fail(name, f"{what} shaped like the positions {q.shape}", f"{arr.shape} in {source}")
    bad = ~np.isfinite(arr)
    if bad.any():
        i = int(np.argwhere(bad)[0][0])
        raise fail(name, f"finite {what}", f"{arr[bad][0]} at sample {i + 1} of {source}")
    return arr


def check_names(name: str, names: Sequence[str], source: str) -> tuple[str, ...]:
    out = tuple(names)
    bad = [j for j in out if not j.strip()]
    if bad:
        raise fail(name, "a name for every joint", f"an empty joint name in {source}")
    seen = {j for j in out if out.count(j) > 1}
    if seen:
        raise fail(name, "each joint named once", "repeated " + ", ".join(map(repr, sorted(seen))))
    return out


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
        from .ros import read_ros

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
            names = check_names(name, [str(x) for x in raw], path.name)
            if q.ndim != 2 or q.shape[1] != len(names):
                raise fail(
                    name,
                    f"q with one column per joint name ({len(names)})",
                    f"q of shape {q.shape} in {path.name}",
                )
    return from_first(name, t, q, names, path.name, rates=rates)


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
