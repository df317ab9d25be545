"""Tasks of a sweep: the expansion of its axes, and each task's id."""

from __future__ import annotations

import hashlib
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .sweepfile import Axis, Sweep, canonical, plain_value

__all__ = ["Task", "iter_tasks", "task_id"]


@dataclass(frozen=True)
class Task:
    """One job of a sweep.

    Attributes
    ----------
    index : int
        Position in the sweep, from 0.
    id : str
        Hash of the sweep's digest (base job, settings, axes and all their values), the
        task's index and its values: tasks with equal values (a random draw of a list axis,
        a grid with a repeated value) are still two tasks.
    params : dict
        Dotted field to value, one per axis.
    factors : dict
        Dotted field to factor, for ``{factor = ...}`` axes.
    """

    index: int
    id: str
    params: dict[str, Any]
    factors: dict[str, float]


def task_id(sweep: Sweep, index: int, params: dict[str, Any]) -> str:
    """The id of a task: 16 hex digits of SHA-256 over the sweep's digest, the task's index
    and its values."""
    text = sweep.digest + canonical([index, params])
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _draw(axis: Axis, rng: np.random.Generator) -> tuple[Any, float | None]:
    """A random value of an axis (and its factor)."""
    if not axis.is_range:
        i = int(rng.integers(len(axis.values)))
        return axis.values[i], (axis.factors[i] if axis.factors else None)
    lo, hi = np.asarray(axis.low, dtype=float), np.asarray(axis.high, dtype=float)
    u = rng.random(lo.shape)
    x = (
        np.exp(np.log(lo) + u * (np.log(hi) - np.log(lo)))
        if axis.scale == "log"
        else lo + u * (hi - lo)
    )
    if axis.base is not None:
        f = float(x)
        return plain_value(f * np.asarray(axis.base), axis.kind), f
    return plain_value(x, axis.kind), None


#: Axes up to this long are listed once when tasks are generated; longer ones (ranges of
#: millions of values) are computed value by value.
LISTED = 4096


class _Pairs(Sequence[tuple[Any, float | None]]):
    """(value, factor) of each value of an axis, computed when asked."""

    def __init__(self, axis: Axis):
        self.axis = axis

    def __len__(self) -> int:
        return len(self.axis.values)

    def __getitem__(self, i: Any) -> Any:
        factors = self.axis.factors
        return self.axis.values[i], (None if factors is None else factors[i])


def _column(axis: Axis) -> Sequence[tuple[Any, float | None]]:
    pairs = _Pairs(axis)
    return list(pairs) if len(pairs) <= LISTED else pairs


def _product(columns: list[Sequence[Any]]) -> Iterator[list[Any]]:
    """``itertools.product`` without listing its inputs (the last column varies fastest)."""
    if not columns:
        yield []
        return
    head, rest = columns[0], columns[1:]
    for i in range(len(head)):
        value = head[i]
        for tail in _product(rest):
            yield [value, *tail]


def _combinations(sweep: Sweep) -> Iterator[list[tuple[Any, float | None]]]:
    axes = sweep.axes
    if sweep.combine == "random":
        rng = np.random.default_rng(sweep.seed)
        for _ in range(sweep.random_n):
            yield [_draw(a, rng) for a in axes]
        return
    columns = [_column(a) for a in axes]
    if sweep.combine == "zip":
        yield from ([c[i] for c in columns] for i in range(sweep.size))
    else:
        yield from _product(columns)


def iter_tasks(sweep: Sweep) -> Iterator[Task]:
    """The tasks of a sweep in order, generated one at a time (a sweep may hold millions)."""
    for index, row in enumerate(_combinations(sweep)):
        params = {a.field: v for a, (v, _) in zip(sweep.axes, row, strict=True)}
        factors = {a.field: f for a, (_, f) in zip(sweep.axes, row, strict=True) if f is not None}
        yield Task(index, task_id(sweep, index, params), params, factors)
