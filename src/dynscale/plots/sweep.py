"""Figures of sweeps: one varied parameter, two (a heat map), or a motion library.

The figures draw the table of :func:`dynscale.sweep.run_sweep` (a pandas DataFrame) and what
:mod:`dynscale.sweep.analysis` computes from it; plot functions take ``ax=None`` and return
what they drew.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..sweep.analysis import axis_values, grid, slowdown, worst_motions

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..jobs.sweepfile import Sweep

__all__ = [
    "FIGURES",
    "plot_heatmap",
    "plot_one_parameter",
    "plot_slowdown",
    "sweep_figures",
]

#: Figure file stems and captions, for reports.
FIGURES = {
    "sweep_lambda": "λ_max and the fastest time against the varied parameter, per model",
    "sweep_heatmap_{model}": "fastest time over two varied parameters ({model} model), with "
    "the contour of the target cycle time",
    "library_slowdown": "distribution of the slow-down each motion needs (1/λ_max)",
}
MODEL_STYLES = {
    "elastic": {"color": "C0", "marker": "o"},
    "rigid": {"color": "C1", "marker": "s", "linestyle": "--"},
}
_DPI = 120


def _axes(ax: Axes | None) -> Axes:
    if ax is not None:
        return ax
    from matplotlib.figure import Figure

    return Figure(figsize=(6.4, 4.2), dpi=_DPI, layout="constrained").add_subplot()


def _log_like(x: np.ndarray) -> bool:
    """Geometrically spaced values (a log range), or positive ones spanning 20× or more."""
    u = np.unique(x[np.isfinite(x)])
    if u.size < 3 or np.any(u <= 0):
        return False
    steps, logs = np.diff(u), np.diff(np.log(u))
    geometric = np.allclose(logs, logs[0], rtol=1e-6) and not np.allclose(steps, steps[0])
    return bool(geometric or u[-1] / u[0] >= 20)


@dataclass(frozen=True)
class OneParameterArtists:
    """What :func:`plot_one_parameter` drew: the λ_max and fastest-time lines per model."""

    axes: tuple[Any, Any]
    lam: dict[str, Any]
    time: dict[str, Any]


def plot_one_parameter(
    table: pd.DataFrame,
    field: str,
    *,
    axes: Sequence[Axes] | None = None,
    target_time: float | None = None,
) -> OneParameterArtists:
    """λ_max (top) and the fastest time (bottom) against one varied field, per model."""
    if axes is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(6.4, 5.6), dpi=_DPI, layout="constrained")
        top, bottom = fig.subplots(2, 1, sharex=True)
    else:
        top, bottom = axes
    lam, time = {}, {}
    label = field
    for model, part in table[table["status"] != "error"].groupby("model", sort=False):
        x, label = axis_values(part, field)
        order = np.argsort(x, kind="stable")
        style = MODEL_STYLES.get(str(model), {})
        (lam[model],) = top.plot(
            x[order], part["lambda_max"].to_numpy()[order], label=model, **style
        )
        (time[model],) = bottom.plot(
            x[order], part["fastest_time"].to_numpy()[order], label=model, **style
        )
    if target_time is not None:
        bottom.axhline(target_time, color="k", linewidth=0.8, linestyle=":", label="target")
    top.set_ylabel("λ_max")
    bottom.set_ylabel("fastest time T/λ_max [s]")
    bottom.set_xlabel(label)
    if lam and _log_like(np.concatenate([line.get_xdata() for line in lam.values()])):
        bottom.set_xscale("log")
    top.legend(fontsize="small")
    return OneParameterArtists((top, bottom), lam, time)


@dataclass(frozen=True)
class HeatmapArtists:
    """What :func:`plot_heatmap` drew: the mesh, its colour bar, the target contour (or None)."""

    ax: Any
    mesh: Any
    colorbar: Any
    contour: Any


def plot_heatmap(
    table: pd.DataFrame,
    x: str,
    y: str,
    *,
    target_time: float | None = None,
    ax: Axes | None = None,
) -> HeatmapArtists:
    """Heat map of the fastest time over two varied fields (one model's rows), with the
    contour where it equals ``target_time``."""
    ax = _axes(ax)
    xs, ys, z, xlabel, ylabel = grid(table, x, y)
    z = np.where(np.isfinite(z), z, np.nan)  # an empty set (inf) is left blank
    mesh = ax.pcolormesh(xs, ys, z, shading="nearest", cmap="viridis")
    bar = ax.figure.colorbar(mesh, ax=ax, label="fastest time T/λ_max [s]")
    contour = None
    finite = z[np.isfinite(z)]
    if (
        target_time is not None
        and xs.size > 1
        and ys.size > 1
        and finite.size
        and finite.min() < target_time < finite.max()
    ):
        contour = ax.contour(xs, ys, z, levels=[target_time], colors="w", linewidths=1.5)
        ax.clabel(contour, fmt=lambda v: f"{v:g} s", fontsize="small")
    if _log_like(xs):
        ax.set_xscale("log")
    if _log_like(ys):
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    return HeatmapArtists(ax, mesh, bar, contour)


@dataclass(frozen=True)
class SlowdownArtists:
    """What :func:`plot_slowdown` drew: the histogram bars per model and the line at 1."""

    ax: Any
    bars: dict[str, Any]
    unity: Any


def plot_slowdown(
    table: pd.DataFrame, *, ax: Axes | None = None, bins: int = 20
) -> SlowdownArtists:
    """Histogram of the slow-down each motion needs, 1/λ_max, per model (right of the
    dashed line at 1 the motion is too fast as given)."""
    ax = _axes(ax)
    ok = table[table["status"] != "error"]
    values = {m: slowdown(p).to_numpy() for m, p in ok.groupby("model", sort=False)}
    finite = np.concatenate([v[np.isfinite(v)] for v in values.values()] or [np.ones(1)])
    edges = np.histogram_bin_edges(finite, bins=bins)
    bars = {}
    for model, v in values.items():
        infeasible = int(np.sum(~np.isfinite(v)))
        label = f"{model}" + (f" ({infeasible} with no feasible scaling)" if infeasible else "")
        bars[model] = ax.hist(
            v[np.isfinite(v)],
            bins=edges.tolist(),
            histtype="step",
            linewidth=1.5,
            label=label,
            color=MODEL_STYLES.get(str(model), {}).get("color"),
        )
    unity = ax.axvline(1.0, color="k", linestyle="--", linewidth=0.8)
    ax.set_xlabel("required slow-down 1/λ_max (> 1: too fast as given)")
    ax.set_ylabel("motions")
    ax.legend(fontsize="small")
    return SlowdownArtists(ax, bars, unity)


def _save(fig: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path


def _numeric(table: pd.DataFrame, field: str) -> bool:
    try:
        values, _ = axis_values(table, field)
    except (TypeError, ValueError):
        return False
    return bool(np.unique(values).size > 1)


def sweep_figures(table: pd.DataFrame, sweep: Sweep, folder: str | Path) -> list[Path]:
    """The figures that fit the sweep, as PNG files in ``folder``; the paths.

    A motion library: the slow-down histogram and ``worst_motions.md``. Otherwise, with
    one numeric varied field, λ_max and the fastest time against it; with two or more, a
    heat map per model over the first two (the other fields at their first value).
    """
    folder = Path(folder)
    files: list[Path] = []
    if "trajectory.file" in sweep.fields:
        files.append(_save(plot_slowdown(table).ax.figure, folder / "library_slowdown.png"))
        lines = []
        for model, part in table.groupby("model", sort=False):
            lines += [
                f"## {model} model",
                "",
                worst_motions(part).to_markdown(index=False)
                if _has_tabulate()
                else worst_motions(part).to_string(index=False),
                "",
            ]
        path = folder / "worst_motions.md"
        path.write_text("\n".join(lines), encoding="utf-8")
        files.append(path)
        return files
    fields = [f for f in sweep.fields if _numeric(table, f)]
    if len(fields) == 1:
        art = plot_one_parameter(table, fields[0], target_time=sweep.target_time)
        files.append(_save(art.axes[0].figure, folder / "sweep_lambda.png"))
    elif len(fields) >= 2:
        part = table
        for other in fields[2:]:
            x, _ = axis_values(part, other)
            part = part[x == x[0]] if x.size else part
        for model, rows in part.groupby("model", sort=False):
            heat = plot_heatmap(rows, fields[0], fields[1], target_time=sweep.target_time)
            title = f"{sweep.name}: {model} model"
            if fields[2:]:
                title += " (" + ", ".join(f"{f} at its first value" for f in fields[2:]) + ")"
            heat.ax.set_title(title, fontsize="small")
            files.append(_save(heat.ax.figure, folder / f"sweep_heatmap_{model}.png"))
    return files


def _has_tabulate() -> bool:
    try:
        import tabulate  # noqa: F401  (pandas' to_markdown needs it)
    except ImportError:
        return False
    return True
