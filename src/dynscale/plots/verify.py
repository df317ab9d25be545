"""Figures of a verification (:func:`dynscale.verify`): the link tracking error of the
forward simulation and the limited quantities against their bounds over the scaled time."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .style import joint_label, new_axes

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.lines import Line2D

    from ..verification import Verification

__all__ = ["LimitArtists", "TrackingArtists", "plot_limits", "plot_tracking"]


@dataclass
class TrackingArtists:
    """What :func:`plot_tracking` drew.

    Attributes
    ----------
    ax : Axes
    errors : list of Line2D
        One line per joint: x = τ (s) at the grid points simulated, y = |q − q_desired| (rad),
        raised to the round-off floor of q where below it.
    tolerance : Line2D
        The horizontal line at the tracking tolerance.
    """

    ax: Axes
    errors: list[Line2D]
    tolerance: Line2D


@dataclass
class LimitArtists:
    """What :func:`plot_limits` drew.

    Attributes
    ----------
    ax : Axes
    values : list of list of Line2D
        Per joint, one line of the bounded quantity over τ per inequality block of the kind
        (two for a torque-speed envelope); the feed-forward torque when the result has no
        limit of the kind.
    lower, upper : list of list of Line2D
        Per joint, the lines of the bounds of each block (empty without such a limit).
    breaches : list of Line2D
        A marker at the worst breach of each :class:`~dynscale.verification.Violation` of the kind.
    """

    ax: Axes
    values: list[list[Line2D]]
    lower: list[list[Line2D]] = field(default_factory=list)
    upper: list[list[Line2D]] = field(default_factory=list)
    breaches: list[Line2D] = field(default_factory=list)


def plot_tracking(
    result: Verification,
    *,
    ax: Axes | None = None,
    joint_names: Sequence[str] | None = None,
) -> TrackingArtists:
    """Plot |q − q_desired| of each joint over the scaled time (log scale).

    Parameters
    ----------
    result : Verification
        From :func:`dynscale.verify`.
    ax : Axes, optional
        Axes to draw into; a new figure is created when None.
    joint_names : sequence of str, optional
        The model's joint names, shown in the legend.

    Returns
    -------
    TrackingArtists
        One error line per joint, over the grid points the simulation reached, and the
        tolerance line.
    """
    ax = new_axes(ax)
    sim = result.simulation
    err = np.abs(sim.link_error)
    # Below the round-off of q itself the error is noise: draw it at that floor.
    floor = np.finfo(float).eps * max(1.0, float(np.max(np.abs(sim.q_desired))))
    errors = []
    for j in range(err.shape[1]):
        (line,) = ax.semilogy(
            sim.reached_times, np.maximum(err[:, j], floor), label=joint_label(j, joint_names)
        )
        errors.append(line)
    tolerance = ax.axhline(
        result.tracking_tolerance, color="k", linestyle="-.", linewidth=0.8, label="tolerance"
    )
    ax.set_xlabel("scaled time τ [s]")
    ax.set_ylabel("|q − q_d| [rad]")
    ax.set_ylim(bottom=floor)
    ax.set_title(f"link tracking error, {result.model} model, λ = {result.lam:.6g}")
    ax.legend(loc="best", fontsize="small")
    ax.grid(True, which="both", alpha=0.3)
    return TrackingArtists(ax, errors, tolerance)


def plot_limits(
    result: Verification,
    kind: str = "torque",
    *,
    ax: Axes | None = None,
    joint_names: Sequence[str] | None = None,
) -> LimitArtists:
    """Plot the quantities of one limit kind over the scaled time, with their bounds.

    Parameters
    ----------
    result : Verification
        From :func:`dynscale.verify`.
    kind : str
        Limit kind to draw; without such a limit the feed-forward torque is drawn alone.
    ax : Axes, optional
        Axes to draw into; a new figure is created when None.
    joint_names : sequence of str, optional
        The model's joint names, shown in the legend.

    Returns
    -------
    LimitArtists
        Per joint the quantity (in the joint's colour) and its bounds (dash-dot), and a
        cross at the worst breach of each violation of the kind.
    """
    ax = new_axes(ax)
    taus = result.times
    traces = [tr for tr in result.traces if tr.kind == kind]
    dof = result.simulation.torque.shape[1]
    colors = [f"C{j}" for j in range(dof)]
    drawn = LimitArtists(
        ax, [[] for _ in range(dof)], [[] for _ in range(dof)], [[] for _ in range(dof)]
    )
    if not traces:
        for j, c in enumerate(colors):
            (line,) = ax.plot(
                taus,
                result.simulation.torque[:, j],
                color=c,
                label=f"u, {joint_label(j, joint_names)}",
            )
            drawn.values[j].append(line)
    for b, tr in enumerate(traces):
        for j, c in enumerate(colors):
            label = joint_label(j, joint_names) if b == 0 else None
            (line,) = ax.plot(taus, tr.values[:, j], color=c, label=label)
            (hi,) = ax.plot(taus, tr.upper[:, j], color=c, linestyle="-.", linewidth=0.8)
            (lo,) = ax.plot(taus, tr.lower[:, j], color=c, linestyle="-.", linewidth=0.8)
            drawn.values[j].append(line)
            drawn.upper[j].append(hi)
            drawn.lower[j].append(lo)
    for v in result.violations:
        if v.kind == kind:
            (mark,) = ax.plot([v.time], [v.value], "x", color=colors[v.joint], markersize=9)
            drawn.breaches.append(mark)
    ax.set_xlabel("scaled time τ [s]")
    ax.set_ylabel("motor torque u [N·m]" if kind == "torque" else kind)
    ax.set_title(f"{kind} and limits (dash-dot), {result.model} model, λ = {result.lam:.6g}")
    ax.legend(loc="best", fontsize="small")
    ax.grid(True, alpha=0.3)
    return drawn
