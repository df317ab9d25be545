"""The NLP of one refinement level (CasADi + IPOPT), built for each set of its points."""

from __future__ import annotations

import numpy as np
from scipy.interpolate import BSpline

from .blas import one_blas_thread
from .polynomials import Exponents, monomial_gradient, monomial_values
from .rows import RowTable

__all__ = [
    "NEAR_RATIO",
    "NormalizedRows",
    "SlotNlp",
    "Slots",
    "monomial_hessian",
    "monotone_rows",
    "near_slot_rows",
]


def monotone_rows(free: int) -> int:
    """The NLP's monotonicity rows for ``free`` control points, the first of its
    constraints (and multipliers): 0 ≤ c₁, c_(k+1) − c_k ≥ 0, 1 − c_free ≥ 0, the fixed
    points (0 at the start, 1 at the end) before and after them (see :class:`SlotNlp`)."""
    return free + 1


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


#: A row joins a slot's NLP where its ratio at the last law is at least this (see
#: :func:`near_slot_rows`).
NEAR_RATIO = 0.5


def near_slot_rows(
    ratio: np.ndarray, kinds: tuple[str, ...] | None = None, near: float = NEAR_RATIO
) -> np.ndarray:
    """The rows an NLP needs at its slots: indices into the slots' rows (slot by slot) of
    those whose limit ratio ``ratio`` (slots, R) is at least ``near``, and at each slot
    the worst row of each of the ``kinds`` (one per row; None: all rows one kind); every
    row at a slot where none is near.

    A time-optimal law keeps one or two rows at their bound at each point; the others are
    far inside (the motor-speed rows where the torque binds, the torques of the joints
    that move little) and stay there while a level moves T by a few percent. Left out, they
    do not enlarge IPOPT's KKT system. The worst row of each kind keeps every slot's
    timing bounded (one torque row alone bounds a combination of ṡ² and s̈, not each:
    measured on the Panda, slots with the torque rows only let ṡ grow tenfold), and where
    no row is near (the ends of a rest-to-rest path) the next level's law moves most. The
    driver checks the rows left out at the slots after each solve and solves again with
    those exceeded.

    Examples
    --------
    >>> ratio = np.array([[0.9, 0.1, 0.2], [0.2, 0.6, 0.1]])
    >>> near_slot_rows(ratio).tolist()
    [0, 4]
    >>> near_slot_rows(ratio, ("torque", "torque", "speed")).tolist()
    [0, 2, 4, 5]
    >>> near_slot_rows(np.array([[0.3, 0.2]])).tolist()
    [0, 1]
    """
    ratio = np.asarray(ratio, dtype=float)
    keep = ratio >= near
    keep[~keep.any(axis=1)] = True  # a slot with no row near: the law is free to move there
    names = ("",) * ratio.shape[1] if kinds is None else kinds
    for kind in dict.fromkeys(names):
        cols = np.flatnonzero(np.asarray(names) == kind)
        worst = cols[np.argmax(ratio[:, cols], axis=1)]
        keep[np.arange(ratio.shape[0]), worst] = True
    return np.flatnonzero(keep.ravel())


class SlotNlp:
    """The NLP of a level's constraint points, ``caps[i]`` of them in knot interval i.

    A slot is a constraint point τ in one knot interval: its rows touch only the degree + 1
    control points of that interval, through the values of their basis functions and
    derivatives at τ, which are parameters (a banded sparse matrix per derivative order).
    The multipliers of one solve warm-start the next, with more points (:class:`Slots`).
    The rows at s = σ(τ) are the table's cubic splines (:class:`NormalizedRows`), evaluated
    with their exact sparse Jacobian in numpy; CasADi chains it with the basis matrices.
    ``hessian="exact"`` gives IPOPT the Lagrangian's exact Hessian, also in numpy
    (:class:`_LagrangianHessian`, ``hess_lag``); "limited-memory" leaves it to IPOPT's
    quasi-Newton (L-BFGS) one. The solver and ``constraints`` call back into this object:
    they work while it lives.

    ``keep`` (indices into the slots' rows, slot by slot) gives IPOPT only those rows: the
    others are far from their bounds at the level's law and would only enlarge its KKT
    system (:func:`near_slot_rows`). Multipliers go in and come out in the layout of every
    row, the rows left out at 0. The exact Hessian takes every row (``keep`` None).
    """

    def __init__(
        self,
        table: NormalizedRows,
        intervals: int,
        degree: int,
        fixed: tuple[int, int],
        caps: list[int],
        options: dict,
        hessian: str = "limited-memory",
        keep: np.ndarray | None = None,
    ) -> None:
        import casadi as ca

        if keep is not None and hessian == "exact":
            raise ValueError("keep: the exact Hessian takes every row's multiplier")
        self.caps, self.rows = list(caps), table.rows
        self.keep = keep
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
        rows = self.callback(sigma, lam)
        # σ monotone from 0 to 1 as rows, not as bounds on the control points: IPOPT would
        # push a start 1e-2 inside those, and at fine knots the control points near the
        # ends are closer than that (2.6e-3 apart at 390 intervals), so the law's start,
        # feasible, would violate its rows 400-fold (measured on the 12-waypoint Panda
        # tour, elastic: the last level's cold solve took 79 iterations instead of 35).
        mono = ca.vertcat(x[0], x[1:] - x[:-1], 1.0 - x[-1])
        g = ca.vertcat(mono, rows if keep is None else rows[keep.tolist()])
        z = ca.vertcat(x, lam)
        self.constraints = ca.Function("g", [z, par], [g])  # for checks: g(z, p)
        options = {**options, "ipopt.hessian_approximation": hessian}
        if hessian == "exact":  # ours, not CasADi's (which would differentiate the Jacobian)
            layout = (span, nb, fixed, self.nfree)
            self.hess = _hessian_callback(table, self.nz, layout, nnz, int(g.numel()))
            options["hess_lag"] = self.hess
        self.solver = ca.nlpsol("timing", "ipopt", {"x": z, "p": par, "f": -lam, "g": g}, options)
        # With every row the control points are left unbounded (see the rows above). With
        # rows left out they keep the bounds [0, 1] as well: there the near rows alone
        # bound the law loosely, and unbounded points took more iterations (the Panda
        # through 24 waypoints, rigid: a cold solve of 594 iterations, 2,375 in all
        # against 1,874); IPOPT pushes little there (warm starts, or coarse knots).
        box = (-np.inf, np.inf) if keep is None else (0.0, 1.0)
        self.lbx = np.r_[np.full(self.nfree, box[0]), 1e-8]
        self.ubx = np.r_[np.full(self.nfree, box[1]), np.inf]

    def params(self, knots: np.ndarray, degree: int, tau: np.ndarray) -> np.ndarray:
        """Nonzeros of the basis matrices at the slots' points τ (slots,), derivatives 0..4."""
        full = BSpline(knots, np.eye(knots.size - degree - 1), degree)
        return np.concatenate([full(tau, nu=k)[self.nz] for k in range(5)])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """lbg, ubg: monotone control points from 0 to 1, then every row within ±1."""
        mono = monotone_rows(self.nfree)
        size = self.slots * self.rows if self.keep is None else self.keep.size
        return (np.r_[np.zeros(mono), -np.ones(size)], np.r_[np.full(mono, np.inf), np.ones(size)])

    def solve(self, x0, lam0, params, duals=None) -> tuple:
        """Solve from (x0, λ0); ``duals`` = (lam_g, lam_x) of the last solve, or None.

        Returns
        -------
        tuple
            Free control points, λ, IPOPT status, success, iterations, (lam_g, lam_x).
        """
        lbg, ubg = self.bounds()
        head = monotone_rows(self.nfree)
        kwargs = {}
        if duals is not None:
            lam_g = (
                duals[0]
                if self.keep is None
                else np.r_[duals[0][:head], duals[0][head + self.keep]]
            )
            kwargs = {"lam_g0": lam_g, "lam_x0": duals[1]}
        with one_blas_thread():
            sol = self.solver(
                x0=np.r_[x0, lam0], p=params, lbx=self.lbx, ubx=self.ubx, lbg=lbg, ubg=ubg, **kwargs
            )
        stats = self.solver.stats()
        z = np.asarray(sol["x"]).ravel()
        lam_g = np.asarray(sol["lam_g"]).ravel()
        if self.keep is not None:  # back in the layout of every row
            full = np.zeros(head + self.slots * self.rows)
            full[:head], full[head + self.keep] = lam_g[:head], lam_g[head:]
            lam_g = full
        mult = (lam_g, np.asarray(sol["lam_x"]).ravel())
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
        spline = make_interp_spline(table.s, values.reshape(table.s.size, -1), k=3)
        #: The coefficients' splines in s and their first two derivatives.
        self.splines = (spline, spline.derivative(), spline.derivative(2))
        # The last points each was evaluated at, and its values there: IPOPT asks the
        # values, the Jacobian and the Hessian at the same point.
        self._last = [(np.empty(0), np.empty(0)) for _ in self.splines]

    def _parts(self, sigma: np.ndarray, lam: float):
        """s (P,), coefficients (P, R, M), timing derivatives (4, P) and λ¹…λ⁴."""
        power = lam ** np.arange(1, 5)
        timing = sigma[1:] * power[:, None]  # ṡ, s̈, s⁽³⁾, s⁽⁴⁾
        s = np.clip(sigma[0], 0.0, 1.0)  # σ may leave [0, 1] a little while IPOPT iterates
        return s, self._at(0, s), timing, power

    def _at(self, nu: int, s: np.ndarray) -> np.ndarray:
        """The coefficients' ``nu``-th derivative in s at the points s, (P, R, M)."""
        if not np.array_equal(s, self._last[nu][0]):
            self._last[nu] = (s, self.splines[nu](s).reshape(s.size, self.rows, -1))
        return self._last[nu][1]

    def values(self, sigma: np.ndarray, lam: float) -> np.ndarray:
        """Normalized rows (P, R) at points of σ and its τ-derivatives ``sigma`` (5, P)."""
        _, coeffs, timing, _ = self._parts(sigma, lam)
        return np.matmul(coeffs, monomial_values(timing, self.monomials)[..., None])[..., 0]

    def jacobian(self, sigma: np.ndarray, lam: float) -> tuple[np.ndarray, np.ndarray]:
        """∂rows/∂σ⁽ᵏ⁾ (P, 5, R) and ∂rows/∂λ (P, R) at the points ``sigma`` (5, P)."""
        s, coeffs, timing, power = self._parts(sigma, lam)
        # Where σ was clipped the rows do not change with it.
        inside = (sigma[0] >= 0.0) & (sigma[0] <= 1.0)
        slope = self._at(1, s) * inside[:, None, None]
        by_s = np.matmul(slope, monomial_values(timing, self.monomials)[..., None])[..., 0]
        by_d = np.matmul(coeffs, monomial_gradient(timing, self.monomials))  # (P, R, 4)
        # d_k = σ⁽ᵏ⁾ λᵏ: ∂/∂σ⁽ᵏ⁾ = λᵏ ∂/∂d_k and ∂/∂λ = Σ_k k σ⁽ᵏ⁾ λᵏ⁻¹ ∂/∂d_k.
        by_sigma = np.concatenate([by_s[:, None], (by_d * power).transpose(0, 2, 1)], axis=1)
        rate = np.arange(1, 5) * np.r_[1.0, power[:3]]
        by_lam = np.einsum("prk,kp->pr", by_d, sigma[1:] * rate[:, None])
        return by_sigma, by_lam

    def hessian(self, sigma: np.ndarray, lam: float, weights: np.ndarray) -> np.ndarray:
        """Second derivatives of Σ_r w_pr row_r at each point, (P, 6, 6).

        The variables are σ and its four τ-derivatives at the point, then λ; ``weights``
        (P, R) are the rows' multipliers. The rows are contracted with them first: the cost
        is that of one row per point, whatever the number of rows.
        """
        s, coeffs, timing, power = self._parts(sigma, lam)
        inside = ((sigma[0] >= 0.0) & (sigma[0] <= 1.0))[:, None]  # clipped: no σ terms
        c0 = np.einsum("pr,prm->pm", weights, coeffs)
        c1 = np.einsum("pr,prm->pm", weights * inside, self._at(1, s))
        c2 = np.einsum("pr,prm->pm", weights * inside, self._at(2, s))
        grad = monomial_gradient(timing, self.monomials)  # (P, M, 4)
        r_d = np.einsum("pm,pmk->pk", c0, grad)  # ∂/∂d_k of the weighted row
        r_dd = np.einsum("pm,pmkl->pkl", c0, monomial_hessian(timing, self.monomials))
        # d_k = σ⁽ᵏ⁾ λᵏ, k = 1..4: its Jacobian in (σ⁽¹⁾…σ⁽⁴⁾, λ) is [diag λᵏ | k σ⁽ᵏ⁾ λᵏ⁻¹].
        k = np.arange(1, 5)
        rate = k * np.r_[1.0, power[:3]]  # k λᵏ⁻¹
        jac = np.zeros((s.size, 4, 5))
        jac[:, k - 1, k - 1] = power
        jac[:, :, 4] = (sigma[1:] * rate[:, None]).T
        out = np.zeros((s.size, 6, 6))
        out[:, 0, 0] = np.einsum("pm,pm->p", c2, monomial_values(timing, self.monomials))
        out[:, 0, 1:] = np.einsum("pk,pkj->pj", np.einsum("pm,pmk->pk", c1, grad), jac)
        out[:, 1:, 0] = out[:, 0, 1:]
        out[:, 1:, 1:] = jac.transpose(0, 2, 1) @ r_dd @ jac
        # The second derivatives of d_k: ∂²/∂σ⁽ᵏ⁾∂λ = k λᵏ⁻¹, ∂²/∂λ² = k (k - 1) σ⁽ᵏ⁾ λᵏ⁻².
        out[:, k, 5] += r_d * rate
        out[:, 5, k] += r_d * rate
        second = k * (k - 1) * np.r_[0.0, 1.0, lam, lam**2]
        out[:, 5, 5] += np.einsum("pk,kp->p", r_d, sigma[1:] * second[:, None])
        return out


def monomial_hessian(timing: np.ndarray, exponents: Exponents | np.ndarray) -> np.ndarray:
    """Second derivatives of the monomials of ``exponents`` in (ṡ, s̈, s⁽³⁾, s⁽⁴⁾).

    Parameters
    ----------
    timing : ndarray, shape (4, ...)
        ṡ, s̈, s⁽³⁾, s⁽⁴⁾ at which to differentiate.
    exponents : tuple of exponents or ndarray, shape (M, 4)
        The exponents of each monomial (a table of
        :func:`~dynscale.timing.polynomials.monomial_table`).

    Returns
    -------
    ndarray, shape (..., M, 4, 4)

    Examples
    --------
    >>> h = monomial_hessian(np.array([2.0, 3.0, 0.0, 0.0]), np.array([[2, 1, 0, 0]]))
    >>> h[0, :2, :2].tolist()  # ṡ² s̈: [[2 s̈, 2 ṡ], [2 ṡ, 0]]
    [[6.0, 4.0], [4.0, 0.0]]
    """
    x = np.asarray(timing, dtype=float)
    exps = np.asarray(exponents, dtype=int)
    out = np.zeros((*x.shape[1:], exps.shape[0], 4, 4))
    # Every nonzero entry (m, k, j), k ≤ j: its factor and the exponents left.
    m, k, j = (
        a.ravel() for a in np.meshgrid(*map(np.arange, (exps.shape[0], 4, 4)), indexing="ij")
    )
    unit = np.eye(4, dtype=int)
    lower = exps[m] - unit[k] - unit[j]
    factor = exps[m, k] * (exps[m, j] - (j == k))
    use = (k <= j) & (factor != 0) & (lower.min(axis=1) >= 0)
    m, k, j, lower, factor = m[use], k[use], j[use], lower[use], factor[use]
    top = max(int(exps.max()), 1)
    power = x[:, None] ** np.arange(top + 1).reshape(1, -1, *([1] * (x.ndim - 1)))  # (4, e, ...)
    value = factor.reshape(-1, *([1] * (x.ndim - 1))) * np.prod(
        [power[i, lower[:, i]] for i in range(4)], axis=0
    )  # (entries, ...): no division, x_k may be 0
    value = np.moveaxis(value, 0, -1)
    out[..., m, k, j] = value
    out[..., m, j, k] = value
    return out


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


class _LagrangianHessian:
    """The Hessian of the NLP's Lagrangian in numpy: a sum over slots of small dense blocks.

    A slot's rows depend on (σ⁽⁰⁾…σ⁽⁴⁾ at its point, λ) only
    (:meth:`NormalizedRows.hessian`), and those on the degree + 1 control points of its
    interval through the basis values B (the parameters), so the slot adds Mᵀ H M,
    M = [B 0; 0 1], to the (degree + 2)² entries of its control points and λ: a banded
    matrix bordered by λ. The objective (-λ) and the monotone rows are linear.
    """

    def __init__(self, rows: NormalizedRows, nz, layout, nnz: int) -> None:
        span, nb, fixed, nfree = layout
        self.rows, self.span, self.nb, self.fixed = rows, span, nb, fixed
        self.head = monotone_rows(nfree)  # the monotone rows come first
        self.nnz, self.slots = nnz, span.size
        slot, col = nz
        self.where = (slot, col - span[slot])  # basis nonzero i: (slot, local control point)
        # The variable of each local column: free control point, λ, or -1 (a fixed one).
        cp = span[:, None] + np.arange(nb)
        nc = nfree + fixed[0] + fixed[1]
        var = np.where((cp >= fixed[0]) & (cp < nc - fixed[1]), cp - fixed[0], -1)
        var = np.hstack([var, np.full((span.size, 1), nfree)])
        a, b = var[:, :, None], var[:, None, :]
        keep = ((a >= 0) & (b >= 0) & (a <= b)).reshape(span.size, -1)  # upper triangle
        self.keep = np.flatnonzero(keep.ravel())
        n = nfree + 1
        keys = (b * n + a).ravel()[self.keep]  # column-major: CasADi's order of nonzeros
        uniq, self.inverse = np.unique(keys, return_inverse=True)
        self.triplet = ((uniq % n).tolist(), (uniq // n).tolist(), n)

    def basis(self, params: np.ndarray) -> np.ndarray:
        """The basis values of each slot's control points, (5, slots, degree + 1)."""
        out = np.zeros((5, self.slots, self.nb))
        out[:, self.where[0], self.where[1]] = params.reshape(5, self.nnz)
        return out

    def values(self, z: np.ndarray, params: np.ndarray, lam_g: np.ndarray) -> np.ndarray:
        """The nonzeros of the Hessian's upper triangle at z = (free points, λ)."""
        basis = self.basis(params)
        c = np.r_[np.zeros(self.fixed[0]), z[:-1], np.ones(self.fixed[1])]
        sigma = np.einsum("kpa,pa->kp", basis, c[self.span[:, None] + np.arange(self.nb)])
        weights = lam_g[self.head :].reshape(self.slots, -1)
        local = self.rows.hessian(sigma, float(z[-1]), weights)  # (slots, 6, 6)
        m = np.zeros((self.slots, 6, self.nb + 1))
        m[:, :5, : self.nb] = basis.transpose(1, 0, 2)
        m[:, 5, self.nb] = 1.0
        block = np.einsum("pka,pkl,plb->pab", m, local, m).reshape(self.slots, -1)
        return np.bincount(self.inverse, block.ravel()[self.keep], minlength=len(self.triplet[0]))


def _hessian_callback(rows: NormalizedRows, nz, layout, nnz: int, constraints: int):
    """CasADi function (z, p, λ_f, λ_g) ↦ upper triangle of the Lagrangian's Hessian, for
    IPOPT's ``hess_lag`` (see :class:`_LagrangianHessian`)."""
    import casadi as ca

    hess = _LagrangianHessian(rows, nz, layout, nnz)
    r, c, n = hess.triplet
    out = ca.Sparsity.triplet(n, n, r, c)
    ins = [
        ca.Sparsity.dense(n, 1),
        ca.Sparsity.dense(5 * nnz, 1),
        ca.Sparsity.dense(1, 1),
        ca.Sparsity.dense(constraints, 1),
    ]

    class Hessian(ca.Callback):
        def __init__(self) -> None:
            ca.Callback.__init__(self)
            self.construct("rows_hess", {})

        def get_n_in(self):
            return 4

        def get_n_out(self):
            return 1

        def get_sparsity_in(self, i):
            return ins[i]

        def get_sparsity_out(self, i):
            return out

        def get_name_in(self, i):
            return ["x", "p", "lam_f", "lam_g"][i]

        def get_name_out(self, i):
            return "hess_gamma_x_x"

        def has_eval_buffer(self):
            return True

        def eval_buffer(self, arg, res):
            if res[0] is not None:
                z, par, lam_g = (np.frombuffer(arg[i], dtype=np.float64) for i in (0, 1, 3))
                np.frombuffer(res[0], dtype=np.float64)[:] = hess.values(z, par, lam_g)
            return 0

    return Hessian()


def _points(buffer) -> np.ndarray:
    """σ and its four τ-derivatives (5, P) from a (5, P) input's column-major nonzeros."""
    return np.frombuffer(buffer, dtype=np.float64).reshape(-1, 5).T


def _scalar(buffer) -> float:
    """The value of a 1 × 1 input's buffer."""
    return float(np.frombuffer(buffer, dtype=np.float64)[0])
