"""Limit rows of a path in the timing monomials, and the dense check of a motion.

What the NLP, the driver, the result and the TOPP-RA comparison share: the rows of every limit
tabulated on an s-grid (:func:`row_table`), the rows of already evaluated quantities
(:func:`value_poly`, :func:`rows_of`) and the check of a timed motion by the core's dynamics
(:func:`dense_check`), independent of the NLP.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property
from typing import Any

import numpy as np

from ..coulomb import check_reversals, has_coulomb
from ..errors import InputError
from ..jets import DynamicsJets, dynamics_jets
from ..limits import Limit, limit_ratio
from ..model import ElasticRobot
from ..polynomials import LambdaPolynomials
from ..trajectory import Trajectory
from ..uncertainty import Vertex
from .coulomb import coulomb_ratio, coulomb_variants, kinetic_torque
from .polynomials import (
    MONOMIALS,
    Exponents,
    TimingPolynomials,
    direct_quantities,
    monomial_values,
    path_derivatives,
    timing_polynomials,
)
from .spline import TimedPath

__all__ = [
    "DenseCheck",
    "RowSpline",
    "RowTable",
    "dense_check",
    "narrowed_table",
    "rest_reason",
    "row_table",
    "rows_of",
    "table_polynomials",
    "table_rows",
    "torque_rows",
    "value_poly",
]


@dataclass(frozen=True, eq=False)
class DenseCheck:
    """Every limit evaluated by the core's dynamics on a dense grid of the motion.

    Attributes
    ----------
    times : ndarray, shape (S,)
    ratio : ndarray, shape (S, R)
        Limit ratio of every row (≤ 1 inside the bounds; |u|/U for a symmetric torque limit).
    kinds : tuple of str
        Limit kind of each row (R,).
    joints : ndarray, shape (R,), int
        0-based joint of each row.
    """

    times: np.ndarray
    ratio: np.ndarray
    kinds: tuple[str, ...]
    joints: np.ndarray

    @property
    def max_ratio(self) -> float:
        return float(self.ratio.max())


@dataclass(frozen=True, eq=False)
class RowTable:
    """All limit rows tabulated in the timing monomials on a fine s-grid."""

    s: np.ndarray  # (S,)
    coeffs: np.ndarray  # (S, R, M), divided by scale
    lower: np.ndarray  # (S, R) / scale
    upper: np.ndarray  # (S, R) / scale
    scale: np.ndarray  # (R,)
    kinds: tuple[str, ...]
    joints: np.ndarray  # (R,)
    monomials: Exponents = MONOMIALS  # the M monomials of the coefficients (monomial_table)
    rest: RowTable | None = None  # with Coulomb friction: the ends at rest (row_table)


@dataclass(frozen=True, eq=False)
class RowSpline:
    """A row table as cubic splines in s: every row of any timing law, without dynamics.

    What the NLP sees (:class:`~dynscale.timing.nlp.NormalizedRows` are the same splines
    of the values normalized to their bounds): the exchange rounds scan a law with it, many
    times faster than the core's dynamics, which certify the law at the end of its level
    (:func:`dense_check`).
    """

    spline: Any  # scipy BSpline, s ↦ coefficients (R·M), lower (R), upper (R)
    rows: int
    monomials: Exponents = MONOMIALS

    @classmethod
    def of(cls, table: RowTable) -> RowSpline:
        from scipy.interpolate import make_interp_spline

        size, rows = table.lower.shape
        values = np.hstack([table.coeffs.reshape(size, -1), table.lower, table.upper])
        return cls(make_interp_spline(table.s, values, k=3), rows, table.monomials)

    def ratio(self, law: Any, tau: np.ndarray) -> np.ndarray:
        """Limit ratio of every row at normalized times ``tau`` (S,) of ``law``, (S, R)."""
        m, r = len(self.monomials), self.rows
        out = np.empty((tau.size, r))
        for start in range(0, tau.size, CHECK_BLOCK):
            part = slice(start, start + CHECK_BLOCK)
            s, mono = self._law_at(law, tau[part])
            v = self.spline(s)
            coeffs = v[:, : r * m].reshape(-1, r, m)
            value = np.einsum("srm,sm->sr", coeffs, mono)
            out[part] = limit_ratio(value, v[:, r * m : r * m + r], v[:, r * m + r :])
        return out

    def ratio_where(self, law: Any, tau: np.ndarray, hot: np.ndarray) -> np.ndarray:
        """Limit ratio of the rows at normalized times ``tau`` (S,) of ``law`` where ``hot``
        (S, R) marks them, NaN elsewhere, (S, R).

        The values of :meth:`ratio` at the marks: each row's coefficients are evaluated
        only where it is marked (one row's spline at a time), so a scan that needs a few
        rows at each point (those near their bounds) costs a fraction of a full one.
        """
        m = len(self.monomials)
        out = np.full((tau.size, self.rows), np.nan)
        for start in range(0, tau.size, CHECK_BLOCK):
            mark = hot[start : start + CHECK_BLOCK]
            idx = np.flatnonzero(mark.any(axis=1))
            if idx.size == 0:
                continue
            s, mono = self._law_at(law, tau[start + idx])
            for row in np.flatnonzero(mark[idx].any(axis=0)):
                at = np.flatnonzero(mark[idx, row])
                v = self.row_splines[row](s[at])  # (P, M + 2): coefficients, lower, upper
                value = np.einsum("pm,pm->p", v[:, :m], mono[at])
                out[start + idx[at], row] = limit_ratio(value, v[:, m], v[:, m + 1])
        return out

    def _law_at(self, law: Any, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The path parameter s (P,) and the timing monomials (P, M) at normalized times
        ``tau`` of ``law``."""
        timing = law.derivatives(tau * law.duration)
        return np.clip(timing[0], 0.0, 1.0), monomial_values(timing[1:], self.monomials)

    @cached_property
    def row_splines(self) -> tuple[Any, ...]:
        """Each row's part of :attr:`spline`: its coefficients, lower and upper bound."""
        from scipy.interpolate import BSpline

        m, r = len(self.monomials), self.rows
        t, c, k = self.spline.t, self.spline.c, self.spline.k
        cols = [[*range(i * m, (i + 1) * m), r * m + i, r * m + r + i] for i in range(r)]
        return tuple(BSpline(t, np.ascontiguousarray(c[:, each]), k) for each in cols)


def rows_of(lims: tuple[Limit, ...], poly: Any, s: np.ndarray, width: int = len(MONOMIALS)):
    """Every limit's rows, their coefficients padded to ``width`` (values: ``width=1``)."""
    coeffs, lower, upper, kinds, joints = [], [], [], [], []
    for lim in lims:
        for rows in lim.rows(poly, s):
            n = rows.coeffs.shape[1]
            c = np.zeros((*rows.coeffs.shape[:2], width))
            c[..., : rows.coeffs.shape[2]] = rows.coeffs[..., :width]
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


def row_table(
    robot: ElasticRobot,
    path: Trajectory,
    lims,
    model: str,
    samples: int,
    margin: float,
    *,
    motor_sign: np.ndarray | None = None,
    poly: TimingPolynomials | None = None,
    jets: DynamicsJets | None = None,
) -> RowTable:
    """The rows on a fine s-grid; the NLP's bounds are narrowed by the relative margin.

    With Coulomb friction (:mod:`dynscale.timing.coulomb`) the rows that hold it are there
    at the friction's high and low extreme (``motor_sign``: the sign of θ̇ where it is
    known, :func:`~dynscale.timing.coulomb.motor_signs`), and ``rest`` holds the rows of
    the two ends at rest with the static friction at both extremes (for
    :func:`rest_reason`). ``poly``: the :func:`table_polynomials`, computed already;
    ``jets``: the link dynamics of :func:`~dynscale.timing.polynomials.timing_polynomials`
    at the table's points, computed already (see there).
    """
    if poly is None:
        poly = table_polynomials(robot, path, model, samples, jets=jets)
    s = poly.s
    table = narrowed_table(s, table_rows(robot, lims, poly, motor_sign=motor_sign), margin, poly)
    if not has_coulomb(robot):
        return table
    if model == "elastic":  # the core's refusal, with the path's own times
        check_reversals(robot, poly.uniform(path.duration), s * path.duration)
    ends = np.array([0.0, 1.0])
    end_poly = timing_polynomials(robot, path_derivatives(path, ends), model, s=ends)
    rest = narrowed_table(ends, table_rows(robot, lims, end_poly, rest=True), margin, poly)
    return replace(table, rest=rest)


def table_polynomials(
    robot: ElasticRobot,
    path: Trajectory,
    model: str,
    samples: int,
    *,
    jets: DynamicsJets | None = None,
) -> TimingPolynomials:
    """The timing polynomials of the path at the ``samples`` even points of a row table
    (``jets``: their link dynamics, computed already)."""
    s = np.linspace(0.0, 1.0, samples)
    return timing_polynomials(robot, path_derivatives(path, s), model, s=s, jets=jets)


def table_rows(
    robot: ElasticRobot,
    lims,
    poly: TimingPolynomials,
    *,
    rest: bool = False,
    motor_sign: np.ndarray | None = None,
):
    """The rows of :func:`rows_of` of the limits on the timing polynomials of ``robot``.

    With Coulomb friction, the rows at the friction's high extreme, then those at its low
    extreme that differ (:func:`~dynscale.timing.coulomb.coulomb_variants`; ``rest``: every
    point at rest; ``motor_sign``: sign(θ̇) where known).
    """
    width = len(poly.monomials)
    if not has_coulomb(robot):
        return rows_of(lims, poly, poly.s, width)
    variants = coulomb_variants(robot, poly, rest=rest, motor_sign=motor_sign)
    high, low = (rows_of(lims, p, p.s, width) for p in variants)
    differ = np.flatnonzero(np.any(high[0] != low[0], axis=(0, 2)))
    kinds = high[3] + tuple(low[3][r] for r in differ)
    return (
        *(
            np.concatenate([h, lo[:, differ]], axis=1)
            for h, lo in zip(high[:3], low[:3], strict=True)
        ),
        kinds,
        np.concatenate([high[4], low[4][differ]]),
    )


def narrowed_table(s: np.ndarray, rows, margin: float, poly: TimingPolynomials) -> RowTable:
    """A :class:`RowTable` of ``rows`` (as :func:`rows_of` returns them) at the points ``s``,
    the bounds narrowed by the relative ``margin`` and every row scaled to its bounds."""
    coeffs, lower, upper, kinds, joints = rows
    mid, half = 0.5 * (upper + lower), 0.5 * (upper - lower)
    straddle = (lower < 0) & (upper > 0)
    lower = np.where(straddle, lower * (1 - margin), mid - half * (1 - margin))
    upper = np.where(straddle, upper * (1 - margin), mid + half * (1 - margin))
    scale = np.maximum(np.abs(lower).max(axis=0), np.abs(upper).max(axis=0))
    scale = np.where(scale > 0, scale, 1.0)
    coeffs, lower, upper = coeffs / scale[:, None], lower / scale, upper / scale
    return RowTable(s, coeffs, lower, upper, scale, kinds, joints, poly.monomials)


def value_poly(values: dict) -> LambdaPolynomials:
    """Quantities already evaluated, as degree-0 'polynomials' the limits can read."""
    model = "elastic"
    return LambdaPolynomials(model, **{k: v[..., None] for k, v in values.items()})


def dense_check(
    robot: ElasticRobot,
    motion: TimedPath,
    lims: tuple[Limit, ...],
    model: str,
    times: np.ndarray,
    vertices: tuple[Vertex, ...] = (),
) -> DenseCheck:
    """Limit ratios of the motion at the times, by the core's dynamics (no interpolant).

    Evaluated in blocks of ``CHECK_BLOCK`` samples: the dynamics' temporaries of a block,
    not of the whole grid, are in memory at once. With ``vertices`` (the vertex models of a
    parameter box, :func:`dynscale.uncertainty.vertex_models`) every vertex model is checked
    instead of ``robot``, its rows side by side vertex by vertex; the motion is evaluated
    once per block and the link dynamics once per payload mass.
    """
    times = np.asarray(times, dtype=float)
    models = [(v.robot, v.mass, v.jets_robot) for v in vertices] or [(robot, 0.0, robot)]
    parts: list[list[np.ndarray]] = [[] for _ in models]
    for start in range(0, max(times.size, 1), CHECK_BLOCK):
        t = times[start : start + CHECK_BLOCK]
        derivs = motion.derivatives(t)
        s = np.clip(motion.timing.derivatives(t)[0], 0.0, 1.0)
        jets: dict[float, Any] = {}
        for k, (each, mass, links) in enumerate(models):
            if mass not in jets:
                jets[mass] = dynamics_jets(links, derivs)
            values = direct_quantities(each, derivs, model, jets=jets[mass])
            coeffs, lower, upper, kinds, joints = rows_of(lims, value_poly(values), s, 1)
            if has_coulomb(each):  # the friction's sign is the motion's, exactly
                parts[k].append(coulomb_ratio(each, derivs, jets[mass], lims, model, s))
            else:
                parts[k].append(limit_ratio(coeffs[..., 0], lower, upper))
    ratio = np.concatenate([np.concatenate(p) for p in parts], axis=1)
    return DenseCheck(times, ratio, kinds * len(models), np.tile(joints, len(models)))


#: Samples per block of :func:`dense_check`.
CHECK_BLOCK = 8192


def torque_rows(robot, lims, model: str, derivs: np.ndarray | None, s: np.ndarray, values=None):
    """Motor torque normalized to its bounds, (2u − (hi + lo)) / (hi − lo), shape (S, n).

    ``values`` are the quantities already evaluated; without them, ``derivs`` (5, S, n).
    """
    if values is None:
        if derivs is None:
            raise InputError("derivs: expected the motion's derivatives without values, got None")
        values = direct_quantities(robot, derivs, model)
        values = {**values, "torque": kinetic_torque(value_poly(values), robot)}
    coeffs, lower, upper, kinds, _ = rows_of(lims, value_poly(values), s, 1)
    torque = np.array([k == "torque" for k in kinds])
    if not torque.any():
        return None
    u, lo, hi = coeffs[:, torque, 0], lower[:, torque], upper[:, torque]
    return (2.0 * u - (hi + lo)) / (hi - lo)


def rest_reason(table: RowTable, lims_desc: str = "") -> str | None:
    """At the ends of a rest-to-rest motion u equals its constant term: check it (with
    Coulomb friction, at both extremes of the static friction: ``table.rest``)."""
    for t, why in ((table, "gravity alone"), (table.rest, "gravity and static friction")):
        if t is None:
            continue
        for end, k in (("start (s = 0)", 0), ("end (s = 1)", -1)):
            c0 = t.coeffs[k, :, 0]
            bad = (c0 > t.upper[k] + 1e-12) | (c0 < t.lower[k] - 1e-12)
            if bad.any():
                r = int(np.argmax(bad))
                sc = t.scale[r]
                return (
                    f"no feasible timing: at rest at the {end} the {t.kinds[r]} of joint "
                    f"{t.joints[r] + 1} is {c0[r] * sc:.6g} whatever the timing ({why}), "
                    f"outside its bounds [{t.lower[k, r] * sc:.6g}, {t.upper[k, r] * sc:.6g}]"
                )
    return None
