"""The inequality rows of a scaling problem, stacked and solved, and the dense check of a
λ against them (certification). Private to the package: shared by scaling and certify."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ._memory import RECYCLED_BYTES, mapped_zeros
from .feasible import RowSets, solve_compact
from .limits import LimitRows, limit_ratio
from .polynomials import polyval, zero_planes

__all__ = [
    "Rows",
    "densify",
    "excess",
    "local_maxima",
    "neighbours",
    "no_rows",
    "sample_series",
    "slot_series",
    "solved_rows",
    "stacked_coeffs",
    "stacked_rows",
]


@dataclass(frozen=True, eq=False)
class Rows:
    """All inequality rows of a problem, flattened, with their labels and row sets.

    Attributes
    ----------
    coeffs : ndarray, shape (R, D + 1)
        λ-coefficients of each row, ascending powers (D = 4 for linear springs, up to 12
        for nonlinear ones).
    lower, upper : ndarray, shape (R,)
        Bounds of each row.
    kind : ndarray of int32, shape (R,)
        Index into ``kinds`` (a read-only view of 0 when there is one kind).
    sample, joint : ndarray of int32, shape (R,)
        Sample and joint (0-based) of each row.
    kinds : tuple of str
        Limit kinds, e.g. ("torque",).
    sets : RowSets
        The row sets (compact: as many columns as the most intervals of a row).
    coulomb, switch : ndarray, shapes (R,) and (R, 4), or None
        Rows with motor-side Coulomb friction whose θ̇ changes sign with λ
        (:mod:`dynscale.coulomb`): the row's value is p(λ) + coulomb · sign(θ̇(λ)), θ̇ having
        the coefficients ``switch`` (0 in the other rows); None without such rows.
    vertex : ndarray of int32, shape (R,), or None
        For robust rows (:mod:`dynscale.uncertainty`), the vertex model of each row; None
        for the rows of one model.
    damped : dynscale.damping.DampedRows or None
        For visco-elastic joints (:mod:`dynscale.damping`), what gives the rows' values at
        a λ (not polynomials; ``coeffs`` are the undamped model's); None otherwise.
    """

    coeffs: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    kind: np.ndarray
    sample: np.ndarray
    joint: np.ndarray
    kinds: tuple[str, ...]
    sets: RowSets
    coulomb: np.ndarray | None = None
    switch: np.ndarray | None = None
    vertex: np.ndarray | None = None
    damped: Any = None


def no_rows(rows: Rows) -> Rows:
    """``rows`` with none of its rows left (every array empty, its own memory freed): the
    rows of a result kept only for its sets and ends (:meth:`ScalingResult.summary
    <dynscale.scaling.ScalingResult.summary>`)."""

    def empty(x: Any) -> Any:
        return None if x is None else np.array(x[:0])  # a copy: no view keeps the buffer

    sets = RowSets(*(empty(getattr(rows.sets, f)) for f in RowSets.__dataclass_fields__))
    arrays = {f: empty(getattr(rows, f)) for f in ("coeffs", "lower", "upper", "kind")}
    arrays |= {f: empty(getattr(rows, f)) for f in ("sample", "joint", "coulomb", "switch")}
    return Rows(**arrays, kinds=rows.kinds, sets=sets, vertex=empty(rows.vertex))


_Stacked = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, tuple]


def _stacked(blocks: list[LimitRows]) -> _Stacked:
    """The rows of all limit blocks, flattened: coeffs, lower, upper, kind, sample, joint and
    the kinds (the fields of :class:`Rows` but the sets)."""
    kinds = tuple(dict.fromkeys(b.kind for b in blocks))
    # Filled in place rather than concatenated from per-block copies: at 100,000 samples
    # each (R,) array is 5.6 MB and the coefficients 28 MB, so copies would add up.
    sizes = [b.coeffs.shape[0] * b.coeffs.shape[1] for b in blocks]
    n_rows = sum(sizes)
    width = max([5, *(b.coeffs.shape[-1] for b in blocks)])
    single = len(blocks) == 1 and blocks[0].coeffs.shape[-1] == width
    # One block of the widest (motor torque alone, the common case) is used as it is; else
    # the coefficients are stored plane by plane, as the row kernel reads them (no copy
    # there), and a block's planes that are zero are never written (nor backed by memory).
    c = blocks[0].coeffs.reshape(n_rows, width) if single else zero_planes(width, (n_rows,))
    # Past what the C library recycles, small-page maps (see dynscale._memory).
    lo, hi = (mapped_zeros((n_rows,), float, RECYCLED_BYTES) for _ in range(2))
    sample, joint = (mapped_zeros((n_rows,), np.int32, RECYCLED_BYTES) for _ in range(2))
    # one kind (the common case): every row's index is 0, a read-only view of one value
    one = len(kinds) == 1
    kind = np.broadcast_to(np.int32(0), (n_rows,)) if one else np.empty(n_rows, dtype=np.int32)
    if not single:
        stacked_coeffs(blocks, c)
    start = 0
    for b, size in zip(blocks, sizes, strict=True):
        s, n, _ = b.coeffs.shape
        part = slice(start, start + size)
        np.copyto(lo[part].reshape(s, n), b.lower)  # no flat copy of a broadcast bound
        np.copyto(hi[part].reshape(s, n), b.upper)
        if not one:
            kind[part] = kinds.index(b.kind)
        sample[part].reshape(s, n)[...] = np.arange(s)[:, None]
        joint[part].reshape(s, n)[...] = np.arange(n)
        start += size
    return c, lo, hi, kind, sample, joint, kinds


def stacked_coeffs(blocks: list[LimitRows], out: np.ndarray) -> None:
    """Write the λ-coefficients of the blocks' rows into ``out`` (R, 5), zeroed, in the row
    order of :func:`stacked_rows` (a block of lower degree leaves its top columns zero).

    ``out`` may be any (R, 5) view, e.g. the transpose of coefficient planes (5, R): each
    block is copied plane by plane, and its planes that are all zero are left as they are."""
    start = 0
    for b in blocks:
        s, n, d = b.coeffs.shape
        part = out[start : start + s * n].view()
        part.shape = (s, n, out.shape[1])  # a view of out (raises rather than copy)
        for h in range(d):
            plane = b.coeffs[..., h]
            if plane.any():  # zero already (e.g. the odd powers of a torque without friction)
                np.copyto(part[..., h], plane)
        start += s * n


def stacked_rows(blocks: list[LimitRows]) -> _Stacked:
    """The rows of all limit blocks flattened, not solved: the fields of :class:`Rows` but
    the sets (for callers that choose rows before solving them)."""
    return _stacked(blocks)


def _solved(stacked: _Stacked, lam_unit: float) -> Rows:
    """The stacked rows with their sets: compact (as many columns as the most intervals of a
    row), round-off judged with λ in units of the duration (sets proportional to it)."""
    c, lo, hi = stacked[:3]
    return Rows(*stacked, solve_compact(c, lo, hi, lam_unit=lam_unit))


def solved_rows(blocks: list[LimitRows], lam_unit: float) -> Rows:
    """The rows of all limit blocks, solved; round-off judged with λ in units of ``lam_unit``
    (the duration, so that sets scale with the time unit)."""
    return _solved(_stacked(blocks), lam_unit)


# -- the dense check of certification ---------------------------------------------------


def densify(times: np.ndarray, factor: int) -> np.ndarray:
    """Every step of a sorted grid split into ``factor`` equal steps."""
    frac = np.arange(factor) / factor
    inner = (times[:-1, None] + np.diff(times)[:, None] * frac).ravel()
    return np.append(inner, times[-1])


def excess(rows: Rows, lam: float, mask: np.ndarray | None = None) -> np.ndarray:
    """Relative excess of every row (of ``mask``) over its bound at λ, shape (R,); ≤ 0 where
    met (the measure of :func:`dynscale.limits.limit_ratio`)."""
    if mask is None:
        mask = np.ones(rows.coeffs.shape[0], dtype=bool)
    c, lo, hi = rows.coeffs[mask], rows.lower[mask], rows.upper[mask]
    value = polyval(c, lam) if rows.damped is None else rows.damped.values(lam)[mask]
    if rows.coulomb is None or rows.switch is None:
        return limit_ratio(value, lo, hi) - 1.0
    # Coulomb friction of sign θ̇(λ); where θ̇ vanishes, the worse of its two extremes
    amp, sign = rows.coulomb[mask], np.sign(polyval(rows.switch[mask], lam))
    up = limit_ratio(value + amp * np.where(sign == 0, 1.0, sign), lo, hi)
    down = limit_ratio(value + amp * np.where(sign == 0, -1.0, sign), lo, hi)
    return np.maximum(up, down) - 1.0


def slot_series(
    rows: Rows, n_samples: int, dof: int, lam: float, joint: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The :func:`excess` of the rows at λ as one time series per slot: the slots (b·n + j
    for joint j of limit block b) and their series, shape (slots, S); every slot, or those
    of one joint. The rows are stacked block by block, each sample by sample and joint by
    joint (every block holds S × n rows)."""
    if joint is None:
        values = excess(rows, lam).reshape(-1, n_samples, dof).transpose(0, 2, 1)
        series = values.reshape(-1, n_samples)
        return np.arange(series.shape[0]), series
    series = excess(rows, lam, rows.joint == joint).reshape(-1, n_samples)
    return np.arange(series.shape[0]) * dof + joint, series


def sample_series(rows: Rows, n_samples: int, lam: float, joint: int | None = None) -> np.ndarray:
    """The largest :func:`excess` of the rows at λ per sample, shape (S,) (-inf where no row
    is left): for rows not stacked S × n per block (the pruned rows of many vertex models)."""
    mask = None if joint is None else rows.joint == joint
    sample = rows.sample if mask is None else rows.sample[mask]
    series = np.full(n_samples, -np.inf)
    np.maximum.at(series, sample, excess(rows, lam, mask))
    return series


def neighbours(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The left and right neighbours of each value along the last axis (an end is its own
    neighbour on its open side)."""
    padded = np.concatenate([values[..., :1], values, values[..., -1:]], axis=-1)
    return padded[..., :-2], padded[..., 2:]


def local_maxima(values: np.ndarray) -> np.ndarray:
    """Where a value along the last axis is at least both its neighbours (the peaks of a
    sampled series, ends included): the candidates of an exchange step.

    Examples
    --------
    >>> local_maxima(np.array([3.0, 1.0, 2.0, 2.0, 0.0])).tolist()
    [True, False, True, True, False]
    """
    left, right = neighbours(values)
    return (values >= left) & (values >= right)
