"""The equations of motion of a simulated plant, and their Jacobian, for the integrators.

:func:`dynscale.simulation.simulate` integrates x' = f(τ, x) for the elastic model
(x = (q, θ, q̇, θ̇)) or the rigid one (x = (q, q̇)), driven by a reference r(τ): the
feed-forward torque free of Coulomb friction, and the PD's desired state when closed loop.
Every term but the link dynamics and the smooth Coulomb friction (and a nonlinear spring) is
linear in x and r, so f is written as

    f(τ, x) = A x + B r(τ),  with the link acceleration rows replaced by ABA(q, q̇, T x + U r + …)

(``pin.aba``; the rigid model's motor inertia J is the Pinocchio model's armature, so ABA is
(M + J)⁻¹ (τ − c − g)). A stiff integrator also wants ∂f/∂x: the linear rows are A, the
link rows ∂q̈/∂q and ∂q̈/∂q̇ at a fixed torque plus M⁻¹ ∂τ/∂x, all three from
``pin.computeABADerivatives``.

The reference is a quintic spline on a uniform grid, read per call of f by an integrator:
:class:`GridPolynomials` holds it as one polynomial per grid cell, so that a call is an
index and a short product instead of a spline search. A call of f costs its Python overhead
more than its arithmetic (28 states for a 7-joint arm): A x and the drive's cell polynomial
are one compiled call (numba), then ``pin.aba`` (measured on the 10 s Panda tour of
``benchmarks/bench_verify.py``: 7.2 µs of CPU per call, 3.2 µs of it ABA, against 14.9 µs
with numpy's products; the Jacobian 22 µs against 53 µs).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import pinocchio as pin
from scipy.interpolate import BSpline

from ._numba import njit
from .compliance import spring_torque
from .model import ElasticRobot

__all__ = ["GridPolynomials", "PlantDynamics", "plant_model"]

_DEGREE = 5  # the reference splines are quintic


def plant_model(plant: ElasticRobot, armature: bool = False) -> pin.Model:
    """A copy of the link model with the robot's gravity vector.

    dynscale's Newton-Euler reads only the link inertias, so any armature of the Pinocchio
    model is cleared: the motor inertia is J, given separately; with ``armature`` the copy
    carries J as its armature instead (the rigid model, whose inertia is M + J).
    """
    model = pin.Model(plant.model)
    model.gravity = pin.Motion(np.asarray(plant.gravity, dtype=float), np.zeros(3))
    model.armature = plant.rotor_inertia.copy() if armature else np.zeros(model.nv)
    return model


class GridPolynomials:
    """Splines on equal pieces of a uniform grid as one Taylor polynomial per grid cell.

    Each cell [t_i, t_i+1] lies in one polynomial piece of its spline (the knots are grid
    points), where the spline is the quintic Σ_k s⁽ᵏ⁾(m_i) (t − m_i)ᵏ / k! about the cell's
    midpoint m_i: the same polynomial up to round-off, evaluated with |t − m_i| ≤ h/2. Outside
    the grid the end cells are extended, as the splines are.

    Parameters
    ----------
    times : ndarray, shape (S,)
        The uniform grid.
    splines : sequence of scipy.interpolate.BSpline
        The splines of ``pieces`` equal pieces of the grid, in order, each with values of
        shape (m,).
    """

    def __init__(self, times: np.ndarray, splines: Sequence) -> None:
        cells = times.size - 1
        per = cells // len(splines)
        self.start = float(times[0])
        self.inverse = cells / float(times[-1] - times[0])
        self.mid = mid = 0.5 * (times[:-1] + times[1:])
        width = np.asarray(splines[0](times[:1])).reshape(1, -1).shape[1]
        coeffs = np.empty((cells, width, _DEGREE + 1))
        for p, spline in enumerate(splines):
            cell = slice(p * per, (p + 1) * per)
            coeffs[cell] = _taylor(spline, mid[cell], width, 1.0 / self.inverse)
        self.coeffs = coeffs

    def __call__(self, t: float) -> np.ndarray:
        """The splines' values at one time, shape (m,)."""
        out, ones = np.zeros(self.coeffs.shape[1]), np.ones(self.coeffs.shape[1])
        _linear_and_cell(
            t, _NO_STATE, _NO_MATRIX, self.coeffs, self.mid, self.start, self.inverse, 0, ones, out
        )
        return out


def _taylor(spline, mid: np.ndarray, width: int, h: float) -> np.ndarray:
    """The Taylor coefficients s⁽ᵏ⁾(m) / k! of a quintic spline at the midpoints m of cells
    of width h, shape (cells, width, 6).

    Where the 12 knots around a cell are equally spaced (all but the cells near the ends of
    an interpolating spline) the six B-splines that do not vanish there are the same up to a
    shift, so the coefficients are one 6 × 6 map of six spline coefficients (half the time
    of six evaluations of the spline and its derivatives, which the other cells take).
    """
    knots, coef = spline.t, np.asarray(spline.c).reshape(spline.c.shape[0], width)
    factorial = np.array([math.factorial(k) for k in range(_DEGREE + 1)], dtype=float)
    out = np.empty((mid.size, width, _DEGREE + 1))
    interval = np.clip(np.searchsorted(knots, mid, side="right") - 1, _DEGREE, coef.shape[0] - 1)
    gaps = np.lib.stride_tricks.sliding_window_view(np.diff(knots), 2 * _DEGREE + 1)
    first = np.clip(interval - _DEGREE, 0, gaps.shape[0] - 1)
    uniform = (interval - _DEGREE < gaps.shape[0]) & np.all(
        np.abs(gaps[first] - h) <= 1e-9 * h, axis=1
    )
    uniform &= spline.k == _DEGREE  # the map is of quintic B-splines
    # the six B-splines of uniform knots about the middle interval, at its midpoint
    basis = BSpline(h * np.arange(-_DEGREE, _DEGREE + 2), np.eye(_DEGREE + 1), _DEGREE)
    weights = np.stack([basis(0.5 * h, nu=k) / factorial[k] for k in range(_DEGREE + 1)])
    _uniform_cells(np.ascontiguousarray(coef), first, weights, np.flatnonzero(uniform), out)
    rest = np.flatnonzero(~uniform)
    for k in range(_DEGREE + 1):
        out[rest, :, k] = (
            np.asarray(spline(mid[rest], nu=k)).reshape(rest.size, width) / factorial[k]
        )
    return out


@njit
def _uniform_cells(coef, first, weights, rows, out):  # pragma: no cover
    """out[i, c, k] = Σ_r weights[k, r] coef[first[i] + r, c] for the cells i in ``rows``
    (compiled: numpy's batched matmul took 10 ms for 20,000 cells of 7 columns at load 4,
    86 ms as one product in OpenBLAS, whose threads spin on a busy machine; this 5 ms)."""
    for i in rows:
        for c in range(coef.shape[1]):
            for k in range(weights.shape[0]):
                total = 0.0
                for r in range(weights.shape[1]):
                    total += weights[k, r] * coef[first[i] + r, c]
                out[i, c, k] = total


@njit
def _link_rows(matrix, minv, dq, dv, acc, vel, out):  # pragma: no cover
    """out = ∂f/∂x of a linear plant: ``matrix``, whose rows acc:acc + n (those of q̈) hold
    ∂τ/∂x, with those rows replaced by M⁻¹ ∂τ/∂x plus ABA's ∂q̈/∂q and ∂q̈/∂q̇ in the
    columns of q (0:n) and of q̇ (vel:vel + n)."""
    dim, n = matrix.shape[0], minv.shape[0]
    for i in range(dim):
        for j in range(dim):
            out[i, j] = matrix[i, j]
    for i in range(n):
        for j in range(dim):
            total = 0.0
            for k in range(n):
                total += minv[i, k] * matrix[acc + k, j]
            out[acc + i, j] = total
        for j in range(n):
            out[acc + i, j] += dq[i, j]
            out[acc + i, vel + j] += dv[i, j]


_NO_STATE = np.zeros(0)
_NO_MATRIX = np.zeros((0, 0))
_Function = Callable[[float, np.ndarray], np.ndarray]  # f(τ, x) or ∂f/∂x(τ, x)


@njit
def _linear_and_cell(t, x, matrix, coeffs, mid, start, inv, first, weight, out):  # pragma: no cover
    """out = matrix @ x, plus the polynomials of the cell of t times ``weight`` in
    out[first:] (zeroed there when the matrix has no rows).

    One compiled call per evaluation of f, where numpy's would be a few, each about a
    microsecond of overhead on 28 values; ``out`` is the caller's, as an array made here
    would cost its boxing on every call.
    """
    cells, width, terms = coeffs.shape
    cell = min(max(math.floor((t - start) * inv), 0), cells - 1)
    s = t - mid[cell]
    for i in range(matrix.shape[0]):
        total = 0.0
        for j in range(x.size):
            total += matrix[i, j] * x[j]
        out[i] = total
    for i in range(width):
        value = coeffs[cell, i, terms - 1]
        for k in range(terms - 2, -1, -1):  # Horner, about the cell's midpoint
            value = value * s + coeffs[cell, i, k]
        out[first + i] += value * weight[i]


class PlantDynamics:
    """x' = f(τ, x) of the elastic or rigid plant, and ∂f/∂x, under a drive d(τ).

    The drive is the torque that does not depend on the state: the feed-forward u free of
    Coulomb friction, plus Kp x_d + Kd ẋ_d of the PD's desired motor position and velocity
    (the link ones for the rigid model) when closed loop; it acts on the motors (on the
    links for the rigid model), with −Kp x − Kd ẋ of the PD in the state's linear terms.

    Parameters
    ----------
    plant : ElasticRobot
        The robot simulated.
    model : {"elastic", "rigid"}
    gains : ndarray, shape (2, n)
        The PD gains (Kp, Kd); zeros open loop.
    width : float
        Width w of the smoothed Coulomb friction Fc tanh(v / w).
    drive : callable
        d(τ), shape (n,), at one time (a :class:`GridPolynomials`).
    friction : callable, optional
        The feed-forward's Coulomb friction at one time, shape (n,), beside the drive.
    report : callable, optional
        Called with the time at every evaluation of f (progress).
    """

    def __init__(
        self,
        plant: ElasticRobot,
        model: str,
        gains: np.ndarray,
        width: float,
        drive,
        friction=None,
        report=None,
    ) -> None:
        n = plant.dof
        self.n, self.width, self.rigid = n, width, model == "rigid"
        self.drive, self.friction, self.report = drive, friction, report
        self.pmodel = plant_model(plant, armature=self.rigid)
        self.data = self.pmodel.createData()
        kp, kd = gains
        fq, ft, jm = plant.link_friction, plant.motor_friction, plant.rotor_inertia
        self.inverse_j = 1.0 / jm
        eye = np.eye(n)
        if self.rigid:
            self.dim = 2 * n
            self.vel = self.acc = self.driven = slice(n, 2 * n)  # q̇, the rows of q̈
            # q̇, and the link torque's linear terms: −Kp q − (Kd + Fq + Fθ) q̇
            self.matrix = np.block(
                [[np.zeros((n, n)), eye], [-np.diag(kp), -np.diag(kd + fq + ft)]]
            )
            self.link_coulomb = plant.link_coulomb + plant.motor_coulomb
            self.motor_coulomb = np.zeros(n)
            self.spring = None
            self.weights = np.ones(n)
        else:
            self.dim = 4 * n
            self.vel = self.acc = slice(2 * n, 3 * n)
            self.driven = slice(3 * n, 4 * n)  # the rows of θ̈
            linear = plant.compliance_degree == 1
            k = plant.stiffness if linear else np.zeros(n)
            d = plant.damping
            # the joint torque K (θ − q) + D (θ̇ − q̇), the linear spring's part
            joint = np.hstack([-np.diag(k), np.diag(k), -np.diag(d), np.diag(d)])
            motor = -joint
            motor[:, n : 2 * n] -= np.diag(kp)
            motor[:, 3 * n :] -= np.diag(kd + ft)
            link = joint.copy()
            link[:, 2 * n : 3 * n] -= np.diag(fq)
            velocities = np.hstack([np.zeros((2 * n, 2 * n)), np.eye(2 * n)])
            self.matrix = np.vstack([velocities, link, motor / jm[:, None]])
            self.link_coulomb, self.motor_coulomb = plant.link_coulomb, plant.motor_coulomb
            self.spring = None if linear else plant.compliance
            self.weights = self.inverse_j  # θ̈ takes d(τ) / J
        self.has_link_coulomb = bool(np.any(self.link_coulomb))
        self.has_motor_coulomb = bool(np.any(self.motor_coulomb))
        self.nonlinear = (
            self.spring is not None
            or friction is not None
            or self.has_link_coulomb
            or self.has_motor_coulomb
        )
        self.diag = np.arange(n)
        self.grid = self.drive if isinstance(self.drive, GridPolynomials) else None
        self.first = self.driven.start
        #: f and ∂f/∂x as the integrators call them: :meth:`rhs` and :meth:`jac`, or the
        #: same arithmetic in closures where the drive is a GridPolynomials and f is linear
        #: but for ABA (see :meth:`_grid_functions`).
        self.fun: _Function = self.rhs
        self.fun_jac: _Function = self.jac
        if self.grid is not None and not self.nonlinear:
            self.fun, self.fun_jac = self._grid_functions(self.grid)

    def _grid_functions(self, grid: GridPolynomials) -> tuple[_Function, _Function]:
        """:meth:`rhs` and :meth:`jac` of a linear plant under a GridPolynomials drive, as
        closures, without the methods' look-ups and branches.

        f is the same two calls, bit for bit (0.8 µs of CPU, 12 %, less per call on the
        10 s Panda tour, ~16,000 calls); ∂f/∂x puts M⁻¹ ∂τ/∂x, with ∂τ/∂x the constant
        link rows of the linear terms, and ABA's derivatives in one compiled call instead
        of five numpy operations (21 → 13 µs of CPU, ~1,100 calls), equal up to round-off.
        """
        report, n, dim, acc, vel = self.report, self.n, self.dim, self.acc, self.vel
        matrix, coeffs, mid = self.matrix, grid.coeffs, grid.mid
        start, inverse, first, weights = grid.start, grid.inverse, self.first, self.weights
        model, data, aba, derivatives = self.pmodel, self.data, pin.aba, pin.computeABADerivatives
        kernel, rows, empty = _linear_and_cell.dispatcher, _link_rows.dispatcher, np.empty

        def rhs(t: float, x: np.ndarray) -> np.ndarray:
            if report is not None:
                report(t)
            out = empty(dim)
            kernel(t, x, matrix, coeffs, mid, start, inverse, first, weights, out)
            out[acc] = aba(model, data, x[:n], x[vel], out[acc])
            return out

        def jac(t: float, x: np.ndarray) -> np.ndarray:
            torques, out = empty(dim), empty((dim, dim))
            kernel(t, x, matrix, coeffs, mid, start, inverse, first, weights, torques)
            dq, dv, minv = derivatives(model, data, x[:n], x[vel], torques[acc])
            rows(matrix, minv, dq, dv, acc.start, vel.start, out)
            return out

        return rhs, jac

    def _torques(self, t: float, x: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """(f with the link torque, ABA's input, in the rows of q̈; the nonlinear spring's
        torque or None)."""
        grid = self.grid
        if grid is None:
            out = self.matrix.dot(x)
            out[self.driven] += self.drive(t) * self.weights
        else:
            out = np.empty(self.dim)
            _linear_and_cell(
                t,
                x,
                self.matrix,
                grid.coeffs,
                grid.mid,
                grid.start,
                grid.inverse,
                self.first,
                self.weights,
                out,
            )
        if not self.nonlinear:
            return out, None
        n, spring = self.n, None
        tau = out[self.acc]  # views: the terms below add to out
        if self.rigid:
            if self.friction is not None:
                tau += self.friction(t)
        else:
            motor = out[3 * n :]
            if self.spring is not None:
                spring = spring_torque(self.spring, x[n : 2 * n] - x[:n])
                tau += spring
                motor -= spring * self.inverse_j
            if self.has_motor_coulomb:
                w = x[3 * n :]
                motor -= self.motor_coulomb * np.tanh(w / self.width) * self.inverse_j
            if self.friction is not None:
                motor += self.friction(t) * self.inverse_j
        if self.has_link_coulomb:
            tau -= self.link_coulomb * np.tanh(x[self.vel] / self.width)
        return out, spring

    def rhs(self, t: float, x: np.ndarray) -> np.ndarray:
        """f(τ, x), shape (N,)."""
        if self.report is not None:
            self.report(t)
        out, _ = self._torques(t, x)
        acc = self.acc
        out[acc] = pin.aba(self.pmodel, self.data, x[: self.n], x[self.vel], out[acc])
        return out

    def jac(self, t: float, x: np.ndarray) -> np.ndarray:
        """∂f/∂x, shape (N, N)."""
        n, diag = self.n, self.diag
        torques, spring = self._torques(t, x)
        out = self.matrix.copy()  # the linear rows; those of q̈ hold ∂τ/∂x until replaced
        dtau = out[self.acc]
        if spring is not None and self.spring is not None:
            # dτ/dδ = 1 / φ'(τ) of φ(τ) = c1 τ + c3 τ³ + c5 τ⁵
            c, t2 = self.spring, spring * spring
            slope = 1.0 / (c[:, 0] + t2 * (3.0 * c[:, 1] + 5.0 * c[:, 2] * t2))
            dtau[diag, diag] -= slope
            dtau[diag, n + diag] += slope
            out[3 * n + diag, diag] += slope * self.inverse_j
            out[3 * n + diag, n + diag] -= slope * self.inverse_j
        if self.has_motor_coulomb:  # elastic only: the rigid model's is on the link
            sech2 = 1.0 - np.tanh(x[3 * n :] / self.width) ** 2
            slope = self.motor_coulomb * sech2 / self.width
            out[3 * n + diag, 3 * n + diag] -= slope * self.inverse_j
        if self.has_link_coulomb:
            sech2 = 1.0 - np.tanh(x[self.vel] / self.width) ** 2
            dtau[diag, diag + self.vel.start] -= self.link_coulomb * sech2 / self.width
        tau = torques[self.acc]
        dq, dv, minv = pin.computeABADerivatives(self.pmodel, self.data, x[:n], x[self.vel], tau)
        rows = minv.dot(dtau)
        rows[:, :n] += dq
        rows[:, self.vel] += dv
        out[self.acc] = rows
        return out
