"""TOPP-RA's rigid time-optimal timing of a path, set against :mod:`dynscale.timing`.

:func:`toppra_timing` solves the rigid problem with TOPP-RA (``pip install toppra``) and
evaluates what its timing asks of the elastic robot; :func:`elastic_ratio` is the largest
elastic limit ratio of any timed motion (a rigid or a TOPP-RA timing). The text summary is
:func:`dynscale.report.toppra_text`.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping
from dataclasses import dataclass, field, fields

import numpy as np
from scipy.interpolate import make_lsq_spline

from .._problem import check_problem
from ..coulomb import has_coulomb
from ..jets import dynamics_jets
from ..limits import limit_ratio
from ..model import ElasticRobot
from ..quantities import NAMES
from ..trajectory import Trajectory
from .coulomb import coulomb_ratio, kinetic_torque
from .polynomials import (
    MONOMIALS,
    direct_quantities,
    monomial_values,
    path_derivatives,
    timing_polynomials,
)
from .result import TimingResult
from .rows import DenseCheck, dense_check, rows_of, table_rows, torque_rows, value_poly
from .spline import SplineTiming, TimedPath, monotone_points, uniform_knots

__all__ = [
    "ToppraResult",
    "elastic_ratio",
    "toppra_json",
    "toppra_rigid",
    "toppra_timing",
    "toppra_torque_ratios",
]


@dataclass(frozen=True, eq=False)
class ToppraResult(Mapping):
    """TOPP-RA's rigid time-optimal timing of a path, and what it asks of the elastic robot.

    Fields that were not computed (TOPP-RA failed, or found no row it can take) are None.
    The result also reads as a read-only mapping of its computed fields (``topp["T"]``), as
    the dictionary it replaces did.

    Attributes
    ----------
    success : bool
        TOPP-RA found a parameterization.
    message : str
    ignored : tuple of str
        Kinds of the limit rows TOPP-RA cannot take.
    available : bool
        Always True (``toppra_timing`` returns None when toppra is not installed).
    solve_time : float or None
        Seconds of TOPP-RA's solve and the checks.
    T : float or None
        Total time of TOPP-RA's timing, s.
    t, s, sdot, sddot : ndarray or None
        Its samples: times (G,), path grid (G,), ṡ (G,), piecewise-constant s̈ (G − 1,).
    rigid_ratio : float or None
        Largest rigid limit ratio on the grid and its midpoints (exact s̈ profile).
    elastic_ratio, elastic_torque_ratio : float or None
        Largest elastic limit ratio (all rows, torque rows) on the finest spline fit.
    fit_error : float or None
        max |s_fit − s| of the finest fit.
    elastic_by_fit : tuple of (int, float, float, float) or None
        (intervals, fit error, elastic ratio, elastic torque ratio) of a coarser and the
        finest fit: the ratio grows as the fit converges (TOPP-RA's s̈ jumps).
    speed_cap, capped_span : float or None
        The ṡ cap where the path is at rest, and the length of path where it binds.
    timing : SplineTiming or None
        The finest fit; ``check`` its elastic :class:`DenseCheck`.
    """

    success: bool
    message: str
    ignored: tuple[str, ...] = ()
    available: bool = True
    solve_time: float | None = None
    T: float | None = None
    t: np.ndarray | None = field(default=None, repr=False)
    s: np.ndarray | None = field(default=None, repr=False)
    sdot: np.ndarray | None = field(default=None, repr=False)
    sddot: np.ndarray | None = field(default=None, repr=False)
    rigid_ratio: float | None = None
    elastic_ratio: float | None = None
    elastic_torque_ratio: float | None = None
    fit_error: float | None = None
    elastic_by_fit: tuple[tuple[int, float, float, float], ...] | None = None
    speed_cap: float | None = None
    capped_span: float | None = None
    timing: SplineTiming | None = field(default=None, repr=False)
    check: DenseCheck | None = field(default=None, repr=False)

    def _keys(self) -> list[str]:
        return [f.name for f in fields(self) if getattr(self, f.name) is not None]

    def __getitem__(self, key: str):
        if key not in self._keys():
            raise KeyError(key)
        return getattr(self, key)

    def __iter__(self):
        return iter(self._keys())

    def __len__(self) -> int:
        return len(self._keys())

    def to_dict(self) -> dict:
        """JSON-ready summary (no arrays)."""
        out: dict = {}
        for key in _JSON_KEYS:
            value = getattr(self, key)
            if value is None:
                continue
            if key == "elastic_by_fit":
                value = [list(row) for row in value]
            elif key == "ignored":
                value = list(value)
            out[key] = value
        return out


_JSON_KEYS = (
    "available",
    "success",
    "message",
    "T",
    "rigid_ratio",
    "elastic_ratio",
    "elastic_torque_ratio",
    "fit_error",
    "elastic_by_fit",
    "speed_cap",
    "capped_span",
    "solve_time",
    "ignored",
)


def toppra_json(topp: ToppraResult | None) -> dict:
    """The JSON summary of :func:`toppra_timing`'s result (``{"available": False}`` for None)."""
    return {"available": False} if topp is None else topp.to_dict()


def elastic_ratio(
    robot: ElasticRobot, motion: Trajectory, limits: object, samples: int = 20001
) -> float:
    """Largest limit ratio of a motion under the elastic model on an even grid.

    What a timing computed for another model (rigid, TOPP-RA) would need of the elastic
    robot: above 1, the elastic robot cannot follow it within its limits.
    """

    _, lims = check_problem(robot, motion, limits, "elastic")
    t = np.linspace(0.0, motion.duration, samples)
    derivs = motion.derivatives(t)
    s = t / motion.duration
    if isinstance(motion, TimedPath):
        s = np.clip(motion.timing.derivatives(t)[0], 0.0, 1.0)
    if has_coulomb(robot):  # the friction's sign is the motion's
        return float(
            coulomb_ratio(robot, derivs, dynamics_jets(robot, derivs), lims, "elastic", s).max()
        )
    values = direct_quantities(robot, derivs, "elastic")
    coeffs, lower, upper, _, _ = rows_of(lims, value_poly(values), s, 1)
    return float(limit_ratio(coeffs[..., 0], lower, upper).max())


def _toppra_rows(robot: ElasticRobot, path: Trajectory, lims, s: np.ndarray):
    """The rigid limit rows at the path points, split as TOPP-RA can take them.

    Returns (a, b, c, lower, upper) of the second-order rows lower ≤ a s̈ + b ṡ² + c ≤ upper,
    each (S, R2); the squared-speed bound x_max (S,) of the rows c₁ ṡ within bounds (link or
    motor speed); and the kinds of the rows TOPP-RA cannot take (terms in ṡ alone next to
    others, such as viscous friction, or of weighted degree 3, such as jerk).
    """
    poly = timing_polynomials(robot, path_derivatives(path, s), "rigid", s=s)
    coeffs, lower, upper, kinds, _ = table_rows(robot, lims, poly)  # with Coulomb friction
    size = np.abs(coeffs).max(axis=(0, 2))
    used = np.abs(coeffs).max(axis=0) > 1e-12 * np.where(size > 0, size, 1.0)[:, None]
    second = np.zeros(len(MONOMIALS), bool)
    second[[0, 2, 3]] = True
    speed = np.zeros(len(MONOMIALS), bool)
    speed[1] = True
    rows2, rows1, ignored = [], [], set()
    for r in range(coeffs.shape[1]):
        if not used[r].any():
            continue
        if not (used[r] & ~second).any():
            rows2.append(r)
        elif not (used[r] & ~speed).any() and np.all(lower[:, r] <= 0) and np.all(upper[:, r] >= 0):
            rows1.append(r)
        else:
            ignored.add(kinds[r])
    x_max = np.full(s.size, np.inf)
    for r in rows1:
        c1 = coeffs[:, r, 1]
        with np.errstate(divide="ignore"):
            bound = np.where(c1 > 0, upper[:, r] / c1, np.where(c1 < 0, lower[:, r] / c1, np.inf))
        x_max = np.minimum(x_max, bound**2)
    idx = np.array(rows2, dtype=int)
    return (
        coeffs[:, idx, 3],
        coeffs[:, idx, 2],
        coeffs[:, idx, 0],
        lower[:, idx],
        upper[:, idx],
        x_max,
        sorted(ignored),
    )


def _fit_timing(t: np.ndarray, s: np.ndarray, intervals: int, degree: int = 7) -> SplineTiming:
    """A smooth, monotone SplineTiming through samples (t, s) of a timing law (least squares)."""
    T = float(t[-1])
    knots = uniform_knots(intervals, degree)
    fit = make_lsq_spline(t / T, s, knots, degree)
    coef = monotone_points(fit.c)
    coef[0], coef[-1] = 0.0, 1.0
    return SplineTiming(knots, coef, degree, T)


def toppra_rigid(
    robot: ElasticRobot, path: Trajectory, limits: object, gridpoints: int = 2001
) -> ToppraResult | None:
    """TOPP-RA's rigid time-optimal timing of the path alone, without the elastic evaluation.

    The fields of :func:`toppra_timing` up to ``rigid_ratio`` (and ``speed_cap``,
    ``capped_span``); the elastic ones are None. :func:`~dynscale.timing.optimize_timing`
    starts from it: it costs TOPP-RA's solve and one rigid check (measured on the Panda
    job: 0.45 s of the 1.0 s of :func:`toppra_timing`). The arguments are those of
    :func:`toppra_timing`; None when ``toppra`` is not installed.
    """
    try:
        import toppra as ta
        import toppra.algorithm as algo
        import toppra.constraint as constraint
    except ImportError:
        return None

    start = time.perf_counter()
    _, lims = check_problem(robot, path, limits, "rigid")
    grid = np.linspace(0.0, 1.0, int(gridpoints))
    a, b, c, lower, upper, x_max, ignored = _toppra_rows(robot, path, lims, grid)
    m = a.shape[1]
    # Where the path is at rest (its ends) a = b = 0 leaves ṡ unbounded, which TOPP-RA's
    # LPs cannot take (they fail for caps of 10⁶ and more): cap ṡ² at 10³ times the median
    # over the path of the largest ṡ² at s̈ = 0 (speed rows included); where the cap binds
    # is reported.
    with np.errstate(divide="ignore", invalid="ignore"):
        x0 = np.where(b > 0, (upper - c) / b, np.where(b < 0, (lower - c) / b, np.inf))
    x0 = np.minimum(np.min(x0, axis=1) if m else np.inf, x_max)
    x0 = x0[np.isfinite(x0) & (x0 > 0)]
    x_cap = 1e3 * float(np.median(x0)) if x0.size else (1e2 / float(path.duration)) ** 2

    class _Rows(constraint.LinearConstraint):
        def __init__(self) -> None:
            super().__init__()
            self.set_discretization_type(constraint.DiscretizationType.Interpolation)

        def compute_constraint_params(self, _path, gridpoints, *args, **kwargs):
            F = np.broadcast_to(np.vstack([np.eye(m), -np.eye(m)]), (grid.size, 2 * m, m))
            g = np.concatenate([upper, -lower], axis=1)
            xb = np.c_[np.zeros(grid.size), np.minimum(x_max, self.cap)]
            params = constraint.linear_constraint.canlinear_colloc_to_interpolate(
                a, b, c, np.array(F), g, None, None, grid
            )
            return (*params[:5], None, xb)

    class _Geo(ta.interpolator.AbstractGeometricPath):
        def __call__(self, s, order=0):
            p = path_derivatives(path, np.atleast_1d(s))[order]
            return p[0] if np.ndim(s) == 0 else p

        @property
        def dof(self):
            return robot.dof

        @property
        def path_interval(self):
            return np.array([0.0, 1.0])

    if m == 0:
        return ToppraResult(False, "no limit row TOPP-RA can take", tuple(ignored))
    for _ in range(4):  # a cap too high for TOPP-RA's LPs: lower it
        rows = _Rows()
        rows.cap = x_cap
        inst = algo.TOPPRA([rows], _Geo(), gridpoints=grid, parametrizer="ParametrizeConstAccel")
        sdd, sd, _ = inst.compute_parameterization(0.0, 0.0)
        if sd is not None and np.all(np.isfinite(sd)):
            break
        x_cap *= 0.1
    solve_time = time.perf_counter() - start
    if sd is None or not np.all(np.isfinite(sd)):
        message = f"TOPP-RA found no parameterization ({inst.problem_data.return_code})"
        return ToppraResult(False, message, tuple(ignored), solve_time=solve_time)
    sd = np.maximum(np.asarray(sd, float), 0.0)
    capped = (sd**2 >= (1.0 - 1e-6) * x_cap) & (x_max > x_cap)
    sdd = np.asarray(sdd, float)
    dt = 2.0 * np.diff(grid) / np.maximum(sd[:-1] + sd[1:], 1e-300)
    t = np.r_[0.0, np.cumsum(dt)]
    T = float(t[-1])
    # Rigid check of TOPP-RA's own timing: gridpoints and segment midpoints, exact profile.
    mid = 0.5 * (grid[:-1] + grid[1:])
    s_chk = np.r_[grid, mid]
    x_chk = np.r_[sd**2, sd[:-1] ** 2 + sdd * np.diff(grid)]
    u_chk = np.r_[np.r_[sdd, sdd[-1]], sdd]
    timing = np.zeros((4, s_chk.size))
    timing[0], timing[1] = np.sqrt(np.maximum(x_chk, 0.0)), u_chk
    poly = timing_polynomials(robot, path_derivatives(path, s_chk), "rigid", s=s_chk)
    coeffs, lo, hi, _, _ = table_rows(robot, lims, poly)
    values = np.einsum("srm,sm->sr", coeffs, monomial_values(timing))
    rigid_ratio = float(limit_ratio(values, lo, hi).max())
    return ToppraResult(
        success=True,
        ignored=tuple(ignored),
        solve_time=solve_time,
        message=f"TOPP-RA rigid optimum T = {T:.6g} s",
        T=T,
        t=t,
        s=grid,
        sdot=sd,
        sddot=sdd,
        rigid_ratio=rigid_ratio,
        speed_cap=float(np.sqrt(x_cap)),
        capped_span=float(np.sum(np.diff(grid)[capped[:-1] & capped[1:]])),
    )


def toppra_timing(
    robot: ElasticRobot,
    path: Trajectory,
    limits: object,
    gridpoints: int = 2001,
    fit_intervals: int = 256,
) -> ToppraResult | None:
    """TOPP-RA's rigid time-optimal timing of the path, and what it asks of the elastic robot.

    TOPP-RA (``pip install toppra``) solves the rigid problem exactly on a grid of the path:
    every rigid limit row of the form a(s) s̈ + b(s) ṡ² + c(s) (motor torque without
    viscous friction, link acceleration) and every speed row (link or motor velocity) is
    passed on; rows it cannot take are listed under "ignored". Its timing has piecewise-
    constant s̈, so q⁽³⁾ and q⁽⁴⁾, which the elastic motor torque contains, are not defined;
    the elastic demand is evaluated on a C⁶ spline fit of its s(t) (``fit_intervals`` knot
    intervals of degree 7, the fit error reported), with the core's dynamics.

    Parameters
    ----------
    robot : ElasticRobot
    path : Trajectory
        Read as a path, as in :func:`optimize_timing`.
    limits : Limit, sequence of Limit, or array_like (n,)
    gridpoints : int
        Points of TOPP-RA's path grid (interpolation discretization).
    fit_intervals : int
        Knot intervals of the spline fit used for the elastic evaluation.

    Returns
    -------
    ToppraResult or None
        None when ``toppra`` is not installed (the only case without a result).
    """
    rigid = toppra_rigid(robot, path, limits, gridpoints)
    if rigid is None or not rigid.success:
        return rigid
    t, grid = np.asarray(rigid.t), np.asarray(rigid.s)
    T = float(t[-1])
    _, lims_e = check_problem(robot, path, limits, "elastic")
    by_fit = []
    for n in (max(8, fit_intervals // 4), fit_intervals):
        law = _fit_timing(t, grid, n)
        fit_error = float(np.max(np.abs(law.derivatives(t)[0] - grid)))
        check = dense_check(
            robot, TimedPath(path, law), lims_e, "elastic", np.linspace(0.0, T, 20001)
        )
        torque = np.array([k == "torque" for k in check.kinds])
        u_ratio = float(check.ratio[:, torque].max()) if torque.any() else float("nan")
        by_fit.append((n, fit_error, check.max_ratio, u_ratio))
    return dataclasses.replace(
        rigid,
        elastic_ratio=check.max_ratio,
        elastic_torque_ratio=u_ratio,
        fit_error=fit_error,
        timing=law,
        check=check,
        elastic_by_fit=tuple(by_fit),
    )


def toppra_torque_ratios(
    result: TimingResult, topp: Mapping
) -> tuple[np.ndarray, np.ndarray] | None:
    """Rigid motor torque normalized to its bounds along TOPP-RA's timing of a result's path.

    ``topp`` is a successful output of :func:`toppra_timing`; its exact piecewise-constant
    s̈ is used at its path grid. Returns (t, u), u (S, n) with ±1 at the limits, or None
    without a torque limit (see :func:`dynscale.timing.torque_ratios`).
    """
    if result.motion is None:
        return None
    grid = np.asarray(topp["s"])
    timing = np.zeros((4, grid.size))
    timing[0] = topp["sdot"]
    timing[1] = np.r_[topp["sddot"], topp["sddot"][-1]]
    poly = timing_polynomials(
        result.robot, path_derivatives(result.motion.path, grid), "rigid", s=grid
    )
    values = {name: poly.evaluate(name, timing) for name in NAMES}
    values["torque"] = kinetic_torque(value_poly(values), result.robot, link=True)  # rigid: θ̇ = q̇
    ut = torque_rows(result.robot, result.limits, "rigid", None, grid, values)
    return None if ut is None else (topp["t"], ut)
