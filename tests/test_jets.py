"""Dynamics jets and λ-coefficients against independent oracles.

* the planar 2R arm: a sympy Lagrange model (tests/oracles/planar2r.py), jets by the chain rule;
* the UR5, the Panda (fingers locked) and a tree of prismatic and unaligned joints built in
  code: Pinocchio's RNEA, its analytical derivatives and its gravity derivatives; τ̈ and g̈ by an
  8th-order central difference in time of the exact τ̇ and ġ.

The λ-coefficients are checked against the inverse dynamics of the *scaled* trajectory computed
from the oracle at several λ, and recovered from those values by polynomial interpolation, so
the grouping of terms by differential order is tested, not restated.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import dynscale
from dynscale.jets import dynamics_jets
from dynscale.polynomials import lambda_polynomials, polyval
from oracles.planar2r import inverse_dynamics_jets


@dataclass(frozen=True, eq=False)
class Fourier:
    """q_j(t) = c_j + Σ_k a_kj sin(ω_k t + φ_kj): smooth, with exact derivatives of any order."""

    offset: np.ndarray  # (n,)
    amp: np.ndarray  # (m, n)
    omega: np.ndarray  # (m,)
    phase: np.ndarray  # (m, n)
    duration: float = 1.0

    @property
    def dof(self) -> int:
        return self.offset.size

    def derivatives(self, t: object, order: int = 4) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        arg = self.omega[:, None, None] * t[None, :, None] + self.phase[:, None, :]
        out = np.empty((order + 1, t.size, self.dof))
        for h in range(order + 1):
            w = self.omega[:, None, None] ** h
            out[h] = np.sum(self.amp[:, None, :] * w * np.sin(arg + h * np.pi / 2), axis=0)
        out[0] += self.offset
        return out


def random_fourier(rng: np.random.Generator, dof: int, terms: int = 3) -> Fourier:
    return Fourier(
        offset=rng.uniform(-np.pi, np.pi, dof),
        amp=rng.uniform(-1.0, 1.0, (terms, dof)),
        omega=rng.uniform(0.5, 6.0, terms),
        phase=rng.uniform(-np.pi, np.pi, (terms, dof)),
    )


def assert_close(actual: np.ndarray, expected: np.ndarray, rtol: float, what: str) -> None:
    """|actual − expected| ≤ rtol · max|expected| (plus a round-off floor for all-zero arrays)."""
    actual, expected = np.asarray(actual), np.asarray(expected)
    assert actual.shape == expected.shape, what
    scale = max(float(np.max(np.abs(expected))), 1e-300)
    err = float(np.max(np.abs(actual - expected)))
    assert err <= rtol * scale + 1e-13, f"{what}: error {err:.3g} against scale {scale:.3g}"


# -- planar 2R against the sympy Lagrange oracle ---------------------------------------------

angles = arrays(float, 2, elements=st.floats(-np.pi, np.pi))
fourier_2r = st.builds(
    Fourier,
    offset=angles,
    amp=arrays(float, (3, 2), elements=st.floats(-1.5, 1.5)),
    omega=arrays(float, 3, elements=st.floats(0.2, 8.0)),
    phase=arrays(float, (3, 2), elements=st.floats(-np.pi, np.pi)),
)
times_2r = np.linspace(0.0, 1.0, 17)
fast = settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _robot(gravity: bool, friction: bool, k: float = 100.0, j: float = 0.05) -> object:
    f = (0.02, 0.013) if friction else 0.0
    fm = (0.011, 0.035) if friction else 0.0
    return dynscale.planar_2r(
        gravity=gravity,
        stiffness=(k, 1.7 * k),
        rotor_inertia=(j, 0.6 * j),
        link_friction=f,
        motor_friction=fm,
    )


@pytest.mark.parametrize("gravity", [False, True])
@fast
@given(traj=fourier_2r)
def test_2r_jets_match_lagrange_oracle(gravity: bool, traj: Fourier) -> None:
    robot = dynscale.planar_2r(gravity=gravity)
    derivs = traj.derivatives(times_2r)
    jets = dynamics_jets(robot, derivs)
    tau, grav = inverse_dynamics_jets(derivs, gravity=gravity)
    for k, name in enumerate(("τ", "τ̇", "τ̈")):
        assert_close(jets.inertial[k], tau[k], 1e-10, name)
    for k, name in enumerate(("g", "ġ", "g̈")):
        assert_close(jets.gravity[k], grav[k], 1e-10, name)
    if not gravity:
        assert not np.any(jets.gravity)


def _oracle_scaled(robot, derivs: np.ndarray, lam: float, gravity: bool) -> dict[str, np.ndarray]:
    """Inverse dynamics of the trajectory scaled by λ, straight from the Lagrange oracle."""
    d = derivs * lam ** np.arange(5)[:, None, None]
    tau, grav = inverse_dynamics_jets(d, gravity=gravity)
    k, jm = robot.stiffness, robot.rotor_inertia
    fq, ft = robot.link_friction, robot.motor_friction
    # τ_L = K (θ − q) = M q̈ + c + Fq q̇ + g and its first two time derivatives.
    tl = [tau[h] + fq * d[h + 1] + grav[h] for h in range(3)]
    return {
        "elastic": tl[0] + jm * d[2] + ft * d[1] + jm / k * tl[2] + ft / k * tl[1],
        "rigid": tau[0] + grav[0] + jm * d[2] + (fq + ft) * d[1],
        "transmission": tl[0],
        "deflection": tl[0] / k,
        "motor_velocity": d[1] + tl[1] / k,
        "velocity": d[1],
        "acceleration": d[2],
        "jerk": d[3],
    }


LAMS = np.array([0.5, 0.875, 1.25, 1.625, 2.0])  # five nodes: a quartic is determined by them


@pytest.mark.parametrize("model", ["elastic", "rigid"])
@pytest.mark.parametrize("gravity", [False, True])
@pytest.mark.parametrize("friction", [False, True])
@fast
@given(traj=fourier_2r, k=st.floats(20.0, 2000.0), j=st.floats(0.005, 0.5))
def test_2r_lambda_coefficients_match_oracle(
    model: str, gravity: bool, friction: bool, traj: Fourier, k: float, j: float
) -> None:
    _check_lambda_coefficients(model, gravity, friction, traj, k, j)


@pytest.mark.slow
@settings(max_examples=400, deadline=None)
@given(
    model=st.sampled_from(["elastic", "rigid"]),
    gravity=st.booleans(),
    friction=st.booleans(),
    traj=fourier_2r,
    k=st.floats(5.0, 1e5),
    j=st.floats(1e-3, 2.0),
)
def test_2r_lambda_coefficients_match_oracle_many(
    model: str, gravity: bool, friction: bool, traj: Fourier, k: float, j: float
) -> None:
    _check_lambda_coefficients(model, gravity, friction, traj, k, j)


def _check_lambda_coefficients(
    model: str, gravity: bool, friction: bool, traj: Fourier, k: float, j: float
) -> None:
    robot = _robot(gravity, friction, k, j)
    derivs = traj.derivatives(times_2r)
    poly = lambda_polynomials(robot, derivs, dynamics_jets(robot, derivs), model)
    direct = [_oracle_scaled(robot, derivs, lam, gravity) for lam in LAMS]
    # Values at each λ.
    for lam, ref in zip(LAMS, direct, strict=True):
        assert_close(polyval(poly.torque, lam), ref[model], 1e-10, f"u at λ = {lam}")
        assert_close(polyval(poly.transmission_torque, lam), ref["transmission"], 1e-10, "τ_L")
        assert_close(polyval(poly.link_velocity, lam), ref["velocity"], 1e-12, "λ q̇")
        assert_close(polyval(poly.link_acceleration, lam), ref["acceleration"], 1e-12, "λ² q̈")
        assert_close(polyval(poly.link_jerk, lam), ref["jerk"], 1e-12, "λ³ q⁽³⁾")
        if model == "elastic":
            assert_close(polyval(poly.deflection, lam), ref["deflection"], 1e-10, "θ − q")
            assert_close(polyval(poly.motor_velocity, lam), ref["motor_velocity"], 1e-10, "θ̇")
        else:
            assert not np.any(poly.deflection)
            assert_close(polyval(poly.motor_velocity, lam), ref["velocity"], 1e-12, "θ̇ = q̇")
    # Coefficients A0..A4, recovered from the five values by solving the Vandermonde system.
    values = np.stack([ref[model] for ref in direct])  # (5, S, n)
    vander = np.vander(LAMS, 5, increasing=True)
    coeffs = np.moveaxis(
        np.linalg.solve(vander, values.reshape(5, -1)).reshape(values.shape), 0, -1
    )
    for h in range(5):
        # Each coefficient relative to the torque scale: recovery loses ~cond(V) · eps of it.
        scale = max(float(np.max(np.abs(values))), 1e-300)
        err = float(np.max(np.abs(poly.torque[..., h] - coeffs[..., h])))
        assert err <= 1e-10 * scale, f"A{h}: error {err:.3g} against {scale:.3g}"
    if model == "rigid":
        assert not np.any(poly.torque[..., 3:])
    if not friction:
        assert not np.any(poly.torque[..., 1]) and not np.any(poly.torque[..., 3])


def test_2r_paper_case_coefficients_by_hand() -> None:
    """Case I: at rest at t = 0 every coefficient vanishes; mid-path A2 = (M + J) q̈ + c and
    A4 = J K⁻¹ τ̈, the only two terms without gravity and friction (Section 3)."""
    case = dynscale.paper_case("I")
    t = np.array([0.0, 0.5])
    derivs = case.trajectory.derivatives(t)
    robot = case.robot
    poly = lambda_polynomials(robot, derivs, dynamics_jets(robot, derivs), "elastic")
    # All derivatives 1..4 vanish at t = 0: the torque is zero at every λ.
    assert np.allclose(poly.torque[0], 0.0, atol=1e-14)
    # No friction, no gravity: only A2 and A4 remain (the biquadratic of Section 3).
    assert not np.any(poly.torque[..., [0, 1, 3]])
    tau, _ = inverse_dynamics_jets(derivs, gravity=False)
    k, jm = robot.stiffness, robot.rotor_inertia
    assert_close(poly.torque[1, :, 2], tau[0, 1] + jm * derivs[2, 1], 1e-12, "A2")
    assert_close(poly.torque[1, :, 4], jm / k * tau[2, 1], 1e-12, "A4")


# -- Pinocchio models ------------------------------------------------------------------------


def _with_gravity(model: pin.Model, gravity: np.ndarray) -> pin.Model:
    out = pin.Model(model)
    out.gravity = pin.Motion(np.asarray(gravity, dtype=float), np.zeros(3))
    out.armature = np.zeros(out.nv)  # rnea adds armature · q̈; dynscale's τ is the links' only
    return out


def _pin_jets(model: pin.Model, gravity: np.ndarray, d: np.ndarray) -> dict[str, np.ndarray]:
    """τ, τ̇ (no gravity) and g, ġ at each sample, from Pinocchio's analytical derivatives."""
    inertial = _with_gravity(model, np.zeros(3))
    heavy = _with_gravity(model, gravity)
    di, dg = inertial.createData(), heavy.createData()
    out = {key: np.empty(d.shape[1:]) for key in ("tau", "dtau", "g", "dg")}
    for s in range(d.shape[1]):
        q, v, a, j = d[0, s], d[1, s], d[2, s], d[3, s]
        out["tau"][s] = pin.rnea(inertial, di, q, v, a)
        dq, dv, da = pin.computeRNEADerivatives(inertial, di, q, v, a)
        out["dtau"][s] = dq @ v + dv @ a + da @ j
        out["g"][s] = pin.computeGeneralizedGravity(heavy, dg, q)
        out["dg"][s] = pin.computeGeneralizedGravityDerivatives(heavy, dg, q) @ v
    return out


# 8th-order central difference of the first derivative: f'(t) ≈ Σ_k c_k f(t + k h) / h.
_FD8 = np.array([1 / 280, -4 / 105, 1 / 5, -4 / 5, 0.0, 4 / 5, -1 / 5, 4 / 105, -1 / 280])


def _fd_second(
    model: pin.Model, gravity: np.ndarray, traj: Fourier, t: np.ndarray, h: float
) -> tuple[np.ndarray, np.ndarray]:
    """τ̈ and g̈ by differentiating Pinocchio's exact τ̇ and ġ along the trajectory."""
    offsets = np.arange(-4, 5) * h
    grid = (t[:, None] + offsets[None, :]).ravel()
    jets = _pin_jets(model, gravity, traj.derivatives(grid))
    shape = (t.size, offsets.size, -1)
    ddtau = np.einsum("k,skn->sn", _FD8, jets["dtau"].reshape(shape)) / h
    ddg = np.einsum("k,skn->sn", _FD8, jets["dg"].reshape(shape)) / h
    return ddtau, ddg


def _branching_model() -> pin.Model:
    """A tree with prismatic, unaligned revolute and unaligned prismatic joints."""
    rng = np.random.default_rng(11)
    model = pin.Model()
    model.name = "branching"

    def unit(v: np.ndarray) -> np.ndarray:
        return v / np.linalg.norm(v)

    joints = [
        (0, pin.JointModelRZ()),
        (1, pin.JointModelPX()),
        (2, pin.JointModelRevoluteUnaligned(unit(rng.normal(size=3)))),
        (2, pin.JointModelPrismaticUnaligned(unit(rng.normal(size=3)))),  # branch at joint 2
        (4, pin.JointModelRY()),
        (1, pin.JointModelRevoluteUnaligned(unit(rng.normal(size=3)))),  # branch at joint 1
    ]
    for k, (parent, joint) in enumerate(joints):
        placement = pin.SE3(pin.exp3(rng.normal(size=3)), 0.3 * rng.normal(size=3))
        jid = model.addJoint(parent, joint, placement, f"j{k + 1}")
        a = rng.normal(size=(3, 3))
        inertia = pin.Inertia(
            rng.uniform(0.5, 2.0), 0.1 * rng.normal(size=3), 0.01 * (a @ a.T) + 0.005 * np.eye(3)
        )
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
    model.gravity = pin.Motion(np.array([0.4, -1.1, -9.7]), np.zeros(3))
    return model


@pytest.fixture(scope="module")
def pinocchio_robots() -> dict[str, dynscale.ElasticRobot]:
    erd = pytest.importorskip("example_robot_data")
    ur5 = erd.load("ur5").model
    panda = erd.load("panda").model
    fingers = [panda.getJointId(n) for n in ("panda_finger_joint1", "panda_finger_joint2")]
    panda7 = pin.buildReducedModel(panda, fingers, pin.neutral(panda))
    out = {}
    for name, model in (("ur5", ur5), ("panda", panda7), ("branching", _branching_model())):
        out[name] = dynscale.ElasticRobot.from_model(
            model, stiffness=3000.0, rotor_inertia=0.2, gravity=True, name=name
        )
    assert out["panda"].dof == 7 and out["ur5"].dof == 6 and out["branching"].dof == 6
    return out


SEEDS = {"ur5": 1, "panda": 2, "branching": 3}


@pytest.mark.parametrize("name", ["ur5", "panda", "branching"])
def test_jets_match_pinocchio(pinocchio_robots, name: str) -> None:
    robot = pinocchio_robots[name]
    traj = random_fourier(np.random.default_rng(SEEDS[name]), robot.dof)
    t = np.linspace(0.1, 0.9, 9)
    derivs = traj.derivatives(t)
    jets = dynamics_jets(robot, derivs)
    ref = _pin_jets(robot.model, robot.gravity, derivs)
    assert_close(jets.inertial[0], ref["tau"], 1e-10, f"{name} τ")
    assert_close(jets.inertial[1], ref["dtau"], 1e-10, f"{name} τ̇")
    assert_close(jets.gravity[0], ref["g"], 1e-10, f"{name} g")
    assert_close(jets.gravity[1], ref["dg"], 1e-10, f"{name} ġ")
    ddtau, ddg = _fd_second(robot.model, robot.gravity, traj, t, h=2e-3)
    # The difference of exact values: truncation ~ h⁸ τ⁽⁹⁾, round-off ~ eps |τ̇| / h.
    assert_close(jets.inertial[2], ddtau, 1e-10, f"{name} τ̈")
    assert_close(jets.gravity[2], ddg, 1e-10, f"{name} g̈")


def test_jets_take_q_and_four_derivatives(pinocchio_robots) -> None:
    """The kernel's jets have three coefficients (τ, τ̇, τ̈, a compile-time constant): rows
    past q⁽⁴⁾ are not read, fewer than five are refused."""
    robot = pinocchio_robots["branching"]
    traj = random_fourier(np.random.default_rng(4), robot.dof)
    t = np.linspace(0.0, 1.0, 37)  # a short last block of lanes
    derivs = traj.derivatives(t)
    jets = dynamics_jets(robot, derivs)
    more = dynamics_jets(robot, traj.derivatives(t, order=6))
    assert jets.inertial.shape == jets.gravity.shape == (3, t.size, robot.dof)
    assert np.array_equal(more.inertial, jets.inertial)
    assert np.array_equal(more.gravity, jets.gravity)
    with pytest.raises(dynscale.InputError, match="4 derivatives"):
        dynamics_jets(robot, derivs[:4])


def test_branching_model_joint_kinds(pinocchio_robots) -> None:
    tree = pinocchio_robots["branching"].tree
    assert tree.prismatic.tolist() == [False, True, False, True, False, False]
    assert tree.parent.tolist() == [-1, 0, 1, 1, 3, 0]
    assert np.allclose(np.linalg.norm(tree.axis, axis=1), 1.0)


def test_full_torque_matches_pinocchio_rnea_with_gravity(pinocchio_robots) -> None:
    """u of the rigid model at λ = 1 is rnea(q, q̇, q̈) + J q̈ with gravity on."""
    robot = pinocchio_robots["panda"]
    traj = random_fourier(np.random.default_rng(5), robot.dof)
    derivs = traj.derivatives(np.linspace(0.0, 1.0, 7))
    poly = lambda_polynomials(robot, derivs, dynamics_jets(robot, derivs), "rigid")
    heavy = _with_gravity(robot.model, robot.gravity)
    data = heavy.createData()
    ref = (
        np.array(
            [
                pin.rnea(heavy, data, derivs[0, s], derivs[1, s], derivs[2, s])
                for s in range(derivs.shape[1])
            ]
        )
        + robot.rotor_inertia * derivs[2]
    )
    assert_close(polyval(poly.torque, 1.0), ref, 1e-10, "rigid u")


# -- numba's cache where the package folder is read-only (issue 8) -----------------------------


def _read_only_runner(tmp_path):
    """A command prefix and environment that run Python with a read-only copy of the package
    and no writable home: chmod for a normal user; for root (whom permissions do not stop),
    a read-only bind mount in a private mount namespace."""
    import os
    import shutil
    import subprocess

    root = tmp_path / "ro"
    shutil.copytree(
        Path(dynscale.__file__).parent,
        root / "dynscale",
        ignore=shutil.ignore_patterns("__pycache__"),
    )
    (root / "home").mkdir()
    (tmp_path / "tmp").mkdir()
    env = {k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_", "XDG_"))}
    env |= {"PYTHONPATH": str(root), "HOME": str(root / "home"), "TMPDIR": str(tmp_path / "tmp")}
    if os.geteuid() != 0:
        for path in [*root.rglob("*"), root]:
            path.chmod(0o555 if path.is_dir() else 0o444)
        return [sys.executable], env
    unshare = shutil.which("unshare")
    if unshare is None:
        pytest.skip("root without unshare: no read-only folder to test with")
    mount = f'mount --bind {root} {root} && mount -o remount,bind,ro {root} && exec "$@"'
    prefix = [unshare, "-m", "sh", "-c", mount, "sh", sys.executable]
    probe = subprocess.run([*prefix, "-c", f"open('{root}/x', 'w')"], capture_output=True)
    if probe.returncode == 0 or b"Read-only file system" not in probe.stderr:
        pytest.skip("cannot make a read-only bind mount here")
    return prefix, env


@pytest.mark.slow  # a cold compile in a subprocess
def test_numba_cache_falls_back_when_the_package_folder_is_read_only(tmp_path) -> None:
    import subprocess

    prefix, env = _read_only_runner(tmp_path)
    code = (
        "import dynscale as ds; c = ds.paper_case('I'); "
        "print(ds.scale(c.robot, c.trajectory, c.limits).feasible)"
    )
    for _ in range(2):  # compile and write the cache, then load it
        out = subprocess.run([*prefix, "-c", code], env=env, capture_output=True, text=True)
        assert out.returncode == 0, out.stderr
        assert out.stdout == "(0, 2.53654]\n" and out.stderr == ""
    cached = list((tmp_path / "tmp").glob("dynscale-numba-*/*/jets._rnea_kernel-*.nbi"))
    assert len(cached) == 1  # the private fallback folder under the temporary directory


def test_the_kernel_is_found_in_the_cache_once_compiled() -> None:
    from dynscale import jets

    robot = dynscale.planar_2r()
    jets.dynamics_jets(robot, dynscale.RestToRest([0.0, 0.0], [1.0, 1.0], 1.0).derivatives([0.5]))
    assert jets._rnea_kernel.signatures  # compiled (or loaded) in this process
    line = jets._rnea_kernel.py_func.__code__.co_firstlineno  # numba's index is named by it
    index = Path(jets._rnea_kernel.stats.cache_path).glob(f"jets._rnea_kernel-{line}.*.nbi")
    assert len(list(index)) == 1  # and written to numba's cache: no notice next time


@pytest.mark.slow  # a cold compile in a subprocess
def test_a_cold_compile_says_so_once_on_a_terminal(tmp_path) -> None:
    sys.path.insert(0, str(Path(__file__).parents[1] / "benchmarks"))
    from bench_compile import measure
    from dynscale._numba import COMPILE_NOTICE

    m = measure()
    assert m["notice"] == COMPILE_NOTICE  # one line, while compiling
    assert m["warm_notice"] == ""  # loaded from the cache: nothing to say
    assert m["warm"] < m["cold"]
