"""Plots of scaling results: motor torques, feasible sets Λ(i, t), the paper's figures, the
tracking error and limits of a verification, and the non-uniform timings of
:mod:`dynscale.optimize`.

Computing and plotting are separate: every function here draws an existing
:class:`~dynscale.scaling.ScalingResult` (or :class:`~dynscale.verify.Verification`) and
computes nothing but what it draws. matplotlib is
imported only inside the functions. Each plot function takes ``ax=None`` (a new figure is
created then) and returns the artists it drew; none calls ``plt.show()``.

Examples
--------
>>> import matplotlib
>>> matplotlib.use("Agg")
>>> import dynscale
>>> from dynscale.plotting import plot_intervals, plot_torques
>>> case = dynscale.paper_case("I")
>>> result = dynscale.scale(case.robot, case.trajectory, case.limits)
>>> drawn = plot_torques(result, lam=2.0)
>>> len(drawn.torques)
2
>>> drawn = plot_intervals(result, joint=1)
>>> drawn.ax.get_yscale()
'log'
"""

from __future__ import annotations

import textwrap
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._checks import positive_scalar
from .errors import InputError, InputTypeError
from .intervals import IntervalSet
from .limits import LimitRows, limit_ratio

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Rectangle

    from .paper import PaperCase
    from .scaling import ScalingResult
    from .verify import Verification

__all__ = [
    "IntervalArtists",
    "LimitArtists",
    "SetArtists",
    "SpeedArtists",
    "TorqueArtists",
    "TorqueRatioArtists",
    "TrackingArtists",
    "job_figures",
    "optimize_figures",
    "paper_figures",
    "plot_intervals",
    "plot_limits",
    "plot_sets",
    "plot_timing_speed",
    "plot_torque_ratios",
    "plot_torques",
    "plot_tracking",
    "save_figure",
    "torque_bounds",
    "verification_figures",
]

#: Line styles of joints 1, 2, 3, ...: solid, dashed, then dotted and mixed dashes.
#: Dash-dot ("-.") is kept for the gravity-shifted bounds.
JOINT_STYLES: tuple[Any, ...] = (
    "-",
    "--",
    (0, (1, 1)),
    (0, (6, 2, 1, 2, 1, 2)),
    (0, (8, 3)),
    (0, (3, 1, 1, 1, 1, 1)),
)

#: The default range of a λ axis is clipped to this range.
LAM_AXIS_CLIP = (1e-3, 1e4)

_SUB = str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉")

_FIGSIZE = (7.0, 4.3)
_DPI = 130


@dataclass
class TorqueArtists:
    """What :func:`plot_torques` drew.

    Attributes
    ----------
    ax : Axes
    torques : list of Line2D
        One line per joint: x = t/λ (s), y = u(t) or u(t) − g(q(t)) (N·m).
    lower, upper : list of list of Line2D
        Per joint, the lines of its lower and upper torque bounds (one per
        :class:`~dynscale.limits.MotorTorque` limit). A constant bound is a horizontal line
        (``axhline``); a time-varying or gravity-shifted one is a line over the samples.
    """

    ax: Axes
    torques: list[Line2D]
    lower: list[list[Line2D]] = field(default_factory=list)
    upper: list[list[Line2D]] = field(default_factory=list)


@dataclass
class IntervalArtists:
    """What :func:`plot_intervals` drew.

    Attributes
    ----------
    ax : Axes
    segments : LineCollection
        One vertical segment per interval of Λ(joint, t) per sample, from its lower to its
        upper end clipped to the λ range of the axis (an end at 0 or ∞ is drawn at the
        axis edge). Its ``get_segments()`` are ((t, lo), (t, hi)) pairs, in sample order.
    empty : Line2D or None
        Markers at the bottom edge at the samples where Λ(joint, t) is empty.
    joint_ends : list of Line2D
        Horizontal lines at the finite, non-zero ends of Λ(joint) = ∩_t Λ(joint, t).
    bands : list of Rectangle
        Shaded bands, one per interval of Λ(joint), clipped to the axis range.
    feasible_ends : list of Line2D
        Horizontal lines at the finite, non-zero ends of the overall Λ when it differs from
        Λ(joint).
    lam_range : tuple of float
        The λ range of the axis.
    """

    ax: Axes
    segments: LineCollection
    empty: Line2D | None
    joint_ends: list[Line2D]
    bands: list[Rectangle]
    feasible_ends: list[Line2D]
    lam_range: tuple[float, float]


@dataclass
class SetArtists:
    """What :func:`plot_sets` drew.

    Attributes
    ----------
    ax : Axes
    bars : dict
        ``bars[(label, row)]`` is the list of Line2D drawn for the set of that result and
        row (``row`` is the joint index, or ``None`` for the overall Λ): one thick
        horizontal line per interval, clipped to the axis range.
    lam_range : tuple of float
    """

    ax: Axes
    bars: dict[tuple[str, int | None], list[Line2D]]
    lam_range: tuple[float, float]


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
        A marker at the worst breach of each :class:`~dynscale.verify.Violation` of the kind.
    """

    ax: Axes
    values: list[list[Line2D]]
    lower: list[list[Line2D]] = field(default_factory=list)
    upper: list[list[Line2D]] = field(default_factory=list)
    breaches: list[Line2D] = field(default_factory=list)


# -- helpers -------------------------------------------------------------------------------


def save_figure(fig: Figure, folder: str | Path, stem: str, *, dpi: float | None = None) -> Path:
    """Write ``fig`` as ``<folder>/<stem>.png`` atomically (:func:`dynscale._files.write_atomic`).

    ``stem`` must be a file name (no path separator: a job named "../x" cannot write outside
    ``folder``); the folder is created when missing. Raises
    :class:`~dynscale.errors.OutputError` when the file cannot be written.
    """
    import io

    from ._files import file_in, write_atomic

    path = file_in(folder, f"{stem}.png")
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi if dpi is not None else "figure")
    return write_atomic(path, buffer.getvalue())


def _check_dof(results: Sequence[ScalingResult]) -> None:
    for r in results:
        if len(r.per_joint) == 0:
            raise InputError("results: expected a robot with at least one joint, got 0 joints")


def _new_axes(ax: Axes | None) -> Axes:
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, ax = plt.subplots(figsize=_FIGSIZE, layout="constrained")
    return ax


def _joint_style(j: int) -> Any:
    return JOINT_STYLES[j % len(JOINT_STYLES)]


def _check_joint(result: ScalingResult, joint: int) -> int:
    dof = len(result.per_joint)
    if not isinstance(joint, (int, np.integer)) or isinstance(joint, bool):
        raise InputTypeError(f"joint: expected an int index, got {type(joint).__name__}")
    if not 0 <= joint < dof:
        raise InputError(f"joint: expected an index in [0, {dof - 1}] (0-based), got {joint}")
    return int(joint)


def _fmt_lam(lam: float) -> str:
    return "∞" if lam == np.inf else f"{lam:.4g}"


def _limit_rows(result: ScalingResult, kind: str) -> list[LimitRows]:
    """The inequality blocks of every limit of a kind in ``result.limits``, at its samples."""
    s = result.times / result.duration
    return [
        rows
        for lim in result.limits
        if lim.kind == kind
        for rows in lim.rows(result.polynomials, s)
    ]


def torque_bounds(result: ScalingResult) -> list[tuple[np.ndarray, np.ndarray]]:
    """The motor-torque bounds of a result at its samples.

    Parameters
    ----------
    result : ScalingResult

    Returns
    -------
    list of (lower, upper)
        One pair per :class:`~dynscale.limits.MotorTorque` limit in ``result.limits``, each
        an ndarray of shape (S, n), N·m (``lower = -upper`` for a symmetric limit): the
        bounds of :meth:`MotorTorque.rows <dynscale.limits.MotorTorque.rows>`. Empty when
        the result has no motor-torque limit.

    Examples
    --------
    >>> import dynscale
    >>> case = dynscale.paper_case("I")
    >>> result = dynscale.scale(case.robot, case.trajectory, case.limits, samples=5)
    >>> (lower, upper), = torque_bounds(result)
    >>> upper[0].tolist(), lower[0].tolist()
    ([90.0, 30.0], [-90.0, -30.0])
    """
    return [
        (np.array(r.lower, dtype=float), np.array(r.upper, dtype=float))
        for r in _limit_rows(result, "torque")
    ]


def _finite_ends(sets: Sequence[IntervalSet]) -> np.ndarray:
    return np.concatenate([np.empty(0), *(s.finite_ends for s in sets)])


def _default_lam_range(
    sets: Sequence[IntervalSet], focus: Sequence[IntervalSet] = ()
) -> tuple[float, float]:
    """From the least finite end / 10 to the greatest * 10, within :data:`LAM_AXIS_CLIP`.

    Ends of ``focus`` sets (the final sets) are always inside the range.
    """
    lo_clip, hi_clip = LAM_AXIS_CLIP
    ends = _finite_ends(sets)
    key = _finite_ends(focus)
    if ends.size == 0 and key.size == 0:
        return 0.1, 10.0
    both = np.concatenate([ends, key])
    lo = max(float(both.min()) / 10.0, lo_clip)
    hi = min(float(both.max()) * 10.0, hi_clip)
    if key.size:
        lo = min(lo, float(key.min()) / 2.0)
        hi = max(hi, float(key.max()) * 2.0)
    if hi <= lo:
        hi = lo * 100.0
    return float(lo), float(hi)


def _check_range(lam_range: Sequence[float]) -> tuple[float, float]:
    lo, hi = (float(x) for x in lam_range)
    if not (0.0 < lo < hi < np.inf):
        raise InputError(f"lam_range: expected 0 < low < high < inf, got ({lo}, {hi})")
    return lo, hi


def _clip(x: float, lo: float, hi: float) -> float:
    return float(min(max(x, lo), hi))


# -- torques -------------------------------------------------------------------------------


def plot_torques(
    result: ScalingResult,
    lam: float = 1.0,
    *,
    ax: Axes | None = None,
    shift_gravity: bool = False,
) -> TorqueArtists:
    """Plot the motor torque of each joint over time for the motion scaled by λ.

    Parameters
    ----------
    result : ScalingResult
    lam : float, default 1.0
        Scaling factor λ > 0; the scaled motion passes sample t at time t/λ, which is the
        time axis. λ = 1 is the original motion.
    ax : Axes, optional
        Axes to draw into; a new figure is created when None.
    shift_gravity : bool, default False
        Plot u − g(q(t)), the torque up to gravity, against the gravity-shifted bounds
        U⁻ − g(q(t)) and U⁺ − g(q(t)) (dash-dotted), as in the paper's Fig. 4. Gravity does
        not scale with λ, so this shows what λ can still change.

    Returns
    -------
    TorqueArtists
        The axes, one torque line per joint (solid for joint 1, dashed for joint 2, other
        styles for further joints) and the bound lines, in the joint's colour.

    Notes
    -----
    The torque is drawn at the samples of the result only, joined by straight lines: the
    limits are checked there and nowhere else.
    """
    lam = positive_scalar("lam", lam)
    ax = _new_axes(ax)
    t = result.scaled_times(lam)
    u = result.scaled_torque(lam)
    g = result.polynomials.torque[..., 0]
    y = u - g if shift_gravity else u
    bounds = torque_bounds(result)
    drawn = TorqueArtists(ax, [])
    for j in range(u.shape[1]):
        color, style = f"C{j}", _joint_style(j)
        name = f"joint {j + 1}"
        (line,) = ax.plot(t, y[:, j], color=color, linestyle=style, linewidth=1.8, label=name)
        drawn.torques.append(line)
        lowers, uppers = [], []
        sub = str(j + 1).translate(_SUB)
        for k, (lower, upper) in enumerate(bounds):
            first = k == 0
            lo_j, hi_j = lower[:, j], upper[:, j]
            if shift_gravity:
                kw = dict(color=color, linestyle="-.", linewidth=1.1, alpha=0.9)
                lab = f"±U{sub} − g{sub}(q)" if first else None
                (lo_line,) = ax.plot(t, lo_j - g[:, j], label=lab, **kw)
                (hi_line,) = ax.plot(t, hi_j - g[:, j], **kw)
            else:
                kw = dict(color=color, linestyle=(0, (1, 1.5)), linewidth=1.3, alpha=0.9)
                constant = np.all(lo_j == lo_j[0]) and np.all(hi_j == hi_j[0])
                if constant:
                    symmetric = lo_j[0] == -hi_j[0]
                    lab = (
                        (
                            f"±U{sub} = ±{hi_j[0]:g} N·m"
                            if symmetric
                            else f"U{sub} ∈ [{lo_j[0]:g}, {hi_j[0]:g}] N·m"
                        )
                        if first
                        else None
                    )
                    lo_line = ax.axhline(lo_j[0], label=lab, **kw)
                    hi_line = ax.axhline(hi_j[0], **kw)
                else:
                    lab = f"U{sub}±(t)" if first else None
                    (lo_line,) = ax.plot(t, lo_j, label=lab, **kw)
                    (hi_line,) = ax.plot(t, hi_j, **kw)
            lowers.append(lo_line)
            uppers.append(hi_line)
        drawn.lower.append(lowers)
        drawn.upper.append(uppers)
    ax.axhline(0.0, color="0.6", linewidth=0.6, zorder=0)
    ax.set_xlim(float(t[0]), float(t[-1]))
    ax.set_xlabel("time t/λ [s]" if lam != 1.0 else "time t [s]")
    ax.set_ylabel("u − g(q) [N·m]" if shift_gravity else "motor torque u [N·m]")
    what = "motor torque up to gravity" if shift_gravity else "motor torque"
    ax.set_title(
        f"{result.model} model, {what}, λ = {_fmt_lam(lam)} (T = {result.duration / lam:.4g} s)"
    )
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small", ncol=2, framealpha=0.85)
    return drawn


# -- Λ(joint, t) -----------------------------------------------------------------------------


def plot_intervals(
    result: ScalingResult,
    joint: int,
    *,
    ax: Axes | None = None,
    lam_range: Sequence[float] | None = None,
) -> IntervalArtists:
    """Plot the feasible set Λ(joint, t) at every sample time, on a logarithmic λ axis.

    As the paper's Figs. 2, 5 and 8: at each sample time t (x axis) the λ meeting all
    limits of the joint there are vertical segments (y axis, log scale); an end at 0 or at
    ∞ runs to the edge of the axis. The joint's set Λ(joint) = ∩_t Λ(joint, t) is shaded
    and its finite ends drawn as horizontal lines; the ends of the overall Λ (all joints)
    are drawn dashed when it differs.

    Parameters
    ----------
    result : ScalingResult
    joint : int
        Joint index, 0-based.
    ax : Axes, optional
        Axes to draw into; a new figure is created when None.
    lam_range : (float, float), optional
        The λ range of the axis. By default from the least finite end / 10 to the greatest
        finite end × 10 (ends of all Λ(joint, t), Λ(joint) and Λ), clipped to [1e-3, 1e4]
        (the ends of Λ(joint) and Λ are always shown).

    Returns
    -------
    IntervalArtists
    """
    from matplotlib.collections import LineCollection

    joint = _check_joint(result, joint)
    ax = _new_axes(ax)
    sets = result.sample_sets(joint)
    final = result.per_joint[joint]
    overall = result.feasible
    if lam_range is None:
        lo_ax, hi_ax = _default_lam_range(sets, [final, overall])
    else:
        lo_ax, hi_ax = _check_range(lam_range)
    color = f"C{joint}"

    segs, empty_t = [], []
    for t, s in zip(result.times, sets, strict=True):
        if s.is_empty:
            empty_t.append(t)
        for lo, hi in s:
            segs.append(((t, _clip(lo, lo_ax, hi_ax)), (t, _clip(hi, lo_ax, hi_ax))))
    width = 2.2 if result.times.size <= 80 else 1.2
    segments = LineCollection(
        segs, colors=color, linewidths=width, label=f"Λ({joint + 1}, t)", zorder=3
    )
    ax.add_collection(segments)
    empty = None
    if empty_t:
        (empty,) = ax.plot(
            empty_t,
            np.full(len(empty_t), lo_ax),
            linestyle="none",
            marker="x",
            color="k",
            markersize=5,
            clip_on=False,
            label="Λ(t) = ∅",
            zorder=4,
        )

    bands, joint_ends = [], []
    for k, (lo, hi) in enumerate(final):
        a, b = _clip(lo, lo_ax, hi_ax), _clip(hi, lo_ax, hi_ax)
        bands.append(
            ax.axhspan(
                a,
                b,
                color="C3",
                alpha=0.12,
                zorder=1,
                label=f"Λ({joint + 1}) = {final}" if k == 0 else None,
            )
        )
        # Lower ends labelled just below their line, upper ends just above: close ends of a
        # narrow interval stay readable.
        for end, va in ((lo, "top"), (hi, "bottom")):
            if np.isfinite(end) and end > 0.0:
                joint_ends.append(ax.axhline(end, color="C3", linewidth=1.3, zorder=2))
                ax.annotate(
                    f"{end:.4g}",
                    xy=(1.0, end),
                    xycoords=("axes fraction", "data"),
                    xytext=(3, 0),
                    textcoords="offset points",
                    va=va,
                    fontsize="small",
                    color="C3",
                )
    if final.is_empty:
        ax.plot([], [], " ", label=f"Λ({joint + 1}) = ∅")

    feasible_ends = []
    if not overall.isclose(final):
        first = True
        for lo, hi in overall:
            for end in (lo, hi):
                if np.isfinite(end) and end > 0.0:
                    feasible_ends.append(
                        ax.axhline(
                            end,
                            color="k",
                            linestyle="--",
                            linewidth=1.1,
                            zorder=2,
                            label=f"Λ = {overall}" if first else None,
                        )
                    )
                    first = False
        if first:
            ax.plot([], [], " ", label=f"Λ = {overall}")

    ax.set_yscale("log")
    ax.set_ylim(lo_ax, hi_ax)
    t0, t1 = float(result.times[0]), float(result.times[-1])
    pad = 0.02 * (t1 - t0)
    ax.set_xlim(t0 - pad, t1 + pad)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("scaling factor λ")
    ax.set_title(f"{result.model} model, feasible λ of joint {joint + 1} at each sample")
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(loc="best", fontsize="small", framealpha=0.85)
    return IntervalArtists(
        ax, segments, empty, joint_ends, bands, feasible_ends, (float(lo_ax), float(hi_ax))
    )


# -- sets side by side -------------------------------------------------------------------------


def plot_sets(
    results: Mapping[str, ScalingResult],
    *,
    ax: Axes | None = None,
    lam_range: Sequence[float] | None = None,
) -> SetArtists:
    """Compare the feasible sets of several results, per joint and overall.

    One row per joint and one for the overall Λ; within a row one thick horizontal bar per
    result (e.g. the elastic and the rigid model), on a logarithmic λ axis. Ends at 0 or ∞
    run to the edge of the axis; each bar is labelled with its set.

    Parameters
    ----------
    results : mapping of str to ScalingResult
        Label → result, all with the same number of joints, e.g.
        ``{"elastic": ..., "rigid": ...}``.
    ax : Axes, optional
        Axes to draw into; a new figure is created when None.
    lam_range : (float, float), optional
        The λ range of the axis; by default as for :func:`plot_intervals`, from the ends of
        all the sets drawn.

    Returns
    -------
    SetArtists
    """
    if not results:
        raise InputError("results: expected at least one result, got none")
    labels = list(results)
    dofs = {len(r.per_joint) for r in results.values()}
    if len(dofs) != 1:
        raise InputError(f"results: expected the same number of joints, got {sorted(dofs)}")
    dof = dofs.pop()
    ax = _new_axes(ax)
    rows: list[int | None] = [*range(dof), None]
    every = [s for r in results.values() for s in (*r.per_joint, r.feasible)]
    if lam_range is None:
        lo_ax, hi_ax = _default_lam_range(every, every)
    else:
        lo_ax, hi_ax = _check_range(lam_range)

    m = len(labels)
    height = 0.8 / m
    bars: dict[tuple[str, int | None], list[Line2D]] = {}
    yticks, yticklabels = [], []
    for i, row in enumerate(rows):
        base = len(rows) - 1 - i  # joint 1 at the top, the overall Λ at the bottom
        yticks.append(base)
        yticklabels.append("Λ (all)" if row is None else f"Λ(joint {row + 1})")
        for k, label in enumerate(labels):
            r = results[label]
            s = r.feasible if row is None else r.per_joint[row]
            y = base + 0.4 - height * (k + 0.5)
            lines = []
            for lo, hi in s:
                a, b = _clip(lo, lo_ax, hi_ax), _clip(hi, lo_ax, hi_ax)
                if a == b:  # an isolated point: draw a marker so it shows
                    (line,) = ax.plot([a], [y], marker="|", markersize=12, color=f"C{k}")
                else:
                    (line,) = ax.plot(
                        [a, b],
                        [y, y],
                        color=f"C{k}",
                        linewidth=7,
                        solid_capstyle="butt",
                    )
                lines.append(line)
            bars[(label, row)] = lines
            # The set, written just above its bar from the left edge.
            ax.annotate(
                f"{label}: {s}",
                xy=(0.0, y),
                xycoords=("axes fraction", "data"),
                xytext=(4, 4.5),
                textcoords="offset points",
                va="bottom",
                fontsize="small",
                color=f"C{k}",
            )
        if i:
            ax.axhline(base + 0.5, color="0.8", linewidth=0.8)
    ax.set_xscale("log")
    ax.set_xlim(lo_ax, hi_ax)
    ax.set_ylim(-0.5, len(rows) - 0.5)
    ax.set_yticks(yticks, yticklabels)
    ax.set_xlabel("scaling factor λ")
    ax.grid(True, axis="x", which="major", alpha=0.3)
    return SetArtists(ax, bars, (float(lo_ax), float(hi_ax)))


# -- the paper's figures -------------------------------------------------------------------


def _figure() -> tuple[Figure, Axes]:
    from matplotlib.figure import Figure

    fig = Figure(figsize=_FIGSIZE, dpi=_DPI, layout="constrained")
    return fig, fig.add_subplot()


def _legend_below(ax: Axes, ncol: int) -> None:
    """Move the legend of the axes below them, out of the way of the curves."""
    handles, labels = ax.get_legend_handles_labels()
    legend = ax.get_legend()
    if legend is not None:
        legend.remove()
    ax.figure.legend(
        handles,
        labels,
        loc="outside lower center",
        ncol=min(ncol, len(labels)),
        fontsize="small",
        frameon=False,
    )


def paper_figures(
    case: PaperCase, results: Mapping[str, ScalingResult], outdir: str | Path
) -> list[Path]:
    """Write PNG figures equivalent to the paper's figures for one case of Section 5.

    Parameters
    ----------
    case : PaperCase
        From :func:`dynscale.paper.paper_case`.
    results : mapping
        ``{"elastic": ScalingResult, "rigid": ScalingResult}`` of the case.
    outdir : str or Path
        Directory for the files; created when missing.

    Returns
    -------
    list of Path
        The files written, in figure order. Per case:

        * I: ``fig01_caseI_torques_before.png`` (λ = 1), ``fig02_caseI_intervals_joint2.png``,
          ``fig03_caseI_torques_lambda_max.png``;
        * II: ``fig04_caseII_torques_before.png`` (u − g against the gravity-shifted bounds),
          ``fig05_caseII_intervals_joint1.png``, ``fig06_caseII_torques_lambda_max.png``,
          ``fig07_caseII_torques_lambda_min.png``;
        * III: ``fig08_caseIII_intervals_joint1.png``, ``fig09_caseIII_torques_lambda_max.png``
          (λ = c, the top of the last interval), ``fig10_caseIII_torques_first_top.png``
          (λ = a, the top of the first interval);
        * every case: ``case<name>_sets.png``, the elastic and rigid sets per joint.

        Intervals are those of the elastic model. A figure of torques at a scaling that does
        not exist (Λ empty, λ_max = ∞, λ_min = 0, or a single interval for Fig. 10) is
        skipped.
    """
    missing = {"elastic", "rigid"} - set(results)
    if missing:
        raise InputError(f"results: expected 'elastic' and 'rigid' results, got {sorted(results)}")
    el = results["elastic"]
    name = case.name
    written: list[Path] = []

    def save(fig: Figure, stem: str) -> None:
        written.append(save_figure(fig, outdir, stem))

    def torques(num: int, what: str, lam: float, heading: str, shift: bool = False) -> None:
        if not (np.isfinite(lam) and lam > 0.0):
            return
        fig, ax = _figure()
        plot_torques(el, lam, ax=ax, shift_gravity=shift)
        _legend_below(ax, 4)
        ax.set_title(f"Fig. {num}, case {name}: {heading}, λ = {lam:.4g}", fontsize="medium")
        save(fig, f"fig{num:02d}_case{name}_torques_{what}")

    def intervals(num: int, joint: int) -> None:
        fig, ax = _figure()
        plot_intervals(el, joint, ax=ax)
        _legend_below(ax, 3)
        ax.set_title(
            f"Fig. {num}, case {name}: Λ(joint {joint + 1}, t), elastic model",
            fontsize="medium",
        )
        save(fig, f"fig{num:02d}_case{name}_intervals_joint{joint + 1}")

    ok = el.success
    if name == "I":
        torques(1, "before", 1.0, "motor torques before scaling")
        intervals(2, 1)
        if ok:
            torques(3, "lambda_max", el.lambda_max, "motor torques at λ_max")
    elif name == "II":
        torques(4, "before", 1.0, "motor torques up to gravity before scaling", shift=True)
        intervals(5, 0)
        if ok:
            torques(6, "lambda_max", el.lambda_max, "motor torques at λ_max")
            torques(7, "lambda_min", el.lambda_min, "motor torques at λ_min")
    else:
        intervals(8, 0)
        if ok:
            torques(9, "lambda_max", el.lambda_max, "motor torques at λ_max = c")
            if len(el.feasible) >= 2:
                first_top = float(el.feasible.hi[0])
                torques(10, "first_top", first_top, "motor torques at the first top a")

    fig, ax = _figure()
    plot_sets({m: results[m] for m in ("elastic", "rigid")}, ax=ax)
    ax.set_title(f"Case {name}: {case.title}", fontsize="medium")
    save(fig, f"case{name}_sets")
    return written


# -- the figures of a job ------------------------------------------------------------------


def _grid(n: int) -> tuple[int, int]:
    cols = 1 if n == 1 else 2 if n <= 4 else 3 if n <= 9 else 4
    return -(-n // cols), cols


_QUANTITY_LABELS = {
    "motor_velocity": ("motor velocity θ̇", "θ̇ [rad/s]"),
    "transmission_torque": ("transmission torque K(θ − q)", "K(θ − q) [N·m]"),
    "deflection": ("joint deflection θ − q", "θ − q [rad]"),
    "velocity": ("link velocity q̇", "q̇ [rad/s]"),
    "acceleration": ("link acceleration q̈", "q̈ [rad/s²]"),
    "jerk": ("link jerk q⁽³⁾", "q⁽³⁾ [rad/s³]"),
}


def _torque_panels(result: ScalingResult, lam: float, heading: str, kind: str = "torque") -> Figure:
    """One panel per joint: u_i (or the quantity a limit kind bounds) over t/λ, with bounds."""
    from matplotlib.figure import Figure

    from .limits import KINDS
    from .polynomials import polyval

    dof = len(result.per_joint)
    rows, cols = _grid(dof)
    fig = Figure(figsize=(max(7.0, 3.3 * cols), 2.0 * rows + 0.9), dpi=_DPI, layout="constrained")
    axes = fig.subplots(rows, cols, sharex=True, squeeze=False).ravel()
    t = result.scaled_times(lam)
    if kind == "torque":
        u, bounds, ylabel = result.scaled_torque(lam), torque_bounds(result), "u [N·m]"
    else:
        coeffs = getattr(result.polynomials, KINDS[kind].quantity)
        u = polyval(coeffs, lam)
        bounds = [(r.lower, r.upper) for r in _limit_rows(result, kind)]
        ylabel = _QUANTITY_LABELS.get(kind, (kind, kind))[1]
    for j in range(dof):
        ax = axes[j]
        ax.plot(t, u[:, j], color=f"C{j}", linewidth=1.6)
        for lower, upper in bounds:
            for b in (lower[:, j], upper[:, j]):
                if np.all(b == b[0]):
                    ax.axhline(b[0], color="0.25", linestyle=(0, (1, 1.5)), linewidth=1.1)
                else:
                    ax.plot(t, b, color="0.25", linestyle=(0, (1, 1.5)), linewidth=1.1)
        ax.axhline(0.0, color="0.6", linewidth=0.6, zorder=0)
        # How far through its bounds the quantity gets (limit_ratio: ≤ 1 within them).
        peak = max(
            (float(np.max(limit_ratio(u[:, j], lo[:, j], hi[:, j]))) for lo, hi in bounds),
            default=None,
        )
        share = f", peak {100 * peak:.0f} % of limit" if peak is not None else ""
        ax.set_title(f"joint {j + 1}{share}", fontsize="small")
        ax.tick_params(labelsize="small")
        ax.grid(True, alpha=0.3)
        ax.set_xlim(float(t[0]), float(t[-1]))
    for ax in axes[dof:]:
        ax.set_visible(False)
    for ax in axes[(rows - 1) * cols :]:
        ax.set_xlabel("time t/λ [s]" if lam != 1.0 else "time t [s]", fontsize="small")
    for ax in axes[::cols]:
        ax.set_ylabel(ylabel, fontsize="small")
    what = "torque" if kind == "torque" else kind.replace("_", " ")
    fig.suptitle(heading + f" (dotted: {what} limits)", fontsize="medium")
    return fig


def _interval_panels(result: ScalingResult, heading: str) -> Figure:
    """One panel per joint: Λ(i, t) at each sample, on a λ axis common to all panels."""
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from matplotlib.ticker import NullLocator

    dof = len(result.per_joint)
    rows, cols = _grid(dof)
    fig = Figure(figsize=(max(7.0, 3.3 * cols), 2.2 * rows + 1.1), dpi=_DPI, layout="constrained")
    axes = fig.subplots(rows, cols, sharex=True, sharey=True, squeeze=False).ravel()
    sets = [s for j in range(dof) for s in result.sample_sets(j)]
    lam_range = _default_lam_range(sets, [*result.per_joint, result.feasible])
    for j in range(dof):
        ax = axes[j]
        drawn = plot_intervals(result, j, ax=ax, lam_range=lam_range)
        drawn.segments.set_linewidth(1.2)
        ax.yaxis.set_minor_locator(NullLocator())  # minor log ticks: unreadable, and slow
        legend = ax.get_legend()
        if legend is not None:
            legend.remove()
        ax.set_title(f"joint {j + 1}: Λ({j + 1}) = {result.per_joint[j]}", fontsize="small")
        ax.set_xlabel("")
        ax.set_ylabel("")
        ax.tick_params(labelsize="small")
    for ax in axes[dof:]:
        ax.set_visible(False)
    for ax in axes[(rows - 1) * cols :]:
        ax.set_xlabel("time t [s]", fontsize="small")
    for ax in axes[::cols]:
        ax.set_ylabel("λ", fontsize="small")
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
    fig.legend(
        handles=handles,
        loc="outside lower center",
        ncol=3 if cols >= 3 else 2,
        fontsize="small",
        frameon=False,
    )
    fig.suptitle(heading, fontsize="medium")
    return fig


def job_figures(
    results: Mapping[str, ScalingResult],
    outdir: str | Path,
    *,
    name: str = "job",
    title: str | None = None,
) -> list[Path]:
    """Write the PNG figures of a job: sets, motor torques and Λ(i, t) for every model.

    Parameters
    ----------
    results : mapping of str to ScalingResult
        Model name → result, e.g. ``{"elastic": ..., "rigid": ...}``, all of one robot.
    outdir : str or Path
        Directory for the files; created when missing.
    name : str
        Prefix of the file names.
    title : str, optional
        Heading of the sets figure (default: ``name``).

    Returns
    -------
    list of Path
        The files written:

        * ``<name>_sets.png``: Λ(i) and Λ of every result side by side;
        * per model ``<m>``: ``<name>_<m>_torques_lambda1.png`` (the motion as given),
          ``<name>_<m>_torques_lambda_max.png`` and ``<name>_<m>_torques_lambda_min.png``
          (skipped where λ_max or λ_min is 0, ∞ or Λ is empty),
          ``<name>_<m>_<kind>_lambda_max.png`` for every other limit kind with symmetric
          bounds (e.g. ``motor_velocity``), one panel per joint,
          ``<name>_<m>_intervals.png`` (Λ(i, t) of every joint) and
          ``<name>_<m>_intervals_joint<i>.png`` for the joint setting λ_max.

        Torques of robots with more than three joints are drawn one panel per joint.

    Examples
    --------
    >>> import tempfile
    >>> import dynscale
    >>> case = dynscale.paper_case("I")
    >>> res = {m: dynscale.scale(case.robot, case.trajectory, case.limits, samples=11, model=m)
    ...        for m in ("elastic", "rigid")}
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     files = job_figures(res, folder, name="case1")
    >>> [f.name for f in files][:3]
    ['case1_sets.png', 'case1_elastic_torques_lambda1.png', 'case1_elastic_torques_lambda_max.png']
    """
    if not results:
        raise InputError("results: expected at least one result, got none")
    _check_dof(list(results.values()))
    written: list[Path] = []

    def save(fig: Figure, stem: str) -> None:
        written.append(save_figure(fig, outdir, stem))

    from matplotlib.figure import Figure

    rows = len(next(iter(results.values())).per_joint) + 1
    height = max(_FIGSIZE[1], 1.2 + 0.3 * len(results) * rows)
    fig = Figure(figsize=(_FIGSIZE[0], height), dpi=_DPI, layout="constrained")
    ax = fig.add_subplot()
    drawn = plot_sets(results, ax=ax)
    if drawn.lam_range[0] < 1.0 < drawn.lam_range[1]:
        line = ax.axvline(1.0, color="0.3", linestyle="--", linewidth=1.0)
        ax.legend(
            [line],
            ["λ = 1: the motion as given"],
            loc="lower right",
            fontsize="small",
            framealpha=0.9,
        )
    heading = textwrap.fill(title or f"{name}: feasible scalings per joint", width=80)
    ax.set_title(heading, fontsize="medium")
    save(fig, f"{name}_sets")

    for model, res in results.items():
        dof = len(res.per_joint)
        scalings = [("lambda1", 1.0, "as given")]
        if res.success:
            scalings.append(("lambda_max", res.lambda_max, "at λ_max (fastest)"))
            scalings.append(("lambda_min", res.lambda_min, "at λ_min (slowest)"))
        for what, lam, words in scalings:
            if not (np.isfinite(lam) and lam > 0.0):
                continue
            heading = (
                f"{name}, {model} model: motor torques {words}, λ = {lam:.4g}, "
                f"T = {res.duration / lam:.4g} s"
            )
            if dof > 3:
                fig = _torque_panels(res, lam, heading)
            else:
                fig, ax = _figure()
                plot_torques(res, lam, ax=ax)
                _legend_below(ax, 4)
                ax.set_title(heading, fontsize="medium")
            save(fig, f"{name}_{model}_torques_{what}")
        if res.success and np.isfinite(res.lambda_max):
            kinds = dict.fromkeys(lim.kind for lim in res.limits if hasattr(lim, "maximum"))
            for kind in kinds:
                words = _QUANTITY_LABELS.get(kind, (kind,))[0]
                heading = (
                    f"{name}, {model} model: {words} at λ_max = {res.lambda_max:.4g}, "
                    f"T = {res.duration / res.lambda_max:.4g} s"
                )
                save(
                    _torque_panels(res, res.lambda_max, heading, kind),
                    f"{name}_{model}_{kind}_lambda_max",
                )
        heading = f"{name}, {model} model: feasible λ of each joint at each sample"
        save(_interval_panels(res, heading), f"{name}_{model}_intervals")
        top = [e for e in res.ends if e.end == "upper" and e.lam == res.lambda_max]
        if top:
            j = top[0].joint
            fig, ax = _figure()
            plot_intervals(res, j, ax=ax)
            _legend_below(ax, 3)
            ax.set_title(
                f"{name}, {model} model: Λ(joint {j + 1}, t), the joint setting "
                f"λ_max = {res.lambda_max:.4g}",
                fontsize="medium",
            )
            save(fig, f"{name}_{model}_intervals_joint{j + 1}")
    return written


# -- verification ----------------------------------------------------------------------------


def plot_tracking(result: Verification, *, ax: Axes | None = None) -> TrackingArtists:
    """Plot |q − q_desired| of each joint over the scaled time (log scale).

    Parameters
    ----------
    result : Verification
        From :func:`dynscale.verify`.
    ax : Axes, optional
        Axes to draw into; a new figure is created when None.

    Returns
    -------
    TrackingArtists
        One error line per joint, over the grid points the simulation reached, and the
        tolerance line.
    """
    ax = _new_axes(ax)
    sim = result.simulation
    err = np.abs(sim.link_error)
    # Below the round-off of q itself the error is noise: draw it at that floor.
    floor = np.finfo(float).eps * max(1.0, float(np.max(np.abs(sim.q_desired))))
    errors = []
    for j in range(err.shape[1]):
        (line,) = ax.semilogy(
            sim.reached_times, np.maximum(err[:, j], floor), label=f"joint {j + 1}"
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
    result: Verification, kind: str = "torque", *, ax: Axes | None = None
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

    Returns
    -------
    LimitArtists
        Per joint the quantity (in the joint's colour) and its bounds (dash-dot), and a
        cross at the worst breach of each violation of the kind.
    """
    ax = _new_axes(ax)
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
                taus, result.simulation.torque[:, j], color=c, label=f"u, joint {j + 1}"
            )
            drawn.values[j].append(line)
    for b, tr in enumerate(traces):
        for j, c in enumerate(colors):
            label = f"joint {j + 1}" if b == 0 else None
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


def verification_figures(
    result: Verification, directory: str | Path, stem: str = "verify"
) -> list[Path]:
    """Write the tracking error and torque figures of a verification as PNG files.

    Parameters
    ----------
    result : Verification
    directory : str or Path
        Created when missing.
    stem : str
        Prefix of the file names.

    Returns
    -------
    list of Path
        ``<stem>_tracking.png`` (:func:`plot_tracking`) and ``<stem>_torque.png``
        (:func:`plot_limits` of the motor torque).
    """
    files = []
    for name, draw in (("tracking", plot_tracking), ("torque", plot_limits)):
        fig, ax = _figure()
        draw(result, ax=ax)
        files.append(save_figure(fig, directory, f"{stem}_{name}"))
    return files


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
        Model → result of :func:`dynscale.optimize.optimize_timing`.
    toppra : mapping, optional
        The output of :func:`dynscale.compare.toppra_timing`; drawn when successful. Its
        ṡ spikes where the path is at rest (the ends): the y range keeps the others readable.
    ax : Axes, optional
        Axes to draw into; a new figure is created when None.

    Returns
    -------
    SpeedArtists
    """
    ax = _new_axes(ax)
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
    ax.legend(fontsize="small", loc="upper right")
    ax.grid(True, alpha=0.3)
    return drawn


def plot_torque_ratios(
    series: Mapping[str, tuple[np.ndarray, np.ndarray]],
    joint: int,
    *,
    ax: Axes | None = None,
    color: Any = None,
) -> TorqueRatioArtists:
    """Plot one joint's motor torque normalized to its bounds (±1 at the limits) over t.

    Parameters
    ----------
    series : mapping of str to (t, u)
        From :func:`dynscale.optimize.torque_ratios` ("optimized" solid, "uniform" dashed)
        and :func:`dynscale.compare.toppra_torque_ratios` ("toppra", dotted, in TOPP-RA's
        colour); u is (S, n). Each line is labelled with its name and T = t[-1].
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
    ax = _new_axes(ax)
    lines = {}
    for name, (t, u) in series.items():
        style, lw, words = _RATIO_STYLES[name]
        c = TIMING_COLORS["toppra"] if name == "toppra" else color
        (lines[name],) = ax.plot(
            t, u[:, joint], style, color=c, lw=lw, label=f"{words}, T = {t[-1]:.4g} s"
        )
    limits = [ax.axhline(1.0, color="k", lw=0.8), ax.axhline(-1.0, color="k", lw=0.8)]
    ax.set_ylim(-1.15, 1.15)
    ax.set_ylabel(f"joint {joint + 1}")
    ax.grid(True, alpha=0.3)
    return TorqueRatioArtists(ax, lines, limits)


def optimize_figures(
    results: Mapping[str, Any],
    outdir: str | Path,
    stem: str = "optimize",
    toppra: Mapping[str, Any] | None = None,
) -> list[Path]:
    """ṡ(t) of every timing, and the motor torques over their limits.

    Parameters
    ----------
    results : dict of str to TimingResult
        Model → optimized timing.
    outdir : path
        Folder of the PNG files.
    stem : str
        Start of the file names: ``{stem}_sdot.png`` (ṡ(t) of the optimized and uniform
        timings of each model, and TOPP-RA's, :func:`plot_timing_speed`),
        ``{stem}_{model}_torque.png`` (each joint's torque normalized to its bounds, ±1 at
        the limits, along the optimized and the uniform timing, and for the rigid model
        along TOPP-RA's, :func:`plot_torque_ratios`).
    toppra : dict, optional
        The output of :func:`dynscale.compare.toppra_timing`.

    Returns
    -------
    list of Path
    """
    from matplotlib.figure import Figure

    from .compare import toppra_torque_ratios
    from .optimize import torque_ratios

    topp = toppra if toppra and toppra.get("success") else None
    files = []
    fig = Figure(figsize=(7.5, 4.2))
    plot_timing_speed(results, topp, ax=fig.add_subplot())
    fig.tight_layout()
    files.append(save_figure(fig, outdir, f"{stem}_sdot", dpi=120))
    for model, res in results.items():
        series = torque_ratios(res)
        if not series:
            continue
        if topp is not None and model == "rigid":
            ratios = toppra_torque_ratios(res, topp)
            if ratios is not None:
                series["toppra"] = ratios
        n = series["optimized"][1].shape[1]
        cols = 2 if n > 3 else 1
        rows = -(-n // cols)
        fig = Figure(figsize=(7.5 if cols == 2 else 7, 1.9 * rows + 0.9))
        axes = fig.subplots(rows, cols, sharex=True, squeeze=False)
        for j in range(rows * cols):
            ax = axes.flat[j]
            if j >= n:
                ax.set_visible(False)
                above = axes.flat[j - cols]
                above.xaxis.set_tick_params(labelbottom=True)
                above.set_xlabel("t [s]")
                continue
            plot_torque_ratios(series, j, ax=ax, color=TIMING_COLORS.get(model))
        for ax in axes[-1]:
            if ax.get_visible():
                ax.set_xlabel("t [s]")
        title = f"{model} model: motor torque over its limits (±1 = limit)"
        if topp is not None and model == "elastic" and topp.get("elastic_by_fit"):
            title += (
                f"\nTOPP-RA's timing would need ≥ {topp['elastic_by_fit'][0][3]:.2g}× "
                "the limit here (off the scale)"
            )
        fig.suptitle(title, fontsize="medium")
        handles, labels = axes.flat[0].get_legend_handles_labels()
        fig.legend(
            handles,
            labels,
            loc="lower center",
            ncol=len(series),
            fontsize="small",
            bbox_to_anchor=(0.5, 0.0),
        )
        fig.tight_layout(rect=(0, 0.5 / (1.9 * rows + 0.9), 1, 1))
        files.append(save_figure(fig, outdir, f"{stem}_{model}_torque", dpi=120))
    return files
