"""The inequality rows of a scaling problem, stacked and solved, and the dense check of a
λ against them (certification). Private to the package: shared by scaling and certify."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .feasible import RowSets, solve_compact
from .limits import LimitRows, limit_ratio
from .polynomials import polyval

__all__ = [
    "Rows",
    "densify",
    "excess",
    "max_excess",
    "solved_rows",
    "stacked_coeffs",
    "stacked_rows",
]


@dataclass(frozen=True, eq=False)
class Rows:
    """All inequality rows of a problem, flattened, with their labels and row sets.

    Attributes
    ----------
    coeffs : ndarray, shape (R, 5)
        λ-coefficients of each row, ascending powers.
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
    vertex : ndarray of int32, shape (R,), or None
        For robust rows (:mod:`dynscale.uncertainty`), the vertex model of each row; None
        for the rows of one model.
    """

    coeffs: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    kind: np.ndarray
    sample: np.ndarray
    joint: np.ndarray
    kinds: tuple[str, ...]
    sets: RowSets
    vertex: np.ndarray | None = None


_Stacked = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, tuple]


def _stacked(blocks: list[LimitRows]) -> _Stacked:
    """The rows of all limit blocks, flattened: coeffs, lower, upper, kind, sample, joint and
    the kinds (the fields of :class:`Rows` but the sets)."""
    kinds = tuple(dict.fromkeys(b.kind for b in blocks))
    # Filled in place rather than concatenated from per-block copies: at 100,000 samples
    # each (R,) array is 5.6 MB and the coefficients 28 MB, so copies would add up.
    sizes = [b.coeffs.shape[0] * b.coeffs.shape[1] for b in blocks]
    n_rows = sum(sizes)
    single = len(blocks) == 1 and blocks[0].coeffs.shape[-1] == 5
    # one quartic block (motor torque alone, the common case) is used as it is, not copied
    c = blocks[0].coeffs.reshape(n_rows, 5) if single else np.zeros((n_rows, 5))
    lo, hi = np.empty(n_rows), np.empty(n_rows)
    sample, joint = np.empty(n_rows, dtype=np.int32), np.empty(n_rows, dtype=np.int32)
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
    block is copied in one pass, plane by plane where both are stored so."""
    start = 0
    for b in blocks:
        s, n, d = b.coeffs.shape
        part = out[start : start + s * n].view()
        part.shape = (s, n, out.shape[1])  # a view of out (raises rather than copy)
        np.copyto(part[..., :d], b.coeffs)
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
        return limit_ratio(polyval(rows.coeffs, lam), rows.lower, rows.upper) - 1.0
    c, lo, hi = rows.coeffs[mask], rows.lower[mask], rows.upper[mask]
    return limit_ratio(polyval(c, lam), lo, hi) - 1.0


def max_excess(rows: Rows, lams: np.ndarray, mask: np.ndarray | None = None) -> float:
    """Largest :func:`excess` over the rows (of ``mask``) and the λ; 0 when all are met."""
    return max([0.0, *(float(excess(rows, lam, mask).max(initial=-np.inf)) for lam in lams)])
