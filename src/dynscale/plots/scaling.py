"""Axes-level plots of uniform scaling results: motor torques over time, the feasible sets
Λ(i, t) at each sample, and the sets of several results side by side.

Each function draws an existing :class:`~dynscale.scaling.ScalingResult` and computes nothing
but what it draws (the result's own polynomials evaluated at λ). It takes ``ax=None`` and
returns the artists it drew; the figures of one panel per joint are in
:mod:`dynscale.plots.panels`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .._checks import positive_scalar
from ..errors import InputError
from ..limits import LimitRows
from .style import (
    LAM_LABEL,
    THIN_BUCKETS,
    check_joint,
    check_range,
    clip,
    default_lam_range,
    finite_ends,
    fmt_lam,
    hline,
    joint_label,
    joint_style,
    new_axes,
    plain_log_ticks,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Rectangle

    from ..intervals import IntervalSet
    from ..scaling import LimitingEnd, ScalingResult

__all__ = [
    "IntervalArtists",
    "SetArtists",
    "TorqueArtists",
    "drawn_sets",
    "end_words",
    "ends_at",
    "limit_rows",
    "mark_ends",
    "nominal_of",
    "plot_intervals",
    "plot_sets",
    "plot_torques",
    "robust_envelope",
    "torque_bounds",
]

_SUB = str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉")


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
    ends : list of Line2D
        One marker per end of Λ set by a torque limit at this λ (λ = λ_max or an interval's
        end): at the time t/λ and the torque where the limit is reached, labelled with the
        end and the joint.
    envelopes : list of PolyCollection
        For a robust result (over a parameter box), per joint the band between the least
        and the greatest torque over the box's vertex models at each sample (the torque
        lines are then the nominal robot's); empty otherwise.
    """

    ax: Axes
    torques: list[Line2D]
    lower: list[list[Line2D]] = field(default_factory=list)
    upper: list[list[Line2D]] = field(default_factory=list)
    ends: list[Line2D] = field(default_factory=list)
    envelopes: list[Any] = field(default_factory=list)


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
        Beyond ``4 * THIN_BUCKETS`` samples (4,000), one per interval of the union of each
        run of consecutive samples, at the run's first time (see :func:`drawn_sets`).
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


def limit_rows(result: ScalingResult, kind: str) -> list[LimitRows]:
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
        for r in limit_rows(result, "torque")
    ]


# -- torques -------------------------------------------------------------------------------


def nominal_of(result: ScalingResult) -> ScalingResult:
    """What the lines of a figure draw: a robust result's nominal result (its polynomials
    and samples: a certified robust result refines its own samples), else the result."""
    return result.nominal if result.nominal is not None else result


def robust_envelope(
    result: ScalingResult, lam: float, kind: str = "torque"
) -> tuple[np.ndarray, np.ndarray] | None:
    """The least and greatest value over the parameter box of what limits of ``kind``
    bound, of the motion scaled by λ, at each sample, shapes (S, n); None for a result
    without a box.

    The worst vertex model per sample: the quantity is multi-affine in the box's
    parameters, so its extremes over the box are at vertices
    (:func:`dynscale.uncertainty.vertex_values`). A robust result's own polynomials are
    the nominal robot's.
    """
    from ..quantities import by_kind
    from ..uncertainty import vertex_values

    box = result.uncertainty
    if box is None or result.robot is None or result.trajectory is None:
        return None
    name = by_kind(kind).name
    values = vertex_values(
        box, result.robot, result.trajectory, result.times, result.model, name, lam
    )
    return values.min(axis=0), values.max(axis=0)


def ends_at(result: ScalingResult, lam: float, kind: str | None = None) -> list[LimitingEnd]:
    """The ends of Λ at λ = ``lam`` (of limits of ``kind``, or any), e.g. the one at λ_max."""
    return [
        e
        for e in result.ends
        if np.isclose(e.lam, lam, rtol=1e-12, atol=0.0) and (kind is None or e.kind == kind)
    ]


def end_words(end: LimitingEnd, result: ScalingResult, names: Sequence[str] | None) -> str:
    """ "λ_max: torque upper bound of joint 2" (λ_max, λ_min, or the interval's end)."""
    which = (
        "λ_max"
        if end.lam == result.lambda_max
        else "λ_min"
        if end.lam == result.lambda_min
        else f"{end.end} end"
    )
    return f"{which}: {end.kind} {end.bound} bound of {joint_label(end.joint, names)}"


def mark_ends(
    result: ScalingResult,
    lam: float,
    kind: str,
    axes_of: Any,
    values: np.ndarray,
    names: Sequence[str] | None,
    *,
    panels: bool = False,
    envelope: tuple[np.ndarray, np.ndarray] | None = None,
) -> list[Line2D]:
    """Mark where each end of Λ at ``lam`` is set: a circle at the joint's value there.

    ``axes_of(j)`` gives the axes of joint j; ``values`` (S, n) is what is drawn there. The
    words go into the panel's title (``panels``) or a box in the lower left corner. With a
    robust ``envelope`` (:func:`robust_envelope`) the circle is on its edge: the vertex
    model that sets the end reaches the bound there, not the nominal robot.
    """
    drawn: list[Line2D] = []
    t = result.scaled_times(lam)
    notes: dict[int, list[str]] = {}
    for end in ends_at(result, lam, kind):
        ax = axes_of(end.joint)
        drawn_at = values if envelope is None else envelope[1 if end.bound == "upper" else 0]
        x, y = float(t[end.sample]), float(drawn_at[end.sample, end.joint])
        (mark,) = ax.plot(
            [x],
            [y],
            marker="o",
            markersize=9,
            markerfacecolor="none",
            markeredgewidth=1.8,
            color="k",
            linestyle="none",
            zorder=5,
            clip_on=False,  # an end at the last sample sits on the axes' edge
            label="where the end of Λ is set" if not drawn else None,
        )
        drawn.append(mark)
        words = end_words(end, result, names)
        if panels:
            which, what = words.split(": ", 1)
            notes.setdefault(end.joint, []).append(
                f"○ sets {which}: {what.split(' of ')[0]}, t/λ = {x:.3g} s"
            )
        else:
            notes.setdefault(-1, []).append(f"○ {words}, t/λ = {x:.3g} s")
    for j, lines in notes.items():
        ax = axes_of(max(j, 0))
        box = ax.text(
            0.01,
            0.02,
            "\n".join(lines),
            transform=ax.transAxes,
            fontsize="x-small",
            va="bottom",
            ha="left",
            bbox={"boxstyle": "round,pad=0.25", "fc": "white", "ec": "0.6", "alpha": 0.9},
            zorder=6,
        )
        box.set_in_layout(False)  # a note inside the axes: the layout stays as it is
    return drawn


def plot_torques(
    result: ScalingResult,
    lam: float = 1.0,
    *,
    ax: Axes | None = None,
    shift_gravity: bool = False,
    joint_names: Sequence[str] | None = None,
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
    joint_names : sequence of str, optional
        The model's joint names (``robot.joint_names``), shown in the legend.

    Returns
    -------
    TorqueArtists
        The axes, one torque line per joint (solid for joint 1, dashed for joint 2, other
        styles for further joints) and the bound lines, in the joint's colour; a circle
        where an end of Λ at this λ is set by a torque limit, with its words in a box. For
        a robust result (``result.uncertainty``) the lines are the nominal robot's and a
        band in the joint's colour is the torque over the box (its worst vertex model at
        each sample: :func:`robust_envelope`; not drawn with ``shift_gravity``, gravity
        changes with the payload).

    Notes
    -----
    The torque is drawn at the samples of the result only, joined by straight lines: the
    limits are checked there and nowhere else.
    """
    lam = positive_scalar("lam", lam)
    ax = new_axes(ax)
    shown = nominal_of(result)
    t = shown.scaled_times(lam)
    u = shown.scaled_torque(lam)
    g = shown.polynomials.torque[..., 0]
    y = u - g if shift_gravity else u
    bounds = torque_bounds(shown)
    drawn = TorqueArtists(ax, [])
    envelope = None if shift_gravity else robust_envelope(result, lam)
    t_box = result.scaled_times(lam)  # the samples of the envelope and of the ends
    for j in range(u.shape[1]):
        color, style = f"C{j}", joint_style(j)
        name = joint_label(j, joint_names)
        if envelope is not None:
            band = ax.fill_between(
                t_box, envelope[0][:, j], envelope[1][:, j], color=color, alpha=0.25, linewidth=0
            )
            band.set_label(f"{name} over the box")
            drawn.envelopes.append(band)
            name = f"{name}, nominal"
        (line,) = ax.plot(t, y[:, j], color=color, linestyle=style, linewidth=1.8, label=name)
        drawn.torques.append(line)
        lowers, uppers = [], []
        sub = str(j + 1).translate(_SUB)
        for k, (lower, upper) in enumerate(bounds):
            first = k == 0
            lo_j, hi_j = lower[:, j], upper[:, j]
            if shift_gravity:
                kw: dict[str, Any] = dict(color=color, linestyle="-.", linewidth=1.1, alpha=0.9)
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
    if not shift_gravity:
        drawn.ends = mark_ends(
            result, lam, "torque", lambda j: ax, y, joint_names, envelope=envelope
        )
    ax.axhline(0.0, color="0.6", linewidth=0.6, zorder=0)
    ax.set_xlim(float(t[0]), float(t[-1]))
    ax.set_xlabel("time t/λ [s]" if lam != 1.0 else "time t [s]")
    ax.set_ylabel("u − g(q) [N·m]" if shift_gravity else "motor torque u [N·m]")
    what = "motor torque up to gravity" if shift_gravity else "motor torque"
    if envelope is not None:
        what = "motor torque over the box (band) and nominal (line)"
    ax.set_title(
        f"{result.model} model, {what}, λ = {fmt_lam(lam)} (T = {result.duration / lam:.4g} s)"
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
    joint_names: Sequence[str] | None = None,
) -> IntervalArtists:
    """Plot the feasible set Λ(joint, t) at every sample time, on a logarithmic λ axis.

    As the paper's Figs. 2, 5 and 8: at each sample time t (x axis) the λ meeting all
    limits of the joint there are vertical segments (y axis, log scale); an end at 0 or at
    ∞ runs to the edge of the axis. The joint's set Λ(joint) = ∩_t Λ(joint, t) is shaded
    and its finite ends drawn as horizontal lines; the ends of the overall Λ (all joints)
    are drawn dashed when it differs. A robust result (over a parameter box) draws its
    nominal result's Λ(joint, t) behind, wider and in grey, and the nominal Λ(joint)'s
    finite ends dotted: both sets, the robust one inside the nominal one.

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
    joint_names : sequence of str, optional
        The model's joint names, shown in the title.

    Returns
    -------
    IntervalArtists
    """
    from matplotlib.collections import LineCollection

    joint = check_joint(len(result.per_joint), joint)
    ax = new_axes(ax)
    sets = result.sample_sets(joint)
    final = result.per_joint[joint]
    overall = result.feasible
    if lam_range is None:
        beside = [] if result.nominal is None else [result.nominal.per_joint[joint]]
        lo_ax, hi_ax = default_lam_range(sets, [final, overall, *beside])
    else:
        lo_ax, hi_ax = check_range(lam_range)
    color = f"C{joint}"

    segs, empty_t = _segments(result, sets, lo_ax, hi_ax)
    width = 2.2 if result.times.size <= 80 else 1.2
    nominal = result.nominal
    if nominal is not None:
        behind, _ = _segments(nominal, nominal.sample_sets(joint), lo_ax, hi_ax)
        label = f"nominal Λ({joint + 1}, t), Λ({joint + 1}) = {nominal.per_joint[joint]}"
        ax.add_collection(
            LineCollection(behind, colors="0.7", linewidths=2.5 * width, label=label, zorder=2)
        )
        for end in finite_ends([nominal.per_joint[joint]]):
            if end > 0.0:
                ax.axhline(end, color="0.45", linestyle=":", linewidth=1.3, zorder=2)
    segments = LineCollection(
        segs, colors=color, linewidths=width, label=f"Λ({joint + 1}, t)", zorder=3
    )
    # no autoscaling: the limits are set below, and on the log axis the collection's data
    # limits cost one transform per segment (16 s of 33 at 5,000 Panda samples, profiled)
    ax.add_collection(segments, autolim=False)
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
        a, b = clip(lo, lo_ax, hi_ax), clip(hi, lo_ax, hi_ax)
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
    ax.set_ylabel(LAM_LABEL)
    ax.set_title(
        f"{result.model} model, feasible λ of {joint_label(joint, joint_names)} at each sample"
    )
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(loc="best", fontsize="small", framealpha=0.85)
    return IntervalArtists(
        ax, segments, empty, joint_ends, bands, feasible_ends, (float(lo_ax), float(hi_ax))
    )


def _segments(
    result: ScalingResult, sets: Sequence[Any], lo_ax: float, hi_ax: float
) -> tuple[list, list[float]]:
    """The vertical segments of Λ(joint, t) at each sample, clipped to the axis, and the
    times where it is empty (the sets of long runs drawn per pixel column: :func:`drawn_sets`)."""
    empty_t = [t for t, s in zip(result.times, sets, strict=True) if s.is_empty]
    segs = []
    for t, s in drawn_sets(result.times, sets):
        for lo, hi in s:
            segs.append(((t, clip(lo, lo_ax, hi_ax)), (t, clip(hi, lo_ax, hi_ax))))
    return segs, empty_t


def drawn_sets(
    times: np.ndarray, sets: Sequence[IntervalSet], buckets: int = THIN_BUCKETS
) -> list[tuple[float, IntervalSet]]:
    """(t, Λ(t)) of every sample, or, beyond ``4 * buckets`` samples, of each run of
    consecutive samples the union of their sets at its first time.

    Runs of ``ceil(S / buckets)`` samples: on an axes at most ``buckets`` pixels wide (a
    figure of 7 in at 130 dpi is 910) each is within a pixel column of an equally spaced
    grid, where the vertical segments of its samples draw their union. The cost of drawing
    grows with the segments (on the log axis each is transformed alone), so 100,000 samples
    cost what 1,000 runs do.
    """
    n = len(sets)
    if n <= 4 * buckets:
        return [(float(t), s) for t, s in zip(times, sets, strict=True)]
    from ..intervals import IntervalSet

    def union(run: Sequence[IntervalSet]) -> IntervalSet:  # one merge, not len(run) - 1
        lo = np.concatenate([s.lo for s in run]).tolist()
        hi = np.concatenate([s.hi for s in run]).tolist()
        return IntervalSet.from_pairs(zip(lo, hi, strict=True))

    per = -(-n // buckets)
    return [(float(times[i]), union(sets[i : i + per])) for i in range(0, n, per)]


# -- sets side by side -------------------------------------------------------------------------


def plot_sets(
    results: Mapping[str, ScalingResult],
    *,
    ax: Axes | None = None,
    lam_range: Sequence[float] | None = None,
    joint_names: Sequence[str] | None = None,
    values: bool = True,
) -> SetArtists:
    """Compare the feasible sets of several results, per joint and overall.

    One row per joint and one for the overall Λ; within a row one thick horizontal bar per
    result (e.g. the elastic and the rigid model), on a logarithmic λ axis. Ends at 0 or ∞
    run to the edge of the axis; each bar is labelled with its set (``values``), and each
    result has a legend entry in its colour (also when all its sets are empty).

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
    joint_names : sequence of str, optional
        The model's joint names, shown on the rows.
    values : bool, default True
        Write each set above its bar (the job figures leave them to the report's table: a
        text each costs more than the bars).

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
    ax = new_axes(ax)
    rows: list[int | None] = [*range(dof), None]
    every = [s for r in results.values() for s in (*r.per_joint, r.feasible)]
    if lam_range is None:
        lo_ax, hi_ax = default_lam_range(every, every)
    else:
        lo_ax, hi_ax = check_range(lam_range)

    m = len(labels)
    height = 0.8 / m
    for k, label in enumerate(labels):  # one legend entry per result, even of empty sets only
        ax.plot([], [], color=f"C{k}", linewidth=7, solid_capstyle="butt", label=label)
    bars: dict[tuple[str, int | None], list[Line2D]] = {}
    yticks, yticklabels = [], []
    for i, row in enumerate(rows):
        base = len(rows) - 1 - i  # joint 1 at the top, the overall Λ at the bottom
        yticks.append(base)
        yticklabels.append("Λ (all)" if row is None else f"Λ({joint_label(row, joint_names)})")
        for k, label in enumerate(labels):
            r = results[label]
            s = r.feasible if row is None else r.per_joint[row]
            y = base + 0.4 - height * (k + 0.5)
            lines: list[Line2D] = []
            for lo, hi in s:
                a, b = clip(lo, lo_ax, hi_ax), clip(hi, lo_ax, hi_ax)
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
            if not values:
                continue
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
            hline(ax, base + 0.5, color="0.8", linewidth=0.8)
    ax.set_xscale("log")
    plain_log_ticks(ax.xaxis)
    ax.set_xlim(lo_ax, hi_ax)
    ax.set_ylim(-0.5, len(rows) - 0.5)
    ax.set_yticks(yticks, yticklabels)
    ax.set_xlabel(LAM_LABEL)
    ax.grid(True, axis="x", which="major", alpha=0.3)
    return SetArtists(ax, bars, (float(lo_ax), float(hi_ax)))
