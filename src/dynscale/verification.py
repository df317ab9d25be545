"""Verification of one scaling: simulate it and check every limit on a dense grid.

:func:`verify` answers "does the trajectory scaled by λ really run within the limits?" in two
independent parts:

* tracking: the feed-forward torque drives a forward simulation of the model
  (:func:`dynscale.simulation.simulate`, Pinocchio's dynamics) and the links must follow the
  scaled path;
* limits: every limited quantity is evaluated at λ by dynscale's pipeline on a dense grid
  (with Coulomb friction, where it is static the value of [−Fc, Fc] farthest through the
  bounds)
  (20001 points by default, against the 51 samples of the paper) and compared with its
  bounds. Between the samples that :func:`dynscale.scale` uses, a quantity can exceed its
  bound slightly; the dense grid shows by how much.

For a row lower ≤ p ≤ upper the *ratio* is p/upper where p ≥ 0 and p/lower where p < 0 when
lower < 0 < upper (|u|/U for a symmetric torque limit), else the distance from the middle of
the bounds over their half-width. Either way ratio ≤ 1 exactly when the bound holds.

The simulation runs open loop (the feed-forward alone) or closed loop (a motor-side PD around
it, :func:`dynscale.simulation.pd_gains`). Open loop, an arm under gravity is unstable: on a
long motion round-off grows exponentially until the links leave the path, whatever the
feed-forward. ``mode="auto"`` (the default) therefore runs closed loop for a robot under
gravity, and open loop otherwise, switching to closed loop when the open-loop run diverges
(:attr:`dynscale.simulation.Simulation.divergence`). Closed loop, the largest feedback torque
as a fraction of the feed-forward (``feedback_ratio``) is ~1e-12 when the feed-forward is
right. In any mode a divergence is said in words in ``message``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ._checks import choice, joint_text, positive_scalar, renamed_keyword
from ._problem import check_problem
from ._progress import check_progress
from .coulomb import coulomb_values, has_coulomb
from .damping import check_damping, has_damping
from .errors import InputError
from .limits import limit_ratio
from .model import ElasticRobot
from .polynomials import polyval
from .quantities import by_kind
from .simulation import METHODS, Simulation, check_samples, check_steps, feedforward, run
from .trajectory import Trajectory

__all__ = [
    "MODES",
    "LimitTrace",
    "Verification",
    "Violation",
    "limit_ratio",
    "verify",
]


#: Simulation modes of :func:`verify`.
MODES = ("auto", "open", "closed")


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
    joint_name : str
        The joint's name in the model (``robot.joint_names[joint]``); "" when unknown.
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
    joint_name: str = ""

    @property
    def label(self) -> str:
        """``joint N (name)``: the 1-based number and the model's name (see LimitingEnd)."""
        return joint_text(self.joint, self.joint_name)

    def describe(self) -> str:
        """The breach in words, naming the limit, bound, joint and times."""
        return (
            f"{self.kind} {self.side} bound of {self.label} broken at τ = "
            f"{self.time:.6g} s (t = {self.original_time:.6g} s of the unscaled trajectory): "
            f"{self.value:.8g} against {self.bound:.8g}, ratio {self.ratio:.8g}, by "
            f"{self.excess:.3g}; broken for τ in [{self.first_time:.6g}, {self.last_time:.6g}] s"
        )

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "joint": self.joint + 1,
            "joint_name": self.joint_name,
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
    mode : {"open", "closed"}
        The loop of ``simulation``.
    open_loop : Simulation or None
        In ``mode="auto"``, the open-loop run that diverged and made verify switch to closed
        loop; else None.
    """

    model: str
    lam: float
    simulation: Simulation
    traces: tuple[LimitTrace, ...]
    ratios: dict[str, np.ndarray]
    violations: tuple[Violation, ...]
    rtol: float
    tracking_tolerance: float
    mode: str = "open"
    open_loop: Simulation | None = None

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

    @property
    def success(self) -> bool:
        """The same as ``ok`` (the vocabulary of scipy.optimize)."""
        return self.ok

    @property
    def feedback_ratio(self) -> float:
        """Largest feedback torque over the largest feed-forward torque (0 open loop)."""
        return self.simulation.feedback_ratio

    @property
    def diverged(self) -> bool:
        """The simulation (the final one, in ``mode``) diverged."""
        return self.simulation.diverged

    @property
    def message(self) -> str:
        """The outcome in one sentence: what holds, or what breaks and why."""
        sim = self.simulation
        loop = f"{self.mode} loop"
        if self.mode == "closed":
            loop += f", feedback {self.feedback_ratio:.2g} of the feed-forward"
        parts = []
        if self.open_loop is not None:
            parts.append(
                f"the open-loop simulation diverged ({self.open_loop.divergence}), so it was "
                "run closed loop"
            )
        if self.violations:
            v = self.violations[0]
            more = len(self.violations) - 1
            parts.append(
                f"{v.kind} {v.side} bound of {v.label} broken (ratio {v.ratio:.8g})"
                + (f" and {more} more" if more else "")
            )
        if sim.diverged:
            parts.append(f"the {self.mode}-loop simulation diverged: {sim.divergence}")
        elif not self.tracks:
            parts.append(
                f"the links do not track: error {self.tracking_error:.3g} rad above the "
                f"tolerance {self.tracking_tolerance:.3g}"
            )
        if self.ok:
            parts.append(
                f"every limit holds within 1 + {self.rtol:g} and the links track within "
                f"{self.tracking_tolerance:.3g} rad ({loop})"
            )
        elif self.tracks:
            parts.append(f"the links track ({loop})")
        text = "; ".join(parts)
        return text[0].upper() + text[1:]

    def to_dict(self) -> dict:
        """JSON-ready summary."""
        sim = self.simulation
        return {
            "model": self.model,
            "lam": self.lam,
            "duration": sim.duration,
            "samples": int(sim.times.size),
            "ok": self.ok,
            "success": self.success,
            "message": self.message,
            "mode": self.mode,
            "feedback_ratio": self.feedback_ratio,
            "diverged": self.diverged,
            "open_loop_divergence": None if self.open_loop is None else self.open_loop.divergence,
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
                "method": sim.method,
                "wall_time": sim.wall_time,
                "feedback": sim.feedback,
                "gains": None if sim.gains is None else np.asarray(sim.gains).tolist(),
                "divergence": sim.divergence,
            },
        }

    def __str__(self) -> str:
        sim = self.simulation
        verdict = "OK" if self.ok else "FAILED"
        loop = f"{self.mode} loop"
        if self.mode == "closed":
            loop += f", largest feedback torque {self.feedback_ratio:.3g} of the feed-forward"
        lines = [
            f"{self.model} model at λ = {self.lam!r} (T/λ = {sim.duration:.6g} s, "
            f"{sim.times.size} grid points): {verdict}",
            f"  link tracking error {self.tracking_error:.3g} rad (tolerance "
            f"{self.tracking_tolerance:.3g}), motor {sim.motor_error:.3g} rad, torque "
            f"interpolation {sim.interpolation_error:.3g} N·m, {sim.nfev} evaluations "
            f"by {sim.method} ({loop})",
        ]
        if self.open_loop is not None:
            lines.append(f"  open loop diverged, closed loop used: {self.open_loop.divergence}")
        if not sim.success:
            lines.append(f"  simulation failed: {sim.message}")
        if sim.diverged:
            lines.append(f"  {self.mode}-loop simulation diverged: {sim.divergence}")
        for kind, r in self.ratios.items():
            per = ", ".join(f"{x:.8g}" for x in r)
            lines.append(f"  max {kind} ratio per joint: {per}")
        if self.violations:
            lines += [f"  {v.describe()}" for v in self.violations]
        else:
            lines.append(f"  every limit holds within 1 + {self.rtol:g}")
        return "\n".join(lines)


def _violations(
    traces: tuple[LimitTrace, ...],
    scaled_times: np.ndarray,
    t: np.ndarray,
    rtol: float,
    joint_names: tuple[str, ...] = (),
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
                float(scaled_times[k]),
                float(t[k]),
                value,
                bound,
                "upper" if upper else "lower",
                float(tr.ratio[k, j]),
                value - bound if upper else bound - value,
                float(scaled_times[hits[0]]),
                float(scaled_times[hits[-1]]),
                joint_names[j] if j < len(joint_names) else "",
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
    method: str = "auto",
    ode_tolerance: float = 1e-12,
    progress: bool | None = None,
    mode: str = "auto",
    integration_tolerance: float | None = None,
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
        Tolerance on the limits: a limit holds when its ratio is ≤ 1 + rtol.
    tracking_tolerance : float
        Largest link tracking error accepted, rad (m for prismatic joints).
    method : {"auto", "LSODA", "DOP853", "Radau"}
        Integrator (see :func:`dynscale.simulation.simulate`; ``"auto"``: LSODA unless the
        plant amplifies errors over the motion, then DOP853).
    ode_tolerance : float
        rtol and atol of the integrator (not a limit tolerance).
    progress : bool, optional
        Progress of the simulation on stderr (see :func:`dynscale.simulation.simulate`).
    mode : {"auto", "open", "closed"}
        Simulate open loop, closed loop (a motor-side PD around the feed-forward), or
        ``"auto"``: closed loop for a robot under gravity, else open loop, switching to
        closed loop when the open-loop run diverges.
    integration_tolerance : float, optional
        Deprecated name of ``ode_tolerance``.

    Returns
    -------
    Verification

    Raises
    ------
    InputError
        For bad arguments, a λ at which the scaled motion overflows, or a λ so small that
        the simulation would take more than :data:`dynscale.simulation.MAX_STEPS` steps.

    Examples
    --------
    >>> import dynscale
    >>> case = dynscale.paper_case("I")
    >>> check = dynscale.verify(case.robot, case.trajectory, case.limits, 2.0, samples=201)
    >>> check.ok, round(check.max_ratio, 3)
    (True, 0.665)
    """
    model, lims = check_problem(robot, trajectory, limits, model)
    if has_damping(robot):
        check_damping(lims)
    lam = positive_scalar("lam", lam)
    samples = check_samples(samples, robot.dof)
    rtol = positive_scalar("rtol", rtol)
    tracking_tolerance = positive_scalar("tracking_tolerance", tracking_tolerance)
    tol = positive_scalar(
        *renamed_keyword(
            "verify", "integration_tolerance", integration_tolerance, "ode_tolerance", ode_tolerance
        )
    )
    method = choice("method", method, METHODS)
    mode = choice("mode", mode, MODES)
    check_progress(progress, auto=True)
    ff = feedforward(robot, trajectory, lam, model, samples)
    loop = mode if mode != "auto" else "closed" if np.any(robot.gravity) else "open"
    check_steps(robot, ff, trajectory, loop, method)
    s = ff.t / trajectory.duration
    traces = []
    for lim in lims:
        for rows in lim.rows(ff.poly, s):
            with np.errstate(over="ignore", invalid="ignore"):
                values = (
                    coulomb_values(rows, ff.poly, robot, lam)
                    if has_coulomb(robot)
                    else polyval(rows.coeffs, lam)
                )
            if ff.damped is not None:  # visco-elastic joints (no torque_speed: refused)
                values = ff.damped.get(by_kind(rows.kind).name, values)
            if not np.isfinite(values).all():
                raise InputError(
                    f"lam: expected a λ at which the scaled motion is finite, got {lam:g}: "
                    f"the {rows.kind} overflows",
                    field="lam",
                )
            lower = np.broadcast_to(rows.lower, values.shape)
            upper = np.broadcast_to(rows.upper, values.shape)
            traces.append(
                LimitTrace(rows.kind, values, lower, upper, limit_ratio(values, lower, upper))
            )
    ratios: dict[str, np.ndarray] = {}
    for tr in traces:
        r = tr.ratio.max(axis=0)
        ratios[tr.kind] = np.maximum(ratios[tr.kind], r) if tr.kind in ratios else r

    def simulate(feedback: str) -> Simulation:
        return run(
            robot,
            trajectory,
            ff,
            plant=robot,
            method=method,
            ode_rtol=tol,
            ode_atol=tol,
            progress=progress,
            feedback=feedback,
        )

    sim = simulate(loop)
    open_loop = None
    if mode == "auto" and loop == "open" and sim.diverged:
        check_steps(robot, ff, trajectory, "closed", method)
        open_loop, sim, loop = sim, simulate("closed"), "closed"
    return Verification(
        model,
        lam,
        sim,
        tuple(traces),
        ratios,
        _violations(tuple(traces), sim.times, ff.t, rtol, tuple(robot.joint_names)),
        rtol,
        tracking_tolerance,
        mode=loop,
        open_loop=open_loop,
    )
