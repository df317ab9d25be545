"""Tasks of a sweep: the expansion of its axes, and each task's id."""

from __future__ import annotations

import hashlib
import itertools
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._spec import Axis, Sweep, canonical, plain_value

__all__ = ["Task", "iter_tasks", "task_id"]


@dataclass(frozen=True)
class Task:
    """One job of a sweep.

    Attributes
    ----------
    index : int
        Position in the sweep, from 0.
    id : str
        Hash of the task's full parameters (the base job, the run settings and the values).
    params : dict
        Dotted field to value, one per axis.
    factors : dict
        Dotted field to factor, for ``{factor = ...}`` axes.
    """

    index: int
    id: str
    params: dict[str, Any]
    factors: dict[str, float]


def task_id(sweep: Sweep, params: dict[str, Any]) -> str:
    """The id of a task: 16 hex digits of SHA-256 over the sweep's digest and the values."""
    text = sweep.digest + canonical(params)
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


def _combinations(sweep: Sweep) -> Iterator[list[tuple[Any, float | None]]]:
    axes = sweep.axes
    if sweep.combine == "random":
        rng = np.random.default_rng(sweep.seed)
        for _ in range(sweep.random_n):
            yield [_draw(a, rng) for a in axes]
        return
    columns = [list(zip(a.values, a.factors or [None] * len(a.values), strict=True)) for a in axes]
    if sweep.combine == "zip":
        yield from (list(row) for row in zip(*columns, strict=True))
    else:
        yield from (list(row) for row in itertools.product(*columns))


def iter_tasks(sweep: Sweep) -> Iterator[Task]:
    """The tasks of a sweep in order, generated one at a time (a sweep may hold millions)."""
    for index, row in enumerate(_combinations(sweep)):
        params = {a.field: v for a, (v, _) in zip(sweep.axes, row, strict=True)}
        factors = {a.field: f for a, (_, f) in zip(sweep.axes, row, strict=True) if f is not None}
        yield Task(index, task_id(sweep, params), params, factors)
