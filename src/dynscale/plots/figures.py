"""The figure files of the commands, and the one table of their names and captions.

:data:`FIGURES` names every kind of figure file dynscale writes: its file name pattern and
its caption. A *plan* (:func:`job_figure_plan`, :func:`paper_figure_plan`,
:func:`verification_figure_plan`, :func:`optimize_figure_plan`) lists the figures a set of
results gives, with their file stems and filled-in captions; the writers draw what their plan
lists, and reports (:mod:`dynscale.report`) read the captions from the same plan, so a figure
and its caption cannot drift apart.
"""

from __future__ import annotations

import textwrap
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InputError
from ..intervals import format_inward
from .overlay import plot_joint_intervals, plot_ratios
from .panels import MODEL_STYLES, QUANTITY_LABELS, spring_panels
from .scaling import end_words, ends_at, plot_intervals, plot_sets, plot_torques
from .style import (
    FIGSIZE,
    default_lam_range,
    fixed_figure,
    joint_label,
    legend_below,
    new_figure,
    save_figure,
    set_margins,
    text_inches,
)
from .timing import TIMING_COLORS, plot_timing_speed, plot_torque_ratios
from .verify import plot_limits, plot_tracking

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..paper import PaperCase
    from ..scaling import ScalingResult
    from ..verification import Verification

__all__ = [
    "FIGURES",
    "FigureKind",
    "PlannedFigure",
    "captions",
    "job_figure_plan",
    "job_figures",
    "optimize_figure_plan",
    "optimize_figures",
    "paper_figure_plan",
    "paper_figures",
    "verification_figure_plan",
    "verification_figures",
]


@dataclass(frozen=True)
class FigureKind:
    """One kind of figure file.

    Attributes
    ----------
    key : str
    stem : str
        File name without ``.png``, a :meth:`str.format` pattern.
    caption : str
        Its caption, a :meth:`str.format` pattern over the same fields.
    """

    key: str
    stem: str
    caption: str


FIGURES: dict[str, FigureKind] = {
    k.key: k
    for k in (
        FigureKind(
            "sets",
            "{name}_sets",
            "Feasible sets Λ(i) of every joint and Λ of the whole arm, per model, on a log "
            "λ axis (λ > 1 is faster than the motion as given); the dashed line λ = 1 is the "
            "motion as given.",
        ),
        FigureKind(
            "torques_given",
            "{name}_{model}_torques_lambda1",
            "Motor torques of the {model} model for the motion as given (λ = 1), normalized "
            "to the torque limits (±1, dotted).",
        ),
        FigureKind(
            "limits_max",
            "{name}_{model}_lambda_max",
            "The {model} model at λ_max = {at}, the fastest feasible scaling, one axes "
            "per quantity with every joint drawn together: {words}, each normalized to its "
            "limits (±1, dotted){free}; the circle marks where λ_max is set: the {end}.",
        ),
        FigureKind(
            "torques_min",
            "{name}_{model}_torques_lambda_min",
            "Motor torques of the {model} model at λ_min = {at}, the slowest feasible "
            "scaling, normalized to their limits (±1, dotted); the circle marks where λ_min "
            "is set: the {end}.",
        ),
        FigureKind(
            "spring",
            "{name}_{model}_spring_lambda_max",
            "The joint springs' characteristic (spring torque against deflection θ − q; "
            "dashed: the linear spring of the same c1 = 1/K) with the operating points of the "
            "{model} model's motion at λ_max = {at} (dots).",
        ),
        FigureKind(
            "torques_compared",
            "{name}_torques_compared",
            "Motor torques of the elastic (solid) and the rigid (dashed) model for the motion "
            "as given (λ = 1), normalized to the torque limits (±1, dotted): the torque the "
            "joint springs add.",
        ),
        FigureKind(
            "intervals",
            "{name}_{model}_intervals",
            "Λ(i, t), the feasible λ of each joint at each sample, {model} model (λ > 1 is "
            "faster), the joints side by side on one λ axis; shaded: Λ(i), their "
            "intersection over t, its upper end written; dashed: the ends of Λ.{setter}",
        ),
        FigureKind(
            "paper_torques",
            "fig{num:02d}_case{case}_torques_{what}",
            "Fig. {num} of the paper, case {case}: {words}, elastic model, λ = {lam:.4g}.",
        ),
        FigureKind(
            "paper_intervals",
            "fig{num:02d}_case{case}_intervals_joint{number}",
            "Fig. {num} of the paper, case {case}: Λ({number}, t) of the elastic model.",
        ),
        FigureKind(
            "paper_sets",
            "case{case}_sets",
            "Case {case}: the elastic and rigid sets per joint and overall (λ > 1 is faster).",
        ),
        FigureKind(
            "verify_tracking",
            "{stem}_tracking",
            "Link tracking error |q − q_d| of the forward simulation, {model} model, "
            "λ = {lam:.6g}, against the tracking tolerance.",
        ),
        FigureKind(
            "verify_torque",
            "{stem}_torque",
            "Motor torque of the forward simulation, {model} model, λ = {lam:.6g}, against "
            "its limits (crosses: the worst breach of each violation).",
        ),
        FigureKind(
            "timing_speed",
            "{stem}_sdot",
            "Path speed ṡ(t) of the optimized timings (solid), the uniform optima (dashed, "
            "ṡ = 1/T) and TOPP-RA's rigid optimum where installed (its spikes at the ends, "
            "where the path is at rest, are cut off).",
        ),
        FigureKind(
            "timing_torque",
            "{stem}_{model}_torque",
            "{model} model: each joint's motor torque normalized to its bounds (±1 at the "
            "limits) along the optimized (solid) and the uniform (dashed) timing{toppra}"
            "{box}.",
        ),
    )
}


@dataclass(frozen=True)
class PlannedFigure:
    """One figure of a plan: what it shows, its file stem and its caption.

    Attributes
    ----------
    key : str
        Its kind, a key of :data:`FIGURES`.
    stem : str
        File name without ``.png``.
    caption : str
    model : str or None
    lam : float or None
        The scaling it is drawn at.
    kind : str or None
        The limit kind or quantity it draws.
    joint : int or None
        The joint it is about, 0-based.
    """

    key: str
    stem: str
    caption: str
    model: str | None = None
    lam: float | None = None
    kind: str | None = None
    joint: int | None = None
    heading: str = ""


def _planned(key: str, *, heading: str = "", **fields: Any) -> PlannedFigure:
    spec = FIGURES[key]
    keep = {k: fields.get(k) for k in ("model", "lam", "kind", "joint")}
    return PlannedFigure(
        key, spec.stem.format(**fields), spec.caption.format(**fields), heading=heading, **keep
    )


def captions(plan: Sequence[PlannedFigure]) -> dict[str, str]:
    """File stem → caption of every figure of a plan."""
    return {p.stem: p.caption for p in plan}


def _ok(lam: float) -> bool:
    return bool(np.isfinite(lam) and lam > 0.0)


def _end_text(result: ScalingResult, lam: float, names: Sequence[str] | None, kind=None) -> str:
    ends = ends_at(result, lam, kind)
    if not ends:
        return "limits"
    return end_words(ends[0], result, names).split(": ", 1)[1]


def _check_dof(results: Mapping[str, ScalingResult]) -> None:
    if not results:
        raise InputError("results: expected at least one result, got none")
    for r in results.values():
        if len(r.per_joint) == 0:
            raise InputError("results: expected a robot with at least one joint, got 0 joints")


# -- jobs ---------------------------------------------------------------------------------------


#: The resolution of the job figures: 7 in wide, 700 pixels (the others' 130 dpi: 40 % more
#: pixels to raster, glyphs among them, and to compress).
JOB_DPI = 100


def _limited(res: ScalingResult) -> set[str]:
    return {lim.kind for lim in res.limits}


def _max_kinds(model: str, res: ScalingResult) -> list[str]:
    """What the figure at λ_max draws, one axes each: the motor torque, every other limit
    kind with symmetric bounds (e.g. motor_velocity) and, for the elastic model, the spring
    deflection θ − q, limited or not; none where λ_max is 0, ∞ or Λ is empty."""
    if not (res.success and _ok(res.lambda_max)):
        return []
    kinds = dict.fromkeys(["torque", *(lim.kind for lim in res.limits if hasattr(lim, "maximum"))])
    if model == "elastic":
        kinds.setdefault("deflection")
    return list(kinds)


def job_figure_plan(
    results: Mapping[str, ScalingResult],
    name: str = "job",
    *,
    joint_names: Sequence[str] | None = None,
) -> list[PlannedFigure]:
    """The figures :func:`job_figures` writes for these results, in order."""
    _check_dof(results)
    names = joint_names
    plan = [_planned("sets", name=name)]
    # With both models, the figure comparing their torques at λ = 1 holds each one's.
    both = {"elastic", "rigid"} <= set(results)
    for model, res in results.items():
        f = {"name": name, "model": model}
        # λ and T as the table prints them, rounded inward: a number read back is feasible
        top_lam = res.format_end(res.lambda_max, "upper")
        if not both:
            plan.append(
                _planned(
                    "torques_given",
                    lam=1.0,
                    heading=f"{name}, {model} model: motor torques as given, λ = 1, "
                    f"T = {res.duration:.4g} s",
                    **f,
                )
            )
        kinds = _max_kinds(model, res)
        if kinds:
            lam = res.lambda_max
            words = [QUANTITY_LABELS.get(k, (k,))[0] for k in kinds]
            free = [w for k, w in zip(kinds, words, strict=True) if k not in _limited(res)]
            plan.append(
                _planned(
                    "limits_max",
                    kind=",".join(kinds),
                    lam=lam,
                    words=", ".join(words),
                    free=f" ({' and '.join(free)}: no limit, in its unit)" if free else "",
                    end=_end_text(res, lam, names),
                    at=top_lam,
                    heading=f"{name}, {model} model at λ_max = {top_lam} (fastest), "
                    f"T = {format_inward(res.fastest_time, 'lower')} s",
                    **f,
                )
            )
        if res.success and _ok(res.lambda_min):
            lam = res.lambda_min
            plan.append(
                _planned(
                    "torques_min",
                    lam=lam,
                    end=_end_text(res, lam, names, "torque"),
                    at=res.format_end(lam, "lower"),
                    heading=f"{name}, {model} model: motor torques at λ_min (slowest), "
                    f"λ = {res.format_end(lam, 'lower')}, "
                    f"T = {format_inward(res.slowest_time, 'upper')} s",
                    **f,
                )
            )
        if kinds and model == "elastic" and res.robot is not None:
            if res.robot.compliance_degree > 1:  # a nonlinear spring's characteristic
                plan.append(
                    _planned(
                        "spring",
                        lam=res.lambda_max,
                        at=top_lam,
                        heading=f"{name}, {model} model: the springs at λ_max = {top_lam}",
                        **f,
                    )
                )
        # The joint setting λ_max is named, not drawn again alone: its panel is in this one.
        top = ends_at(res, res.lambda_max) if res.success else []
        setter = (
            f" Λ({top[0].joint + 1}) of {joint_label(top[0].joint, names)} sets λ_max = {top_lam}."
            if top
            else ""
        )
        plan.append(
            _planned(
                "intervals",
                heading=f"{name}, {model} model: feasible λ of each joint at each sample",
                setter=setter,
                **f,
            )
        )
    if both:
        plan.append(
            _planned(
                "torques_compared",
                name=name,
                lam=1.0,
                heading=f"{name}: motor torques as given (λ = 1), elastic and rigid model",
            )
        )
    return plan


def job_figures(
    results: Mapping[str, ScalingResult],
    outdir: str | Path,
    *,
    name: str = "job",
    title: str | None = None,
    joint_names: Sequence[str] | None = None,
) -> list[Path]:
    """Write the PNG figures of a job: sets, motor torques and Λ(i, t) for every model.

    Parameters
    ----------
    results : mapping of str to ScalingResult
        Model name → result, e.g. ``{"elastic": ..., "rigid": ...}``, all of one robot.
    outdir : str or Path
        Directory for the files; created when missing.
    name : str
        Prefix of the file names (a file name: no path separators).
    title : str, optional
        Heading of the sets figure (default: ``name``).
    joint_names : sequence of str, optional
        The model's joint names (``robot.joint_names``), shown in the figures.

    Returns
    -------
    list of Path
        The files of :func:`job_figure_plan`, in order:

        * ``<name>_sets.png``: Λ(i) and Λ of every result side by side;
        * per model ``<m>``: ``<name>_<m>_torques_lambda1.png`` (the motion as given; only
          without both models, whose torques the compared figure holds),
          ``<name>_<m>_lambda_max.png`` (one axes per quantity at λ_max: the motor torque,
          every other limit kind with symmetric bounds, e.g. ``motor_velocity``, and for the
          elastic model the spring deflection θ − q), ``<name>_<m>_torques_lambda_min.png``
          (skipped where λ_max or λ_min is 0, ∞ or Λ is empty; a circle marks where and by
          which joint the end is set), ``<name>_<m>_spring_lambda_max.png`` for nonlinear
          springs (their characteristic with the motion's operating points at λ_max, the
          linear spring beside it), ``<name>_<m>_intervals.png`` (Λ(i, t) of all joints
          side by side, :func:`~dynscale.plots.overlay.plot_joint_intervals`; its caption
          names the joint setting λ_max);
        * with both models, ``<name>_torques_compared.png``: their torques at λ = 1.

        Every joint is drawn on the same axes, in its colour, a quantity with limits
        normalized to them (±1: :func:`~dynscale.plots.overlay.plot_ratios`).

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
    ['case1_sets.png', 'case1_elastic_lambda_max.png', 'case1_elastic_intervals.png']
    """
    plan = job_figure_plan(results, name, joint_names=joint_names)
    names = joint_names
    written: list[Path] = []
    for p in plan:
        res = results[p.model] if p.model is not None else None
        if p.key == "sets":
            fig = _sets_figure(results, title or f"{name}: feasible scalings per joint", names)
        elif p.key in ("torques_given", "torques_min", "limits_max"):
            assert res is not None and p.lam is not None
            fig = _limits_figure(res, p.lam, p.heading, (p.kind or "torque").split(","), names)
        elif p.key == "spring":
            assert res is not None and p.lam is not None
            fig = spring_panels(res, p.lam, p.heading, joint_names=names)
        elif p.key == "intervals":
            assert res is not None
            fig = _intervals_figure(res, p.heading, names)
        else:  # torques_compared
            fig = _compare_figure({m: results[m] for m in ("elastic", "rigid")}, p.heading, names)
        written.append(save_figure(fig, outdir, p.stem, dpi=JOB_DPI))
    return written


def _with_nominal(results: Mapping[str, ScalingResult]) -> dict[str, ScalingResult]:
    """The results, each robust one (over a parameter box) with its nominal beside it."""
    out = {}
    for m, r in results.items():
        if r.nominal is None:
            out[m] = r
        else:
            out[f"{m}, robust"], out[f"{m}, nominal"] = r, r.nominal
    return out


def _sets_figure(
    results: Mapping[str, ScalingResult], title: str, names: Sequence[str] | None
) -> Figure:
    results = _with_nominal(results)
    rows = len(next(iter(results.values())).per_joint) + 1
    height = max(3.0, 1.2 + 0.2 * len(results) * rows)
    fig = fixed_figure((FIGSIZE[0], height))
    ax = fig.add_subplot()
    # λ = 1, the motion as given, always on the axis: the caption names its line
    every = [s for r in results.values() for s in (*r.per_joint, r.feasible)]
    lo, hi = default_lam_range(every, every)
    lam_range = (min(lo, 0.5), max(hi, 2.0))
    plot_sets(results, ax=ax, joint_names=names, values=False, lam_range=lam_range)
    # left: the rows' labels, as wide as the joint names make them
    labels = [t.get_text() for t in ax.get_yticklabels()]
    lines = textwrap.wrap(title, width=72)
    set_margins(
        fig,
        left=0.3 + text_inches(labels, 10.0),
        right=0.25,
        top=0.2 + 0.2 * len(lines),
        bottom=0.6,
    )
    ax.axvline(1.0, color="0.3", linestyle="--", linewidth=1.0, label="λ = 1: as given")
    ax.legend(loc="lower right", fontsize="small", framealpha=0.9)
    ax.set_title("\n".join(lines), fontsize="medium", y=1.0)
    return fig


def _one_axes(legend_rows: int, *, height: float = FIGSIZE[1]) -> tuple[Figure, Axes]:
    """A figure of one axes, a heading above and room for a legend below, laid out once."""
    fig = fixed_figure((FIGSIZE[0], height + 0.25 * legend_rows))
    set_margins(fig, left=0.85, right=0.25, top=0.35, bottom=0.55 + 0.25 * legend_rows)
    return fig, fig.add_subplot()


def _legend_rows(entries: int) -> int:
    return -(-entries // _LEGEND_COLUMNS)


_LEGEND_COLUMNS = 3


def _limits_figure(
    res: ScalingResult,
    lam: float,
    heading: str,
    kinds: Sequence[str],
    names: Sequence[str] | None,
) -> Figure:
    """One axes per kind, stacked on a shared time axis, the joints together on each
    (normalized to their limits: :func:`~dynscale.plots.overlay.plot_ratios`), one legend of
    the joints below."""
    n, dof = len(kinds), len(res.per_joint)
    rows = _legend_rows(dof + 1)
    top, bottom, gap, each = 0.62, 0.5 + 0.2 * rows, 0.35, 1.9 if n > 1 else 3.2
    fig = fixed_figure(
        (FIGSIZE[0], top + bottom + n * each + (n - 1) * gap),
        n,
        1,
        left=0.85,
        right=0.25,
        top=top,
        bottom=bottom,
        hgap=gap,
    )
    axes = fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
    box = False
    for ax, kind in zip(axes, kinds, strict=True):
        drawn = plot_ratios(res, lam, kind, ax=ax, joint_names=names, legend=False)
        box = box or bool(drawn.envelopes)
        words = QUANTITY_LABELS.get(kind, (kind,))[0]
        if drawn.peaks:  # the share of its limit each joint reaches: the panels' titles before
            words += ", peak % of limit: " + ", ".join(f"{100 * p:.0f}" for p in drawn.peaks)
        ax.set_title(words, fontsize="small", loc="left", y=1.0)
        ax.tick_params(labelsize="small")
        ax.yaxis.label.set_fontsize("small")
    for ax in axes[:-1]:
        ax.set_xlabel("")
    handles, labels = axes[0].get_legend_handles_labels()
    for ax in axes[1:]:  # the circle where λ_max is set, wherever it is
        for h, label in zip(*ax.get_legend_handles_labels(), strict=True):
            if label not in labels:
                handles.append(h)
                labels.append(label)
    fig.legend(
        handles,
        labels,
        loc="outside lower center",
        ncol=_LEGEND_COLUMNS,
        fontsize="small",
        frameon=False,
    )
    note = "; band: the box, line: nominal" if box else ""
    fig.suptitle(heading + note, fontsize="medium", y=1 - 0.1 / fig.get_figheight(), va="top")
    return fig


def _compare_figure(
    results: Mapping[str, ScalingResult], heading: str, names: Sequence[str] | None
) -> Figure:
    """The motor torques of both models at λ = 1 on one axes: elastic solid, rigid dashed."""
    from matplotlib.lines import Line2D

    dof = len(next(iter(results.values())).per_joint)
    handles = [Line2D([], [], color=f"C{j}", label=joint_label(j, names)) for j in range(dof)]
    handles += [
        Line2D([], [], color="0.2", linestyle=MODEL_STYLES.get(m, ":"), label=f"{m} model")
        for m in results
    ]
    fig, ax = _one_axes(_legend_rows(len(handles)))
    for model, res in results.items():
        plot_ratios(
            res, 1.0, ax=ax, linestyle=MODEL_STYLES.get(model, ":"), joint_names=names, legend=False
        )
    fig.legend(
        handles=handles,
        loc="outside lower center",
        ncol=_LEGEND_COLUMNS,
        fontsize="small",
        frameon=False,
    )
    ax.set_title(heading, fontsize="medium", y=1.0)
    return fig


def _intervals_figure(res: ScalingResult, heading: str, names: Sequence[str] | None) -> Figure:
    """Λ(i, t) of all joints side by side on one λ axis, the legend below."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = [
        Line2D([], [], color="C0", linewidth=2.2, label="Λ(i, t): feasible λ at each sample"),
        Patch(color="C3", alpha=0.25, label="Λ(i) = ∩ₜ Λ(i, t) (upper end written)"),
        Line2D(
            [], [], color="k", linestyle="--", linewidth=1.1, label=f"ends of Λ = {res.feasible}"
        ),
    ]
    if res.nominal is not None:  # a robust result: the nominal sets behind
        handles.append(
            Line2D(
                [],
                [],
                color="0.7",
                linewidth=3.0,
                label=f"nominal Λ(i, t), Λ = {res.nominal.feasible}",
            )
        )
    fig, ax = _one_axes(-(-len(handles) // 2))
    set_margins(fig, left=0.85, right=0.25, top=0.35, bottom=0.75 + 0.22 * -(-len(handles) // 2))
    plot_joint_intervals(res, ax=ax, joint_names=names)
    fig.legend(handles=handles, loc="outside lower center", ncol=2, fontsize="small", frameon=False)
    ax.set_title(heading, fontsize="medium", y=1.0)
    return fig


# -- the paper ----------------------------------------------------------------------------------


def paper_figure_plan(case: PaperCase, results: Mapping[str, ScalingResult]) -> list[PlannedFigure]:
    """The figures :func:`paper_figures` writes for one case, in order."""
    missing = {"elastic", "rigid"} - set(results)
    if missing:
        raise InputError(f"results: expected 'elastic' and 'rigid' results, got {sorted(results)}")
    el = results["elastic"]
    c = case.name
    plan: list[PlannedFigure] = []

    def torques(num: int, what: str, lam: float, words: str, shift: bool = False) -> None:
        if _ok(lam):
            plan.append(
                _planned(
                    "paper_torques",
                    num=num,
                    case=c,
                    what=what,
                    words=words,
                    lam=lam,
                    kind="shift" if shift else "torque",
                    model="elastic",
                    heading=f"Fig. {num}, case {c}: {words}, λ = {lam:.4g}",
                )
            )

    def intervals(num: int, joint: int) -> None:
        plan.append(
            _planned(
                "paper_intervals",
                num=num,
                case=c,
                number=joint + 1,
                joint=joint,
                model="elastic",
                heading=f"Fig. {num}, case {c}: Λ(joint {joint + 1}, t), elastic model",
            )
        )

    ok = el.success
    if c == "I":
        torques(1, "before", 1.0, "motor torques before scaling")
        intervals(2, 1)
        if ok:
            torques(3, "lambda_max", el.lambda_max, "motor torques at λ_max")
    elif c == "II":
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
                top = float(el.feasible.hi[0])
                torques(10, "first_top", top, "motor torques at the first top a")
    plan.append(_planned("paper_sets", case=c, heading=f"Case {c}: {case.title}"))
    return plan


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
    el = results.get("elastic")
    names = case.robot.joint_names
    written: list[Path] = []
    for p in paper_figure_plan(case, results):
        assert el is not None
        fig = new_figure()
        ax = fig.add_subplot()
        if p.key == "paper_torques":
            assert p.lam is not None
            plot_torques(el, p.lam, ax=ax, shift_gravity=p.kind == "shift", joint_names=names)
            legend_below(ax, 4)
        elif p.key == "paper_intervals":
            assert p.joint is not None
            plot_intervals(el, p.joint, ax=ax, joint_names=names)
            legend_below(ax, 3)
        else:
            plot_sets({m: results[m] for m in ("elastic", "rigid")}, ax=ax, joint_names=names)
        ax.set_title(p.heading, fontsize="medium")
        written.append(save_figure(fig, outdir, p.stem))
    return written


# -- verification -------------------------------------------------------------------------------


def verification_figure_plan(result: Verification, stem: str = "verify") -> list[PlannedFigure]:
    """The figures :func:`verification_figures` writes."""
    f: dict[str, Any] = {"stem": stem, "model": result.model, "lam": result.lam}
    return [_planned("verify_tracking", **f), _planned("verify_torque", **f)]


def verification_figures(
    result: Verification,
    directory: str | Path,
    stem: str = "verify",
    *,
    joint_names: Sequence[str] | None = None,
) -> list[Path]:
    """Write the tracking error and torque figures of a verification as PNG files.

    Parameters
    ----------
    result : Verification
    directory : str or Path
        Created when missing.
    stem : str
        Prefix of the file names (a file name: no path separators).
    joint_names : sequence of str, optional
        The model's joint names, shown in the legends.

    Returns
    -------
    list of Path
        ``<stem>_tracking.png`` (:func:`plot_tracking`) and ``<stem>_torque.png``
        (:func:`plot_limits` of the motor torque).
    """
    draw: dict[str, Callable[..., Any]] = {
        "verify_tracking": plot_tracking,
        "verify_torque": plot_limits,
    }
    files = []
    for p in verification_figure_plan(result, stem):
        fig = new_figure()
        draw[p.key](result, ax=fig.add_subplot(), joint_names=joint_names)
        files.append(save_figure(fig, directory, p.stem))
    return files


# -- non-uniform timings ------------------------------------------------------------------------

Series = Mapping[str, tuple[np.ndarray, np.ndarray]]


def optimize_figure_plan(
    results: Mapping[str, Any],
    stem: str = "optimize",
    ratios: Mapping[str, Series] | None = None,
) -> list[PlannedFigure]:
    """The figures :func:`optimize_figures` writes."""
    plan = [_planned("timing_speed", stem=stem)]
    for model in results:
        series = (ratios or {}).get(model)
        if series and "optimized" in series:
            toppra = ", and TOPP-RA's (dotted)" if "toppra" in series else ""
            box = (
                "; the lines are the nominal robot's, the band the optimized timing's "
                "torque over the parameter box (its vertex models)"
                if "box" in series
                else ""
            )
            plan.append(_planned("timing_torque", stem=stem, model=model, toppra=toppra, box=box))
    return plan


def optimize_figures(
    results: Mapping[str, Any],
    outdir: str | Path,
    stem: str = "optimize",
    toppra: Mapping[str, Any] | None = None,
    *,
    ratios: Mapping[str, Series] | None = None,
    joint_names: Sequence[str] | None = None,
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
        the limits, :func:`plot_torque_ratios`) for every model in ``ratios``.
    toppra : dict, optional
        The output of :func:`dynscale.timing.toppra_timing`.
    ratios : mapping of str to mapping, optional
        Per model, the normalized torques to draw: ``{"optimized": (t, u), "uniform":
        (t, u), "toppra": (t, u)}`` as computed by :func:`dynscale.timing.torque_ratios`
        and :func:`dynscale.timing.toppra_torque_ratios` (figures draw, they do not
        compute). Without it only the ṡ figure is written.
    joint_names : sequence of str, optional

    Returns
    -------
    list of Path
    """
    from matplotlib.figure import Figure

    topp = toppra if toppra and toppra.get("success") else None
    files = []
    plan = optimize_figure_plan(results, stem, ratios)
    fig = Figure(figsize=(7.5, 4.2))
    plot_timing_speed(results, topp, ax=fig.add_subplot())
    fig.tight_layout()
    files.append(save_figure(fig, outdir, plan[0].stem, dpi=120))
    for p in plan[1:]:
        model = p.model
        assert model is not None and ratios is not None
        series = ratios[model]
        n = series["optimized"][1].shape[1]
        fig = new_figure((7.5 if n > 3 else 7.0, 1.9 * -(-n // (2 if n > 3 else 1)) + 1.2))
        from .style import panel_grid

        axes = panel_grid(fig, n)
        for j in range(n):
            plot_torque_ratios(
                series, j, ax=axes[j], color=TIMING_COLORS.get(model), joint_names=joint_names
            )
        for ax in axes:
            ax.set_xlabel("t [s]", fontsize="small")
        title = f"{model} model: motor torque over its limits (±1 = limit)"
        if topp is not None and model == "elastic" and topp.get("elastic_by_fit"):
            title += (
                f"\nTOPP-RA's timing would need ≥ {topp['elastic_by_fit'][0][3]:.2g}× "
                "the limit here (off the scale)"
            )
        fig.suptitle(title, fontsize="medium")
        handles, labels = axes[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncol=len(series), fontsize="small")
        files.append(save_figure(fig, outdir, p.stem, dpi=120))
    return files
