"""Validators of job-file fields: each names the field and says what was expected and got.

Every check raises :class:`JobFileError` (an :class:`~dynscale.errors.InputError`) or
:class:`JobFileTypeError` with a message ``field: expected X, got Y``, e.g.
``limits.torque: expected 1 or 7 positive values (one per joint), got 2 values``.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from .. import _choices
from ..errors import DynscaleError, InputError

if TYPE_CHECKING:
    import numpy as np

# numpy is imported by the validators of numbers only: the structure of a job file
# (tables, keys, names) is checked with this module before any numerical library loads.

__all__ = [
    "JobFileError",
    "JobFileTypeError",
    "check_keys",
    "choice",
    "fail",
    "field_prefix",
    "file_path",
    "get_table",
    "is_number",
    "kind_of",
    "missing",
    "number",
    "numbers",
    "optional_table",
    "per_joint",
    "positions",
    "show",
    "string",
    "vector",
]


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
        self.path = path
        self.detail = message
        super().__init__(f"{path}: {message}" if path is not None else message, field=field)


class JobFileTypeError(JobFileError, TypeError):
    """A field of the wrong type, e.g. a string where numbers are expected."""


def kind_of(value: object) -> str:
    """The TOML (or YAML) type of a value, for messages."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return f"a boolean ({str(value).lower()})"
    if isinstance(value, int) and abs(value) >= 10**20:
        return f"an integer of {_digits(value)} digits"
    if isinstance(value, (int, float)):
        return f"a number ({value!r})"
    if isinstance(value, str):
        return f"a string ({value!r})"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return f"an array of {len(value)}"
    return type(value).__name__


def fail(name: str, expected: str, got: str, *, typ: bool = False) -> JobFileError:
    cls = JobFileTypeError if typ else JobFileError
    return cls(f"{name}: expected {expected}, got {got}", field=name)


def check_keys(
    table: Mapping[str, Any],
    name: str,
    allowed: Sequence[str],
    *,
    error: Callable[..., InputError] = JobFileError,
) -> None:
    """Refuse a key of ``table`` not in ``allowed``, suggesting the closest one; ``error``
    is the exception type raised (called with the message and ``field=``)."""
    for key in table:
        if key not in allowed:
            where = f"{name}.{key}" if name else key
            raise error(
                f"{where}: unknown field{_choices.did_you_mean(key, allowed)}; expected one of "
                f"{', '.join(allowed)}",
                field=where,
            )


def get_table(data: Mapping[str, Any], key: str) -> dict:
    """A required table."""
    value = optional_table(data, key)
    if value is None:
        raise JobFileError(f"[{key}]: missing required table", field=key)
    return value


def optional_table(data: Mapping[str, Any], key: str, name: str | None = None) -> dict | None:
    """A table, None when absent; errors name it ``name`` (a nested table's dotted name),
    else ``key``."""
    if key not in data:
        return None
    value = data[key]
    if not isinstance(value, dict):
        raise fail(name or key, "a table", kind_of(value), typ=True)
    return value


def missing(name: str, what: str) -> JobFileError:
    return JobFileError(f"{name}: missing required field ({what})", field=name)


def is_number(x: object) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


#: Largest magnitude of a TOML integer read as a number (beyond it a double overflows).
_FLOAT_MAX = sys.float_info.max


def _too_big(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and abs(value) > _FLOAT_MAX


def _digits(value: int) -> int:
    if value.bit_length() < 10000:  # within Python's limit for int -> str
        return len(str(abs(value)))
    return int(abs(value).bit_length() * 0.30103) + 1


def number(name: str, value: object, *, positive: bool = False) -> float:
    if not is_number(value):
        raise fail(name, "a number", kind_of(value), typ=True)
    if _too_big(value):
        raise fail(name, "a number below 1.8e308", kind_of(value))
    x = float(value)  # type: ignore[arg-type]
    if not math.isfinite(x) or (positive and x <= 0):
        raise fail(name, "a positive number" if positive else "a finite number", repr(value))
    return x


def show(arr: np.ndarray) -> str:
    import numpy as np

    return "[" + ", ".join(f"{x:g}" for x in np.ravel(arr)) + "]"


def numbers(name: str, value: object) -> np.ndarray:
    """A number or an array of numbers (no booleans or strings) as a float array."""
    import numpy as np

    if isinstance(value, (np.ndarray, tuple)):
        value = np.asarray(value).tolist()
    if is_number(value):
        if _too_big(value):
            raise fail(name, "a number below 1.8e308", kind_of(value))
        return np.array(float(value))  # type: ignore[arg-type]
    if isinstance(value, list):
        if all(is_number(x) for x in value):
            big = next((x for x in value if _too_big(x)), None)
            if big is not None:
                raise fail(name, "numbers below 1.8e308", f"an array holding {kind_of(big)}")
            return np.array(value, dtype=float)
        if all(isinstance(x, list) for x in value):
            rows = [numbers(f"{name}[{i}]", x) for i, x in enumerate(value)]
            if len({r.shape for r in rows}) > 1:
                raise fail(name, "rows of equal length", str([r.size for r in rows]))
            return np.array(rows)
        bad = next(x for x in value if not is_number(x))
        raise fail(name, "an array of numbers", f"an array holding {kind_of(bad)}", typ=True)
    raise fail(name, "a number or an array of numbers", kind_of(value), typ=True)


def per_joint(name: str, value: object, dof: int, sign: str = "positive") -> np.ndarray:
    """A per-joint field: its TOML types checked (:func:`numbers`), then
    :func:`dynscale._checks.per_joint` (one number for all joints or one per joint)."""
    from .. import _checks

    arr = numbers(name, value)
    try:
        return _checks.per_joint(name, arr, dof, sign=sign)
    except InputError as e:
        raise JobFileError(str(e), field=name) from e


def vector(name: str, value: object, size: int, what: str = "one per joint") -> np.ndarray:
    """``size`` finite numbers; ``what`` says what they are, e.g. "x, y, z in m"."""
    import numpy as np

    arr = numbers(name, value)
    if arr.shape != (size,):
        got = f"{arr.size} values" if arr.ndim <= 1 else f"an array of shape {arr.shape}"
        raise fail(name, f"{size} values ({what})", got)
    if not np.isfinite(arr).all():
        raise fail(name, "finite values", show(arr))
    return arr


def file_path(name: str, value: object, what: str) -> Path:
    """A file name given in Python (str or Path) as a Path; ``what`` is the file in words."""
    if not isinstance(value, str | os.PathLike):
        raise fail(name, f"the name of {what} (str or Path)", kind_of(value), typ=True)
    return Path(value)


def string(name: str, value: object) -> str:
    if not isinstance(value, str):
        raise fail(name, "a string", kind_of(value), typ=True)
    return value


def choice(name: str, value: object, options: Sequence[str]) -> str:
    """A string of a field that is one of ``options`` (:func:`dynscale._choices.choice`)."""
    return _choices.choice(name, string(name, value), options, error=JobFileError)


class field_prefix:
    """Re-raise ValueError/TypeError of the library as JobFileError with a message prefix.

    The field is the error's own (:attr:`dynscale.errors.DynscaleError.field`) below a
    dotted prefix (``"limits."`` and ``torque.lower`` give ``limits.torque.lower``), else
    the prefix's name (``"robot: "`` gives ``robot``).
    """

    def __init__(self, prefix: str):
        self.prefix = prefix

    def __enter__(self) -> None:
        return None

    def __exit__(self, typ, exc, tb) -> Literal[False]:
        if exc is None or isinstance(exc, JobFileError):
            return False
        if isinstance(exc, (ValueError, TypeError)):
            cls = JobFileTypeError if isinstance(exc, TypeError) else JobFileError
            own = exc.field if isinstance(exc, DynscaleError) else None
            dotted = self.prefix.endswith(".") or not self.prefix
            name = f"{self.prefix}{own}" if own and dotted else self.prefix.rstrip(": .") or own
            raise cls(f"{self.prefix}{exc}", field=name) from exc
        return False


#: Largest joint position a job file accepts, rad (m): beyond it the λ-polynomials overflow.
MAX_POSITION = 1e6


def positions(name: str, arr: np.ndarray) -> np.ndarray:
    """Joint positions (any shape) of magnitude at most :data:`MAX_POSITION`."""
    import numpy as np

    big = np.abs(arr) > MAX_POSITION
    if big.any():
        raise fail(
            name,
            f"joint positions of magnitude at most {MAX_POSITION:g} rad (m)",
            f"{arr[big].flat[0]:g}",
        )
    return arr
