"""The NLP of one refinement level (CasADi + IPOPT), built for each set of its points."""

from __future__ import annotations

import numpy as np
from scipy.interpolate import BSpline

from .polynomials import monomial_gradient, monomial_values
from .rows import RowTable

__all__ = ["NormalizedRows", "SlotNlp", "Slots"]


class Slots:
    """Constraint points of a level by knot interval, in the order of the NLP's slots.

    The NLP has one slot per point, interval by interval; each exchange round adds points
    and the NLP is rebuilt for them, its multipliers carried over slot by slot
    (:meth:`remap`). A disabled spare slot (unbounded rows) would still be a row of
    IPOPT's KKT system: measured on the Panda at 96 intervals, spares of 6 per interval
    made a run 28 % slower than rebuilding (about 30 ms a build).
    """

    def __init__(self, intervals: int, breaks: np.ndarray | None = None) -> None:
        self.intervals = intervals
        #: The ends of the knot intervals (uniform unless given).
        self.breaks = np.linspace(0.0, 1.0, intervals + 1) if breaks is None else breaks
        self.tau: list[list[float]] = [[] for _ in range(intervals)]

    @property
    def caps(self) -> list[int]:
        """Points (slots) in each knot interval."""
        return [len(row) for row in self.tau]

    def points(self) -> np.ndarray:
        """All points, sorted."""
        return np.sort(self.layout())

    def add(self, tau: np.ndarray) -> None:
        """Add the points that are new (farther than 1e-13 from every point of theirs)."""
        for t in np.unique(np.asarray(tau, dtype=float)):
            i = int(np.clip(np.searchsorted(self.breaks, t, "right") - 1, 0, self.intervals - 1))
            row = self.tau[i]
            if row and np.min(np.abs(np.asarray(row) - t)) <= 1e-13:
                continue
            row.append(float(t))

    def layout(self) -> np.ndarray:
        """τ of every slot, interval by interval (in each, in the order added)."""
        return np.array([t for row in self.tau for t in row], dtype=float)

    def remap(self, old_caps: list[int], lam_g: np.ndarray, head: int, rows: int) -> np.ndarray:
        """Constraint multipliers of the NLP of ``old_caps`` moved to this layout's slots.

        ``head`` multipliers come first (the monotonicity rows), then ``rows`` per slot; a
        point added since keeps its place in its interval and its rows start at 0.
        """
        old = np.cumsum([0, *old_caps])
        new = np.cumsum([0, *self.caps])
        out = np.zeros(head + new[-1] * rows)
        out[:head] = lam_g[:head]
        for i, cap in enumerate(old_caps):
            a, b = head + old[i] * rows, head + new[i] * rows
            out[b : b + cap * rows] = lam_g[a : a + cap * rows]
        return out


class SlotNlp:
    """The NLP of a level's constraint points, ``caps[i]`` of them in knot interval i.

    A slot is a constraint point τ in one knot interval: its rows touch only the degree + 1
    control points of that interval, through the values of their basis functions and
    derivatives at τ, which are parameters (a banded sparse matrix per derivative order).
    The multipliers of one solve warm-start the next, with more points (:class:`Slots`).
    The rows at s = σ(τ) are the table's cubic splines (:class:`NormalizedRows`), evaluated
    with their exact sparse Jacobian in numpy; CasADi chains it with the basis matrices.
    They have first derivatives only, so IPOPT's Hessian is its quasi-Newton one. The
    solver and ``constraints`` call back into this object: they work while it lives.
    """

    def __init__(
        self,
        table: NormalizedRows,
        intervals: int,
        degree: int,
        fixed: tuple[int, int],
        caps: list[int],
        options: dict,
    ) -> None:
        import casadi as ca

        self.caps, self.rows = list(caps), table.rows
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
        self.callback = _row_callback(table, self.slots)  # CasADi holds no reference
        g = ca.vertcat(x[1:] - x[:-1], self.callback(sigma, lam))
        z = ca.vertcat(x, lam)
        self.constraints = ca.Function("g", [z, par], [g])  # for checks: g(z, p)
        options = {**options, "ipopt.hessian_approximation": "limited-memory"}
        self.solver = ca.nlpsol("timing", "ipopt", {"x": z, "p": par, "f": -lam, "g": g}, options)
        self.lbx = np.r_[np.zeros(self.nfree), 1e-8]
        self.ubx = np.r_[np.ones(self.nfree), np.inf]

    def params(self, knots: np.ndarray, degree: int, tau: np.ndarray) -> np.ndarray:
        """Nonzeros of the basis matrices at the slots' points τ (slots,), derivatives 0..4."""
        full = BSpline(knots, np.eye(knots.size - degree - 1), degree)
        return np.concatenate([full(tau, nu=k)[self.nz] for k in range(5)])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """lbg, ubg: monotone control points, then every row within ±1."""
        mono, size = self.nfree - 1, self.slots * self.rows
        return (np.r_[np.zeros(mono), -np.ones(size)], np.r_[np.full(mono, np.inf), np.ones(size)])

    def solve(self, x0, lam0, params, duals=None) -> tuple:
        """Solve from (x0, λ0); ``duals`` = (lam_g, lam_x) of the last solve, or None.

        Returns
        -------
        tuple
            Free control points, λ, IPOPT status, success, iterations, (lam_g, lam_x).
        """
        lbg, ubg = self.bounds()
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


class NormalizedRows:
    """Every row of a table as a cubic spline in s, normalized to its bounds, with its Jacobian.

    The derivatives are exact, in σ, its four τ-derivatives and λ: these rows are the NLP's
    constraints.

    lower ≤ Σ c_m μ_m ≤ upper ⟺ |Σ c̃_m μ_m| ≤ 1 with c̃ = 2 c / (upper − lower) and the
    constant term less (upper + lower) / (upper − lower): one constraint per row. The
    spline is the one :class:`~dynscale.timing.rows.RowSpline` (the exchange scans' model)
    makes, of the normalized values.
    """

    def __init__(self, table: RowTable) -> None:
        from scipy.interpolate import make_interp_spline

        width = table.upper - table.lower
        values = 2.0 * table.coeffs / width[..., None]
        values[..., 0] -= (table.upper + table.lower) / width
        self.rows = values.shape[1]
        self.monomials = table.monomials
        self.spline = make_interp_spline(table.s, values.reshape(table.s.size, -1), k=3)
        self.slope = self.spline.derivative()
        self._last: tuple[np.ndarray, np.ndarray] = (np.empty(0), np.empty(0))

    def _parts(self, sigma: np.ndarray, lam: float):
        """s (P,), coefficients (P, R, M), timing derivatives (4, P) and λ¹…λ⁴."""
        power = lam ** np.arange(1, 5)
        timing = sigma[1:] * power[:, None]  # ṡ, s̈, s⁽³⁾, s⁽⁴⁾
        s = np.clip(sigma[0], 0.0, 1.0)  # IPOPT may relax the bounds of σ by ~1e-8
        if not np.array_equal(s, self._last[0]):  # IPOPT asks values, then the Jacobian
            self._last = (s, self.spline(s).reshape(s.size, self.rows, -1))
        return s, self._last[1], timing, power

    def values(self, sigma: np.ndarray, lam: float) -> np.ndarray:
        """Normalized rows (P, R) at points of σ and its τ-derivatives ``sigma`` (5, P)."""
        _, coeffs, timing, _ = self._parts(sigma, lam)
        return np.matmul(coeffs, monomial_values(timing, self.monomials)[..., None])[..., 0]

    def jacobian(self, sigma: np.ndarray, lam: float) -> tuple[np.ndarray, np.ndarray]:
        """∂rows/∂σ⁽ᵏ⁾ (P, 5, R) and ∂rows/∂λ (P, R) at the points ``sigma`` (5, P)."""
        s, coeffs, timing, power = self._parts(sigma, lam)
        # Where σ was clipped the rows do not change with it.
        inside = (sigma[0] >= 0.0) & (sigma[0] <= 1.0)
        slope = self.slope(s).reshape(coeffs.shape) * inside[:, None, None]
        by_s = np.matmul(slope, monomial_values(timing, self.monomials)[..., None])[..., 0]
        by_d = np.matmul(coeffs, monomial_gradient(timing, self.monomials))  # (P, R, 4)
        # d_k = σ⁽ᵏ⁾ λᵏ: ∂/∂σ⁽ᵏ⁾ = λᵏ ∂/∂d_k and ∂/∂λ = Σ_k k σ⁽ᵏ⁾ λᵏ⁻¹ ∂/∂d_k.
        by_sigma = np.concatenate([by_s[:, None], (by_d * power).transpose(0, 2, 1)], axis=1)
        rate = np.arange(1, 5) * np.r_[1.0, power[:3]]
        by_lam = np.einsum("prk,kp->pr", by_d, sigma[1:] * rate[:, None])
        return by_sigma, by_lam


def _row_callback(rows: NormalizedRows, points: int):
    """CasADi callback (σ (5, P), λ) ↦ rows (R·P,), with its exact sparse Jacobian.

    A row at a point depends on that point's σ, four τ-derivatives and λ only: the Jacobian
    in σ is block diagonal, (R × 5) per point. Both are evaluated in numpy for all points at
    once (an SX point function mapped over the points through CasADi's interpolant cost
    about 5x more per Jacobian). The classes are defined here, not at module level, because
    CasADi is imported only when an NLP is built.
    """
    import casadi as ca

    r = rows.rows
    shape = (points, 5, r)  # the nonzeros by point, σ derivative, row
    col = np.broadcast_to((np.arange(points)[:, None] * 5 + np.arange(5))[..., None], shape)
    row = np.broadcast_to((np.arange(points) * r)[:, None, None] + np.arange(r), shape)
    block = ca.Sparsity.triplet(r * points, 5 * points, row.ravel().tolist(), col.ravel().tolist())
    dense_in = [ca.Sparsity.dense(5, points), ca.Sparsity.dense(1, 1)]
    column = ca.Sparsity.dense(r * points, 1)

    class Jacobian(ca.Callback):
        def __init__(self) -> None:
            ca.Callback.__init__(self)
            self.construct("rows_jac", {})

        def get_n_in(self):
            return 3

        def get_n_out(self):
            return 2

        def get_sparsity_in(self, i):
            return [*dense_in, column][i]

        def get_sparsity_out(self, i):
            return [block, column][i]

        def has_eval_buffer(self):
            return True

        def eval_buffer(self, arg, res):
            # CasADi orders a sparse matrix's nonzeros by column, then row: (point, k, row).
            by_sigma, by_lam = rows.jacobian(_points(arg[0]), _scalar(arg[1]))
            for out, value in zip(res, (by_sigma, by_lam), strict=True):
                if out is not None:  # None: an output the caller does not ask for
                    np.frombuffer(out, dtype=np.float64)[:] = value.ravel()
            return 0

    class Rows(ca.Callback):
        def __init__(self) -> None:
            ca.Callback.__init__(self)
            self.jac = Jacobian()  # kept alive with the callback that hands it out
            self.construct("rows", {"enable_fd": False})

        def get_n_in(self):
            return 2

        def get_n_out(self):
            return 1

        def get_sparsity_in(self, i):
            return dense_in[i]

        def get_sparsity_out(self, i):
            return column

        def has_eval_buffer(self):
            return True

        def eval_buffer(self, arg, res):  # the raw nonzeros, no DM copies
            if res[0] is not None:
                values = rows.values(_points(arg[0]), _scalar(arg[1]))
                np.frombuffer(res[0], dtype=np.float64)[:] = values.ravel()
            return 0

        def has_jacobian(self):
            return True

        def has_jac_sparsity(self, oind, iind):
            return True

        def get_jac_sparsity(self, oind, iind, symmetric):  # else CasADi assumes it dense
            return [block, column][iind]

        def get_jacobian(self, name, inames, onames, opts):
            return self.jac

    return Rows()


def _points(buffer) -> np.ndarray:
    """σ and its four τ-derivatives (5, P) from a (5, P) input's column-major nonzeros."""
    return np.frombuffer(buffer, dtype=np.float64).reshape(-1, 5).T


def _scalar(buffer) -> float:
    """The value of a 1 × 1 input's buffer."""
    return float(np.frombuffer(buffer, dtype=np.float64)[0])
