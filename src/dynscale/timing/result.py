"""The result of :func:`~dynscale.timing.optimize_timing`, its CSV and JSON output."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import cast

import numpy as np

from .._checks import finite_or_none
from ..errors import InputError
from ..jets import DynamicsJets, dynamics_jets
from ..limits import Limit
from ..model import ElasticRobot
from ..polynomials import Model
from ..uncertainty import Uncertainty, Vertex, vertex_models
from .coulomb import kinetic_torque
from .polynomials import direct_quantities
from .rows import DenseCheck, torque_rows, value_poly
from .spline import SplineTiming, TimedPath, uniform_law

__all__ = ["LevelStats", "TimingResult", "torque_ratios"]


@dataclass(frozen=True)
class LevelStats:
    """One mesh-refinement level.

    Attributes
    ----------
    intervals : int
        Knot intervals of σ.
    points : int
        Constraint points of the last solve (collocation plus exchange points).
    exchanges : int
        Solves at this level (1 + exchange rounds).
    T : float
        Total time of the NLP solution, s (limits at the points only; inf when IPOPT failed).
    certified_T : float
        The best certified total time so far, s: this level's after the dense check (slowed
        uniformly if a limit was exceeded), or an earlier one's. A coarse level (exchanged
        to ``coarse_tol``) is not certified itself.
    max_ratio : float
        Largest limit ratio of the NLP solution on the dense grid (before slowing); for a
        coarse level, on its last exchange scan (the tabulated rows).
    status : str
        IPOPT's return status of the last solve.
    iterations : int
        IPOPT iterations summed over the solves.
    solve_time : float
        Wall-clock seconds of the level (solves and checks).
    """

    intervals: int
    points: int
    exchanges: int
    T: float
    certified_T: float
    max_ratio: float
    status: str
    iterations: int
    solve_time: float


@dataclass(frozen=True, eq=False)
class TimingResult:
    """The outcome of :func:`optimize_timing`.

    Attributes
    ----------
    model : {"elastic", "rigid"}
    success : bool
        The optimization ran to its end (IPOPT succeeded at every level it started) and the
        timing returned is ``certified``. Not the same as ``certified``: when IPOPT fails at
        a finer level, the best earlier timing is returned, certified and a valid answer,
        with ``success`` False and the failure in ``message``.
    message : str
        What happened (the reason when no feasible timing was found, or why it stopped).
    status : str
        IPOPT's return status of the last solve ("" when IPOPT did not run).
    T : float
        Total time of the optimized timing, s (inf without a timing).
    timing : SplineTiming or None
        The law s(t), evaluable with derivatives up to order 4.
    motion : TimedPath or None
        q(t) = path(s(t)), a :class:`~dynscale.trajectory.Trajectory`.
    uniform_T : float
        The certified uniform optimum of the same path, s (inf when none is feasible).
    levels : tuple of LevelStats
        The refinement sequence.
    max_ratio : float
        Largest limit ratio on the dense check of the result.
    check_samples : int
        Points of the dense check grid.
    certified : bool
        The dense check with the core's dynamics found max ratio ≤ 1 + tolerance.
    tolerance : float
    tracking_error : float
        max |q_sim − q| of the forward simulation, rad (inf when not simulated).
    final_velocity : float
        max |q̇|, |θ̇| of the simulation at the end, rad/s (inf when not simulated).
    simulation : object
        The :class:`dynscale.simulation.Simulation` (None when not simulated).
    check : DenseCheck or None
    solve_time : float
        Wall-clock seconds of the whole optimization.
    iterations : int
        IPOPT iterations over all solves.
    continuous : bool
        :func:`dynscale.scale_certified` also certified the motion between all points
        (refining until its feasible set settles), slowing it slightly if needed.
    stop : str
        Why the refinement ended: before its last level, converged, the target reached, or
        the time limit; after it, "not converged" when the last level still shortened T
        by ``level_rtol`` or more ("" when it failed, or converged at the last level).
    stopped_by_time_limit : bool
        The time limit ended the refinement: a finer level was not started.
    uncertainty : Uncertainty or None
        The parameter box the timing is robust over (None: the robot alone). Then
        ``max_ratio``, ``check`` (its rows vertex by vertex), ``uniform_T``, the
        certificates and ``tracking_error`` are over every vertex model; ``robot``, the
        samples and the torque figures are the nominal robot's, ``simulation`` the first
        (heaviest) vertex model's.
    vertices : int
        Vertex models the timing was optimized and checked at (1 without a box).
    """

    model: str
    success: bool
    message: str
    status: str
    T: float
    timing: SplineTiming | None
    motion: TimedPath | None
    uniform_T: float
    levels: tuple[LevelStats, ...]
    max_ratio: float
    check_samples: int
    certified: bool
    tolerance: float
    tracking_error: float
    final_velocity: float
    simulation: object = field(repr=False)
    check: DenseCheck | None = field(repr=False)
    solve_time: float
    iterations: int
    robot: ElasticRobot = field(repr=False)
    limits: tuple[Limit, ...] = field(repr=False)
    continuous: bool = False
    stop: str = ""
    stopped_by_time_limit: bool = False
    uncertainty: Uncertainty | None = field(default=None, repr=False)
    vertices: int = 1

    @property
    def improvement(self) -> float:
        """1 − T / uniform_T: the fraction of the uniform time saved."""
        if not (np.isfinite(self.T) and np.isfinite(self.uniform_T)):
            return float("nan")
        return 1.0 - self.T / self.uniform_T

    def active_limits(self, threshold: float = 1e-3) -> list[dict]:
        """Spans of time where a limit is active (ratio ≥ 1 − threshold) on the dense grid.

        Returns
        -------
        list of dict
            kind, joint (1-based), start, end (s) of each span; over a parameter box also
            the vertex model whose limit it is, in words ("K = 0.8 K₀, payload 3 kg": the
            parameters the limited quantity depends on; "" for none, e.g. a velocity).
        """
        if self.check is None:
            return []
        out = []
        t = self.check.times
        vertices = _vertices(self)
        per_vertex = self.check.ratio.shape[1] // max(1, len(vertices))
        for r in range(self.check.ratio.shape[1]):
            on = self.check.ratio[:, r] >= 1.0 - threshold
            if not on.any():
                continue
            kind, joint = self.check.kinds[r], int(self.check.joints[r])
            edges = np.flatnonzero(np.diff(np.concatenate([[0], on.astype(int), [0]])))
            for a, b in zip(edges[::2], edges[1::2], strict=True):
                span = {
                    "kind": kind,
                    "joint": joint + 1,
                    "start": float(t[a]),
                    "end": float(t[b - 1]),
                }
                if vertices:  # the check's rows are side by side vertex by vertex
                    span["vertex"] = vertices[r // per_vertex].describe(joint, kind)
                if span not in out:  # vertices that differ only where it does not depend
                    out.append(span)
        return sorted(out, key=lambda d: d["start"])

    def samples(self, count: int = 1001) -> dict[str, np.ndarray]:
        """Time-stamped samples: t, s and its derivatives, q..q⁽⁴⁾, u, θ, θ̇.

        Returns
        -------
        dict of str to ndarray
            "t" (S,), "s" (5, S), "q" (5, S, n), "u", "theta", "theta_dot" (S, n).
        """
        if self.motion is None or self.timing is None:
            raise InputError(f"samples: expected a result with a timing, got none ({self.message})")
        t = np.linspace(0.0, self.T, int(count))
        derivs = self.motion.derivatives(t)
        values = direct_quantities(self.robot, derivs, self.model)
        return {
            "t": t,
            "s": self.timing.derivatives(t),
            "q": derivs,
            "u": kinetic_torque(value_poly(values), self.robot),
            "theta": derivs[0] + values["deflection"],
            "theta_dot": values["motor_velocity"],
        }

    def to_csv(self, path: str | Path, count: int = 1001) -> Path:
        """Write the samples of :meth:`samples` as CSV (one row per time stamp)."""
        data = self.samples(count)
        n = self.robot.dof
        names = ["t", "s", "s_d1", "s_d2", "s_d3", "s_d4"]
        cols = [data["t"], *data["s"]]
        for k, label in enumerate(("q", "q_d1", "q_d2", "q_d3", "q_d4")):
            names += [f"{label}_{i + 1}" for i in range(n)]
            cols += list(data["q"][k].T)
        for key in ("u", "theta", "theta_dot"):
            names += [f"{key}_{i + 1}" for i in range(n)]
            cols += list(data[key].T)
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savetxt(
            path,
            np.column_stack(cols),
            delimiter=",",
            header=",".join(names),
            comments="",
            fmt="%.12g",
        )
        return path

    def to_dict(self) -> dict:
        """JSON-ready summary."""
        num = finite_or_none

        return {
            "model": self.model,
            "success": self.success,
            "message": self.message,
            "status": self.status,
            "T": num(self.T),
            "uniform_T": num(self.uniform_T),
            "improvement": num(self.improvement),
            "certified": self.certified,
            "continuous_certificate": self.continuous,
            "max_ratio": num(self.max_ratio),
            "tolerance": self.tolerance,
            "check_samples": self.check_samples,
            "tracking_error": num(self.tracking_error),
            "final_velocity": num(self.final_velocity),
            "solve_time": self.solve_time,
            "iterations": self.iterations,
            "levels": [
                {
                    "intervals": lv.intervals,
                    "points": lv.points,
                    "exchanges": lv.exchanges,
                    "T": num(lv.T),
                    "certified_T": num(lv.certified_T),
                    "max_ratio": num(lv.max_ratio),
                    "status": lv.status,
                    "iterations": lv.iterations,
                    "time": lv.solve_time,
                }
                for lv in self.levels
            ],
            "active_limits": self.active_limits(),
            "stop": self.stop,
            "stopped_by_time_limit": self.stopped_by_time_limit,
            **(
                {"uncertainty": {**self.uncertainty.to_dict(), "vertex_models": self.vertices}}
                if self.uncertainty is not None
                else {}
            ),
        }

    def __str__(self) -> str:
        lines = [f"{self.model} model: {self.message}"]
        if self.uncertainty is not None:
            lines.append(f"  robust over {self.uncertainty} ({self.vertices} vertex models)")
        gain = self.improvement
        shorter = f", {100 * gain:.1f} % shorter" if gain >= 0 else ""
        if self.timing is not None:
            lines.append(
                f"  T = {self.T:.6g} s (uniform {self.uniform_T:.6g} s{shorter}), max ratio "
                f"{self.max_ratio:.9g} on "
                f"{self.check_samples} points, certified {self.certified}, tracking error "
                f"{self.tracking_error:.3g} rad"
            )
        for lv in self.levels:
            lines.append(
                f"  {lv.intervals:4d} intervals: NLP T = {lv.T:.6g} s, certified T = "
                f"{lv.certified_T:.6g} s, {lv.points} points, {lv.exchanges} solves, "
                f"{lv.iterations} it, {lv.status}, {lv.solve_time:.2f} s"
            )
        if self.timing is not None:
            how = "continuously certified" if self.continuous else "certified on the dense grid"
            lines.append(
                f"         final: T = {self.T:.6g} s ({how if self.certified else 'NOT certified'})"
            )
        if self.stop:
            lines.append(f"  stopped: {self.stop}")
        return "\n".join(lines)


def torque_ratios(
    result: TimingResult, samples: int = 4001
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Motor torque normalized to its bounds along the optimized and the uniform timing.

    Returns ``{"optimized": (t, u), "uniform": (t, u)}``, u (samples, n) equal to
    (2u − (hi + lo)) / (hi − lo), ±1 at the limits; "uniform" only where the uniform
    optimum is finite; empty without a timing or a torque limit. A robust result's
    "optimized" is the nominal robot's, and ``"box": (t, band)`` beside it the least and
    greatest over the box at its vertex models, band (samples, n, 2).
    """
    if result.motion is None or result.timing is None:
        return {}
    model = result.model
    t = np.linspace(0.0, result.T, samples)
    s = np.clip(result.timing.derivatives(t)[0], 0.0, 1.0)
    u = torque_rows(result.robot, result.limits, model, result.motion.derivatives(t), s)
    if u is None:
        return {}
    out = {"optimized": (t, u)}
    band = _torque_band(result, t, s)
    if band is not None:
        out["box"] = (t, band)
    if np.isfinite(result.uniform_T):
        tu = np.linspace(0.0, result.uniform_T, samples)
        motion = TimedPath(result.motion.path, uniform_law(result.uniform_T))
        out["uniform"] = (
            tu,
            torque_rows(
                result.robot, result.limits, model, motion.derivatives(tu), tu / result.uniform_T
            ),
        )
    return out


def _vertices(result: TimingResult) -> tuple[Vertex, ...]:
    """The vertex models of a robust result's box (the driver's, in its order); none
    without a box."""
    if result.uncertainty is None:
        return ()
    return vertex_models(result.uncertainty, result.robot, cast(Model, result.model))


def _torque_band(result: TimingResult, t: np.ndarray, s: np.ndarray) -> np.ndarray | None:
    """The normalized motor torque's least and greatest over a robust result's box along
    the optimized timing, (S, n, 2); None without a box.

    At the vertex models (the torque is multi-affine in the box's parameters and the
    normalization affine in it, so its extremes over the box are there), the link dynamics
    once per payload mass.
    """
    vertices = _vertices(result)
    if not vertices or result.motion is None:
        return None
    derivs = result.motion.derivatives(t)
    jets: dict[float, DynamicsJets] = {}
    each = []
    for v in vertices:
        if v.mass not in jets:
            jets[v.mass] = dynamics_jets(v.jets_robot, derivs)
        values = direct_quantities(v.robot, derivs, result.model, jets=jets[v.mass])
        each.append(torque_rows(v.robot, result.limits, result.model, None, s, values=values))
    if any(u is None for u in each):
        return None
    stacked = np.stack(each)
    return np.stack([stacked.min(axis=0), stacked.max(axis=0)], axis=-1)
