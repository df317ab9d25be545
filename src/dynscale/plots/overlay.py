"""Every joint on one axes: a limited quantity normalized to its bounds (±1 at the limits),
and the feasible sets Λ(i, t) of all joints side by side on one λ axis.

The figures of a job draw these (one axes each, not one panel per joint: an axes costs most
of a figure's drawing time). Each function draws an existing
:class:`~dynscale.scaling.ScalingResult`, takes ``ax=None`` and returns the artists it drew.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .._checks import positive_scalar
from ..limits import limit_ratio
from ..quantities import QUANTITIES, by_kind
from .scaling import (
    drawn_sets,
    limit_rows,
    mark_ends,
    nominal_of,
    robust_envelope,
    torque_bounds,
)
from .style import (
    LAM_LABEL,
    check_range,
    clip,
    default_lam_range,
    finite_ends,
    fmt_lam,
    hline,
    joint_label,
    new_axes,
    plain_log_ticks,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    from ..scaling import ScalingResult

__all__ = [
    "QUANTITY_LABELS",
    "JointIntervalArtists",
    "RatioArtists",
    "bounds_of",
    "normalized",
    "peak_shares",
    "plot_joint_intervals",
    "plot_ratios",
]

#: Per limit kind of a quantity: what it is in words, and its axis label (from
#: :mod:`dynscale.quantities`).
QUANTITY_LABELS = {q.kind: (q.words, q.label) for q in QUANTITIES}


@dataclass
class RatioArtists:
    """What :func:`plot_ratios` drew.

    Attributes
    ----------
    ax : Axes
    lines : list of Line2D
        One line per joint, in the joint's colour: x = t/λ (s), y = the quantity normalized
        to its bounds (:func:`normalized`; ±1 at the limits), or the quantity itself where
        no limit bounds it (``normalized`` False).
    limits : list of Line2D
        The lines y = −1 and y = +1 (none without a limit).
    ends : list of Line2D
        A circle where an end of Λ at this λ is set by a limit of the kind.
    envelopes : list of PolyCollection
        A robust result's band over its parameter box per joint (normalized as the lines).
    normalized : bool
    peaks : list of float
        Per joint, how far through its bounds the quantity gets
        (:func:`~dynscale.limits.limit_ratio`, ≤ 1 within them); empty without a limit.
    """

    ax: Axes
    lines: list[Line2D]
    limits: list[Line2D] = field(default_factory=list)
    ends: list[Line2D] = field(default_factory=list)
    envelopes: list[Any] = field(default_factory=list)
    normalized: bool = True
    peaks: list[float] = field(default_factory=list)


def normalized(value: np.ndarray, bounds: Sequence[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """The quantity mapped so that its bounds are ±1: (2v − (hi + lo)) / (hi − lo).

    As the optimizer's torque figures (:func:`dynscale.timing.torque_ratios`): v/U for
    symmetric bounds ±U. With several limits of the kind, at each sample the one the value
    is furthest through.

    Examples
    --------
    >>> v = np.array([[45.0], [-90.0]])
    >>> normalized(v, [(np.full((2, 1), -90.0), np.full((2, 1), 90.0))]).ravel().tolist()
    [0.5, -1.0]
    """
    ratios = np.stack([(2.0 * value - (hi + lo)) / (hi - lo) for lo, hi in bounds])
    worst = np.argmax(np.abs(ratios), axis=0)
    return np.take_along_axis(ratios, worst[None], axis=0)[0]


def bounds_of(result: ScalingResult, kind: str) -> list[tuple[np.ndarray, np.ndarray]]:
    """(lower, upper) at the result's samples, (S, n) each, of every limit of ``kind``."""
    if kind == "torque":
        return torque_bounds(result)
    return [
        (np.asarray(r.lower, float), np.asarray(r.upper, float)) for r in limit_rows(result, kind)
    ]


def _values(result: ScalingResult, lam: float, kind: str) -> np.ndarray:
    if kind == "torque":
        return result.scaled_torque(lam)
    return result.scaled_quantity(lam, by_kind(kind).name)


def peak_shares(
    t: np.ndarray,
    t_box: np.ndarray,
    u: np.ndarray,
    envelope: tuple[np.ndarray, np.ndarray] | None,
    bounds: Sequence[tuple[np.ndarray, np.ndarray]],
) -> list[float]:
    """Per joint how far through its bounds the quantity gets: the largest
    :func:`~dynscale.limits.limit_ratio` of the line ``u`` at ``t`` (or of a robust band,
    at its samples ``t_box`` with the bounds interpolated there); ≤ 1 within them."""
    out = []
    for j in range(u.shape[1]):
        worst = [(t, u[:, j])] if envelope is None else [(t_box, e[:, j]) for e in envelope]
        out.append(
            max(
                float(
                    np.max(limit_ratio(w, np.interp(tw, t, lo[:, j]), np.interp(tw, t, hi[:, j])))
                )
                for lo, hi in bounds
                for tw, w in worst
            )
        )
    return out


def plot_ratios(
    result: ScalingResult,
    lam: float = 1.0,
    kind: str = "torque",
    *,
    ax: Axes | None = None,
    joint_names: Sequence[str] | None = None,
    linestyle: Any = "-",
    label: str | None = None,
    legend: bool = True,
) -> RatioArtists:
    """Plot what limits of ``kind`` bound, every joint on one axes, normalized to its bounds.

    Parameters
    ----------
    result : ScalingResult
    lam : float, default 1.0
        Scaling factor λ > 0; the time axis is t/λ.
    kind : str, default "torque"
        A limit kind (``"torque"``, ``"motor_velocity"``, ``"deflection"``, …). Where the
        result has limits of this kind the axis is normalized (:func:`normalized`: ±1 at
        the limits, drawn dotted); without one (e.g. the deflection θ − q of an unlimited
        spring) the quantity is drawn in its unit.
    ax : Axes, optional
        A new figure's when None.
    joint_names : sequence of str, optional
        The model's joint names, in the labels.
    linestyle : optional
        Of every joint's line (e.g. "--" for a second model on the same axes).
    label : str, optional
        Written after each joint's label (e.g. the model).
    legend : bool, default True
        Draw a legend inside the axes (the job figures put one below instead).

    Returns
    -------
    RatioArtists
        With each joint's peak share of its limit. For a robust result the lines are the
        nominal robot's and a band per joint is the quantity over the box.
    """
    lam = positive_scalar("lam", lam)
    ax = new_axes(ax)
    shown = nominal_of(result)
    t, t_box = shown.scaled_times(lam), result.scaled_times(lam)
    u, bounds = _values(shown, lam, kind), bounds_of(shown, kind)
    envelope = robust_envelope(result, lam, kind)
    drawn = RatioArtists(ax, [], normalized=bool(bounds))
    if bounds:
        drawn.peaks = peak_shares(t, t_box, u, envelope, bounds)
        box_bounds = [(_at(lo, t, t_box), _at(hi, t, t_box)) for lo, hi in bounds]
        u = normalized(u, bounds)
        if envelope is not None:
            envelope = (normalized(envelope[0], box_bounds), normalized(envelope[1], box_bounds))
    for j in range(u.shape[1]):
        name = joint_label(j, joint_names)
        if label:
            name += f", {label}"
        if envelope is not None:
            drawn.envelopes.append(
                ax.fill_between(
                    t_box, envelope[0][:, j], envelope[1][:, j], color=f"C{j}", alpha=0.2, lw=0
                )
            )
        (line,) = ax.plot(t, u[:, j], color=f"C{j}", linestyle=linestyle, linewidth=1.5, label=name)
        drawn.lines.append(line)
    if bounds and not any(line.get_gid() == "limits" for line in ax.lines):  # once per axes
        for y in (-1.0, 1.0):
            drawn.limits.append(
                hline(ax, y, color="0.2", linestyle=(0, (1, 1.5)), lw=1.1, gid="limits")
            )
    drawn.ends = mark_ends(result, lam, kind, lambda j: ax, u, joint_names, envelope=envelope)
    hline(ax, 0.0, color="0.6", linewidth=0.6, zorder=0)
    ax.set_xlim(float(t[0]), float(t[-1]))
    ax.locator_params(axis="x", nbins=4)  # few ticks: each costs a tick and a label
    if bounds and float(np.max(np.abs(u), initial=0.0)) <= 1.05:
        ax.set_ylim(-1.1, 1.1)  # the same scale on every axes of normalized values
        ax.set_yticks([-1.0, -0.5, 0.0, 0.5, 1.0])
    ax.set_xlabel("time t/λ [s]" if lam != 1.0 else "time t [s]")
    _words, unit_label = QUANTITY_LABELS.get(kind, (kind, kind))
    symbol = unit_label.split(" [")[0]
    ax.set_ylabel(f"{symbol} / limit (±1: limits)" if bounds else unit_label)
    ax.grid(True, alpha=0.3)
    if legend:
        ax.legend(loc="upper right", fontsize="x-small", ncol=2, framealpha=0.85)
    return drawn


def _at(values: np.ndarray, t: np.ndarray, t_box: np.ndarray) -> np.ndarray:
    """Bounds read at a band's samples (a certified robust result's differ from its
    nominal's)."""
    if t_box.shape == t.shape and np.array_equal(t_box, t):
        return values
    return np.column_stack([np.interp(t_box, t, values[:, j]) for j in range(values.shape[1])])


# -- Λ(i, t) of all joints ----------------------------------------------------------------------


@dataclass
class JointIntervalArtists:
    """What :func:`plot_joint_intervals` drew.

    Attributes
    ----------
    ax : Axes
    segments : list of LineCollection
        Per joint its Λ(i, t): one vertical segment per interval per sample, at
        x = ``offsets[j]`` + t, from the interval's lower to its upper end clipped to the
        λ range (as :func:`~dynscale.plots.plot_intervals`).
    offsets : list of float
        Where each joint's block of samples starts on the x axis.
    joint_ends : LineCollection
        The finite, non-zero ends of each Λ(i), a horizontal segment over its joint's block
        each, in joint order.
    feasible_ends : list of Line2D
        The finite, non-zero ends of the overall Λ, across all blocks.
    lam_range : tuple of float
    """

    ax: Axes
    segments: list[LineCollection]
    offsets: list[float]
    joint_ends: Any
    feasible_ends: list[Line2D]
    lam_range: tuple[float, float]


def plot_joint_intervals(
    result: ScalingResult,
    *,
    ax: Axes | None = None,
    lam_range: Sequence[float] | None = None,
    joint_names: Sequence[str] | None = None,
) -> JointIntervalArtists:
    """Plot Λ(i, t) of every joint side by side, one block of samples per joint, on one
    logarithmic λ axis.

    Each block is :func:`~dynscale.plots.plot_intervals` of a joint over t from the first
    to the last sample: the feasible λ at each sample as vertical segments, Λ(i) shaded with
    its finite ends drawn and written, and the ends of the overall Λ dashed across all
    blocks. A robust result draws its nominal sets behind in grey.

    Parameters
    ----------
    result : ScalingResult
    ax : Axes, optional
        A new figure's when None.
    lam_range : (float, float), optional
        The λ range; by default that of all the joints' sets (:func:`plot_intervals`).
    joint_names : sequence of str, optional

    Returns
    -------
    JointIntervalArtists
    """
    from matplotlib.collections import LineCollection

    ax = new_axes(ax)
    dof = len(result.per_joint)
    nominal = result.nominal
    every = [result.sample_sets(j) for j in range(dof)]
    if lam_range is None:
        beside = [] if nominal is None else [*nominal.per_joint, nominal.feasible]
        focus = [*result.per_joint, result.feasible, *beside]
        lo_ax, hi_ax = default_lam_range([s for sets in every for s in sets], focus)
    else:
        lo_ax, hi_ax = check_range(lam_range)
    times = result.times - result.times[0]
    span = float(times[-1]) if times[-1] > 0 else 1.0
    step = 1.25 * span  # a block per joint, a quarter of one between them
    width = 1.6 if times.size <= 80 else 0.8
    segments, offsets, empty_x = [], [], []
    for j in range(dof):
        x0 = j * step
        offsets.append(x0)
        if nominal is not None:
            behind = _segments(
                nominal.times - nominal.times[0] + x0, nominal.sample_sets(j), lo_ax, hi_ax
            )
            ax.add_collection(
                LineCollection(behind, colors="0.75", linewidths=2.5 * width, zorder=2),
                autolim=False,
            )
        segs = _segments(times + x0, every[j], lo_ax, hi_ax)
        collection = LineCollection(segs, colors=f"C{j}", linewidths=width, zorder=3)
        ax.add_collection(collection, autolim=False)  # limits set below (log axis: slow)
        segments.append(collection)
        empty_x += [x0 + t for t, s in zip(times, every[j], strict=True) if s.is_empty]
    joint_ends = _joint_sets(ax, result, offsets, span, lo_ax, hi_ax)
    if empty_x:
        ax.plot(empty_x, np.full(len(empty_x), lo_ax), "kx", markersize=4, clip_on=False)
    feasible_ends = [
        hline(ax, end, color="k", linestyle="--", linewidth=1.0, zorder=4)
        for end in finite_ends([result.feasible])
        if end > 0.0
    ]
    ax.set_yscale("log")
    plain_log_ticks(ax.yaxis)
    ax.set_ylim(lo_ax, hi_ax)
    ax.set_xlim(-0.05 * span, (dof - 1) * step + 1.05 * span)
    names = [joint_label(j, joint_names).replace(" (", "\n(") for j in range(dof)]
    ax.set_xticks([x + 0.5 * span for x in offsets], names, fontsize="x-small")
    ax.tick_params(axis="x", length=0)
    ax.set_xlabel(f"each joint's samples, t from 0 to {span:.4g} s", fontsize="small")
    ax.set_ylabel(LAM_LABEL.replace("scaling factor ", ""), fontsize="small")
    ax.grid(True, axis="y", which="major", alpha=0.3)
    return JointIntervalArtists(
        ax, segments, offsets, joint_ends, feasible_ends, (float(lo_ax), float(hi_ax))
    )


def _segments(times: np.ndarray, sets: Sequence[Any], lo_ax: float, hi_ax: float) -> list:
    return [
        ((t, clip(lo, lo_ax, hi_ax)), (t, clip(hi, lo_ax, hi_ax)))
        for t, s in drawn_sets(times, sets)
        for lo, hi in s
    ]


def _joint_sets(
    ax: Axes,
    result: ScalingResult,
    offsets: Sequence[float],
    span: float,
    lo_ax: float,
    hi_ax: float,
) -> Any:
    """Λ(i) over each joint's block: shaded, its finite ends drawn, the upper one written
    (one collection of each for all joints: an artist each per joint costs more than the
    drawing)."""
    from matplotlib.collections import LineCollection, PolyCollection

    boxes, ends = [], []
    for x0, final in zip(offsets, result.per_joint, strict=True):
        own = []
        for lo, hi in final:
            a, b = clip(lo, lo_ax, hi_ax), clip(hi, lo_ax, hi_ax)
            boxes.append([(x0, a), (x0 + span, a), (x0 + span, b), (x0, b)])
            own += [e for e in (lo, hi) if np.isfinite(e) and e > 0.0]
        ends += [((x0, e), (x0 + span, e)) for e in own]
        shown = [e for e in own if lo_ax <= e <= hi_ax]
        if shown:
            ax.annotate(
                fmt_lam(max(shown)),
                xy=(x0 + 0.5 * span, max(shown)),
                xytext=(0, 2),
                textcoords="offset points",
                ha="center",
                va="bottom",
                fontsize="x-small",
                color="C3",
                bbox={"boxstyle": "square,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.8},
                zorder=5,  # above the segments it is written over
            )
    ax.add_collection(
        PolyCollection(boxes, facecolors="C3", alpha=0.12, linewidths=0, zorder=1), autolim=False
    )
    lines = LineCollection(ends, colors="C3", linewidths=1.2, zorder=2)
    ax.add_collection(lines, autolim=False)
    return lines
