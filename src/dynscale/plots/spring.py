"""The characteristic of a joint's spring with the operating points of a scaled motion on it.

A nonlinear spring (:mod:`dynscale.compliance`) carries the torque τ at the deflection
δ = φ(τ); :func:`plot_spring` draws τ against δ, the linear spring of the same c1 (τ = K δ)
beside it, and the (δ, τ) the motion scaled by λ passes through at its samples (the result's
λ-polynomials at λ, computed by the caller's result, not here).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InputError
from .style import joint_label, new_figure

if TYPE_CHECKING:
    from collections.abc import Sequence

    from matplotlib.axes import Axes

    from ..scaling import ScalingResult

__all__ = ["SpringArtists", "plot_spring", "spring_points"]

_CURVE_POINTS = 401  # samples of the characteristic over the torque span drawn
_SPAN = 1.15  # the torque span drawn, in units of the largest operating torque


@dataclass(frozen=True)
class SpringArtists:
    """What :func:`plot_spring` drew.

    Attributes
    ----------
    ax : Axes
    curve, linear : Line2D
        The spring's characteristic τ(δ), and the linear spring τ = K δ of the same c1.
    points : PathCollection
        The operating points (δ, τ) of the motion at its samples.
    """

    ax: Any
    curve: Any
    linear: Any
    points: Any


def spring_points(result: ScalingResult, lam: float) -> tuple[np.ndarray, np.ndarray]:
    """Deflection θ − q and spring torque K(θ − q) of the motion scaled by λ at the result's
    samples, each (S, n): the result's λ-polynomials at λ."""
    from ..polynomials import polyval

    if result.model != "elastic":
        raise InputError(f"result: expected the elastic model's, got the {result.model!r} one")
    poly = result.polynomials
    return polyval(poly.deflection, lam), polyval(poly.transmission_torque, lam)


def plot_spring(
    result: ScalingResult,
    joint: int,
    lam: float,
    *,
    ax: Axes | None = None,
    joint_names: Sequence[str] | None = None,
) -> SpringArtists:
    """The spring torque against the deflection of one joint, with the motion's points.

    Parameters
    ----------
    result : ScalingResult
        Of the elastic model, with its robot (``result.robot``).
    joint : int
        0-based.
    lam : float
        The scaling whose operating points are drawn (e.g. ``result.lambda_max``).
    ax : Axes, optional
        Drawn into; a new figure when None.
    joint_names : sequence of str, optional

    Returns
    -------
    SpringArtists

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import dynscale as ds
    >>> robot = ds.ElasticRobot.from_model(ds.planar_2r().model, rotor_inertia=0.05,
    ...                                    compliance=[0.01, 5e-5, 0.0])
    >>> traj = ds.RestToRest([0.0, 0.0], [1.0, 1.5], 1.0)
    >>> res = ds.scale(robot, traj, [20.0, 10.0], samples=21)
    >>> drawn = plot_spring(res, 0, res.lambda_max)
    >>> len(drawn.points.get_offsets())
    21
    """
    robot = result.robot
    if robot is None:
        raise InputError("result: expected a result that holds its robot, got none")
    if not 0 <= joint < robot.dof:
        raise InputError(f"joint: expected 0 to {robot.dof - 1}, got {joint}")
    from ..compliance import deflection

    delta, torque = (x[:, joint] for x in spring_points(result, lam))
    peak = float(np.max(np.abs(torque), initial=0.0))
    tau = np.linspace(-1.0, 1.0, _CURVE_POINTS) * _SPAN * (peak if peak > 0 else 1.0)
    c = robot.compliance[joint : joint + 1]
    if ax is None:
        ax = new_figure().add_subplot()
    (curve,) = ax.plot(
        deflection(c, tau[:, None])[:, 0], tau, color=f"C{joint}", linewidth=1.6, label="spring"
    )
    (linear,) = ax.plot(
        c[0, 0] * tau, tau, color="0.35", linestyle="--", linewidth=1.0, label="linear, K = 1/c1"
    )
    points = ax.scatter(delta, torque, s=9, color="k", zorder=3, label=f"motion, λ = {lam:.4g}")
    ax.axhline(0.0, color="0.6", linewidth=0.6, zorder=0)
    ax.axvline(0.0, color="0.6", linewidth=0.6, zorder=0)
    ax.set_xlabel("deflection θ − q [rad]", fontsize="small")
    ax.set_ylabel("spring torque [N·m]", fontsize="small")
    ax.set_title(joint_label(joint, joint_names), fontsize="small")
    ax.tick_params(labelsize="small")
    ax.locator_params(axis="x", nbins=4)  # deflections of 1e-4 rad: long tick labels
    ax.ticklabel_format(axis="x", style="sci", scilimits=(-2, 3))
    ax.grid(True, alpha=0.3)
    return SpringArtists(ax, curve, linear, points)
