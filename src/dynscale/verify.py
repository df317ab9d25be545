"""Verification of one scaling: simulate it and check every limit on a dense grid.

:func:`verify` answers "does the trajectory scaled by λ really run within the limits?" in two
independent parts:

* tracking: the feed-forward torque drives a forward simulation of the model
  (:func:`dynscale.simulate.simulate`, Pinocchio's dynamics) and the links must follow the
  scaled path;
* limits: every limited quantity is evaluated at λ by dynscale's pipeline on a dense grid
  (20001 points by default, against the 51 samples of the paper) and compared with its
  bounds. Between the samples that :func:`dynscale.scale` uses, a quantity can exceed its
  bound slightly; the dense grid shows by how much.

For a row lower ≤ p ≤ upper the *ratio* is p/upper where p ≥ 0 and p/lower where p < 0 when
lower < 0 < upper (|u|/U for a symmetric torque limit), else the distance from the middle of
the bounds over their half-width. Either way ratio ≤ 1 exactly when the bound holds.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ._checks import positive_scalar
from ._pipeline import check_problem
from .limits import limit_ratio
from .model import ElasticRobot
from .polynomials import polyval
from .simulate import Simulation, check_samples, feedforward, run
from .trajectory import Trajectory

__all__ = [
    "LimitTrace",
    "Verification",
    "Violation",
    "limit_ratio",
    "verify",
]


def _side(value: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """True where the bound on the side of the value is the upper one."""
    straddle = (lower < 0) & (upper > 0)
    return np.where(straddle, value >= 0, value >= 0.5 * (lower + upper))


@dataclass(frozen=True, eq=False)
class LimitTrace:
    """One inequality block of a limit evaluated at λ on the grid.

    Attributes
    ----------
    kind : str
        Limit kind, e.g. "torque".
    values : ndarray, shape (S, n)
        The bounded quantity at λ (unit of the limit).
    lower, upper : ndarray, shape (S, n)
        Its bounds.
    ratio : ndarray, shape (S, n)
        :func:`limit_ratio` of values against the bounds.
    """

    kind: str
    values: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    ratio: np.ndarray


@dataclass(frozen=True)
class Violation:
    """The worst breach of one limit at one joint.

    Attributes
    ----------
    kind : str
        Limit kind.
    joint : int
        Joint index, 0-based.
    time : float
        Scaled time τ of the worst breach, s.
    original_time : float
        The matching time t = λτ of the unscaled trajectory, s.
    value : float
        The quantity there.
    bound : float
        The bound it breaks.
    side : {"lower", "upper"}
    ratio : float
        :func:`limit_ratio` there (> 1 + rtol).
    excess : float
        By how much the bound is broken, in the unit of the quantity (> 0).
    first_time, last_time : float
        Scaled times of the first and last grid points where this limit of this joint is
        broken, s.
    """

    kind: str
    joint: int
    time: float
    original_time: float
    value: float
    bound: float
    side: str
    ratio: float
    excess: float
    first_time: float
    last_time: float

    def describe(self) -> str:
        return (
            f"{self.kind} {self.side} bound of joint {self.joint + 1} broken at τ = "
            f"{self.time:.6g} s (t = {self.original_time:.6g} s of the unscaled trajectory): "
            f"{self.value:.8g} against {self.bound:.8g}, ratio {self.ratio:.8g}, by "
            f"{self.excess:.3g}; broken for τ in [{self.first_time:.6g}, {self.last_time:.6g}] s"
        )

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "joint": self.joint + 1,
            "time": self.time,
            "original_time": self.original_time,
            "value": self.value,
            "bound": self.bound,
            "side": self.side,
            "ratio": self.ratio,
            "excess": self.excess,
            "first_time": self.first_time,
            "last_time": self.last_time,
        }


@dataclass(frozen=True, eq=False)
class Verification:
    """The outcome of :func:`verify`.

    Attributes
    ----------
    model : {"elastic", "rigid"}
    lam : float
        Scaling factor λ checked.
    simulation : Simulation
        The forward simulation on the grid.
    traces : tuple of LimitTrace
        Every limit row block evaluated at λ on the grid.
    ratios : dict of str to ndarray, shape (n,)
        For each limit kind, the largest ratio of each joint over the grid.
    violations : tuple of Violation
        One per (limit kind, joint) whose ratio exceeds 1 + ``rtol``, worst first.
    rtol : float
        Relative tolerance on the limits.
    tracking_tolerance : float
        Largest link tracking error accepted, rad.
    """

    model: str
    lam: float
    simulation: Simulation
    traces: tuple[LimitTrace, ...]
    ratios: dict[str, np.ndarray]
    violations: tuple[Violation, ...]
    rtol: float
    tracking_tolerance: float

    @property
    def times(self) -> np.ndarray:
        """The grid in the scaled time τ, s, shape (S,)."""
        return self.simulation.times

    @property
    def tracking_error(self) -> float:
        """max |q − q_desired| of the simulation, rad."""
        return self.simulation.tracking_error

    @property
    def max_ratio(self) -> float:
        """The largest ratio of any limit, joint and grid point."""
        return max(float(r.max()) for r in self.ratios.values())

    @property
    def within_limits(self) -> bool:
        """Every limit holds at every grid point within 1 + rtol."""
        return not self.violations

    @property
    def tracks(self) -> bool:
        """The simulation reached the end and the links followed within the tolerance."""
        return self.simulation.success and self.tracking_error <= self.tracking_tolerance

    @property
    def ok(self) -> bool:
        """Within every limit and tracking."""
        return self.within_limits and self.tracks

    def to_dict(self) -> dict:
        """JSON-ready summary."""
        sim = self.simulation
        return {
            "model": self.model,
            "lam": self.lam,
            "duration": sim.duration,
            "samples": int(sim.times.size),
            "ok": self.ok,
            "within_limits": self.within_limits,
            "tracks": self.tracks,
            "tracking_error": self.tracking_error,
            "motor_error": sim.motor_error,
            "tracking_tolerance": self.tracking_tolerance,
            "interpolation_error": sim.interpolation_error,
            "rtol": self.rtol,
            "max_ratio": self.max_ratio,
            "ratios": {k: v.tolist() for k, v in self.ratios.items()},
            "violations": [v.to_dict() for v in self.violations],
            "simulation": {
                "success": sim.success,
                "message": sim.message,
                "nfev": sim.nfev,
                "wall_time": sim.wall_time,
            },
        }

    def __str__(self) -> str:
        sim = self.simulation
        verdict = "OK" if self.ok else "FAILED"
        lines = [
            f"{self.model} model at λ = {self.lam:.8g} (T/λ = {sim.duration:.6g} s, "
            f"{sim.times.size} grid points): {verdict}",
            f"  link tracking error {self.tracking_error:.3g} rad (tolerance "
            f"{self.tracking_tolerance:.3g}), motor {sim.motor_error:.3g} rad, torque "
            f"interpolation {sim.interpolation_error:.3g} N·m, {sim.nfev} evaluations",
        ]
        if not sim.success:
            lines.append(f"  simulation failed: {sim.message}")
        for kind, r in self.ratios.items():
            per = ", ".join(f"{x:.8g}" for x in r)
            lines.append(f"  max {kind} ratio per joint: {per}")
        if self.violations:
            lines += [f"  {v.describe()}" for v in self.violations]
        else:
            lines.append(f"  every limit holds within 1 + {self.rtol:g}")
        return "\n".join(lines)


def _violations(
    traces: tuple[LimitTrace, ...], taus: np.ndarray, t: np.ndarray, rtol: float
) -> tuple[Violation, ...]:
    worst: dict[tuple[str, int], Violation] = {}
    for tr in traces:
        broken = tr.ratio > 1.0 + rtol
        for j in np.flatnonzero(broken.any(axis=0)):
            k = int(np.argmax(tr.ratio[:, j]))
            hits = np.flatnonzero(broken[:, j])
            upper = bool(_side(tr.values[k, j], tr.lower[k, j], tr.upper[k, j]))
            value = float(tr.values[k, j])
            bound = float(tr.upper[k, j] if upper else tr.lower[k, j])
            v = Violation(
                tr.kind,
                int(j),
                float(taus[k]),
                float(t[k]),
                value,
                bound,
                "upper" if upper else "lower",
                float(tr.ratio[k, j]),
                value - bound if upper else bound - value,
                float(taus[hits[0]]),
                float(taus[hits[-1]]),
            )
            key = (tr.kind, int(j))
            prev = worst.get(key)
            if prev is not None:  # TorqueSpeed: two rows of one kind, keep the worst, join spans
                best = v if v.ratio > prev.ratio else prev
                v = replace(
                    best,
                    first_time=min(v.first_time, prev.first_time),
                    last_time=max(v.last_time, prev.last_time),
                )
            worst[key] = v
    return tuple(sorted(worst.values(), key=lambda v: -v.ratio))


def verify(
    robot: ElasticRobot,
    trajectory: Trajectory,
    limits: object,
    lam: float,
    *,
    model: str = "elastic",
    samples: int = 20001,
    rtol: float = 1e-6,
    tracking_tolerance: float = 1e-6,
    method: str = "DOP853",
    integration_tolerance: float = 1e-12,
    progress: bool | None = None,
) -> Verification:
    """Simulate the trajectory scaled by λ and check every limit on a dense grid.

    Parameters
    ----------
    robot : ElasticRobot
    trajectory : Trajectory
    limits : Limit, sequence of Limit, or array_like (n,)
        As for :func:`dynscale.scale` (an array is |u| ≤ U, N·m).
    lam : float
        Scaling factor λ > 0.
    model : {"elastic", "rigid"}
        Model of the feed-forward torque, of the limited quantities and of the simulation.
    samples : int
        Points of the grid on [0, T] (and so on [0, T/λ]), ends included, ≥ 11.
    rtol : float
        A limit holds when its ratio is ≤ 1 + rtol.
    tracking_tolerance : float
        Largest link tracking error accepted, rad (m for prismatic joints).
    method : {"DOP853", "Radau"}
        Integrator.
    integration_tolerance : float
        rtol and atol of the integrator.
    progress : bool, optional
        Progress of the simulation on stderr (see :func:`dynscale.simulate.simulate`).

    Returns
    -------
    Verification

    Examples
    --------
    >>> import dynscale
    >>> case = dynscale.paper_case("I")
    >>> check = dynscale.verify(case.robot, case.trajectory, case.limits, 2.0, samples=201)
    >>> check.ok, round(check.max_ratio, 3)
    (True, 0.665)
    """
    model, lims = check_problem(robot, trajectory, limits, model)
    lam = positive_scalar("lam", lam)
    samples = check_samples(samples)
    rtol = positive_scalar("rtol", rtol)
    tracking_tolerance = positive_scalar("tracking_tolerance", tracking_tolerance)
    tol = positive_scalar("integration_tolerance", integration_tolerance)
    ff = feedforward(robot, trajectory, lam, model, samples)
    s = ff.t / trajectory.duration
    traces = []
    for lim in lims:
        for rows in lim.rows(ff.poly, s):
            values = polyval(rows.coeffs, lam)
            lower = np.broadcast_to(rows.lower, values.shape)
            upper = np.broadcast_to(rows.upper, values.shape)
            traces.append(
                LimitTrace(rows.kind, values, lower, upper, limit_ratio(values, lower, upper))
            )
    ratios: dict[str, np.ndarray] = {}
    for tr in traces:
        r = tr.ratio.max(axis=0)
        ratios[tr.kind] = np.maximum(ratios[tr.kind], r) if tr.kind in ratios else r
    sim = run(
        robot, trajectory, ff, plant=robot, method=method, rtol=tol, atol=tol, progress=progress
    )
    return Verification(
        model,
        lam,
        sim,
        tuple(traces),
        ratios,
        _violations(tuple(traces), sim.times, ff.t, rtol),
        rtol,
        tracking_tolerance,
    )
