"""Robust time-optimal timing: the rows of every vertex model of a parameter box in one NLP.

For a fixed timing and path parameter s, each limited quantity is multi-affine in the box's
parameters (see :mod:`dynscale.uncertainty`), so a timing law meets every limit for every
model of the box exactly when it meets them at the vertex models. :func:`robust_table`
stacks the vertex models' rows into one :class:`~dynscale.timing.rows.RowTable`;
:func:`~dynscale.timing.rows.dense_check` with ``vertices`` checks a motion at every vertex
with the core's dynamics.

Which rows are left out. A row of the timing NLP is a polynomial in the monomials of
(ṡ, s̈, s⁽³⁾, s⁽⁴⁾) (:mod:`dynscale.timing.polynomials`, twelve for the linear springs a box
needs); half of them (s̈, s⁽³⁾, ṡ s̈, ...) take either sign on a timing law, so a row is
implied by another only where their coefficients of those monomials are equal. The Bernstein
test of
:func:`dynscale.uncertainty.robust_rows` is of polynomials in λ ≥ 0 (uniform timing) and does
not carry over. What is exact is the dependence itself: a quantity that does not depend on
a kind of the box (the velocity on none, the transmission torque on Fq and the payload only,
the deflection and θ̇ not on J or Fθ) has the same row at the vertices that differ only in
that kind, and a row equal to an earlier vertex's at every table point is left out (found
by comparing the rows themselves, bit for bit, not assumed).

Which rows the NLP holds (a row exchange, as the points'). Of the vertex rows of one limit
kind and joint, at a point only the worst binds, and which one it is hardly changes with the
timing (a heavier payload or a softer spring is the worse on most of the path). Each level
starts its NLP with the rows of :func:`near_rows` on a scan of its start law and adds every
row an exchange scan finds violated (the driver's exchange rounds); the
scans, the dense check and the certificate still see every row, so nothing is left
unchecked.
"""

from __future__ import annotations

import numpy as np

from ..jets import DynamicsJets, dynamics_jets
from ..limits import Limit
from ..trajectory import Trajectory
from ..uncertainty import Vertex
from .polynomials import design_derivatives, path_derivatives, timing_polynomials
from .rows import RowTable, row_table

__all__ = ["ROW_NEAR", "near_rows", "robust_table", "table_subset"]


def robust_table(
    vertices: tuple[Vertex, ...],
    path: Trajectory,
    lims: tuple[Limit, ...],
    model: str,
    samples: int,
    margin: float,
) -> tuple[RowTable, np.ndarray]:
    """The rows of every vertex model on one s-grid, those equal to an earlier vertex's
    left out; and the vertex (index into ``vertices``) of each row kept, shape (R,).

    Each vertex's table is :func:`~dynscale.timing.rows.row_table` of its robot (the bounds
    narrowed by ``margin`` and scaled as there: the bounds and hence the scales are the
    same at every vertex), the link dynamics computed once per payload mass.
    """
    s = np.linspace(0.0, 1.0, samples)
    at_s = path_derivatives(path, s)
    derivs = design_derivatives(at_s)
    jets: dict[float, DynamicsJets] = {}
    for v in vertices:  # the link dynamics once per payload mass (as dense_check)
        if v.mass not in jets:
            jets[v.mass] = dynamics_jets(v.jets_robot, derivs)
    tables = [
        row_table(
            v.robot,
            path,
            lims,
            model,
            samples,
            margin,
            poly=timing_polynomials(v.robot, at_s, model, s=s, jets=jets[v.mass], design=derivs),
        )
        for v in vertices
    ]
    first = tables[0]
    keep: list[tuple[int, int]] = []  # (vertex, row)
    for r in range(first.coeffs.shape[1]):
        seen: set[bytes] = set()
        for k, t in enumerate(tables):
            key = t.coeffs[:, r].tobytes() + t.lower[:, r].tobytes() + t.upper[:, r].tobytes()
            if key not in seen:
                seen.add(key)
                keep.append((k, r))
    keep.sort()  # vertex by vertex, each in its own row order
    v_idx = np.array([k for k, _ in keep], dtype=np.int32)
    r_idx = np.array([r for _, r in keep], dtype=np.intp)

    def pick(name: str) -> np.ndarray:
        stacked = np.stack([getattr(t, name) for t in tables])  # (V, S, R, ...)
        return stacked[v_idx, :, r_idx].swapaxes(0, 1)  # (S, kept, ...)

    table = RowTable(
        first.s,
        np.ascontiguousarray(pick("coeffs")),
        np.ascontiguousarray(pick("lower")),
        np.ascontiguousarray(pick("upper")),
        first.scale[r_idx],
        tuple(first.kinds[r] for r in r_idx),
        first.joints[r_idx],
        first.monomials,
    )
    return table, v_idx


#: A group's worst row is kept where the group's ratio reaches this (:func:`near_rows`).
ROW_NEAR = 0.5


def near_rows(
    ratio: np.ndarray, kinds: tuple[str, ...], joints: np.ndarray, near: float = ROW_NEAR
) -> np.ndarray:
    """The rows an NLP needs by a scan's ratios ``ratio`` (S, R), sorted indices.

    Of each group of rows of one kind and joint (the vertices' rows of one quantity), the
    worst row at every point where it reaches ``near``: another row of the group is
    implied there.
    """
    keep = np.zeros(ratio.shape[1], dtype=bool)
    groups: dict[tuple[str, int], list[int]] = {}
    for r, (kind, joint) in enumerate(zip(kinds, joints.tolist(), strict=True)):
        groups.setdefault((kind, joint), []).append(r)
    for cols in groups.values():
        part = ratio[:, cols]
        at = part.max(axis=1) >= near
        keep[np.asarray(cols)[np.argmax(part[at], axis=1)]] = True
    return np.flatnonzero(keep)


def table_subset(table: RowTable, rows: np.ndarray) -> RowTable:
    """The table of the rows ``rows`` (indices) alone."""
    return RowTable(
        table.s,
        np.ascontiguousarray(table.coeffs[:, rows]),
        np.ascontiguousarray(table.lower[:, rows]),
        np.ascontiguousarray(table.upper[:, rows]),
        table.scale[rows],
        tuple(table.kinds[r] for r in rows),
        table.joints[rows],
        table.monomials,
    )
