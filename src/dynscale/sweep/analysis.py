"""What sweep figures and reports show, computed from a sweep's table (pandas)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

__all__ = ["axis_values", "grid", "slowdown", "worst_motions"]


def axis_values(table: pd.DataFrame, field: str) -> tuple[np.ndarray, str]:
    """Numbers to plot a varied field against, and their label.

    A ``{factor = ...}`` axis is shown by its factor, a range of an ``[uncertainty]`` field
    (``[lo, hi]``, or one per joint) by its half-width (hi − lo)/2 at the first joint: how
    much uncertainty the box holds (±0.2 for ``[0.8, 1.2]``), a per-joint axis by its value
    at the first joint, a number as it is.
    """
    factor = f"{field}:factor"
    if factor in table.columns:
        return table[factor].to_numpy(float), f"{field} (factor)"
    column = table[field]
    if field.startswith("uncertainty.") and column.map(_is_range).all():
        first = [np.asarray(v, dtype=float).reshape(-1, 2)[0] for v in column]
        per_joint = column.map(lambda v: np.ndim(v) == 2).any()
        label = f"{field}: half-width of the range" + (" (joint 1)" if per_joint else "")
        return np.array([0.5 * (hi - lo) for lo, hi in first]), label
    if column.map(lambda v: isinstance(v, (list, np.ndarray))).any():
        return np.array([float(v[0]) for v in column]), f"{field} (joint 1)"
    return column.to_numpy(float), field


def _is_range(value: object) -> bool:
    """A range [lo, hi] or one per joint [[lo, hi], ...] of numbers."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return False
    return arr.ndim in (1, 2) and arr.shape[-1] == 2


def grid(
    table: pd.DataFrame, x: str, y: str, value: str = "fastest_time"
) -> tuple[np.ndarray, np.ndarray, np.ndarray, str, str]:
    """``value`` on the grid of two varied fields: (xs, ys, Z of shape (ny, nx), x label, y label).

    ``table`` holds one model; cells without a row are NaN (not drawn).
    """
    xv, xlabel = axis_values(table, x)
    yv, ylabel = axis_values(table, y)
    xs, ix = np.unique(xv, return_inverse=True)
    ys, iy = np.unique(yv, return_inverse=True)
    z = np.full((ys.size, xs.size), np.nan)
    z[iy, ix] = table[value].to_numpy(float)
    return xs, ys, z, xlabel, ylabel


def slowdown(table: pd.DataFrame) -> pd.Series:
    """Required slow-down of each motion, 1/λ_max: the factor its duration must grow by
    (below 1, it may run faster; inf, no uniform scaling is feasible)."""
    lam = table["lambda_max"].to_numpy(float)
    with np.errstate(divide="ignore"):
        return pd.Series(np.where(lam > 0, 1.0 / lam, np.inf), index=table.index, name="slowdown")


def worst_motions(table: pd.DataFrame, n: int = 10) -> pd.DataFrame:
    """The ``n`` motions that must slow down most, with what binds each (one model)."""
    columns: list[Any] = [
        "trajectory.file",
        "status",
        "lambda_max",
        "fastest_time",
        "max_kind",
        "max_joint",
        "max_time",
    ]
    out = table.assign(slowdown=slowdown(table))
    out = out.sort_values("slowdown", ascending=False, kind="stable").head(n)
    return out[["slowdown", *[c for c in columns if c in out.columns]]].reset_index(drop=True)
