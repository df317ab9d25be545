"""Figures of one panel per joint: the limited quantities of a scaled motion over time (one
result, or several models side by side) and the feasible sets Λ(i, t) of every joint.

Each function returns a new figure, drawn with the axes-level plots of
:mod:`dynscale.plots.scaling`; it computes nothing but what it draws.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..quantities import by_kind
from .overlay import QUANTITY_LABELS, peak_shares
from .scaling import (
    limit_rows,
    mark_ends,
    nominal_of,
    plot_intervals,
    robust_envelope,
    torque_bounds,
)
from .style import default_lam_range, fixed_figure, grid_shape, joint_label, panel_grid

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..scaling import ScalingResult

__all__ = [
    "MODEL_STYLES",
    "QUANTITY_LABELS",
    "compare_torque_panels",
    "interval_panels",
    "spring_panels",
    "torque_panels",
]


# The fixed layout of the panels (inches): the heading and the first row's titles above, the
# tick labels and x label below, and between rows a title, and the tick labels and x label of
# a panel with none below it.
_TOP, _BOTTOM, _HGAP, _LEGEND = 0.62, 0.55, 0.78, 0.32


def _panels_figure(
    n: int,
    axes_height: float = 1.6,
    *,
    legend_rows: int = 0,
    right: float = 0.2,
    wgap: float = 0.6,
    sharey: bool = False,
) -> tuple[Figure, list[Axes]]:
    """A figure of ``n`` panels (:func:`~dynscale.plots.style.panel_grid`) in a fixed
    layout, with room for ``legend_rows`` rows of a legend below them."""
    rows, cols = grid_shape(n)
    bottom = _BOTTOM + _LEGEND * legend_rows
    height = rows * axes_height + _TOP + bottom + (rows - 1) * _HGAP
    fig = fixed_figure(
        (max(7.0, 3.3 * cols), height),
        rows,
        2 * cols,
        top=_TOP,
        bottom=bottom,
        right=right,
        wgap=wgap,
        hgap=_HGAP,
    )
    return fig, panel_grid(fig, n, sharey=sharey)


def _quantity(result: ScalingResult, lam: float, kind: str) -> np.ndarray:
    """The values (S, n) that limits of ``kind`` bound, of the motion scaled by λ (the
    damped model's for dampers: :meth:`~dynscale.ScalingResult.scaled_quantity`)."""
    return result.scaled_quantity(lam, by_kind(kind).name)


def _label_panels(axes: list[Axes], lam: float, ylabel: str, *, sharey: bool = False) -> None:
    """x labels on the panels with nothing below them, y labels on the first of each row
    (and, for a shared y axis, its tick labels only there)."""
    bottoms: dict[float, Axes] = {}
    boxes = [(ax, ax.get_subplotspec()) for ax in axes]
    for ax, box in boxes:
        if box is None:
            continue
        below = [
            b
            for _, b in boxes
            if b is not None
            and b.rowspan.start == box.rowspan.stop
            and b.colspan.start < box.colspan.stop
            and b.colspan.stop > box.colspan.start
        ]
        if not below:
            ax.set_xlabel("time t/λ [s]" if lam != 1.0 else "time t [s]", fontsize="small")
            ax.xaxis.set_tick_params(labelbottom=True)
        else:
            ax.xaxis.set_tick_params(labelbottom=False)
        first = bottoms.setdefault(box.rowspan.start, ax)
        if first is ax:
            ax.set_ylabel(ylabel, fontsize="small")
        elif sharey:
            ax.yaxis.set_tick_params(labelleft=False)


def torque_panels(
    result: ScalingResult,
    lam: float,
    heading: str,
    kind: str = "torque",
    *,
    joint_names: Sequence[str] | None = None,
) -> Figure:
    """One panel per joint: u_i (or what a limit kind bounds) over t/λ, with its bounds.

    The ends of Λ set at this λ by limits of ``kind`` are marked where they are reached.
    ``kind="deflection"`` draws the spring deflection θ − q, with deflection bounds if any.
    A robust result (over a parameter box) draws the quantity of the nominal robot (line)
    and its least and greatest over the box at each sample (a band:
    :func:`~dynscale.plots.scaling.robust_envelope`); the peak share is the band's.
    """
    dof = len(result.per_joint)
    fig, axes = _panels_figure(dof)
    shown = nominal_of(result)
    t, t_box = shown.scaled_times(lam), result.scaled_times(lam)
    if kind == "torque":
        u, bounds = shown.scaled_torque(lam), torque_bounds(shown)
    else:
        u = _quantity(shown, lam, kind)
        bounds = [(r.lower, r.upper) for r in limit_rows(shown, kind)]
    ylabel = QUANTITY_LABELS.get(kind, (kind, kind))[1]
    envelope = robust_envelope(result, lam, kind)
    peaks = peak_shares(t, t_box, u, envelope, bounds) if bounds else []
    for j in range(dof):
        ax = axes[j]
        if envelope is not None:
            lo_env, hi_env = envelope[0][:, j], envelope[1][:, j]
            ax.fill_between(t_box, lo_env, hi_env, color=f"C{j}", alpha=0.25, linewidth=0)
        ax.plot(t, u[:, j], color=f"C{j}", linewidth=1.6)
        for lower, upper in bounds:
            for b in (lower[:, j], upper[:, j]):
                if np.all(b == b[0]):
                    ax.axhline(b[0], color="0.25", linestyle=(0, (1, 1.5)), linewidth=1.1)
                else:
                    ax.plot(t, b, color="0.25", linestyle=(0, (1, 1.5)), linewidth=1.1)
        ax.axhline(0.0, color="0.6", linewidth=0.6, zorder=0)
        share = f", peak {100 * peaks[j]:.0f} % of limit" if peaks else ""
        # y given: matplotlib then skips placing the title above the other axes' texts
        ax.set_title(f"{joint_label(j, joint_names)}{share}", fontsize="small", y=1.0)
        ax.tick_params(labelsize="small")
        # a power of ten above the axis for small values (deflections of 1e-3 rad): tick
        # labels of a few digits fit the fixed gap between panels
        ax.ticklabel_format(axis="y", scilimits=(-2, 4))
        ax.yaxis.get_offset_text().set_fontsize("small")
        ax.grid(True, alpha=0.3)
        ax.set_xlim(float(t[0]), float(t[-1]))
    mark_ends(result, lam, kind, lambda j: axes[j], u, joint_names, panels=True, envelope=envelope)
    _label_panels(axes, lam, ylabel)
    what = "torque" if kind == "torque" else kind.replace("_", " ")
    note = f" (dotted: {what} limits)" if bounds else ""
    if envelope is not None:
        note += "; band: the box, line: nominal"
    fig.suptitle(heading + note, fontsize="medium")
    return fig


#: Line styles of the models where they are drawn together.
MODEL_STYLES: dict[str, Any] = {"elastic": "-", "rigid": "--"}


def compare_torque_panels(
    results: Mapping[str, ScalingResult],
    lam: float,
    heading: str,
    *,
    joint_names: Sequence[str] | None = None,
) -> Figure:
    """One panel per joint: the motor torque of every model at the same λ, with the limits.

    Elastic solid, rigid dashed: where joint elasticity changes the torque the motion needs.
    """
    first = nominal_of(next(iter(results.values())))
    dof = len(first.per_joint)
    fig, axes = _panels_figure(dof, legend_rows=1)
    bounds = torque_bounds(first)
    for j in range(dof):
        ax = axes[j]
        for model, res in results.items():
            shown = nominal_of(res)  # a robust result: its nominal's torque
            ax.plot(
                shown.scaled_times(lam),
                shown.scaled_torque(lam)[:, j],
                color=f"C{j}",
                linestyle=MODEL_STYLES.get(model, ":"),
                linewidth=1.6,
                label=f"{model} model",
            )
        t = first.scaled_times(lam)
        for lower, upper in bounds:
            for b in (lower[:, j], upper[:, j]):
                ax.plot(t, b, color="0.25", linestyle=(0, (1, 1.5)), linewidth=1.1)
        ax.axhline(0.0, color="0.6", linewidth=0.6, zorder=0)
        ax.set_title(joint_label(j, joint_names), fontsize="small", y=1.0)
        ax.tick_params(labelsize="small")
        ax.grid(True, alpha=0.3)
        ax.set_xlim(float(t[0]), float(t[-1]))
    _label_panels(axes, lam, "u [N·m]")
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], color="0.2", linestyle=MODEL_STYLES.get(m, ":"), label=f"{m} model")
        for m in results
    ]
    if bounds:
        handles.append(Line2D([], [], color="0.25", linestyle=(0, (1, 1.5)), label="torque limits"))
    fig.legend(
        handles=handles,
        loc="outside lower center",
        ncol=len(handles),
        fontsize="small",
        frameon=False,
    )
    fig.suptitle(heading, fontsize="medium")
    return fig


def interval_panels(
    result: ScalingResult, heading: str, *, joint_names: Sequence[str] | None = None
) -> Figure:
    """One panel per joint: Λ(i, t) at each sample, on a λ axis common to all panels."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from matplotlib.ticker import NullLocator

    dof = len(result.per_joint)
    cols = grid_shape(dof)[1]
    legend_rows = 1 if cols >= 3 else 2
    # right of each panel: the value of the upper end of Λ(i)
    fig, axes = _panels_figure(dof, 1.75, legend_rows=legend_rows, right=0.6, wgap=0.6, sharey=True)
    sets = [s for j in range(dof) for s in result.sample_sets(j)]
    nominal = result.nominal
    beside = [] if nominal is None else [*nominal.per_joint, nominal.feasible]
    lam_range = default_lam_range(sets, [*result.per_joint, result.feasible, *beside])
    for j in range(dof):
        ax = axes[j]
        drawn = plot_intervals(result, j, ax=ax, lam_range=lam_range)
        drawn.segments.set_linewidth(1.2)
        ax.yaxis.set_minor_locator(NullLocator())  # minor log ticks: unreadable, and slow
        legend = ax.get_legend()
        if legend is not None:
            legend.remove()
        ax.set_title(
            f"{joint_label(j, joint_names)}: Λ({j + 1}) = {result.per_joint[j]}",
            fontsize="small",
            y=1.0,
        )
        ax.set_xlabel("")
        ax.set_ylabel("")
        ax.tick_params(labelsize="small")
    _label_panels(axes, 1.0, "λ (> 1: faster)", sharey=True)
    handles = [
        Line2D([], [], color="C0", linewidth=2.2, label="Λ(i, t): feasible λ at each sample"),
        Patch(color="C3", alpha=0.25, label="Λ(i) = ∩ₜ Λ(i, t)"),
        Line2D(
            [],
            [],
            color="k",
            linestyle="--",
            linewidth=1.1,
            label=f"ends of Λ (all joints) = {result.feasible}",
        ),
    ]
    if nominal is not None:  # a robust result: the nominal sets behind
        handles.append(
            Line2D(
                [], [], color="0.7", linewidth=3.0, label=f"nominal Λ(i, t), Λ = {nominal.feasible}"
            )
        )
    fig.legend(
        handles=handles,
        loc="outside lower center",
        ncol=3 if legend_rows == 1 else 2,
        fontsize="small",
        frameon=False,
    )
    fig.suptitle(heading, fontsize="medium")
    return fig


def spring_panels(
    result: ScalingResult, lam: float, heading: str, *, joint_names: Sequence[str] | None = None
) -> Figure:
    """One panel per joint: its spring's characteristic, the linear spring of the same c1 and
    the operating points of the motion at λ (:func:`~dynscale.plots.spring.plot_spring`).

    Each panel has its own axes: the joints' deflections differ by orders of magnitude.
    """
    from .spring import plot_spring

    dof = len(result.per_joint)
    rows, cols = grid_shape(dof)
    top, bottom, gap = _TOP, _BOTTOM + _LEGEND, _HGAP
    height = rows * 2.0 + top + bottom + (rows - 1) * gap
    fig = fixed_figure(
        (max(7.0, 3.3 * cols), height), rows, cols, top=top, bottom=bottom, hgap=gap, wgap=0.8
    )
    grid = fig.subplots(rows, cols, squeeze=False).ravel()
    for ax in grid[dof:]:
        ax.remove()
    for j in range(dof):
        plot_spring(result, j, lam, ax=grid[j], joint_names=joint_names)
    handles, labels = grid[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=3, fontsize="small")
    fig.suptitle(heading, fontsize="medium")
    return fig
