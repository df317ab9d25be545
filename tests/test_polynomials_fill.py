"""The compiled fill of the λ-coefficients (issue 20): the bits of the numpy formulas it
replaced, round-off cleaning included, for every friction case and both models.

The oracle is the numpy code of the module's formulas, term by term, as dynscale computed
them before the fill was one compiled pass: a changed order of a sum, a fused multiply-add
or a tolerance one ulp off changes a coefficient's bits, and fails here.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import dynscale as ds
from dynscale import polynomials
from dynscale.errors import InputError
from dynscale.jets import DynamicsJets
from dynscale.polynomials import empty_polynomials, fill_polynomials


def _numpy_tols(derivs: np.ndarray, c_tau: float, c_grav: float):
    v1, v2, v3, v4 = np.abs(derivs[1:5]).sum(axis=-1)
    e = np.stack(
        [
            np.ones_like(v1),
            v1,
            v2 + v1 * v1,
            v3 + 3.0 * v2 * v1 + v1 * v1 * v1,
            v4 + 4.0 * v3 * v1 + 3.0 * v2 * v2 + 6.0 * v2 * v1 * v1 + v1 * v1 * v1 * v1,
        ]
    )
    return c_tau * e[2:5], c_grav * e[:3]


def _numpy_fill(robot, derivs, tau, grav, model):
    """The coefficients by numpy, plane by plane (the code the kernel replaced)."""
    c_tau, c_grav = polynomials._tol_scales(robot, polynomials._reach(robot))
    tol_tau, tol_grav = _numpy_tols(derivs, c_tau, c_grav)
    tau = np.where(np.abs(tau) <= tol_tau[..., None], 0.0, tau)
    grav = np.where(np.abs(grav) <= tol_grav[..., None], 0.0, grav)
    out = empty_polynomials(derivs.shape[1], robot.dof, model)
    k_inv = robot.inverse_stiffness
    jm, fq, ft = robot.rotor_inertia, robot.link_friction, robot.motor_friction
    q1, q2, q3 = derivs[1], derivs[2], derivs[3]
    has_fq, has_ft = bool(np.any(fq)), bool(np.any(ft))
    torque, velocity = out.torque, out.motor_velocity
    torque[..., 0] = grav[0]
    if model == "elastic":
        if has_fq or has_ft:
            torque[..., 1] = (fq + ft) * q1 + ft * k_inv * grav[1]
        u2 = torque[..., 2]
        np.multiply(jm, q2, out=u2)
        np.add(tau[0], u2, out=u2)
        u2 += (jm * k_inv) * grav[2]
        if has_fq and has_ft:
            u2 += (ft * k_inv * fq) * q2
        if has_fq or has_ft:
            torque[..., 3] = ft * k_inv * tau[1] + jm * k_inv * fq * q3
        np.multiply(jm * k_inv, tau[2], out=torque[..., 4])
        np.multiply(k_inv, grav[1], out=velocity[..., 1])
        np.add(q1, velocity[..., 1], out=velocity[..., 1])
        if has_fq:
            velocity[..., 2] = k_inv * fq * q2
        np.multiply(k_inv, tau[1], out=velocity[..., 3])
    else:
        if has_fq or has_ft:
            torque[..., 1] = (fq + ft) * q1
        np.multiply(jm, q2, out=torque[..., 2])
        np.add(tau[0], torque[..., 2], out=torque[..., 2])
        velocity[..., 1] = q1
    transmission = out.transmission_torque
    transmission[..., 0] = grav[0]
    if has_fq:
        transmission[..., 1] = fq * q1
    transmission[..., 2] = tau[0]
    if model != "rigid":
        for h in (0, 1, 2) if has_fq else (0, 2):
            np.multiply(transmission[..., h], k_inv, out=out.deflection[..., h])
    out.link_velocity[..., 1] = q1
    out.link_acceleration[..., 2] = q2
    out.link_jerk[..., 3] = q3
    return out


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    samples=st.integers(1, 40),
    fq=st.sampled_from([0.0, 0.3]),
    ft=st.sampled_from([0.0, 0.2]),
    model=st.sampled_from(["elastic", "rigid"]),
)
def test_fill_has_the_bits_of_the_numpy_formulas(seed, samples, fq, ft, model):
    case = ds.paper_case("I")
    robot = replace(case.robot, link_friction=np.array([fq, 0.0]), motor_friction=np.full(2, ft))
    rng = np.random.default_rng(seed)
    derivs = rng.standard_normal((5, samples, 2)) * 10.0 ** rng.uniform(-3, 3, (5, 1, 2))
    tau, grav = rng.standard_normal((2, 3, samples, 2))
    # a third of the jets within their tolerance (round-off, zeroed), some just above it
    c_tau, c_grav = polynomials._tol_scales(robot, polynomials._reach(robot))
    tol_tau, tol_grav = _numpy_tols(derivs, c_tau, c_grav)
    tiny = rng.random((3, samples, 2)) < 0.3
    tau = np.where(tiny, tol_tau[..., None] * rng.uniform(0.5, 1.5, tau.shape), tau)
    grav = np.where(tiny, tol_grav[..., None] * rng.uniform(0.5, 1.5, grav.shape), grav)
    tau[0, 0, 0] = tol_tau[0, 0]  # exactly at the tolerance: zeroed
    want = _numpy_fill(robot, derivs, tau, grav, model)
    got = empty_polynomials(samples, 2, model)
    fill_polynomials(got, 0, robot, derivs, DynamicsJets(inertial=tau, gravity=grav))
    assert got.transmission_torque[0, 0, 2] == 0.0  # τ at its tolerance: zeroed
    for name in polynomials.NAMES:
        a, b = getattr(got, name), getattr(want, name)
        assert a.shape == b.shape and a.tobytes() == b.tobytes(), name


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), dof=st.sampled_from([1, 2, 7, 8, 9, 16, 17, 128, 129, 300]))
def test_roundoff_tolerances_have_the_bits_of_numpy_sums(seed, dof):
    """The compiled tolerances sum |q⁽ʰ⁾| over the joints in numpy's pairwise order (a
    running sum below 8 joints, 8 running sums to 128, halves above) and form powers as
    products (numpy's SIMD ``pow`` differs from libm's in the last bit on some CPUs): the
    same bits for any number of joints, on any CPU."""
    rng = np.random.default_rng(seed)
    derivs = rng.standard_normal((5, 6, dof)) * 10.0 ** rng.uniform(-6, 6, (5, 6, dof))
    out = np.empty((2, 3, 6))
    polynomials._tols_kernel(derivs, 1.7e-13, 3.1e-12, out)
    tol_tau, tol_grav = _numpy_tols(derivs, 1.7e-13, 3.1e-12)
    assert out[0].tobytes() == tol_tau.tobytes() and out[1].tobytes() == tol_grav.tobytes()


def test_too_few_orders_are_refused_not_read_past():
    """The compiled passes read q⁽⁴⁾ and the jets' second derivatives: fewer orders are
    refused, naming what is short (numpy raised an unnamed error; numba would read on)."""
    case = ds.paper_case("I")
    derivs = case.trajectory.derivatives(np.linspace(0.0, 1.0, 5))
    jets = DynamicsJets(inertial=np.zeros((3, 5, 2)), gravity=np.zeros((3, 5, 2)))
    poly = empty_polynomials(5, 2, "elastic")
    with pytest.raises(InputError, match=r"derivs: expected q and 4 derivatives .* \(4, 5, 2\)"):
        fill_polynomials(poly, 0, case.robot, derivs[:4], jets)
    short = DynamicsJets(inertial=np.zeros((2, 5, 2)), gravity=np.zeros((3, 5, 2)))
    with pytest.raises(InputError, match=r"jets.inertial: expected shape \(3, 5, 2\), got"):
        polynomials.without_roundoff(case.robot, derivs, short)
    assert not poly.torque.any()  # bad input changes nothing
