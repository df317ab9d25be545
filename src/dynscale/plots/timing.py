"""Figures of non-uniform timings (:func:`dynscale.optimize_timing`): the path speed ṡ(t)
against the uniform optima, and each joint's torque normalized to its bounds.

The normalized torques are computed by the caller (``dynscale.timing.torque_ratios`` and
``dynscale.timing.toppra_torque_ratios``) and passed in: these functions only draw.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .style import joint_label, new_axes

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.lines import Line2D

__all__ = [
    "TIMING_COLORS",
    "SpeedArtists",
    "TorqueRatioArtists",
    "plot_timing_speed",
    "plot_torque_ratios",
]

# -- non-uniform timings (dynscale optimize) ---------------------------------------------------

#: Colours of the timing figures: per model, and TOPP-RA's rigid optimum.
TIMING_COLORS = {"elastic": "tab:blue", "rigid": "tab:orange", "toppra": "tab:green"}

# Line style, width and legend name of each series of :func:`plot_torque_ratios`.
_RATIO_STYLES = {
    "optimized": ("-", 1.6, "optimized"),
    "uniform": ("--", 1.1, "uniform"),
    "toppra": (":", 1.1, "TOPP-RA"),
}


@dataclass
class SpeedArtists:
    """What :func:`plot_timing_speed` drew.

    Attributes
    ----------
    ax : Axes
    optimized : dict of str to Line2D
        Per model, ṡ(t) of the optimized timing.
    uniform : dict of str to Line2D
        Per model, the uniform optimum ṡ = 1/T on [0, T] (dashed).
    uniform_ends : dict of str to Line2D
        Per model, the dotted vertical line at the uniform optimum's T.
    toppra : Line2D or None
        ṡ(t) of TOPP-RA's rigid optimum.
    """

    ax: Axes
    optimized: dict[str, Line2D] = field(default_factory=dict)
    uniform: dict[str, Line2D] = field(default_factory=dict)
    uniform_ends: dict[str, Line2D] = field(default_factory=dict)
    toppra: Line2D | None = None


@dataclass
class TorqueRatioArtists:
    """What :func:`plot_torque_ratios` drew.

    Attributes
    ----------
    ax : Axes
    lines : dict of str to Line2D
        Series name ("optimized", "uniform", "toppra") → the joint's normalized torque.
    limits : list of Line2D
        The horizontal lines at +1 and −1 (the limits).
    """

    ax: Axes
    lines: dict[str, Line2D]
    limits: list[Line2D]


def plot_timing_speed(
    results: Mapping[str, Any],
    toppra: Mapping[str, Any] | None = None,
    *,
    ax: Axes | None = None,
) -> SpeedArtists:
    """Plot the path speed ṡ(t) of optimized timings against the uniform optima.

    Parameters
    ----------
    results : mapping of str to TimingResult
        Model → result of :func:`dynscale.timing.optimize_timing`.
    toppra : mapping, optional
        The output of :func:`dynscale.timing.toppra_timing`; drawn when successful. Its
        ṡ spikes where the path is at rest (the ends): the y range keeps the others readable.
    ax : Axes, optional
        Axes to draw into; a new figure is created when None.

    Returns
    -------
    SpeedArtists
    """
    ax = new_axes(ax)
    topp = toppra if toppra and toppra.get("success") else None
    drawn = SpeedArtists(ax)
    top = 0.0
    for model, res in results.items():
        color = TIMING_COLORS.get(model, None)
        if res.timing is not None:
            t = np.linspace(0.0, res.T, 2001)
            sdot = res.timing.derivatives(t)[1]
            top = max(top, float(sdot.max()))
            (drawn.optimized[model],) = ax.plot(
                t, sdot, color=color, lw=1.8, label=f"{model}, optimized: T = {res.T:.4g} s"
            )
        if np.isfinite(res.uniform_T):
            (drawn.uniform[model],) = ax.plot(
                [0, res.uniform_T],
                [1 / res.uniform_T] * 2,
                "--",
                color=color,
                lw=1.2,
                label=f"{model}, uniform: T = {res.uniform_T:.4g} s",
            )
            (drawn.uniform_ends[model],) = ax.plot(
                [res.uniform_T] * 2, [0, 1 / res.uniform_T], ":", color=color, lw=0.8
            )
    if topp is not None:
        (drawn.toppra,) = ax.plot(
            topp["t"],
            topp["sdot"],
            color=TIMING_COLORS["toppra"],
            lw=1.0,
            label=f"TOPP-RA (rigid): T = {topp['T']:.4g} s",
        )
        top = max(top, float(np.percentile(topp["sdot"], 90)))
    ax.set_ylim(0.0, 1.15 * top if top > 0 else None)
    ax.set_xlim(0.0, None)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("ṡ [1/s]")
    ax.set_title("path speed ṡ(t): optimized against uniform timing")
    if ax.get_legend_handles_labels()[1]:
        ax.legend(fontsize="small", loc="upper right")
    ax.grid(True, alpha=0.3)
    return drawn


def plot_torque_ratios(
    series: Mapping[str, tuple[np.ndarray, np.ndarray]],
    joint: int,
    *,
    ax: Axes | None = None,
    color: Any = None,
    joint_names: Sequence[str] | None = None,
) -> TorqueRatioArtists:
    """Plot one joint's motor torque normalized to its bounds (±1 at the limits) over t.

    Parameters
    ----------
    series : mapping of str to (t, u)
        From :func:`dynscale.timing.torque_ratios` ("optimized" solid, "uniform" dashed)
        and :func:`dynscale.timing.toppra_torque_ratios` ("toppra", dotted, in TOPP-RA's
        colour); u is (S, n). Each line is labelled with its name and T = t[-1]. A
        robust result's ``"box": (t, band)``, band (S, n, 2), is drawn as a band in the
        lines' colour under them: the torque's least and greatest over the box (the
        "optimized" line is then the nominal robot's).
    joint : int
        Joint index (from 0).
    ax : Axes, optional
        Axes to draw into; a new figure is created when None.
    color : optional
        Colour of the optimized and uniform lines (e.g. ``TIMING_COLORS[model]``).

    Returns
    -------
    TorqueRatioArtists
    """
    ax = new_axes(ax)
    lines = {}
    band = series.get("box")
    if band is not None:  # drawn first, under the lines
        t, u = band
        ax.fill_between(
            t, u[:, joint, 0], u[:, joint, 1], color=color, alpha=0.25, lw=0, label="over the box"
        )
    for name, (t, u) in series.items():
        if name == "box":
            continue
        style, lw, words = _RATIO_STYLES[name]
        if band is not None and name == "optimized":
            words = "optimized, nominal"
        c = TIMING_COLORS["toppra"] if name == "toppra" else color
        (lines[name],) = ax.plot(
            t, u[:, joint], style, color=c, lw=lw, label=f"{words}, T = {t[-1]:.4g} s"
        )
    limits = [ax.axhline(1.0, color="k", lw=0.8), ax.axhline(-1.0, color="k", lw=0.8)]
    ax.set_ylim(-1.15, 1.15)
    ax.set_ylabel(joint_label(joint, joint_names))
    ax.grid(True, alpha=0.3)
    return TorqueRatioArtists(ax, lines, limits)
