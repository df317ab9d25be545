"""Figures of dynscale results: uniform scalings, verifications and non-uniform timings.

Computing and plotting are separate: every function here draws results that exist
(:class:`~dynscale.scaling.ScalingResult`, :class:`~dynscale.verification.Verification`,
``TimingResult``, and arrays computed by the caller) and computes nothing but what it draws.
matplotlib is imported only inside the functions. Each axes-level plot function takes
``ax=None`` (a new figure is created then) and returns the artists it drew; none calls
``plt.show()``. The files the commands write, and their captions, are listed in one table,
:data:`~dynscale.plots.figures.FIGURES`.

Modules: :mod:`~dynscale.plots.style` (what all figures share),
:mod:`~dynscale.plots.scaling` (torques, Λ(i, t), sets on one axes),
:mod:`~dynscale.plots.overlay` (every joint on one axes: quantities normalized to their
limits, Λ(i, t) side by side; what the job figures draw), :mod:`~dynscale.plots.panels`
(one panel per joint), :mod:`~dynscale.plots.verify`,
:mod:`~dynscale.plots.timing`, :mod:`~dynscale.plots.spring` (a spring's characteristic),
:mod:`~dynscale.plots.figures` (the files and their table).

Examples
--------
>>> import matplotlib
>>> matplotlib.use("Agg")
>>> import dynscale
>>> from dynscale.plots import plot_intervals, plot_torques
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

from typing import TYPE_CHECKING

from .._lazy import lazy_namespace

# Public name -> the module that defines it, loaded on first use (PEP 562): what imports one
# module of this package (the text report: ``style``) does not pay for the others.
_EXPORTS: dict[str, str] = {
    "FIGURES": "figures",
    "JOINT_STYLES": "style",
    "LAM_AXIS_CLIP": "style",
    "LAM_LABEL": "style",
    "TIMING_COLORS": "timing",
    "FigureKind": "figures",
    "IntervalArtists": "scaling",
    "JointIntervalArtists": "overlay",
    "LimitArtists": "verify",
    "PlannedFigure": "figures",
    "RatioArtists": "overlay",
    "SetArtists": "scaling",
    "SpeedArtists": "timing",
    "SpringArtists": "spring",
    "TorqueArtists": "scaling",
    "TorqueRatioArtists": "timing",
    "TrackingArtists": "verify",
    "captions": "figures",
    "compare_torque_panels": "panels",
    "interval_panels": "panels",
    "job_figure_plan": "figures",
    "job_figures": "figures",
    "joint_label": "style",
    "optimize_figure_plan": "figures",
    "optimize_figures": "figures",
    "paper_figure_plan": "figures",
    "paper_figures": "figures",
    "plot_intervals": "scaling",
    "plot_joint_intervals": "overlay",
    "plot_limits": "verify",
    "plot_ratios": "overlay",
    "plot_sets": "scaling",
    "plot_spring": "spring",
    "plot_timing_speed": "timing",
    "plot_torque_ratios": "timing",
    "plot_torques": "scaling",
    "plot_tracking": "verify",
    "save_figure": "style",
    "spring_panels": "panels",
    "torque_bounds": "scaling",
    "torque_panels": "panels",
    "verification_figure_plan": "figures",
    "verification_figures": "figures",
}

__all__ = [
    "FIGURES",
    "JOINT_STYLES",
    "LAM_AXIS_CLIP",
    "LAM_LABEL",
    "TIMING_COLORS",
    "FigureKind",
    "IntervalArtists",
    "JointIntervalArtists",
    "LimitArtists",
    "PlannedFigure",
    "RatioArtists",
    "SetArtists",
    "SpeedArtists",
    "SpringArtists",
    "TorqueArtists",
    "TorqueRatioArtists",
    "TrackingArtists",
    "captions",
    "compare_torque_panels",
    "interval_panels",
    "job_figure_plan",
    "job_figures",
    "joint_label",
    "optimize_figure_plan",
    "optimize_figures",
    "paper_figure_plan",
    "paper_figures",
    "plot_intervals",
    "plot_joint_intervals",
    "plot_limits",
    "plot_ratios",
    "plot_sets",
    "plot_spring",
    "plot_timing_speed",
    "plot_torque_ratios",
    "plot_torques",
    "plot_tracking",
    "save_figure",
    "spring_panels",
    "torque_bounds",
    "torque_panels",
    "verification_figure_plan",
    "verification_figures",
]


__getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS, __all__)


if TYPE_CHECKING:  # the names for type checkers and IDEs
    from .figures import (
        FIGURES,
        FigureKind,
        PlannedFigure,
        captions,
        job_figure_plan,
        job_figures,
        optimize_figure_plan,
        optimize_figures,
        paper_figure_plan,
        paper_figures,
        verification_figure_plan,
        verification_figures,
    )
    from .overlay import JointIntervalArtists, RatioArtists, plot_joint_intervals, plot_ratios
    from .panels import compare_torque_panels, interval_panels, spring_panels, torque_panels
    from .scaling import (
        IntervalArtists,
        SetArtists,
        TorqueArtists,
        plot_intervals,
        plot_sets,
        plot_torques,
        torque_bounds,
    )
    from .spring import SpringArtists, plot_spring
    from .style import JOINT_STYLES, LAM_AXIS_CLIP, LAM_LABEL, joint_label, save_figure
    from .timing import (
        TIMING_COLORS,
        SpeedArtists,
        TorqueRatioArtists,
        plot_timing_speed,
        plot_torque_ratios,
    )
    from .verify import LimitArtists, TrackingArtists, plot_limits, plot_tracking
