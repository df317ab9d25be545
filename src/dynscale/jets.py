"""Dynamics jets: inverse dynamics and its time derivatives along a trajectory.

A Taylor-mode recursive Newton-Euler over a :class:`~dynscale.model.KinematicTree`, compiled
with numba: one kernel loops over blocks of :data:`LANES` samples and, for each, runs the
textbook forward and backward passes on jets. Spatial vectors have rows [linear, angular],
in joint frames (Pinocchio's convention: a joint frame is placed in its parent's by
``jointPlacement * exp(S q)``).

Implementation notes:

* jets are held in normalized Taylor coefficients, ``x[k] = x^(k) / k!``: the product of two
  jets is then a plain Cauchy product ``c[k] = sum_j a[j] b[k - j]``, without the binomial
  weights of Leibniz's rule;
* every joint frame is turned by a constant rotation that brings its axis onto z, so that the
  joint rotation ``exp(S q)`` only mixes x and y: one complex jet product with the jet of
  ``exp(-i q)``, computed once per joint and block and reused, conjugated, in the backward
  pass;
* link forces use the Newton-Euler equations at the centre of mass (two jet cross products);
* the jets have :data:`ORDER` coefficients, a compile-time constant: each primitive is one
  loop over the lanes with its orders and Cauchy terms unrolled inside (the same sums in
  the same order as loops over the orders, so the same bits);
* the gravity pass (at rest) carries the gravity acceleration only, three rows per joint;
* the kernel is compiled on first use and cached on disk, with a one-line notice on a
  terminal while it compiles (see :mod:`dynscale._numba`).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from ._numba import COMPILE_NOTICE as COMPILE_NOTICE  # where it was before ``_numba``
from ._numba import njit, run_chunks
from .errors import InputError
from .model import ElasticRobot, KinematicTree

__all__ = ["DynamicsJets", "dynamics_jets"]


def _skew(axis: np.ndarray) -> np.ndarray:
    x, y, z = axis
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _align_z(axis: np.ndarray) -> np.ndarray:
    """A rotation Q with ``Q e_z = axis`` (exactly the identity when the axis is e_z)."""
    a = np.asarray(axis, dtype=float)
    v = np.array([-a[1], a[0], 0.0])  # e_z × a
    s = float(np.linalg.norm(v))
    if s == 0.0:
        return np.eye(3) if a[2] > 0 else np.diag([1.0, -1.0, -1.0])
    k = _skew(v / s)
    return np.eye(3) + s * k + (1.0 - a[2]) * (k @ k)


@dataclass(frozen=True, eq=False)
class _Plan:
    """The arrays of a tree in the z-aligned joint frames, as the kernel takes them."""

    parent: np.ndarray  # (n,) int64
    prismatic: np.ndarray  # (n,) bool
    rot_t: np.ndarray  # (n, 3, 3) C^T: a parent vector in the child frame (before exp(S q))
    translation: np.ndarray  # (n, 3) p: the child origin in the parent frame (at q = 0)
    mass: np.ndarray  # (n,)
    com: np.ndarray  # (n, 3)
    inertia: np.ndarray  # (n, 3, 3) about the centre of mass


_PLANS: weakref.WeakKeyDictionary[KinematicTree, _Plan] = weakref.WeakKeyDictionary()


def _plan(tree: KinematicTree) -> _Plan:
    plan = _PLANS.get(tree)
    if plan is None:
        plan = _PLANS[tree] = _make_plan(tree)
    return plan


def _make_plan(tree: KinematicTree) -> _Plan:
    n = tree.dof
    align = [_align_z(tree.axis[i]) for i in range(n)]
    rot_t = np.empty((n, 3, 3))
    translation = np.empty((n, 3))
    com = np.empty((n, 3))
    inertia = np.empty((n, 3, 3))
    for i in range(n):
        j = tree.parent[i]
        qp = np.eye(3) if j < 0 else align[j]
        rot_t[i] = (qp.T @ tree.rotation[i] @ align[i]).T
        translation[i] = qp.T @ tree.translation[i]
        com[i] = align[i].T @ tree.com[i]
        inertia[i] = align[i].T @ tree.inertia[i] @ align[i]
    return _Plan(
        parent=np.array(tree.parent, dtype=np.int64),
        prismatic=np.array(tree.prismatic, dtype=np.bool_),
        rot_t=rot_t,
        translation=translation,
        mass=np.array(tree.mass, dtype=float),
        com=com,
        inertia=inertia,
    )


# -- jet primitives -------------------------------------------------------------------------
# A jet of a vector is an array (orders, components, lanes) in normalized coefficients; the
# lanes are samples, processed together: the innermost loops run over contiguous data, which
# the compiler vectorizes.

#: Samples per block (a compile-time constant of the kernel).
LANES = 32
#: Taylor coefficients of every jet (a compile-time constant of the kernel): τ, τ̇, τ̈ from q
#: and its first four derivatives.
ORDER = 3

# Each primitive runs one loop over the lanes, the orders and the terms of its Cauchy
# products unrolled inside it (ORDER is a constant): one vectorized loop per call instead of
# one per order and term, whose set-up cost more than their four vectors of work. Every
# value is summed in the same order as by the textbook loops (k outer, j inner, from 0.0).


@njit(inline="always")
def _cis(q, re, im):
    """Jet (re, im) of ``exp(-i q)`` from the jet q.

    From ``u' = -i q' u``: ``(k+1) u[k+1] = -i sum_j (j+1) q[j+1] u[k-j]``.
    """
    for ln in range(LANES):
        re[0, ln] = np.cos(q[0, ln])
        im[0, ln] = -np.sin(q[0, ln])
    for ln in range(LANES):
        for k in range(ORDER - 1):
            r = 0.0
            m = 0.0
            for j in range(k + 1):
                w = (j + 1) * q[j + 1, ln]
                r += w * im[k - j, ln]
                m += w * re[k - j, ln]
            re[k + 1, ln] = r / (k + 1)
            im[k + 1, ln] = m / -(k + 1)


@njit(inline="always")
def _rotate(x, col, re, im, sign):
    """Multiply ``x[:, col] + i x[:, col+1]`` by the complex jet ``re + i sign im``, in place
    (the highest order first: order k reads the orders up to k only)."""
    for ln in range(LANES):
        for k in range(ORDER - 1, -1, -1):
            t0 = 0.0
            t1 = 0.0
            for j in range(k + 1):
                xr = x[k - j, col, ln]
                xi = x[k - j, col + 1, ln]
                u = sign * im[j, ln]
                t0 += re[j, ln] * xr - u * xi
                t1 += re[j, ln] * xi + u * xr
            x[k, col, ln] = t0
            x[k, col + 1, ln] = t1


@njit(inline="always")
def _cross_add(a, ca, b, cb, out, co):
    """``out[:, co:co+3] += a[:, ca:ca+3] × b[:, cb:cb+3]``, a jet product (``out``'s
    columns apart from ``b``'s)."""
    for ln in range(LANES):
        for k in range(ORDER):
            o0, o1, o2 = out[k, co, ln], out[k, co + 1, ln], out[k, co + 2, ln]
            for j in range(k + 1):
                a0, a1, a2 = a[j, ca, ln], a[j, ca + 1, ln], a[j, ca + 2, ln]
                b0, b1, b2 = b[k - j, cb, ln], b[k - j, cb + 1, ln], b[k - j, cb + 2, ln]
                o0 += a1 * b2 - a2 * b1
                o1 += a2 * b0 - a0 * b2
                o2 += a0 * b1 - a1 * b0
            out[k, co, ln], out[k, co + 1, ln], out[k, co + 2, ln] = o0, o1, o2


@njit(inline="always")
def _ez_cross_add(s, x, col, out, co, sign):
    """``out[:, co:co+2] += sign * (x[:, col:col+3] × e_z s)`` for the scalar jet s
    (``out``'s columns apart from ``x``'s)."""
    for ln in range(LANES):
        for k in range(ORDER):
            o0, o1 = out[k, co, ln], out[k, co + 1, ln]
            for j in range(k + 1):
                w = sign * s[k - j, ln]
                o0 += x[j, col + 1, ln] * w
                o1 -= x[j, col, ln] * w
            out[k, co, ln], out[k, co + 1, ln] = o0, o1


# -- the kernel ------------------------------------------------------------------------------


#: Samples of one task on a thread of its own (see _numba.run_chunks), a multiple of LANES.
CHUNK_SAMPLES = 64 * LANES


@njit(nogil=True)
def _rnea_kernel(
    parent, prismatic, rot_t, trans, mass, com, inertia, q, dq, ddq, base, gravity, out,
    first, last,
):  # fmt: skip
    """Torque jets ``out`` (passes, ORDER, S, n) of the dynamic pass and of a gravity pass, at
    the samples ``first:last`` (``first`` a multiple of :data:`LANES`; each block of
    samples is computed alone, so chunks may run on threads of their own, the GIL released).

    q, dq, ddq are (ORDER, S, n) raw derivatives; base the linear base acceleration of the
    dynamic pass, raw derivatives (ORDER, 1 or S, 3); gravity the linear base acceleration of
    the pass at rest, (3,), used when out has two passes.
    """
    passes, _, _, n = out.shape
    order = ORDER
    lanes = LANES
    fac = np.empty(order)
    fac[0] = 1.0
    for k in range(1, order):
        fac[k] = fac[k - 1] * k
    qn = np.empty((n, order, lanes))
    dqn = np.empty((n, order, lanes))
    ddqn = np.empty((n, order, lanes))
    ure = np.empty((n, order, lanes))
    uim = np.empty((n, order, lanes))
    va = np.empty((n, order, 12, lanes))  # [v_lin, w, a_lin, a_ang]
    g = np.empty((n, order, 3, lanes))  # gravity acceleration of the pass at rest
    f = np.empty((n, passes, order, 6, lanes))  # link forces [lin, ang]
    nb = np.empty((order, 12, lanes))  # Newton-Euler work rows [v_c, I_c w, acc, I_c a_ang]
    for s0 in range(first, last, lanes):
        valid = min(lanes, last - s0)
        # -- forward: velocities, accelerations and link forces --
        for i in range(n):
            for k in range(order):
                w = 1.0 / fac[k]
                for ln in range(lanes):
                    sl = s0 + min(ln, valid - 1)  # a short last block repeats its last sample
                    qn[i, k, ln] = q[k, sl, i] * w
                    dqn[i, k, ln] = dq[k, sl, i] * w
                    ddqn[i, k, ln] = ddq[k, sl, i] * w
            if not prismatic[i]:
                _cis(qn[i], ure[i], uim[i])
            x = va[i]
            gi = g[i]
            c = rot_t[i]
            c00, c01, c02 = c[0, 0], c[0, 1], c[0, 2]
            c10, c11, c12 = c[1, 0], c[1, 1], c[1, 2]
            c20, c21, c22 = c[2, 0], c[2, 1], c[2, 2]
            p0, p1, p2 = trans[i, 0], trans[i, 1], trans[i, 2]
            j = parent[i]
            if j < 0:
                # The base does not move: the parent velocity is 0, so is v × S q̇.
                x[:, :, :] = 0.0
                gi[:, :, :] = 0.0
                for k in range(order):
                    for ln in range(lanes):
                        sb = 0 if base.shape[1] == 1 else s0 + min(ln, valid - 1)
                        b0, b1, b2 = base[k, sb, 0], base[k, sb, 1], base[k, sb, 2]
                        x[k, 6, ln] = (c00 * b0 + c01 * b1 + c02 * b2) / fac[k]
                        x[k, 7, ln] = (c10 * b0 + c11 * b1 + c12 * b2) / fac[k]
                        x[k, 8, ln] = (c20 * b0 + c21 * b1 + c22 * b2) / fac[k]
                if passes > 1:
                    g0, g1, g2 = gravity[0], gravity[1], gravity[2]
                    for ln in range(lanes):
                        gi[0, 0, ln] = c00 * g0 + c01 * g1 + c02 * g2
                        gi[0, 1, ln] = c10 * g0 + c11 * g1 + c12 * g2
                        gi[0, 2, ln] = c20 * g0 + c21 * g1 + c22 * g2
            else:
                xp = va[j]
                gp = g[j]
                for k in range(order):
                    for h in range(0, 12, 6):
                        for ln in range(lanes):
                            # C^T (v + w × p), C^T w
                            w0, w1, w2 = xp[k, h + 3, ln], xp[k, h + 4, ln], xp[k, h + 5, ln]
                            l0 = xp[k, h, ln] + w1 * p2 - w2 * p1
                            l1 = xp[k, h + 1, ln] + w2 * p0 - w0 * p2
                            l2 = xp[k, h + 2, ln] + w0 * p1 - w1 * p0
                            x[k, h, ln] = c00 * l0 + c01 * l1 + c02 * l2
                            x[k, h + 1, ln] = c10 * l0 + c11 * l1 + c12 * l2
                            x[k, h + 2, ln] = c20 * l0 + c21 * l1 + c22 * l2
                            x[k, h + 3, ln] = c00 * w0 + c01 * w1 + c02 * w2
                            x[k, h + 4, ln] = c10 * w0 + c11 * w1 + c12 * w2
                            x[k, h + 5, ln] = c20 * w0 + c21 * w1 + c22 * w2
                    if passes > 1:
                        for ln in range(lanes):
                            g0, g1, g2 = gp[k, 0, ln], gp[k, 1, ln], gp[k, 2, ln]
                            gi[k, 0, ln] = c00 * g0 + c01 * g1 + c02 * g2
                            gi[k, 1, ln] = c10 * g0 + c11 * g1 + c12 * g2
                            gi[k, 2, ln] = c20 * g0 + c21 * g1 + c22 * g2
                if prismatic[i]:
                    # Translation p + C e_z q: lin += (C^T w) × e_z q, for v and a.
                    _ez_cross_add(qn[i], x, 3, x, 0, 1.0)
                    _ez_cross_add(qn[i], x, 9, x, 6, 1.0)
            if not prismatic[i]:
                for col in range(0, 12, 3):
                    _rotate(x, col, ure[i], uim[i], 1.0)
                if passes > 1:
                    _rotate(gi, 0, ure[i], uim[i], 1.0)
            if prismatic[i]:
                for k in range(order):
                    for ln in range(lanes):
                        x[k, 2, ln] += dqn[i, k, ln]
                        x[k, 8, ln] += ddqn[i, k, ln]
                if j >= 0:
                    _ez_cross_add(dqn[i], x, 3, x, 6, 1.0)  # a_lin += w × e_z q̇
            else:
                for k in range(order):
                    for ln in range(lanes):
                        x[k, 5, ln] += dqn[i, k, ln]
                        x[k, 11, ln] += ddqn[i, k, ln]
                if j >= 0:
                    _ez_cross_add(dqn[i], x, 0, x, 6, 1.0)  # a += v × e_z q̇
                    _ez_cross_add(dqn[i], x, 3, x, 9, 1.0)
            # Newton-Euler at the centre of mass cm, with v_c = v_lin + w × cm:
            # f_lin = m (a_lin + a_ang × cm + w × v_c), f_ang = I_c a_ang + w × I_c w + cm × f_lin.
            m0, m1, m2 = com[i, 0], com[i, 1], com[i, 2]
            ic = inertia[i]
            i00, i01, i02 = ic[0, 0], ic[0, 1], ic[0, 2]
            i10, i11, i12 = ic[1, 0], ic[1, 1], ic[1, 2]
            i20, i21, i22 = ic[2, 0], ic[2, 1], ic[2, 2]
            m = mass[i]
            for k in range(order):
                for ln in range(lanes):
                    w0, w1, w2 = x[k, 3, ln], x[k, 4, ln], x[k, 5, ln]
                    b0, b1, b2 = x[k, 9, ln], x[k, 10, ln], x[k, 11, ln]
                    nb[k, 0, ln] = x[k, 0, ln] + w1 * m2 - w2 * m1
                    nb[k, 1, ln] = x[k, 1, ln] + w2 * m0 - w0 * m2
                    nb[k, 2, ln] = x[k, 2, ln] + w0 * m1 - w1 * m0
                    nb[k, 3, ln] = i00 * w0 + i01 * w1 + i02 * w2
                    nb[k, 4, ln] = i10 * w0 + i11 * w1 + i12 * w2
                    nb[k, 5, ln] = i20 * w0 + i21 * w1 + i22 * w2
                    nb[k, 6, ln] = x[k, 6, ln] + b1 * m2 - b2 * m1
                    nb[k, 7, ln] = x[k, 7, ln] + b2 * m0 - b0 * m2
                    nb[k, 8, ln] = x[k, 8, ln] + b0 * m1 - b1 * m0
                    nb[k, 9, ln] = i00 * b0 + i01 * b1 + i02 * b2
                    nb[k, 10, ln] = i10 * b0 + i11 * b1 + i12 * b2
                    nb[k, 11, ln] = i20 * b0 + i21 * b1 + i22 * b2
            _cross_add(x, 3, nb, 0, nb, 6)  # acc += w × v_c
            _cross_add(x, 3, nb, 3, nb, 9)  # I_c a_ang += w × I_c w
            fi = f[i, 0]
            for k in range(order):
                for ln in range(lanes):
                    l0, l1, l2 = m * nb[k, 6, ln], m * nb[k, 7, ln], m * nb[k, 8, ln]
                    fi[k, 0, ln] = l0
                    fi[k, 1, ln] = l1
                    fi[k, 2, ln] = l2
                    fi[k, 3, ln] = nb[k, 9, ln] + m1 * l2 - m2 * l1
                    fi[k, 4, ln] = nb[k, 10, ln] + m2 * l0 - m0 * l2
                    fi[k, 5, ln] = nb[k, 11, ln] + m0 * l1 - m1 * l0
            if passes > 1:
                fg = f[i, 1]
                for k in range(order):
                    for ln in range(lanes):
                        l0, l1, l2 = m * gi[k, 0, ln], m * gi[k, 1, ln], m * gi[k, 2, ln]
                        fg[k, 0, ln] = l0
                        fg[k, 1, ln] = l1
                        fg[k, 2, ln] = l2
                        fg[k, 3, ln] = m1 * l2 - m2 * l1
                        fg[k, 4, ln] = m2 * l0 - m0 * l2
                        fg[k, 5, ln] = m0 * l1 - m1 * l0
        # -- backward: project and accumulate the forces towards the base --
        for i in range(n - 1, -1, -1):
            row = 2 if prismatic[i] else 5
            j = parent[i]
            c = rot_t[i]
            c00, c01, c02 = c[0, 0], c[0, 1], c[0, 2]
            c10, c11, c12 = c[1, 0], c[1, 1], c[1, 2]
            c20, c21, c22 = c[2, 0], c[2, 1], c[2, 2]
            p0, p1, p2 = trans[i, 0], trans[i, 1], trans[i, 2]
            for h in range(passes):
                fi = f[i, h]
                for k in range(order):
                    for ln in range(valid):
                        out[h, k, s0 + ln, i] = fi[k, row, ln] * fac[k]
                if j < 0:
                    continue
                if prismatic[i]:
                    # Translation p + C e_z q: f_ang += e_z q × f_lin = -(f_lin × e_z q).
                    _ez_cross_add(qn[i], fi, 0, fi, 3, -1.0)
                else:
                    _rotate(fi, 0, ure[i], uim[i], -1.0)
                    _rotate(fi, 3, ure[i], uim[i], -1.0)
                # Parent force: [C f_lin, p × C f_lin + C f_ang].
                fp = f[j, h]
                for k in range(order):
                    for ln in range(lanes):
                        f0, f1, f2 = fi[k, 0, ln], fi[k, 1, ln], fi[k, 2, ln]
                        t0, t1, t2 = fi[k, 3, ln], fi[k, 4, ln], fi[k, 5, ln]
                        l0 = c00 * f0 + c10 * f1 + c20 * f2
                        l1 = c01 * f0 + c11 * f1 + c21 * f2
                        l2 = c02 * f0 + c12 * f1 + c22 * f2
                        fp[k, 0, ln] += l0
                        fp[k, 1, ln] += l1
                        fp[k, 2, ln] += l2
                        fp[k, 3, ln] += c00 * t0 + c10 * t1 + c20 * t2 + p1 * l2 - p2 * l1
                        fp[k, 4, ln] += c01 * t0 + c11 * t1 + c21 * t2 + p2 * l0 - p0 * l2
                        fp[k, 5, ln] += c02 * t0 + c12 * t1 + c22 * t2 + p0 * l1 - p1 * l0


def _run(
    tree: KinematicTree,
    q: np.ndarray,
    dq: np.ndarray,
    ddq: np.ndarray,
    base: np.ndarray,
    gravity: np.ndarray | None,
) -> np.ndarray:
    """Torque jets (passes, ORDER, S, n) of the dynamic pass and, optionally, a gravity pass.

    base is the linear base acceleration of the dynamic pass, (3,) or an (ORDER, S, 3) jet;
    gravity the linear base acceleration of an extra pass at rest (3,), or None.
    """
    plan = _plan(tree)
    order, samples, n = q.shape
    passes = 1 if gravity is None else 2
    if base.ndim == 1:
        b = np.zeros((order, 1, 3))
        b[0, 0] = base
    else:
        b = np.ascontiguousarray(np.broadcast_to(base, (order, samples, 3)), dtype=float)
    g = np.zeros(3) if gravity is None else np.ascontiguousarray(gravity, dtype=float)
    out = np.empty((passes, order, samples, n))
    q, dq, ddq = (np.ascontiguousarray(x, dtype=float) for x in (q, dq, ddq))
    tree_arrays = (plan.parent, plan.prismatic, plan.rot_t, plan.translation)
    link_arrays = (plan.mass, plan.com, plan.inertia)
    args = (*tree_arrays, *link_arrays, q, dq, ddq, b, g, out)
    run_chunks(_rnea_kernel, args, samples, CHUNK_SAMPLES)
    return out


@dataclass(frozen=True, eq=False)
class DynamicsJets:
    """Rigid link-side torques and their time derivatives along a trajectory.

    Attributes
    ----------
    inertial : ndarray, shape (3, S, n)
        τ = M(q) q̈ + c(q, q̇) (no gravity, no friction) and its first two time
        derivatives, N·m.
    gravity : ndarray, shape (3, S, n)
        g(q(t)) and its first two time derivatives, N·m.
    """

    inertial: np.ndarray
    gravity: np.ndarray


def dynamics_jets(robot: ElasticRobot, derivs: np.ndarray) -> DynamicsJets:
    """τ, τ̇, τ̈ and g, ġ, g̈ at all samples in one vectorized pass.

    Parameters
    ----------
    robot : ElasticRobot
    derivs : ndarray, shape (5, S, n)
        q, q̇, q̈, q⁽³⁾, q⁽⁴⁾ at S samples (rows past q⁽⁴⁾ are not read).

    Returns
    -------
    DynamicsJets

    Raises
    ------
    InputError
        When ``derivs`` has fewer than these five rows, or not one column per joint (the
        compiled kernel would read past the array).
    """
    derivs = np.asarray(derivs, dtype=float)
    if derivs.ndim != 3 or derivs.shape[0] < ORDER + 2 or derivs.shape[2] != robot.dof:
        raise InputError(
            f"derivs: expected q and 4 derivatives (5, S, {robot.dof}), got {derivs.shape}"
        )
    # the kernel's jets have ORDER coefficients (a compile-time constant): τ, τ̇, τ̈
    q, dq, ddq = derivs[:ORDER], derivs[1 : ORDER + 1], derivs[2 : ORDER + 2]
    if not np.any(robot.gravity):
        torque = _run(robot.tree, q, dq, ddq, np.zeros(3), None)[0]
        return DynamicsJets(inertial=torque, gravity=np.zeros_like(torque))
    # The gravity pass (at rest) rides along with the inertial one (no base acceleration).
    both = _run(robot.tree, q, dq, ddq, np.zeros(3), -np.asarray(robot.gravity, dtype=float))
    return DynamicsJets(inertial=both[0], gravity=both[1])
