"""Non-uniform time-optimal timing of a path for the elastic (or rigid) model.

Given a path q(s), s ∈ [0, 1] (a trajectory read as a path,
:func:`dynscale.timing.path_derivatives`), find a rest-to-rest timing law s(t) of least total
time T that meets every limit on the whole continuous motion.

Formulation (CasADi + IPOPT):

* s(t) = σ(t/T), σ a clamped B-spline of degree 5 or 7 on uniform knots of τ = t/T; its
  first and last five control points are fixed at 0 and 1 (σ⁽¹⁾…σ⁽⁴⁾ = 0 at both ends),
  the others non-decreasing (σ monotone); the variable λ = 1/T is maximized.
* With ṡ = λ σ', s̈ = λ² σ'', …, each limited quantity is the twelve-monomial polynomial of
  :mod:`dynscale.timing` whose coefficients (functions of s alone) are tabulated once on a
  fine s-grid with the core's dynamics and given to CasADi as cubic B-spline interpolants:
  the NLP stays small, smooth and cheap (evaluating the recursive Newton-Euler jets inside
  CasADi would cost an expression graph per collocation point, for the same values).
* Limits are imposed at a few points per knot interval; an exchange step adds the points of
  a grid 100× denser where the core's dynamics finds a violation, and re-solves warm-started;
  mesh refinement doubles the knots, each level warm-started by exact knot insertion from the
  last; the first level starts from the uniform timing, scaled to be feasible.
* Every level ends with a check independent of the NLP: the motion s ↦ q(s(t)) is evaluated
  on the dense grid by the core's dynamics (not the interpolants) and, if a limit is exceeded
  there, the law is slowed uniformly by the largest λ ≤ 1 the core's scaling allows, so the
  reported T always passes the dense check.

The TOPP-RA comparison is in :mod:`dynscale.compare`, the figures in
:func:`dynscale.plotting.optimize_figures`, the text in :mod:`dynscale.report` and the
``dynscale optimize`` command in :mod:`dynscale.cli`.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.interpolate import BSpline, make_lsq_spline

from ._checks import choice
from ._progress import reporter
from .errors import InputError, InputTypeError
from .limits import Limit
from .model import ElasticRobot
from .polynomials import LambdaPolynomials
from .scaling import check_problem, solve_at
from .timing import (
    MONOMIALS,
    SplineTiming,
    TimedPath,
    direct_quantities,
    path_derivatives,
    timing_polynomials,
)
from .trajectory import Trajectory

__all__ = ["LevelStats", "TimingOptions", "TimingResult", "optimize_timing"]

_FIXED = 5  # control points fixed at each end: σ and its first four derivatives
RESTS = ("timing", "auto")


def _free(coef: np.ndarray, fixed: tuple[int, int]) -> np.ndarray:
    return coef[fixed[0] : coef.size - fixed[1]]


def _path_rests(path: Trajectory, tol: float = 1e-9) -> tuple[bool, bool]:
    """Whether the path's derivatives 1..4 vanish at s = 0 and at s = 1."""
    d = path_derivatives(path, np.array([0.0, 1.0]))
    size = max(float(np.max(np.abs(path_derivatives(path, np.linspace(0, 1, 65))[1:]))), 1.0)
    flat = np.max(np.abs(d[1:]), axis=(0, 2)) <= tol * size
    return bool(flat[0]), bool(flat[1])


@dataclass(frozen=True)
class TimingOptions:
    """Options of :func:`optimize_timing` (frozen; ``dataclasses.replace`` makes variants).

    Attributes
    ----------
    degree : {5, 7}
        Degree of the B-spline σ(τ).
    initial_intervals : int
        Knot intervals of the first level (≥ 4); each further level doubles them.
    levels : int
        Refinement levels at most.
    level_rtol : float
        Stop refining when a level shortens the best certified T by less than this fraction.
    points_per_interval : int
        Constraint points per knot interval.
    density : int
        The dense check grid has this many times more points than the collocation.
    scan_density : int
        The exchange rounds look for violations on a grid this many times finer than the
        collocation (peaks refined by a parabola); the final check uses ``density``.
    table_samples : int
        Points of the s-grid on which the twelve-monomial coefficients are tabulated.
    rtol : float
        Certified when the dense check finds max ratio ≤ 1 + rtol.
    exchange_tol : float
        A level's exchange rounds stop when the scan's max ratio is ≤ 1 + exchange_tol (the
        final dense check then slows the law uniformly by what is left, if anything).
    max_exchanges : int
        Exchange rounds per level at most.
    rest : {"timing", "auto"}
        How the motion is made rest-to-rest (see :func:`optimize_timing`).
    simulate : bool
        Run the forward simulation of the result (:func:`dynscale.simulate.simulate`).
    max_iter : int
        IPOPT iterations per solve at most.
    time_limit : float, optional
        Do not start a level expected to end after this many seconds (a level takes about
        2.5 times the last); the best level so far is returned.
    target : float, optional
        Stop refining once a level's certified T is at most this, s.
    warm_start : bool
        Start every exchange re-solve from the last solve's primal and dual point (IPOPT
        warm start); False solves each round from the primal point only.
    """

    degree: int = 5
    initial_intervals: int = 8
    levels: int = 4
    level_rtol: float = 1e-3
    points_per_interval: int = 4
    density: int = 100
    scan_density: int = 100
    table_samples: int = 4001
    rtol: float = 1e-6
    exchange_tol: float = 1e-6
    max_exchanges: int = 10
    rest: str = "auto"
    simulate: bool = True
    max_iter: int = 3000
    time_limit: float | None = None
    target: float | None = None
    warm_start: bool = True

    def __post_init__(self) -> None:
        if self.degree not in (5, 7):
            raise InputError(f"degree: expected 5 or 7, got {self.degree!r}")
        for name, low in (
            ("initial_intervals", 4),
            ("levels", 1),
            ("points_per_interval", 1),
            ("density", 1),
            ("scan_density", 1),
            ("table_samples", 8),
            ("max_exchanges", 0),
            ("max_iter", 1),
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
                raise InputError(f"{name}: expected an int >= {low}, got {value!r}")
        for name in ("level_rtol", "rtol", "exchange_tol"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value >= 0):
                raise InputError(f"{name}: expected a finite number >= 0, got {value!r}")
        for name in ("time_limit", "target"):
            value = getattr(self, name)
            if value is not None and not (
                isinstance(value, (int, float)) and np.isfinite(value) and value > 0
            ):
                raise InputError(f"{name}: expected a finite number > 0 or None, got {value!r}")
        object.__setattr__(self, "rest", choice("rest", self.rest, RESTS))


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
        Total time after the dense check (slowed uniformly if a limit was exceeded), s.
    max_ratio : float
        Largest limit ratio of the NLP solution on the dense grid (before slowing).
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
class DenseCheck:
    """Every limit evaluated by the core's dynamics on a dense grid of the motion.

    Attributes
    ----------
    times : ndarray, shape (S,)
    ratio : ndarray, shape (S, R)
        Limit ratio of every row (≤ 1 inside the bounds; |u|/U for a symmetric torque limit).
    kinds : tuple of str, joints : ndarray (R,) int, sides : ...
        Labels of the rows.
    """

    times: np.ndarray
    ratio: np.ndarray
    kinds: tuple[str, ...]
    joints: np.ndarray

    @property
    def max_ratio(self) -> float:
        return float(self.ratio.max())


@dataclass(frozen=True, eq=False)
class TimingResult:
    """The outcome of :func:`optimize_timing`.

    Attributes
    ----------
    model : {"elastic", "rigid"}
    success : bool
        A timing was found and passed the dense check.
    message : str
        What happened (the reason when no feasible timing was found).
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
        The :class:`dynscale.simulate.Simulation` (None when not simulated).
    check : DenseCheck or None
    solve_time : float
        Wall-clock seconds of the whole optimization.
    iterations : int
        IPOPT iterations over all solves.
    continuous : bool
        :func:`dynscale.scale_certified` also certified the motion between all points
        (refining until its feasible set settles), slowing it slightly if needed.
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
            kind, joint (1-based), start, end (s) of each span.
        """
        if self.check is None:
            return []
        out = []
        t = self.check.times
        for r in range(self.check.ratio.shape[1]):
            on = self.check.ratio[:, r] >= 1.0 - threshold
            if not on.any():
                continue
            edges = np.flatnonzero(np.diff(np.concatenate([[0], on.astype(int), [0]])))
            for a, b in zip(edges[::2], edges[1::2], strict=True):
                out.append(
                    {
                        "kind": self.check.kinds[r],
                        "joint": int(self.check.joints[r]) + 1,
                        "start": float(t[a]),
                        "end": float(t[b - 1]),
                    }
                )
        return sorted(out, key=lambda d: d["start"])

    def samples(self, count: int = 1001) -> dict[str, np.ndarray]:
        """Time-stamped samples: t, s and its derivatives, q..q⁽⁴⁾, u, θ, θ̇.

        Returns
        -------
        dict of str to ndarray
            "t" (S,), "s" (5, S), "q" (5, S, n), "u", "theta", "theta_dot" (S, n).
        """
        if self.motion is None:
            raise InputError(f"samples: expected a result with a timing, got none ({self.message})")
        t = np.linspace(0.0, self.T, int(count))
        derivs = self.motion.derivatives(t)
        values = direct_quantities(self.robot, derivs, self.model)
        return {
            "t": t,
            "s": self.timing.derivatives(t),
            "q": derivs,
            "u": values["torque"],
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

        def num(x: float) -> float | None:
            return float(x) if np.isfinite(x) else None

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
        }

    def __str__(self) -> str:
        lines = [f"{self.model} model: {self.message}"]
        if self.timing is not None:
            lines.append(
                f"  T = {self.T:.6g} s (uniform {self.uniform_T:.6g} s, "
                f"{100 * self.improvement:.1f} % shorter), max ratio {self.max_ratio:.9g} on "
                f"{self.check_samples} points, certified {self.certified}, tracking error "
                f"{self.tracking_error:.3g} rad"
            )
        for lv in self.levels:
            lines.append(
                f"  {lv.intervals:4d} intervals: T = {lv.certified_T:.6g} s, {lv.points} points,"
                f" {lv.exchanges} solves, {lv.iterations} it, {lv.status}, {lv.solve_time:.2f} s"
            )
        return "\n".join(lines)


# --- rows of the limits -----------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class _Table:
    """All limit rows tabulated in the twelve monomials on a fine s-grid."""

    s: np.ndarray  # (S,)
    coeffs: np.ndarray  # (S, R, 12), divided by scale
    lower: np.ndarray  # (S, R) / scale
    upper: np.ndarray  # (S, R) / scale
    scale: np.ndarray  # (R,)
    kinds: tuple[str, ...]
    joints: np.ndarray  # (R,)


def _rows_of(lims: tuple[Limit, ...], poly: object, s: np.ndarray):
    coeffs, lower, upper, kinds, joints = [], [], [], [], []
    for lim in lims:
        for rows in lim.rows(poly, s):
            n = rows.coeffs.shape[1]
            c = np.zeros((*rows.coeffs.shape[:2], len(MONOMIALS)))
            c[..., : rows.coeffs.shape[2]] = rows.coeffs
            coeffs.append(c)
            lower.append(np.broadcast_to(rows.lower, rows.coeffs.shape[:2]))
            upper.append(np.broadcast_to(rows.upper, rows.coeffs.shape[:2]))
            kinds += [rows.kind] * n
            joints.append(np.arange(n))
    return (
        np.concatenate(coeffs, axis=1),
        np.concatenate(lower, axis=1),
        np.concatenate(upper, axis=1),
        tuple(kinds),
        np.concatenate(joints),
    )


def _table(
    robot: ElasticRobot, path: Trajectory, lims, model: str, samples: int, margin: float
) -> _Table:
    """The rows on a fine s-grid; the NLP's bounds are narrowed by the relative margin."""
    s = np.linspace(0.0, 1.0, samples)
    poly = timing_polynomials(robot, path_derivatives(path, s), model, s=s)
    coeffs, lower, upper, kinds, joints = _rows_of(lims, poly, s)
    mid, half = 0.5 * (upper + lower), 0.5 * (upper - lower)
    straddle = (lower < 0) & (upper > 0)
    lower = np.where(straddle, lower * (1 - margin), mid - half * (1 - margin))
    upper = np.where(straddle, upper * (1 - margin), mid + half * (1 - margin))
    scale = np.maximum(np.abs(lower).max(axis=0), np.abs(upper).max(axis=0))
    scale = np.where(scale > 0, scale, 1.0)
    return _Table(s, coeffs / scale[:, None], lower / scale, upper / scale, scale, kinds, joints)


def _value_poly(values: dict) -> LambdaPolynomials:
    """Quantities already evaluated, as degree-0 'polynomials' the limits can read."""
    model = "elastic"
    return LambdaPolynomials(model, **{k: v[..., None] for k, v in values.items()})


def dense_check(
    robot: ElasticRobot,
    motion: TimedPath,
    lims: tuple[Limit, ...],
    model: str,
    times: np.ndarray,
) -> DenseCheck:
    """Limit ratios of the motion at the times, by the core's dynamics (no interpolant)."""
    from .verify import limit_ratio

    derivs = motion.derivatives(times)
    s = np.clip(motion.timing.derivatives(times)[0], 0.0, 1.0)
    values = direct_quantities(robot, derivs, model)
    coeffs, lower, upper, kinds, joints = _rows_of(lims, _value_poly(values), s)
    ratio = limit_ratio(coeffs[..., 0], lower, upper)
    return DenseCheck(times, ratio, kinds, joints)


# --- the spline space ---------------------------------------------------------------------


def _knots(intervals: int, degree: int) -> np.ndarray:
    inner = np.linspace(0.0, 1.0, intervals + 1)
    return np.concatenate([np.zeros(degree), inner, np.ones(degree)])


def _basis(knots: np.ndarray, degree: int, tau: np.ndarray, nu: int):
    """Sparse matrix (P, nc) of the nu-th derivative of every basis function at tau."""
    import scipy.sparse as sp

    nc = knots.size - degree - 1
    dense = BSpline(knots, np.eye(nc), degree)(tau, nu=nu)
    dense[np.abs(dense) < 1e-300] = 0.0
    return sp.csc_matrix(dense)


def _refine(
    knots: np.ndarray, coef: np.ndarray, degree: int, intervals: int, fixed: tuple[int, int]
) -> np.ndarray:
    """Control points of the same spline on a finer uniform knot vector (exact, by lsq)."""
    new = _knots(intervals, degree)
    old = BSpline(knots, coef, degree)
    x = np.linspace(0.0, 1.0, 8 * (intervals + degree) + 1)
    fine = make_lsq_spline(x, old(x), new, degree)
    c = fine.c.copy()
    c[: fixed[0]], c[c.size - fixed[1] :] = 0.0, 1.0
    return np.maximum.accumulate(np.clip(c, 0.0, 1.0))


def _greville(knots: np.ndarray, degree: int) -> np.ndarray:
    nc = knots.size - degree - 1
    return np.array([knots[i + 1 : i + degree + 1].mean() for i in range(nc)])


# --- the NLP ------------------------------------------------------------------------------


class _SlotNlp:
    """The NLP of one level, built once, with ``cap`` constraint slots per knot interval.

    A slot is a constraint point τ in one knot interval: its rows touch only the degree + 1
    control points of that interval, through the values of their basis functions and
    derivatives at τ, which are parameters (a banded sparse matrix per derivative order).
    An exchange round enables a spare slot (its bounds) and sets its basis values: the NLP
    is never rebuilt, and the multipliers of one solve warm-start the next. The rows at
    s = σ(τ) are the table's cubic B-spline interpolant; CasADi gives IPOPT exact sparse
    first and second derivatives.
    """

    def __init__(
        self,
        interp,
        intervals: int,
        degree: int,
        fixed: tuple[int, int],
        rows: int,
        caps: list[int],
        options: dict,
    ) -> None:
        import casadi as ca

        self.caps, self.rows = list(caps), rows
        nb, nc = degree + 1, intervals + degree
        self.nfree = nc - fixed[0] - fixed[1]
        self.slots = int(sum(caps))
        span = np.repeat(np.arange(intervals), caps)
        rr = np.repeat(np.arange(self.slots), nb)
        cc = (span[:, None] + np.arange(nb)).ravel()
        self.sparsity = ca.Sparsity.triplet(self.slots, nc, rr.tolist(), cc.tolist())
        nz_rows, nz_cols = self.sparsity.get_triplet()
        self.nz = (np.asarray(nz_rows), np.asarray(nz_cols))
        nnz = self.sparsity.nnz()
        x = ca.MX.sym("x", self.nfree)
        lam = ca.MX.sym("lam")
        par = ca.MX.sym("p", 5 * nnz)
        c = ca.vertcat(ca.DM.zeros(fixed[0]), x, ca.DM.ones(fixed[1]))
        basis = [ca.MX(self.sparsity, par[k * nnz : (k + 1) * nnz]) for k in range(5)]
        sigma = ca.horzcat(*[ca.mtimes(b, c) for b in basis]).T  # (5, slots)
        point = _point_function(interp, rows)
        g_lim = point.map(self.slots, "serial")(sigma, ca.repmat(lam, 1, self.slots))
        g = ca.vertcat(x[1:] - x[:-1], ca.vec(g_lim))
        z = ca.vertcat(x, lam)
        self.constraints = ca.Function("g", [z, par], [g])  # for checks: g(z, p)
        self.solver = ca.nlpsol("timing", "ipopt", {"x": z, "p": par, "f": -lam, "g": g}, options)
        self.lbx = np.r_[np.zeros(self.nfree), 1e-8]
        self.ubx = np.r_[np.ones(self.nfree), np.inf]

    def params(self, knots: np.ndarray, degree: int, tau: np.ndarray) -> np.ndarray:
        """Nonzeros of the basis matrices at the slots' points τ (slots,), derivatives 0..4."""
        full = BSpline(knots, np.eye(knots.size - degree - 1), degree)
        return np.concatenate([full(tau, nu=k)[self.nz] for k in range(5)])

    def bounds(self, enabled: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """lbg, ubg: monotone control points; rows of enabled slots, free for the others."""
        bound = np.where(enabled[:, None], 1.0, np.inf) * np.ones(self.rows)
        lo, hi = -bound, bound
        mono = self.nfree - 1
        return (np.r_[np.zeros(mono), lo.ravel()], np.r_[np.full(mono, np.inf), hi.ravel()])

    def solve(self, x0, lam0, params, enabled, duals=None) -> tuple:
        """Solve from (x0, λ0); ``duals`` = (lam_g, lam_x) of the last solve, or None.

        Returns
        -------
        tuple
            Free control points, λ, IPOPT status, success, iterations, (lam_g, lam_x).
        """
        lbg, ubg = self.bounds(enabled)
        kwargs = {} if duals is None else {"lam_g0": duals[0], "lam_x0": duals[1]}
        sol = self.solver(
            x0=np.r_[x0, lam0], p=params, lbx=self.lbx, ubx=self.ubx, lbg=lbg, ubg=ubg, **kwargs
        )
        stats = self.solver.stats()
        z = np.asarray(sol["x"]).ravel()
        mult = (np.asarray(sol["lam_g"]).ravel(), np.asarray(sol["lam_x"]).ravel())
        return (
            z[:-1],
            float(z[-1]),
            str(stats.get("return_status", "")),
            bool(stats.get("success", False)),
            int(stats.get("iter_count", 0)),
            mult,
        )


def _point_function(interp, rows: int):
    """SX function (σ, σ', …, σ'''' at one point, λ) → (rows − upper, rows − lower)."""
    import casadi as ca

    sd = ca.SX.sym("sigma", 5)
    lam = ca.SX.sym("lam")
    table = ca.reshape(interp(sd[0]), len(MONOMIALS), rows)
    power = [lam]
    for _ in range(3):
        power.append(power[-1] * lam)
    d = [sd[k + 1] * power[k] for k in range(4)]  # ṡ, s̈, s⁽³⁾, s⁽⁴⁾
    mono = []
    for exps in MONOMIALS:
        term = ca.SX(1.0)
        for var, e in zip(d, exps, strict=True):
            for _ in range(e):
                term = term * var
        mono.append(term)
    return ca.Function("point", [sd, lam], [ca.mtimes(table.T, ca.vertcat(*mono))])


def _interpolant(table: _Table):
    """CasADi cubic B-spline in s of every row's coefficients, normalized to its bounds.

    lower ≤ Σ c_m μ_m ≤ upper ⟺ |Σ c̃_m μ_m| ≤ 1 with c̃ = 2 c / (upper − lower) and the
    constant term less (upper + lower) / (upper − lower): one constraint per row.
    """
    import casadi as ca

    width = table.upper - table.lower
    values = 2.0 * table.coeffs / width[..., None]
    values[..., 0] -= (table.upper + table.lower) / width
    return ca.interpolant("rows", "bspline", [table.s], values.reshape(table.s.size, -1).ravel())


# --- driver -------------------------------------------------------------------------------


def _full(free: np.ndarray, fixed: tuple[int, int]) -> np.ndarray:
    return np.r_[np.zeros(fixed[0]), free, np.ones(fixed[1])]


def _law(knots, free: np.ndarray, degree: int, T: float, fixed: tuple[int, int]) -> SplineTiming:
    coef = _full(free, fixed)
    return SplineTiming(knots, coef, degree, T)


def _on_timing(lims: tuple[Limit, ...], law: SplineTiming) -> tuple[Limit, ...]:
    """The limits with every bound that depends on the path parameter read at s = σ(t/T).

    The core's scaling (:func:`dynscale.scaling.solve_at`, :func:`dynscale.scale_certified`)
    reads a callable bound at s = t/T of the trajectory it is given, which for the motion
    q(t) = path(σ(t/T)) is the normalized time τ, not the path parameter. Composing each
    callable bound with σ makes it right; τ is unchanged by the uniform slowing λ those
    functions apply, so the composition holds for every λ. Constant bounds are kept.
    """
    import dataclasses

    def compose(bound):
        return lambda tau: bound(np.clip(law.normalized(tau)[0], 0.0, 1.0))

    out = []
    for lim in lims:
        changes = {
            f.name: compose(getattr(lim, f.name))
            for f in dataclasses.fields(lim)
            if callable(getattr(lim, f.name))
        }
        out.append(dataclasses.replace(lim, **changes) if changes else lim)
    return tuple(out)


def _certify(robot, path, law: SplineTiming, lims, model, times_tau: np.ndarray, rtol: float):
    """Dense check of a law; slow it uniformly if a limit is exceeded. Returns (law, check)."""
    motion = TimedPath(path, law)
    check = dense_check(robot, motion, lims, model, times_tau * law.duration)
    if check.max_ratio <= 1.0 + rtol:
        return law, check, check.max_ratio
    # The law run uniformly slower: λ ≤ 1 from the core's uniform scaling on the dense grid.
    res = solve_at(robot, motion, _on_timing(lims, law), times_tau * law.duration, model)
    lam = max((min(hi, 1.0) for lo, hi in res.feasible if lo <= 1.0), default=0.0)
    if lam <= 0:  # no uniform slowing helps (e.g. gravity): keep the law, uncertified
        return law, check, check.max_ratio
    lam *= 1.0 - 1e-12
    slow = law.with_duration(law.duration / lam)
    check2 = dense_check(robot, TimedPath(path, slow), lims, model, times_tau * slow.duration)
    return slow, check2, check.max_ratio


def _continuous(robot, path, law: SplineTiming, lims, model, rtol: float):
    """Certify the law on the whole continuous motion with the core's certified scaling.

    :func:`dynscale.scale_certified` refines its samples of the motion until Λ settles; if
    λ = 1 is not in Λ the law is slowed to the largest feasible λ below 1. Returns the law
    and whether the certificate holds. Bounds that depend on the path parameter are
    composed with σ first (:func:`_on_timing`): the core reads them at t/T.
    """
    from .certify import scale_certified

    res = scale_certified(
        robot, TimedPath(path, law), _on_timing(lims, law), model=model, rtol=rtol
    )
    if not res.certified or not res.success:
        return law, False
    lam = max((min(hi, 1.0) for lo, hi in res.feasible if lo <= 1.0), default=0.0)
    if lam <= 0:
        return law, False
    if lam >= 1.0:
        return law, True
    return law.with_duration(law.duration / (lam * (1.0 - 1e-12))), True


def _exchange_points(
    check: DenseCheck, tau_dense: np.ndarray, threshold: float, limit: int
) -> np.ndarray:
    worst = check.ratio.max(axis=1)
    hot = worst > threshold
    if not hot.any():
        return np.empty(0)
    padded = np.concatenate([[-np.inf], worst, [-np.inf]])
    peak = hot & (worst >= padded[:-2]) & (worst >= padded[2:])
    idx = np.flatnonzero(peak)
    idx = idx[np.argsort(-worst[idx])][:limit]
    # The peak and its dense-grid neighbours pin the bulge down in fewer rounds.
    idx = np.clip(np.concatenate([idx - 1, idx, idx + 1]), 0, tau_dense.size - 1)
    return tau_dense[idx]


def _append_points(tau: np.ndarray, new: np.ndarray) -> np.ndarray:
    """The points of ``tau`` in their order, then those of ``new`` not already there."""
    tau = np.asarray(tau, dtype=float)
    new = np.unique(np.asarray(new, dtype=float))
    if new.size == 0:
        return tau
    ref = np.sort(tau)
    pos = np.clip(np.searchsorted(ref, new), 1, max(ref.size - 1, 1))
    near = np.minimum(np.abs(new - ref[pos - 1]), np.abs(new - ref[np.minimum(pos, ref.size - 1)]))
    return np.concatenate([tau, new[near > 1e-14]])


def _rest_reason(table: _Table, lims_desc: str = "") -> str | None:
    """At the ends of a rest-to-rest motion u equals its constant term: check it."""
    for end, k in (("start (s = 0)", 0), ("end (s = 1)", -1)):
        c0 = table.coeffs[k, :, 0]
        bad = (c0 > table.upper[k] + 1e-12) | (c0 < table.lower[k] - 1e-12)
        if bad.any():
            r = int(np.argmax(bad))
            sc = table.scale[r]
            return (
                f"no feasible timing: at rest at the {end} the {table.kinds[r]} of joint "
                f"{table.joints[r] + 1} is {c0[r] * sc:.6g} whatever the timing (gravity "
                f"alone), outside its bounds [{table.lower[k, r] * sc:.6g}, "
                f"{table.upper[k, r] * sc:.6g}]"
            )
    return None


def _uniform(robot, path, lims, model) -> float:
    from .certify import scale_certified

    res = scale_certified(robot, path, lims, model=model)
    if not res.success or res.lambda_max <= 0:
        return float("inf")
    return float(path.duration / res.lambda_max)


IPOPT_OPTIONS: dict = {
    "ipopt.print_level": 0,
    "print_time": False,
    "ipopt.sb": "yes",
    "ipopt.tol": 1e-9,
    "ipopt.acceptable_tol": 1e-7,
    "ipopt.mu_strategy": "adaptive",
}
#: Added for the re-solves of an exchange round: start at the last primal-dual point.
IPOPT_WARM_OPTIONS: dict = {
    "ipopt.warm_start_init_point": "yes",
    "ipopt.warm_start_bound_push": 1e-9,
    "ipopt.warm_start_bound_frac": 1e-9,
    "ipopt.warm_start_slack_bound_push": 1e-9,
    "ipopt.warm_start_slack_bound_frac": 1e-9,
    "ipopt.warm_start_mult_bound_push": 1e-9,
    "ipopt.mu_init": 1e-7,
}
_ACCEPTED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


class _Slots:
    """Constraint points of a level by knot interval, with spare (disabled) slots.

    The NLP has ``caps[i]`` slots in interval i; an interval that runs out of spares grows
    (the NLP is then rebuilt, its multipliers carried over slot by slot).
    """

    def __init__(self, intervals: int, spare: int) -> None:
        self.intervals, self.spare = intervals, spare
        self.tau: list[list[float]] = [[] for _ in range(intervals)]
        self.caps = [spare] * intervals

    def points(self) -> np.ndarray:
        return np.sort(np.concatenate([np.asarray(t, dtype=float) for t in self.tau]))

    def add(self, tau: np.ndarray) -> bool:
        """Enable slots at the new points; True when a capacity had to grow."""
        grown = False
        for t in np.unique(np.asarray(tau, dtype=float)):
            i = min(int(t * self.intervals), self.intervals - 1)
            row = self.tau[i]
            if row and np.min(np.abs(np.asarray(row) - t)) <= 1e-13:
                continue
            row.append(float(t))
            if len(row) > self.caps[i]:
                self.caps[i] = len(row) + self.spare
                grown = True
        return grown

    def layout(self) -> tuple[np.ndarray, np.ndarray]:
        """τ of every slot (a disabled slot sits at its interval's start) and enabled flags."""
        tau, on = [], []
        for i, (row, cap) in enumerate(zip(self.tau, self.caps, strict=True)):
            tau += row + [i / self.intervals] * (cap - len(row))
            on += [True] * len(row) + [False] * (cap - len(row))
        return np.array(tau), np.array(on, dtype=bool)

    def remap(self, old_caps: list[int], lam_g: np.ndarray, head: int, rows: int) -> np.ndarray:
        """Multipliers of an NLP with ``old_caps`` slots moved to the slots of this one."""
        old = np.cumsum([0, *old_caps])
        new = np.cumsum([0, *self.caps])
        out = np.zeros(head + new[-1] * rows)
        out[:head] = lam_g[:head]
        for i, cap in enumerate(old_caps):
            a, b = head + old[i] * rows, head + new[i] * rows
            out[b : b + cap * rows] = lam_g[a : a + cap * rows]
        return out


@dataclass(frozen=True, eq=False)
class _Problem:
    """What every level of one optimization shares."""

    robot: ElasticRobot
    path: Trajectory
    lims: tuple[Limit, ...]
    model: str
    table: _Table
    interp: object  # CasADi interpolant of the table's rows
    fixed: tuple[int, int]
    opts: TimingOptions
    say: Callable[[str], None]


def _solve_level(
    prob: _Problem, law: SplineTiming, intervals: int, extra: np.ndarray, inherited=None
):
    """Exchange rounds of one level from ``law`` (in this level's spline space).

    ``inherited`` = (τ, multipliers (points, rows)) of the last level: the constraint points
    of a coarser level are points of this one, so its multipliers warm-start the first solve.
    Returns (law, status, ok, iterations, solves, points, found, multipliers): the last law
    of the NLP, IPOPT's status, whether it succeeded, the iterations and solves, the
    constraint points, the exchange points found and the points' multipliers.
    """
    opts, fixed, degree = prob.opts, prob.fixed, law.degree
    m = opts.points_per_interval
    slots = _Slots(intervals, m + 2)
    slots.add(np.linspace(0.0, 1.0, intervals * m + 1))
    slots.add(extra)
    rows = prob.table.coeffs.shape[1]
    cold = {**IPOPT_OPTIONS, "ipopt.max_iter": opts.max_iter}
    options = {"cold": cold, "warm": {**cold, **IPOPT_WARM_OPTIONS}}
    solvers: dict[str, _SlotNlp] = {}

    def solver(kind: str) -> _SlotNlp:
        if kind not in solvers or solvers[kind].caps != slots.caps:
            solvers[kind] = _SlotNlp(
                prob.interp, intervals, degree, fixed, rows, slots.caps, options[kind]
            )
        return solvers[kind]

    free, lam = _free(law.coefficients, fixed), 1.0 / law.duration
    scan = np.linspace(0.0, 1.0, opts.scan_density * intervals * m + 1)
    found_all: list[np.ndarray] = []
    duals, caps = None, list(slots.caps)
    if inherited is not None and opts.warm_start:
        duals = _inherit(slots, inherited, free.size, rows)
    iters, solves, status, ok = 0, 0, "", False
    while True:
        use_warm = duals is not None and opts.warm_start
        if use_warm and caps != slots.caps:  # the NLP grew: carry the multipliers over
            duals = (slots.remap(caps, duals[0], free.size - 1, rows), duals[1])
        caps = list(slots.caps)
        nlp = solver("warm" if use_warm else "cold")
        tau, on = slots.layout()
        x, lam_new, status, ok, it, mult = nlp.solve(
            free, lam, nlp.params(law.knots, degree, tau), on, duals if use_warm else None
        )
        iters, solves = iters + it, solves + 1
        if not ok and status not in _ACCEPTED:
            break
        duals = mult
        free = np.maximum.accumulate(np.clip(x, 0.0, 1.0))
        lam = lam_new
        law = _law(law.knots, free, degree, 1.0 / lam, fixed)
        motion = TimedPath(prob.path, law)
        check = dense_check(prob.robot, motion, prob.lims, prob.model, scan * law.duration)
        excess = check.max_ratio - 1.0
        prob.say(
            f"    solve {solves}: {status} ({it} it), T = {1 / lam:.8g} s, "
            f"{int(on.sum())} points, scan excess {excess:.3e}"
        )
        if excess <= opts.exchange_tol or solves > opts.max_exchanges:
            break
        found = _exchange_points(check, scan, 1.0 + 0.5 * opts.exchange_tol, 4 * intervals)
        found_all.append(found)
        slots.add(found)
        # Restart inside the new constraints (slower by the excess): an interior point.
        lam = lam / (1.0 + excess)
    found = np.concatenate(found_all) if found_all else np.empty(0)
    tau, on = slots.layout()
    per_point = np.zeros((0, rows)) if duals is None else duals[0][free.size - 1 :]
    per_point = per_point.reshape(-1, rows)[on] if duals is not None else per_point
    return law, status, ok, iters, solves, slots.points(), found, (tau[on], per_point)


def _inherit(slots: _Slots, inherited, nfree: int, rows: int):
    """Multipliers (lam_g, lam_x) for this level's NLP from the last level's points."""
    tau, on = slots.layout()
    old_tau, old_mult = inherited
    lam_g = np.zeros((tau.size, rows))
    if old_tau.size:
        order = np.argsort(old_tau)
        pos = np.clip(np.searchsorted(old_tau[order], tau), 0, old_tau.size - 1)
        match = on & (np.abs(old_tau[order][pos] - tau) <= 1e-13)
        lam_g[match] = old_mult[order][pos[match]]
    return np.r_[np.zeros(nfree - 1), lam_g.ravel()], np.zeros(nfree + 1)


def optimize_timing(
    robot: ElasticRobot,
    path: Trajectory,
    limits: object,
    options: TimingOptions | None = None,
    *,
    model: str = "elastic",
    progress: bool | Callable[[str], None] = False,
    **overrides: object,
) -> TimingResult:
    """A rest-to-rest timing of least total time along a path, within every limit.

    Parameters
    ----------
    robot : ElasticRobot
    path : Trajectory
        Read as the path q(s) = q(s T0), s ∈ [0, 1] (its own timing is discarded).
    limits : Limit, sequence of Limit, or array_like (n,)
        As for :func:`dynscale.scale` (an array is |u| ≤ U, N·m).
    options : TimingOptions, optional
        Discretization, tolerances and stopping rules (defaults: ``TimingOptions()``).
    model : {"elastic", "rigid"}
    progress : bool or callable
        True prints one line per level on stderr; a callable receives each line.
    **overrides
        Fields of :class:`TimingOptions` replacing those of ``options`` (``levels=1``).

    Returns
    -------
    TimingResult
        ``success`` False, with the reason in ``message``, when no feasible timing was found.

    Notes
    -----
    ``rest``: "timing" fixes σ⁽¹⁾…σ⁽⁴⁾ = 0 at both ends (the first and last five control
    points). "auto" does the same except at an end where the path itself is at rest
    (q', …, q'''' = 0 there, as for a trajectory read as a path): the motion is at rest there
    whatever σ' is, so only σ = 0 (or 1) is fixed and the law may leave the end at speed.
    """
    import casadi  # noqa: F401  (fail early and clearly when the extra is missing)

    t_start = time.perf_counter()
    model, lims = check_problem(robot, path, limits, model)
    opts = options if options is not None else TimingOptions()
    if not isinstance(opts, TimingOptions):
        raise InputTypeError(f"options: expected a TimingOptions, got {type(opts).__name__}")
    if overrides:
        try:
            opts = dataclasses.replace(opts, **overrides)
        except TypeError as e:
            raise InputTypeError(f"optimize_timing: {e}") from e
    say = reporter(progress)
    rests = _path_rests(path) if opts.rest == "auto" else (False, False)
    fixed = (1 if rests[0] else _FIXED, 1 if rests[1] else _FIXED)
    uniform_T = _uniform(robot, path, lims, model)
    table = _table(robot, path, lims, model, opts.table_samples, 0.5 * opts.rtol)
    common = dict(model=model, uniform_T=uniform_T, robot=robot, limits=lims, tolerance=opts.rtol)
    reason = _rest_reason(table)
    if reason is not None:
        return _failure(reason, "", (), t_start, 0, **common)
    prob = _Problem(robot, path, lims, model, table, _interpolant(table), fixed, opts, say)
    say(f"optimize ({model}): uniform optimum T = {uniform_T:.6g} s")

    degree, m, rtol = opts.degree, opts.points_per_interval, opts.rtol
    intervals = opts.initial_intervals
    knots = _knots(intervals, degree)
    free = _free(_greville(knots, degree), fixed)
    start_T = uniform_T if np.isfinite(uniform_T) else path.duration
    # Start from the uniform timing in the spline space, slowed to be feasible.
    start = _law(knots, free, degree, start_T, fixed)
    dense_tau = np.linspace(0.0, 1.0, opts.density * m * intervals + 1)
    law0, check0, _ = _certify(robot, path, start, lims, model, dense_tau, rtol)
    # The start is a candidate too: the result is never worse than the uniform timing.
    best = (check0.max_ratio > 1.0 + rtol, law0.duration, law0, check0)
    failure, status, total_iter = "", "", 0
    stats: list[LevelStats] = []
    extra = np.empty(0)
    inherited = None
    for level in range(opts.levels):
        t_level = time.perf_counter()
        law = best[2]
        if level > 0:  # the best law so far, exactly, in the finer space: never worse
            intervals *= 2
            full = _refine(law.knots, law.coefficients, degree, intervals, fixed)
            law = SplineTiming(_knots(intervals, degree), full, degree, law.duration)
        law, status, ok, iters, solves, points, found, inherited = _solve_level(
            prob, law, intervals, extra, inherited
        )
        extra = np.concatenate([extra, found])
        total_iter += iters
        if not ok and status not in _ACCEPTED:
            inf = float("inf")  # no solution at this level: no finite time or ratio
            elapsed = time.perf_counter() - t_level
            stats.append(
                LevelStats(intervals, points.size, solves, inf, inf, inf, status, iters, elapsed)
            )
            say(f"level {level + 1}: {intervals} intervals: IPOPT {status}")
            failure = f"level {level + 1} ({intervals} intervals): IPOPT returned {status}"
            break
        dense_tau = np.linspace(0.0, 1.0, opts.density * points.size + 1)
        cert_law, check, raw_ratio = _certify(robot, path, law, lims, model, dense_tau, rtol)
        previous = best[1]
        candidate = (check.max_ratio > 1.0 + rtol, cert_law.duration, cert_law, check)
        best = min(best, candidate, key=lambda c: (c[0], c[1]))
        elapsed = time.perf_counter() - t_level
        stats.append(
            LevelStats(
                intervals,
                points.size,
                solves,
                law.duration,
                best[1],
                raw_ratio,
                status,
                iters,
                elapsed,
            )
        )
        say(
            f"level {level + 1}: {intervals} intervals, {points.size} points, {solves} solves, "
            f"T = {best[1]:.6g} s (NLP {law.duration:.6g} s, level's own {cert_law.duration:.6g}"
            f" s, dense ratio {raw_ratio:.9g}), {iters} it, {elapsed:.2f} s"
        )
        if opts.target is not None and not best[0] and best[1] <= opts.target:
            say(f"target T <= {opts.target:g} s reached at level {level + 1}")
            break
        gain = (previous - best[1]) / previous
        if level > 0 and gain < opts.level_rtol:
            say(f"level {level + 1} shortened T by {gain:.2e} < level_rtol: converged")
            break
        # A level costs about 2-3 times the last one: do not start one that would overrun.
        if (
            opts.time_limit is not None
            and level + 1 < opts.levels
            and (time.perf_counter() - t_start + 2.5 * elapsed > opts.time_limit)
        ):
            say(f"time limit {opts.time_limit:g} s: stopping after level {level + 1}")
            break
    return _finish(prob, best, failure, status, stats, t_start, total_iter, common)


def _finish(prob, best, failure, status, stats, t_start, total_iter, common) -> TimingResult:
    """The continuous certificate, the forward simulation and the message of the best law."""
    robot, path, lims, model, rtol = prob.robot, prob.path, prob.lims, prob.model, prob.opts.rtol
    uniform_T = common["uniform_T"]
    _, T, law, check = best
    law, continuous = _continuous(robot, path, law, lims, model, rtol)
    T = law.duration
    check = dense_check(robot, TimedPath(path, law), lims, model, check.times / check.times[-1] * T)
    motion = TimedPath(path, law)
    certified = check.max_ratio <= 1.0 + rtol
    sim, track, final_v = None, float("inf"), float("inf")
    if prob.opts.simulate:
        sim, track, final_v = _simulate(robot, motion, model)
    message = f"optimized timing T = {T:.6g} s" + (
        f", {100 * (1 - T / uniform_T):.1f} % shorter than the uniform optimum {uniform_T:.6g} s"
        if np.isfinite(uniform_T)
        else " (no uniform scaling is feasible)"
    )
    if not certified:
        message += f"; NOT certified: dense max ratio {check.max_ratio:.9g}"
    elif not continuous:
        message += "; the continuous certificate of scale_certified did not settle"
    if failure:
        message += f"; refinement stopped: {failure}"
    return TimingResult(
        success=certified,
        message=message,
        status=status,
        T=T,
        timing=law,
        motion=motion,
        levels=tuple(stats),
        max_ratio=check.max_ratio,
        check_samples=check.times.size,
        certified=certified,
        tracking_error=track,
        final_velocity=final_v,
        simulation=sim,
        check=check,
        solve_time=time.perf_counter() - t_start,
        iterations=total_iter,
        continuous=continuous,
        **common,
    )


def _failure(message, status, stats, t_start, iters, **common) -> TimingResult:
    return TimingResult(
        success=False,
        message=message,
        status=status,
        T=float("inf"),
        timing=None,
        motion=None,
        levels=stats,
        max_ratio=float("inf"),
        check_samples=0,
        certified=False,
        tracking_error=float("inf"),
        final_velocity=float("inf"),
        simulation=None,
        check=None,
        solve_time=time.perf_counter() - t_start,
        iterations=iters,
        **common,
    )


def _simulate(robot, motion: TimedPath, model: str):
    from .simulate import simulate

    sim = simulate(robot, motion, 1.0, model=model, samples=100001)
    if not sim.success:  # it stopped early: no final state to speak of
        return sim, sim.tracking_error, float("inf")
    final = max(float(np.max(np.abs(sim.dq[-1]))), float(np.max(np.abs(sim.dtheta[-1]))))
    return sim, sim.tracking_error, final


# --- what the figures draw ------------------------------------------------------------------


def uniform_law(duration: float) -> SplineTiming:
    """The uniform timing s = t / T as a :class:`SplineTiming` (degree 1)."""
    return SplineTiming([0.0, 0.0, 1.0, 1.0], [0.0, 1.0], 1, duration)


def _torque_rows(robot, lims, model: str, derivs: np.ndarray, s: np.ndarray, values=None):
    """Motor torque normalized to its bounds, (2u − (hi + lo)) / (hi − lo), shape (S, n)."""
    if values is None:
        values = direct_quantities(robot, derivs, model)
    coeffs, lower, upper, kinds, _ = _rows_of(lims, _value_poly(values), s)
    torque = np.array([k == "torque" for k in kinds])
    if not torque.any():
        return None
    u, lo, hi = coeffs[:, torque, 0], lower[:, torque], upper[:, torque]
    return (2.0 * u - (hi + lo)) / (hi - lo)


def torque_ratios(
    result: TimingResult, samples: int = 4001
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Motor torque normalized to its bounds along the optimized and the uniform timing.

    Returns ``{"optimized": (t, u), "uniform": (t, u)}``, u (samples, n) equal to
    (2u − (hi + lo)) / (hi − lo), ±1 at the limits; "uniform" only where the uniform
    optimum is finite; empty without a timing or a torque limit.
    """
    if result.motion is None:
        return {}
    model = result.model
    t = np.linspace(0.0, result.T, samples)
    s = np.clip(result.timing.derivatives(t)[0], 0.0, 1.0)
    u = _torque_rows(result.robot, result.limits, model, result.motion.derivatives(t), s)
    if u is None:
        return {}
    out = {"optimized": (t, u)}
    if np.isfinite(result.uniform_T):
        tu = np.linspace(0.0, result.uniform_T, samples)
        motion = TimedPath(result.motion.path, uniform_law(result.uniform_T))
        out["uniform"] = (
            tu,
            _torque_rows(
                result.robot, result.limits, model, motion.derivatives(tu), tu / result.uniform_T
            ),
        )
    return out
