"""The NLP of one refinement level (CasADi + IPOPT), built once per level."""

from __future__ import annotations

import numpy as np
from scipy.interpolate import BSpline

from .polynomials import MONOMIALS
from .rows import RowTable

__all__ = ["SlotNlp", "Slots", "row_interpolant"]


class Slots:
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


class SlotNlp:
    """The NLP of one level, built once, with ``cap`` constraint slots per knot interval.

    A slot is a constraint point τ in one knot interval: its rows touch only the degree + 1
    control points of that interval, through the values of their basis functions and
    derivatives at τ, which are parameters (a banded sparse matrix per derivative order).
    An exchange round enables a spare slot (its bounds) and sets its basis values: the NLP
    is never rebuilt, and the multipliers of one solve warm-start the next. The rows at
    s = σ(τ) are the table's cubic B-spline interpolant; CasADi gives IPOPT the exact sparse
    constraint Jacobian (the Hessian is IPOPT's quasi-Newton one: see ``IPOPT_OPTIONS``).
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


def row_interpolant(table: RowTable):
    """CasADi cubic B-spline in s of every row's coefficients, normalized to its bounds.

    lower ≤ Σ c_m μ_m ≤ upper ⟺ |Σ c̃_m μ_m| ≤ 1 with c̃ = 2 c / (upper − lower) and the
    constant term less (upper + lower) / (upper − lower): one constraint per row.
    """
    import casadi as ca

    width = table.upper - table.lower
    values = 2.0 * table.coeffs / width[..., None]
    values[..., 0] -= (table.upper + table.lower) / width
    return ca.interpolant("rows", "bspline", [table.s], values.reshape(table.s.size, -1).ravel())
