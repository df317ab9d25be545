"""Sweep files: a base job and what varies.

A sweep file is TOML::

    name = "stiffness"
    base = "panda.toml"              # or an inline [base] table holding a job
    combine = "grid"                 # "grid" (default), "zip", or random = {n = 100, seed = 1}
    samples = 201                    # optional: plain sampling; default: the base job's setting
    optimize = false                 # also the non-uniform time-optimal T (slow)
    models = ["elastic", "rigid"]    # optional: the base job's models
    target_time = 0.3                # optional: a cycle time to draw in figures, s
    trajectories = "motions/*.csv"   # optional: a motion library, one task per file

    [vary]
    "elasticity.stiffness" = {start = 1e3, stop = 1e5, num = 9, scale = "log"}
    "elasticity.rotor_inertia" = [0.05, 0.1, 0.2]
    "limits.torque" = {factor = [0.6, 0.8, 1.0]}

Every axis names a field of the job file by its dotted name and gives its values as a list
(numbers, per-joint arrays, strings or booleans), a range ``{start, stop, num, scale}``
(``scale`` "lin" or "log"; arrays for per-joint ranges), or ``{factor = ...}`` (a list or a
range of factors times the base job's value; "urdf" bounds are resolved first).
"""

from __future__ import annotations

import copy
import glob
import hashlib
import json
import math
import tomllib
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from .._problem import sample_count
from ..errors import InputError
from ..io.fields import JobFileError, check_keys, choice, is_number, number, string
from ..polynomials import MODELS
from .job import job_from_dict

__all__ = ["Axis", "Sweep", "SweepError", "load_sweep", "set_field", "sweep_from_dict"]

_TOP_KEYS = (
    "name",
    "description",
    "base",
    "vary",
    "combine",
    "random",
    "trajectories",
    "samples",
    "optimize",
    "models",
    "target_time",
)
COMBINES = ("grid", "zip")
SCALES = ("lin", "log")
#: Column kinds of an axis.
KINDS = ("float", "floats", "int", "str", "bool")
#: The largest number of values per axis checked by building their job before a sweep runs.
CHECK_VALUES = 64
#: The most tasks a sweep may have (a larger one is refused with its count): a billion
#: tasks of a few milliseconds each are already weeks of a large cluster.
MAX_TASKS = 10**9

#: Trajectory types read from a file, which a motion library keeps.
FILE_TYPES = ("samples", "path")

# The URDF bound each limit field's "urdf" stands for.
_URDF = {
    "limits.torque": "effortLimit",
    "limits.torque_speed.stall": "effortLimit",
    "limits.velocity": "velocityLimit",
    "limits.motor_velocity": "velocityLimit",
}


class SweepError(InputError):
    """A sweep file that cannot be run; the message names the field.

    Attributes
    ----------
    field : str or None
        Dotted name in the sweep file, e.g. ``"vary.elasticity.stiffness"``.
    """

    def __init__(self, message: str, *, field: str | None = None, path: Path | None = None):
        self.detail = message
        super().__init__(f"{path}: {message}" if path is not None else message, field=field)


def _fail(name: str, expected: str, got: object) -> SweepError:
    return SweepError(f"{name}: expected {expected}, got {got!r}", field=name)


class Grid(Sequence[Any]):
    """The values of a range ``{start, stop, num, scale}``, each computed when asked.

    A range of 10⁸ values costs a few numbers, not gigabytes. Value ``i`` is numpy's:
    ``np.linspace(start, stop, num)[i]`` (or ``np.geomspace``), the ends exactly.
    """

    def __init__(self, lo: np.ndarray, hi: np.ndarray, num: int, scale: str):
        self.lo, self.hi, self.num, self.scale = lo, hi, num, scale
        self.kind = "floats" if lo.ndim else "float"

    def __len__(self) -> int:
        return self.num

    def __getitem__(self, i: Any) -> Any:
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(self.num))]
        if not -self.num <= i < self.num:
            raise IndexError(i)
        i %= self.num
        return plain_value(self._value(i), self.kind)

    def _value(self, i: int) -> np.ndarray:
        if i == 0 or i == self.num - 1:
            return self.lo if i == 0 else self.hi
        if self.scale == "log":  # np.geomspace: 10 to the powers of np.linspace of log10s
            lo, hi = np.log10(self.lo), np.log10(self.hi)
            return np.power(10.0, i * ((hi - lo) / (self.num - 1)) + lo)
        return i * ((self.hi - self.lo) / (self.num - 1)) + self.lo

    def __iter__(self) -> Iterator[Any]:
        return (self[i] for i in range(self.num))

    def spec(self) -> dict:
        """What fixes every value (for the sweep's digest)."""
        return {
            "start": self.lo.tolist(),
            "stop": self.hi.tolist(),
            "num": self.num,
            "scale": self.scale,
        }

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Grid) and self.spec() == other.spec()

    def __hash__(self) -> int:
        return hash(canonical(self.spec()))

    def __repr__(self) -> str:
        return f"Grid({self.spec()})"


class Scaled(Sequence[Any]):
    """Factors times a base value (a ``{factor = ...}`` axis), each computed when asked."""

    def __init__(self, factors: Sequence[float], base: np.ndarray, kind: str):
        self.factors, self.base, self.kind = factors, base, kind

    def __len__(self) -> int:
        return len(self.factors)

    def __getitem__(self, i: Any) -> Any:
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(self)))]
        return plain_value(self.factors[i] * self.base, self.kind)

    def __iter__(self) -> Iterator[Any]:
        return (plain_value(f * self.base, self.kind) for f in self.factors)

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, Scaled)
            and self.factors == other.factors
            and np.array_equal(self.base, other.base)
        )

    def __hash__(self) -> int:
        return hash((len(self), self.kind))


@dataclass(frozen=True)
class Axis:
    """One varied field.

    Attributes
    ----------
    field : str
        Dotted field of the job file, e.g. ``"elasticity.stiffness"``.
    kind : {"float", "floats", "int", "str", "bool"}
        Type of each value: a number, a per-joint array of numbers, an integer (a list of
        integers only, so that integer fields such as ``samples`` can be swept), a string,
        a boolean.
    values : sequence
        The values of a list, a range or factors (already times the base value); a range's
        are computed when asked (:class:`Grid`), so its size costs no memory.
    factors : sequence of float, optional
        The factors, for a ``{factor = ...}`` axis.
    low, high : float or tuple of float, optional
        The range of a random sweep (``values`` is then empty).
    scale : {"lin", "log"}
    """

    field: str
    kind: str
    values: Sequence[Any] = ()
    factors: Sequence[float] | None = None
    low: Any = None
    high: Any = None
    scale: str = "lin"
    base: Any = None  # the base value a factor multiplies

    @property
    def is_range(self) -> bool:
        return self.low is not None

    def identity(self) -> Iterator[str]:
        """Text that fixes the axis and every value, piece by piece (for the digest)."""
        head = {
            "field": self.field,
            "kind": self.kind,
            "low": self.low,
            "high": self.high,
            "scale": self.scale,
            "base": self.base,
        }
        yield canonical(head)
        for seq in (self.factors, self.values) if self.factors is not None else (self.values,):
            if isinstance(seq, Grid):
                yield canonical(seq.spec())
            elif isinstance(seq, Scaled):
                yield canonical(seq.base.tolist())  # its factors are hashed already
            else:
                yield from (canonical(v) for v in seq)


@dataclass(frozen=True)
class Sweep:
    """A parsed sweep file; see :func:`load_sweep`.

    Attributes
    ----------
    name : str
    base : dict
        The base job as a job-file table (``base = "job.toml"`` read in).
    base_dir : Path
        Folder the base job's relative paths (URDF, trajectory files) are read from.
    axes : tuple of Axis
    combine : {"grid", "zip", "random"}
    random_n, seed : int
        Tasks and seed of a random sweep.
    samples : int or None
        Plain sampling with this many samples; None keeps the base job's setting.
    optimize : bool
    models : tuple of str
    target_time : float or None
    description : str
    path : Path or None
    """

    name: str
    base: dict
    base_dir: Path
    axes: tuple[Axis, ...]
    combine: str = "grid"
    random_n: int = 0
    seed: int = 0
    samples: int | None = None
    optimize: bool = False
    models: tuple[str, ...] = MODELS
    target_time: float | None = None
    description: str = ""
    path: Path | None = None
    library_root: Path | None = None
    digest: str = field(default="", compare=False)

    @property
    def fields(self) -> tuple[str, ...]:
        """The varied fields, in file order."""
        return tuple(a.field for a in self.axes)

    @property
    def size(self) -> int:
        """Number of tasks (a Python int: no overflow, see :data:`MAX_TASKS`)."""
        if self.combine == "random":
            return self.random_n
        if not self.axes:
            return 1
        if self.combine == "zip":
            return len(self.axes[0].values)
        return math.prod(len(a.values) for a in self.axes)

    def for_workers(self) -> Sweep:
        """This sweep without its axes' values: what a worker needs to run tasks (each task
        carries its values), small to send however long the axes are."""
        axes = tuple(
            replace(a, values=(), factors=None if a.factors is None else ()) for a in self.axes
        )
        return replace(self, axes=axes, digest=self.digest)

    def task_table(self, params: Mapping[str, Any]) -> dict:
        """The job table of one task: the base with the task's values set."""
        table = copy.deepcopy(self.base)
        for name, value in params.items():
            if name == "trajectory.file" and self.library_root is not None:
                value = str(self.library_root / value)
            set_field(table, name, value)
        return table


# -- tables and fields ---------------------------------------------------------------------


def set_field(table: dict, name: str, value: Any) -> None:
    """Set a dotted field of a job table in place, creating tables on the way."""
    parts = name.split(".")
    node = table
    for i, part in enumerate(parts[:-1]):
        nxt = node.setdefault(part, {})
        if not isinstance(nxt, dict):
            where = ".".join(parts[: i + 1])
            raise SweepError(
                f"vary.{name}: expected {where} to be a table in the base job, got a value",
                field=f"vary.{name}",
            )
        node = nxt
    node[parts[-1]] = value


def get_field(table: Mapping[str, Any], name: str) -> Any:
    """A dotted field of a job table, or None."""
    node: Any = table
    for part in name.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return None
        node = node[part]
    return node


# -- axes ----------------------------------------------------------------------------------


def _value_kind(name: str, value: object) -> str:
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int):
        return "int"
    if is_number(value):
        return "float"
    if isinstance(value, str):
        return "str"
    if isinstance(value, list) and value and all(is_number(x) for x in value):
        return "floats"
    raise _fail(name, "numbers, arrays of numbers (one per joint), strings or booleans", value)


def plain_value(value: Any, kind: str) -> Any:
    """A value as stored in tasks and tables: float, list of float, int, str or bool."""
    if kind == "float":
        return float(value)
    if kind == "floats":
        return [float(x) for x in np.ravel(value)]
    if kind == "int":
        return int(value)
    return value


def _list_axis(name: str, values: list) -> tuple[str, tuple]:
    where = f"vary.{name}"
    if not values:
        raise _fail(where, "at least one value", values)
    kinds = {_value_kind(f"{where}[{i}]", v) for i, v in enumerate(values)}
    if kinds == {"int"} and any(not -(2**63) <= v < 2**63 for v in values):
        kinds = {"float"}  # beyond a table's 64-bit integers
    if kinds == {"int", "float"}:
        kinds = {"float"}  # integers among floats are numbers; integers alone stay integers
    if len(kinds) > 1:
        raise _fail(where, "values of one type (all numbers, all arrays, ...)", values)
    kind = kinds.pop()
    try:
        return kind, tuple(plain_value(v, kind) for v in values)
    except OverflowError:  # an integer of hundreds of digits among floats
        raise _fail(where, "numbers below 1.8e308", "a larger one") from None


def _array(value: object) -> np.ndarray:
    """``value`` as an array; a ragged list (``[1, [2, 3]]``) as an object array, which the
    callers refuse by its type like any other non-number."""
    try:
        return np.asarray(value)
    except ValueError:
        return np.empty(0, dtype=object)


def _ends(where: str, table: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray, str]:
    for key in ("start", "stop"):
        if key not in table:
            raise SweepError(f"{where}.{key}: missing (a range needs start and stop)", field=where)
    lo, hi = (_array(table[k]) for k in ("start", "stop"))
    for key, arr in (("start", lo), ("stop", hi)):
        if arr.dtype.kind not in "if" or arr.ndim > 1 or not np.isfinite(arr).all():
            raise _fail(f"{where}.{key}", "a finite number or an array of numbers", table[key])
    if lo.shape != hi.shape:
        raise _fail(f"{where}.stop", f"as many values as start ({lo.size})", table["stop"])
    scale = choice(f"{where}.scale", table.get("scale", "lin"), SCALES)
    if scale == "log" and (np.any(lo <= 0) or np.any(hi <= 0)):
        raise _fail(where, "positive start and stop for scale = 'log'", dict(table))
    return lo.astype(float), hi.astype(float), scale


def _range_values(where: str, table: Mapping[str, Any]) -> tuple[str, Grid]:
    check_keys(table, where, ("start", "stop", "num", "scale"))
    lo, hi, scale = _ends(where, table)
    num = table.get("num")
    if not isinstance(num, int) or isinstance(num, bool) or num < 1:
        raise _fail(f"{where}.num", "an integer >= 1", num)
    if num > MAX_TASKS:
        raise _fail(f"{where}.num", f"at most {MAX_TASKS:,} values", num)
    grid = Grid(lo, hi, num, scale)
    return grid.kind, grid


def _base_value(name: str, sweep_base: dict, base_dir: Path) -> Any:
    """The base job's value of a field, with "urdf" resolved to the model's bounds."""
    value = get_field(sweep_base, name)
    where = f"vary.{name}"
    if value is None:
        raise _fail(where, f"a base value of {name} in the base job for a factor", "none")
    if value == "urdf" and name in _URDF:
        robot = _build(sweep_base, base_dir, "base").robot
        return np.asarray(getattr(robot.model, _URDF[name]), dtype=float)
    arr = _array(value)
    if arr.dtype.kind not in "if" or arr.ndim > 1:
        raise _fail(where, f"a number or per-joint numbers as the base value of {name}", value)
    return arr.astype(float)


def _nested(name: str, spec: dict) -> SweepError:
    """The error of a table that is no range: TOML reads an unquoted dotted key
    (``elasticity.stiffness = [...]``) as a table ``elasticity`` holding ``stiffness``."""
    key = next(iter(spec))
    return _fail(
        f"vary.{name}",
        "a list of values, a range {start, stop, num} or {factor = ...}, and dotted field "
        f'names in quotes ("{name}.{key}" = ...)',
        spec,
    )


def _axis(name: str, spec: object, base: dict, base_dir: Path, random: bool) -> Axis:
    where = f"vary.{name}"
    if not name or any(not part for part in name.split(".")):
        raise _fail("vary", "dotted field names like 'elasticity.stiffness'", name)
    if isinstance(spec, list):
        kind, values = _list_axis(name, spec)
        return Axis(name, kind, values)
    if not isinstance(spec, dict):
        kind, values = _list_axis(name, [spec])
        return Axis(name, kind, values)
    if spec and not spec.keys() & {"factor", "start", "stop", "num", "scale"}:
        raise _nested(name, spec)
    if "factor" in spec:
        check_keys(spec, where, ("factor",))
        base_value = _base_value(name, base, base_dir)
        fspec = spec["factor"]
        if isinstance(fspec, dict):
            if random:
                check_keys(fspec, f"{where}.factor", ("start", "stop", "scale"))
                lo, hi, scale = _ends(f"{where}.factor", fspec)
                if lo.ndim:
                    raise _fail(f"{where}.factor", "one factor range", fspec)
                return Axis(
                    name,
                    "floats" if base_value.ndim else "float",
                    (),
                    None,
                    float(lo),
                    float(hi),
                    scale,
                    plain_value(base_value, "floats" if base_value.ndim else "float"),
                )
            factors: Sequence[float]
            kind, factors = _range_values(f"{where}.factor", fspec)
        else:
            kind, factors = _list_axis(
                f"{name}.factor", fspec if isinstance(fspec, list) else [fspec]
            )
            if kind == "int":
                where_f = f"{where}.factor"
                kind, factors = "float", tuple(number(where_f, f) for f in factors)
        if kind != "float":
            raise _fail(f"{where}.factor", "numbers (one factor per task)", fspec)
        vkind = "floats" if base_value.ndim else "float"
        return Axis(name, vkind, Scaled(factors, base_value, vkind), factors)
    if random:
        check_keys(spec, where, ("start", "stop", "scale"))
        lo, hi, scale = _ends(where, spec)
        kind = "floats" if lo.ndim else "float"
        return Axis(name, kind, (), None, plain_value(lo, kind), plain_value(hi, kind), scale)
    kind, grid = _range_values(where, spec)
    return Axis(name, kind, grid)


# -- the file ------------------------------------------------------------------------------


def _build(table: dict, base_dir: Path, where: str, name: str = "task"):
    try:
        return job_from_dict(table, base=base_dir, name=name)
    except JobFileError as e:
        raise SweepError(f"{where}: {e.detail}", field=f"{where}.{e.field}") from e
    except InputError as e:
        raise SweepError(f"{where}: {e}", field=where) from e


def _library(pattern: object, folder: Path, base: dict) -> Axis:
    """The axis of a motion library: one task per file, in the base job's trajectory table
    (a ``samples`` or ``path`` base keeps its type, units, duration and tolerance; any other
    type becomes ``samples`` in its units)."""
    if not isinstance(pattern, str) or not pattern:
        raise _fail(
            "trajectories", "a glob pattern of trajectory files, e.g. 'motions/*.csv'", pattern
        )
    files = sorted(f for f in glob.glob(str(folder / pattern)) if Path(f).is_file())
    if not files:
        raise _fail("trajectories", f"files matching {pattern!r} in {folder}", "none")
    traj = base.get("trajectory")
    if isinstance(traj, dict) and traj.get("type") in FILE_TYPES:
        table = dict(traj)
    else:
        units = traj.get("units", "rad") if isinstance(traj, dict) else "rad"
        table = {"type": "samples", "units": units}
    table["file"] = files[0]
    base["trajectory"] = table
    # relative to the sweep file's folder where they are in it; an absolute pattern
    # elsewhere gives absolute names (Sweep.task_table joins them to the folder alike)
    names = (
        str(Path(f).relative_to(folder)) if Path(f).is_relative_to(folder) else f for f in files
    )
    return Axis("trajectory.file", "str", tuple(names))


def _read_base(data: Mapping[str, Any], folder: Path) -> tuple[dict, Path]:
    if "base" not in data:
        raise SweepError("base: missing (a job file name or an inline [base] table)", field="base")
    spec = data["base"]
    if isinstance(spec, dict):
        return copy.deepcopy(spec), folder
    if not isinstance(spec, str):
        raise _fail("base", "a job file name or a table", spec)
    path = folder / spec
    try:
        with path.open("rb") as f:
            table = tomllib.load(f)
    except OSError as e:
        raise _fail("base", "a readable job file", f"{spec} ({e.strerror or e})") from e
    except tomllib.TOMLDecodeError as e:
        raise _fail("base", "a job file in valid TOML", f"{spec} ({e})") from e
    table.setdefault("name", path.stem)
    return table, path.parent


def sweep_from_dict(
    data: Mapping[str, Any],
    *,
    base: str | Path | None = None,
    name: str = "sweep",
    path: Path | None = None,
) -> Sweep:
    """Build and check a :class:`Sweep` from a parsed sweep file.

    Every field is checked, and the base job and each value of every axis are built as
    jobs (up to :data:`CHECK_VALUES` per axis, then the ends and a spread of values), so a
    bad sweep is refused before anything runs.

    Raises
    ------
    SweepError
        (an InputError) naming the field, e.g. ``vary.elasticity.stiffness[2]: ...``.
    """
    try:
        return _sweep(data, base, name, path)
    except SweepError:
        raise
    except JobFileError as e:  # a field checked by the job-file kit (io.fields)
        raise SweepError(e.detail, field=e.field) from e


def _sweep(data: Mapping[str, Any], base: str | Path | None, name: str, path: Path | None) -> Sweep:
    if not isinstance(data, Mapping):
        raise _fail("sweep", "a table", type(data).__name__)
    folder = (Path(base) if base is not None else Path.cwd()).resolve()
    check_keys(data, "", _TOP_KEYS)
    job_table, base_dir = _read_base(data, folder)
    vary = data.get("vary", {})
    if not isinstance(vary, dict):
        raise _fail("vary", "a table of dotted field names", vary)
    combine, n, seed = _combine(data)
    settings = _settings(data, job_table)
    axes = [_axis(k, v, job_table, base_dir, combine == "random") for k, v in vary.items()]
    if "trajectories" in data:
        if combine == "random":
            raise _fail("trajectories", "a grid or zip sweep (not random)", data["trajectories"])
        if "trajectory.file" in vary:
            raise _fail("vary.trajectory.file", "no axis when trajectories is given", "one")
        axes.append(_library(data["trajectories"], folder, job_table))
    if combine == "zip" and len({len(a.values) for a in axes}) > 1:
        sizes = {a.field: len(a.values) for a in axes}
        raise _fail("combine", "axes of equal length for 'zip'", sizes)
    if not axes:
        raise SweepError(
            "vary: expected at least one varied field or trajectories, got none", field="vary"
        )
    _check_size(combine, axes)
    first = {a.field: _first(a) for a in axes}
    if "trajectories" in data:
        first["trajectory.file"] = _library_base(job_table, base_dir, axes[-1], folder)
    job = _build(job_table, base_dir, "base")
    sweep = Sweep(
        name=string("name", data.get("name", name)),
        base=job_table,
        base_dir=base_dir,
        axes=tuple(axes),
        combine=combine,
        random_n=n,
        seed=seed,
        description=string("description", data.get("description", "")),
        models=job.models,
        path=path,
        library_root=folder if "trajectories" in data else None,
        **settings,
    )
    _check_axes(sweep, first)
    return replace(sweep, digest=_digest(sweep))  # a new Sweep: a frozen one stays as made


def _first(axis: Axis) -> Any:
    """The axis's first value (its low end in a random sweep), at which the other axes'
    values are checked."""
    if axis.values:
        return axis.values[0]
    if axis.base is not None:  # a range of factors: the value, not the factor
        return plain_value(np.multiply(axis.low, axis.base), axis.kind)
    return axis.low


def _check_size(combine: str, axes: list[Axis]) -> None:
    """Refuse a grid of more than :data:`MAX_TASKS` tasks, with its count."""
    if combine != "grid":
        return
    size = math.prod(len(a.values) for a in axes)
    if size > MAX_TASKS:
        sides = " × ".join(f"{len(a.values):,}" for a in axes)
        raise SweepError(
            f"vary: expected at most {MAX_TASKS:,} tasks, got {size:,} ({sides})", field="vary"
        )


def _trajectory_fault(e: SweepError) -> bool:
    """Whether a failed build of the base is its trajectory file's fault (not the job's)."""
    return (e.field or "").startswith("base.trajectory") or e.detail.startswith("base: trajectory")


def _library_base(table: dict, base_dir: Path, axis: Axis, folder: Path) -> str:
    """Put in the base job the first library file that builds, and return its name.

    A bad file is a task whose row says why (the sweep goes on); a failure that is not the
    file's (or of every file tried) is the base job's, and refused.
    """
    errors: list[SweepError] = []
    for name in axis.values[:CHECK_VALUES]:
        table["trajectory"]["file"] = str(folder / name)
        try:
            _build(table, base_dir, "base")
        except SweepError as e:
            if not _trajectory_fault(e):
                raise
            errors.append(e)
            continue
        return name
    raise SweepError(
        f"trajectories: expected a usable trajectory file, got none of the first "
        f"{len(errors)} ({errors[0].detail})",
        field="trajectories",
    )


def _digest(sweep: Sweep) -> str:
    """SHA-256 over the base job, the settings, the axes and every value of every axis."""
    hashed = copy.deepcopy(sweep.base)
    if sweep.library_root is not None:
        hashed["trajectory"].pop("file")  # each task's file is its parameter
    settings = {
        "base": hashed,
        "samples": sweep.samples,
        "optimize": sweep.optimize,
        "models": sweep.models,
        "combine": sweep.combine,
        "random": [sweep.random_n, sweep.seed],
    }
    h = hashlib.sha256(canonical(settings).encode())
    for axis in sweep.axes:
        for piece in axis.identity():
            h.update(piece.encode() + b"\n")
    return h.hexdigest()


def _combine(data: Mapping[str, Any]) -> tuple[str, int, int]:
    if "random" in data:
        if "combine" in data:
            raise _fail(
                "combine", "no combine with random (random is its own combination)", data["combine"]
            )
        spec = data["random"]
        if not isinstance(spec, dict):
            raise _fail("random", "a table {n = ..., seed = ...}", spec)
        check_keys(spec, "random", ("n", "seed"))
        n, seed = spec.get("n"), spec.get("seed", 0)
        if not isinstance(n, int) or isinstance(n, bool) or not 1 <= n <= MAX_TASKS:
            raise _fail("random.n", f"an integer from 1 to {MAX_TASKS:,}", n)
        if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
            raise _fail("random.seed", "an integer >= 0", seed)
        return "random", n, seed
    combine = data.get("combine", "grid")
    if combine not in COMBINES:
        raise _fail("combine", "'grid' or 'zip' (or a random table)", combine)
    return combine, 0, 0


def _settings(data: Mapping[str, Any], job_table: dict) -> dict:
    out: dict[str, Any] = {}
    samples = data.get("samples")
    if samples is not None:
        try:
            job_table["samples"] = sample_count(samples)
        except InputError as e:
            raise SweepError(str(e), field="samples") from e
    out["samples"] = job_table.get("samples")
    optimize = data.get("optimize", False)
    if not isinstance(optimize, bool):
        raise _fail("optimize", "true or false", optimize)
    out["optimize"] = optimize
    if "models" in data:
        job_table["models"] = data["models"]  # checked with the base job
    target = data.get("target_time")
    out["target_time"] = None if target is None else number("target_time", target, positive=True)
    return out


def _check_axes(sweep: Sweep, first: dict[str, Any]) -> None:
    """Build the job of each axis value (the others at their ``first`` value)."""
    for axis in sweep.axes:
        if axis.field == "trajectory.file" and sweep.library_root is not None:
            continue  # each file is its own task; a bad one is an error row
        if axis.is_range:
            base = axis.base
            candidates: Sequence[Any] = [axis.low, axis.high]
            if base is not None:
                candidates = [plain_value(np.multiply(f, base), axis.kind) for f in candidates]
        else:
            candidates = axis.values
        n = len(candidates)
        index = range(n) if n <= CHECK_VALUES else np.linspace(0, n - 1, CHECK_VALUES)
        for i in sorted({int(i) for i in index}):
            params = {**first, axis.field: candidates[i]}
            where = f"vary.{axis.field}" + (f"[{i}]" if len(candidates) > 1 else "")
            _build(sweep.task_table(params), sweep.base_dir, where)


def load_sweep(path: str | Path) -> Sweep:
    """Read and check a sweep file (TOML); paths in it are relative to its folder.

    Raises
    ------
    SweepError
        For an unreadable file or any invalid field; the message starts with the file name
        and names the field.
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as e:
        raise SweepError(f"expected a readable sweep file, got {e.strerror or e}", path=path) from e
    except tomllib.TOMLDecodeError as e:
        raise SweepError(f"expected valid TOML, got {e}", path=path) from e
    try:
        return sweep_from_dict(data, base=path.parent, name=path.stem, path=path)
    except SweepError as e:
        raise SweepError(e.detail, field=e.field, path=path) from e


def canonical(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=True)
