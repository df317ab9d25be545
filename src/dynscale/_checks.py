"""Shared input checks for the public boundary.

Every message names the argument and says what was expected and what was got, e.g.
``stiffness: expected 2 positive values, got [100, -1]``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TypeGuard

import numpy as np

from ._choices import choice as choice  # the kit's choice, numpy-free for io.structure
from .errors import InputError, InputTypeError


def _show(value: object) -> str:
    arr = np.asarray(value)
    if arr.ndim == 0:
        return f"{arr.item()!r}"
    if arr.size > 8:
        return f"an array of shape {arr.shape}"
    if not np.issubdtype(arr.dtype, np.number):
        return repr(arr.ravel().tolist())
    return "[" + ", ".join(f"{x:g}" for x in arr.ravel()) + "]"


def is_int(value: object) -> TypeGuard[int | np.integer]:
    """An int (numpy's too), not a bool (a flag taken for 0 or 1 is a mistake).

    >>> is_int(3), is_int(np.int64(3)), is_int(True), is_int(3.0)
    (True, True, False, False)
    """
    return isinstance(value, int | np.integer) and not isinstance(value, bool | np.bool_)


def is_real(value: object) -> TypeGuard[int | float | np.integer | np.floating]:
    """A real number (an int or float, numpy's too), not a bool; NaN and ±inf included.

    >>> is_real(0.5), is_real(np.float32(2)), is_real(False), is_real("1")
    (True, True, False, False)
    """
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(
        value, bool | np.bool_
    )


def as_float_array(name: str, value: object) -> np.ndarray:
    """Convert to a float array, raising TypeError with the argument name (text is no number)."""
    try:
        if np.asarray(value).dtype.kind in "USO" and _has_text(value):
            raise TypeError("text")
        arr = np.asarray(value, dtype=float)
    except OverflowError as e:  # an int beyond a double (1.8e308)
        raise InputError(
            f"{name}: expected numbers below 1.8e308, got a larger integer", field=name
        ) from e
    except (TypeError, ValueError) as e:
        raise InputTypeError(f"{name}: expected numbers, got {value!r}", field=name) from e
    return arr


def _has_text(value: object) -> bool:
    """Whether ``value`` is or holds a str or bytes (which numpy would parse as numbers)."""
    if isinstance(value, str | bytes | np.str_ | np.bytes_):
        return True
    if isinstance(value, np.ndarray):
        return value.dtype.kind in "US" or (
            value.dtype.kind == "O" and any(_has_text(x) for x in value.ravel())
        )
    if isinstance(value, list | tuple):
        return any(_has_text(x) for x in value)
    return False


SIGN_WORDS = {"positive": "positive", "nonnegative": "non-negative", "any": "finite"}


def out_of_sign(arr: np.ndarray, sign: str) -> np.ndarray:
    """Mask of the entries that are not finite or break ``sign`` ("positive",
    "nonnegative" or "any")."""
    bad = ~np.isfinite(arr)
    if sign == "positive":
        bad |= arr <= 0
    elif sign == "nonnegative":
        bad |= arr < 0
    return bad


def per_joint(name: str, value: object, dof: int, *, sign: str = "any") -> np.ndarray:
    """One number for all joints or one per joint, as a (dof,) float array: the one check
    of per-joint values (the robot's parameters, a job file's fields).

    Parameters
    ----------
    name : str
        Argument or field name used in messages.
    value : float or array_like, shape (dof,)
    dof : int
        Number of joints.
    sign : {"any", "positive", "nonnegative"}
        Sign requirement; every value must also be finite.

    Examples
    --------
    >>> per_joint("stiffness", [100, -1], 2, sign="positive")
    Traceback (most recent call last):
    ...
    dynscale.errors.InputError: stiffness: expected 2 positive values, got [100, -1]
    """
    arr = as_float_array(name, value)
    what = SIGN_WORDS[sign]
    if arr.ndim == 0:
        arr = np.full(dof, float(arr))
    if arr.shape != (dof,):
        raise InputError(
            f"{name}: expected 1 or {dof} {what} values (one per joint), got {_count(arr)}",
            field=name,
        )
    if out_of_sign(arr, sign).any():
        raise InputError(f"{name}: expected {dof} {what} values, got {_show(arr)}", field=name)
    return arr


def _count(arr: np.ndarray) -> str:
    """What a per-joint value got instead, e.g. "3 values"; [U] for all joints is U."""
    if arr.ndim != 1:
        return f"an array of shape {arr.shape}"
    if arr.size == 1:
        return f"1 value in an array; give the number {arr[0]:g} itself for all joints"
    return f"{arr.size} values"


def finite_array(name: str, value: object, shape: tuple[int | None, ...]) -> np.ndarray:
    """A float array of the given shape (None matches any length) with finite entries."""
    arr = as_float_array(name, value)
    ok = arr.ndim == len(shape) and all(
        s is None or s == a for s, a in zip(shape, arr.shape, strict=True)
    )
    if not ok:
        want = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"
        raise InputError(f"{name}: expected shape {want}, got {arr.shape}", field=name)
    if not np.isfinite(arr).all():
        raise InputError(f"{name}: expected finite values, got {_show(arr)}", field=name)
    return arr


def positive_scalar(name: str, value: object) -> float:
    """A finite number > 0 (not a bool: ``True`` is no count or time)."""
    if isinstance(value, bool | np.bool_):
        raise InputTypeError(f"{name}: expected a positive number, got {value!r}", field=name)
    arr = as_float_array(name, value)
    if arr.ndim != 0 or not np.isfinite(arr) or arr <= 0:
        raise InputError(f"{name}: expected a positive number, got {_show(value)}", field=name)
    return float(arr)


def machine_memory() -> int | None:
    """Physical memory of this machine, bytes, when the system says."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):
        return None


#: Memory assumed where the system does not say, bytes (1 PiB: only absurd sizes are refused).
ASSUMED_MEMORY = 2**50


def fits_in_memory(name: str, count: float, each: float, what: str, detail: str = "") -> None:
    """Refuse ``count`` items of ``each`` bytes that would not fit in this machine's memory.

    Checked before anything is allocated, so that an absurd size is bad input (exit 2) and
    not a MemoryError deep inside numpy. ``what`` names the items, e.g. "samples for 2 joints";
    ``detail`` follows the count in the message (where it comes from).

    Examples
    --------
    >>> fits_in_memory("samples", 10**4, 2000.0, "samples for 2 joints")
    >>> fits_in_memory("samples", 10**30, 2000.0, "samples for 2 joints")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    dynscale.errors.InputError: samples: expected at most about ...
    """
    have = machine_memory() or ASSUMED_MEMORY
    try:
        need = float(count) * each
    except OverflowError:  # an int beyond a double
        need = float("inf")
    if need <= have:
        return
    most = max(0, int(have // each))
    raise InputError(
        f"{name}: expected at most about {most:.3g} {what} (this machine has "
        f"{have / 2**30:.3g} GiB of memory), got {_count_text(count)}{detail}, which would need "
        f"about "
        f"{need / 2**30:.3g} GiB",
        field=name,
    )


def _count_text(count: float) -> str:
    if isinstance(count, int) and count.bit_length() > 1000:
        return f"an integer of about {int(count.bit_length() * 0.30103) + 1} digits"
    return f"{float(count):.3g}"


def renamed_keyword(
    where: str, old: str, old_value: float | None, new: str, new_value: float
) -> tuple[str, float]:
    """(name, value) of a keyword renamed from ``old`` to ``new``.

    The old keyword, when given (not None), still works and wins, with a DeprecationWarning;
    the name returned is the one the caller used, so messages name what they passed.
    """
    if old_value is None:
        return new, new_value
    import warnings

    warnings.warn(
        f"{where}: the keyword {old!r} is deprecated, use {new!r}", DeprecationWarning, stacklevel=3
    )
    return old, old_value


def joint_label(joint: int, names: Sequence[str] | None = None) -> str:
    """ "joint 3 (elbow_joint)": the 1-based number, and the model's name when it says more.

    A name that only repeats the number (``joint3``) is left out.

    Examples
    --------
    >>> joint_label(2, ["a", "b", "elbow_joint"]), joint_label(0, ["joint1"]), joint_label(1)
    ('joint 3 (elbow_joint)', 'joint 1', 'joint 2')
    """
    return joint_text(joint, "" if names is None or joint >= len(names) else str(names[joint]))


def joint_text(joint: int, name: str = "") -> str:
    """:func:`joint_label` of a joint whose name is known: ``joint_text(1, "elbow")`` is
    ``'joint 2 (elbow)'``."""
    text = f"joint {joint + 1}"
    generic = name.replace("_", "").replace(" ", "").lower() in (f"joint{joint + 1}", "")
    return text if generic else f"{text} ({name})"


def finite_or_none(x: float) -> float | None:
    """A number for JSON: the float, or None where it is not finite (JSON has no NaN).

    Examples
    --------
    >>> finite_or_none(2), finite_or_none(float("nan"))
    (2.0, None)
    """
    return float(x) if np.isfinite(x) else None
