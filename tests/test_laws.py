"""Laws the feasible sets obey, as property tests over random robots, motions and limits.

Robots are the 2R arm with random parameters and random kinematic trees of 1-7 revolute
joints built as Pinocchio models in code. Each law compares two computations that share no
shortcut: the same path in another time unit, another stiffness, another joint order, the
printed text against the limits, the certified sets against a grid 100× denser, and the
solving path inside ``scale`` against the public ``solve_rows`` / ``intersect_rows``.
"""

from __future__ import annotations

import re

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq, minimize_scalar

import dynscale as ds
from dynscale import _numba, _problem, feasible, jets, polynomials
from dynscale.feasible import intersect_rows, solve_rows
from dynscale.limits import limit_ratio
from dynscale.quantities import NAMES

# The fast variants run a fixed sequence of examples (CI cannot flake); the slow ones explore.
FAST = settings(
    max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
SLOW = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
AXES = {"x": pin.JointModelRX, "y": pin.JointModelRY, "z": pin.JointModelRZ}

unit = st.floats(-1.0, 1.0, allow_nan=False)
log_uniform = lambda lo, hi: st.floats(np.log10(lo), np.log10(hi)).map(lambda e: 10.0**e)  # noqa: E731


# -- random problems ------------------------------------------------------------------


@st.composite
def link(draw):
    """One revolute joint and its body: axis, placement, mass, centre of mass, inertia."""
    return {
        "axis": draw(st.sampled_from(sorted(AXES))),
        "offset": [draw(unit) * 0.4 for _ in range(3)],
        "mass": draw(st.floats(0.1, 5.0)),
        "com": [draw(unit) * 0.2 for _ in range(3)],
        "inertia": [draw(st.floats(1e-3, 0.1)) for _ in range(3)],
    }


def build_tree(branches: list[list[dict]]) -> pin.Model:
    """A Pinocchio model of serial branches, each hanging from the base."""
    model = pin.Model()
    k = 0
    for branch in branches:
        parent = 0
        for body in branch:
            placement = pin.SE3(np.eye(3), np.array(body["offset"]))
            parent = model.addJoint(parent, AXES[body["axis"]](), placement, f"j{k}")
            inertia = pin.Inertia(body["mass"], np.array(body["com"]), np.diag(body["inertia"]))
            model.appendBodyToJoint(parent, inertia, pin.SE3.Identity())
            k += 1
    return model


@st.composite
def elasticity(draw, n, wide=False):
    """K and J per joint; ``wide``: K up to 1e12 N·m/rad and J up to 1e6 kg·m² (issue 8)."""
    k_max, j_max = (1e12, 1e6) if wide else (1e4, 0.5)
    return {
        "stiffness": [draw(log_uniform(50.0, k_max)) for _ in range(n)],
        "rotor_inertia": [draw(log_uniform(1e-3, j_max)) for _ in range(n)],
        "link_friction": [draw(st.floats(0.0, 0.05)) for _ in range(n)],
        "motor_friction": [draw(st.floats(0.0, 0.05)) for _ in range(n)],
    }


@st.composite
def arm_2r(draw, wide=False):
    e = draw(elasticity(2, wide))
    return ds.planar_2r(gravity=draw(st.booleans()), **e)


@st.composite
def chain(draw, max_dof=7, wide=False):
    """A serial chain of 1 to max_dof revolute joints."""
    n = draw(st.integers(1, max_dof))
    model = build_tree([[draw(link()) for _ in range(n)]])
    gravity = np.array([0.0, 0.0, -9.81]) * draw(st.booleans())
    return ds.ElasticRobot.from_model(model, gravity=gravity, **draw(elasticity(n, wide)))


@st.composite
def motion(draw, dof, duration=None):
    q0 = np.array([draw(unit) * 1.5 for _ in range(dof)])
    dq = np.array([draw(unit) * 1.5 for _ in range(dof)])
    dq[np.abs(dq) < 0.05] = 0.5  # every joint moves
    t = draw(st.floats(0.5, 3.0)) if duration is None else duration
    kind = draw(st.sampled_from([ds.RestToRest, ds.ConstantVelocity]))
    return kind(q0, q0 + dq, t)


def torque_limits(robot, traj, factor):
    """Limits around the torques of the motion as given: λ ≈ 1 is near the boundary."""
    free = ds.scale(robot, traj, np.full(robot.dof, 1e12), samples=51)
    c = free.polynomials.torque
    gravity = np.max(np.abs(c[..., 0]), axis=0)
    dynamic = np.max(np.abs(free.scaled_torque(1.0) - c[..., 0]), axis=0)
    return 1.05 * gravity + factor * dynamic + 1e-3


@st.composite
def problem(draw, robots=None):
    robot = draw(robots if robots is not None else st.one_of(arm_2r(), chain()))
    traj = draw(motion(robot.dof))
    return robot, traj, torque_limits(robot, traj, draw(log_uniform(0.05, 20.0)))


def scaled_set(s: ds.IntervalSet, c: float) -> ds.IntervalSet:
    return ds.IntervalSet(c * s.lo, c * s.hi)


def same_sets(a: ds.IntervalSet, b: ds.IntervalSet, rtol: float) -> bool:
    return len(a) == len(b) and a.isclose(b, rtol=rtol)


# -- time-unit invariance -----------------------------------------------------------------


def check_time_unit(robot, traj, limits, c):
    slow = type(traj)(traj.q0, traj.qf, c * traj.duration)
    a = ds.scale(robot, traj, limits, samples=41)
    b = ds.scale(robot, slow, limits, samples=41)
    for sa, sb in zip([a.feasible, *a.per_joint], [b.feasible, *b.per_joint], strict=True):
        assert same_sets(sb, scaled_set(sa, c), 1e-8), (c, sa, sb)


WIDE = st.one_of(arm_2r(wide=True), chain(wide=True))


@FAST
@given(problem(), log_uniform(1e-3, 1e5))
def test_time_unit_invariance(prob, c):
    """Λ(cT) = c Λ(T): the same path c times slower, c in [1e-3, 1e5]."""
    check_time_unit(*prob, c)


@FAST
@given(problem(robots=WIDE), log_uniform(1e-3, 1e5))
def test_time_unit_invariance_stiff_and_heavy(prob, c):
    """The same law with K up to 1e12 N·m/rad and rotor inertias up to 1e6 kg·m²."""
    check_time_unit(*prob, c)


@pytest.mark.slow
@SLOW
@given(problem(robots=st.one_of(arm_2r(), chain(), WIDE)), log_uniform(1e-3, 1e5))
def test_time_unit_invariance_many(prob, c):
    check_time_unit(*prob, c)


# -- stiff limit -----------------------------------------------------------------------------


@FAST
@given(problem(), st.sampled_from([1e9, 1e12]))
def test_stiff_limit_gives_the_rigid_sets(prob, stiffness):
    """K → ∞: the elastic sets equal the rigid ones to 1e-6 (below λ = 1e3 × the rigid ends,
    far beyond which the elastic model keeps its own genuine islands, where J λ² / K ~ 1)."""
    robot, traj, limits = prob
    traj = ds.RestToRest(traj.q0, traj.qf, traj.duration)
    stiff = ds.ElasticRobot.from_model(
        robot.model,
        stiffness=stiffness,
        rotor_inertia=robot.rotor_inertia,
        link_friction=robot.link_friction,
        motor_friction=robot.motor_friction,
        gravity=robot.gravity,
    )
    e = ds.scale(stiff, traj, limits, samples=41, model="elastic")
    r = ds.scale(stiff, traj, limits, samples=41, model="rigid")
    for se, sr in zip([e.feasible, *e.per_joint], [r.feasible, *r.per_joint], strict=True):
        cap = 1e3 * max(1.0, *sr.finite_ends.tolist())
        window = ds.IntervalSet.from_pairs([(0.0, cap)])
        assert same_sets(se & window, sr & window, 1e-6), (se, sr)


# -- joint relabelling -------------------------------------------------------------------------


@st.composite
def branched(draw):
    """A tree of 1-4 serial branches (1-7 joints in all) from the base, and a branch order."""
    n_branches = draw(st.integers(1, 4))
    branches = [[draw(link()) for _ in range(draw(st.integers(1, 2)))] for _ in range(n_branches)]
    order = draw(st.permutations(range(n_branches)))
    return branches, list(order)


@FAST
@given(branched(), st.data())
def test_joint_relabelling(tree, data):
    """Listing a tree's branches in another order permutes the joints: the per-joint sets
    come out permuted (read back in the original order, they are the same) and Λ is equal."""
    branches, order = tree
    starts = np.cumsum([0] + [len(b) for b in branches])
    perm = np.concatenate([np.arange(starts[k], starts[k + 1]) for k in order])
    n = int(starts[-1])
    e = data.draw(elasticity(n))
    gravity = np.array([0.0, 0.0, -9.81])
    robot = ds.ElasticRobot.from_model(build_tree(branches), gravity=gravity, **e)
    moved = ds.ElasticRobot.from_model(
        build_tree([branches[k] for k in order]),
        gravity=gravity,
        **{name: np.asarray(v)[perm] for name, v in e.items()},
    )
    traj = data.draw(motion(n))
    limits = torque_limits(robot, traj, data.draw(log_uniform(0.05, 20.0)))
    moved_traj = type(traj)(traj.q0[perm], traj.qf[perm], traj.duration)
    a = ds.scale(robot, traj, limits, samples=41)
    b = ds.scale(moved, moved_traj, limits[perm], samples=41)
    assert same_sets(a.feasible, b.feasible, 1e-9)
    for j_new, j_old in enumerate(perm):
        assert same_sets(b.per_joint[j_new], a.per_joint[j_old], 1e-9)


# -- printed sets ----------------------------------------------------------------------------


NUMBER = re.compile(r"[0-9][0-9.e+-]*")


def check_printed(result, limits):
    """Every number printed for a set (and λ_max, λ_min) meets every limit at every sample."""
    text = str(result)
    printed = [result.feasible, *result.per_joint]
    shown = [str(s) for s in printed]
    assert all(s in text for s in shown)
    for s, line in zip(printed, shown, strict=True):
        for token in NUMBER.findall(line):
            lam = float(token)
            if lam == 0.0:
                continue
            assert lam in s, (token, s.lo, s.hi)
    if result.success:
        for token in re.findall(r"λ_max = ([0-9.e+-]+)", text) + re.findall(
            r"λ_min = ([0-9.e+-]+)", text
        ):
            lam = float(token)
            if lam > 0:
                u = result.scaled_torque(lam)
                assert np.all(limit_ratio(u, -limits, limits) <= 1.0), token


@FAST
@given(problem())
def test_printed_ends_are_feasible(prob):
    """Ends print rounded inward: each printed λ is in its set, and λ_max / λ_min printed meet
    every limit at the samples with no tolerance (issue 8: 1.97497 printed for 1.9749668)."""
    robot, traj, limits = prob
    result = ds.scale(robot, traj, limits, samples=41)
    check_printed(result, limits)
    # every printed Λ(joint) meets that joint's limit at every sample
    for i, s in enumerate(result.per_joint):
        for token in NUMBER.findall(str(s)):
            lam = float(token)
            if lam > 0:
                u = result.scaled_torque(lam)[:, i]
                assert np.all(np.abs(u) <= limits[i]), (i, token, s)


# -- certified sets hold between samples ---------------------------------------------------------


def _inside(a: float, b: float) -> float:
    """A finite λ inside (a, b), 0 ≤ a < b ≤ ∞ (1 inside (0, ∞): an unbounded set)."""
    if a > 0 and b < np.inf:
        return float(np.sqrt(a * b))
    if a > 0:
        return 2.0 * a
    return b / 2.0 if b < np.inf else 1.0


def check_certified(robot, traj, limits):
    result = ds.scale_certified(robot, traj, limits, rtol=1e-6)
    assert result.certified, result.certificate.message
    dense = np.linspace(0.0, traj.duration, 100 * result.times.size)
    check = ds.scale(robot, traj, limits, samples=dense)
    u_limits = np.asarray(limits)
    for k, s in enumerate([result.feasible, *result.per_joint]):
        joints = slice(None) if k == 0 else slice(k - 1, k)
        lams = list(s.finite_ends) + [_inside(a, b) for a, b in s if b > a]
        for lam in lams:
            u = check.scaled_torque(float(lam))[:, joints]
            ratio = np.max(np.abs(u) / u_limits[joints])
            assert ratio <= 1 + 1e-6, (k, lam, ratio)


@settings(
    max_examples=4, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(problem(robots=arm_2r()))
def test_certified_sets_hold_on_a_100x_denser_grid(prob):
    check_certified(*prob)


@pytest.mark.slow
@settings(
    max_examples=40, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(problem(robots=chain()))
def test_certified_chains_hold_on_a_100x_denser_grid(prob):
    """The same 40 chains every run: without derandomize, Hypothesis drew a new random
    seed per run (and replayed the failures kept in its database first), so 3 runs in 13
    met a chain that broke the law."""
    check_certified(*prob)


# -- the compact path of scale is the public path ---------------------------------------------


def check_paths(robot, traj, limits):
    result = ds.scale(robot, traj, limits, samples=41)
    rows = result.rows
    sets = solve_rows(rows.coeffs, rows.lower, rows.upper, lam_unit=traj.duration)
    bounds = intersect_rows(sets, rows.joint.astype(np.intp), robot.dof)
    overall = ds.IntervalSet.positive()
    for i, b in enumerate(bounds):
        assert b.set == result.per_joint[i]
        overall = overall & b.set
    assert overall == result.feasible
    (whole,) = intersect_rows(sets, np.zeros(rows.lower.size, dtype=np.intp), 1)
    assert whole.set == result.feasible
    # each limiting end is an end of the set of a row of its sample and joint
    for e in result.ends:
        mine = np.flatnonzero((rows.sample == e.sample) & (rows.joint == e.joint))
        row_ends = np.concatenate(
            [sets.lo[mine][sets.valid[mine]], sets.hi[mine][sets.valid[mine]]]
        )
        assert e.lam in row_ends, (e, row_ends)


@FAST
@given(problem())
def test_compact_path_equals_public_path(prob):
    """scale's compact solve and bound intersection give the sets of solve_rows followed by
    intersect_rows, per joint and overall, exactly."""
    check_paths(*prob)


@pytest.mark.slow
@SLOW
@given(problem())
def test_laws_many(prob):
    """Printed ends and the compact path on many more problems."""
    robot, traj, limits = prob
    check_printed(ds.scale(robot, traj, limits, samples=41), limits)
    check_paths(robot, traj, limits)


# -- regressions found by the laws ------------------------------------------------------------


def one_link_chain(axis: str) -> ds.ElasticRobot:
    body = {
        "axis": axis,
        "offset": [0.1, -0.2, 0.3],
        "mass": 1.3,
        "com": [0.05, 0.1, -0.07],
        "inertia": [0.01, 0.02, 0.03],
    }
    return ds.ElasticRobot.from_model(
        build_tree([[body]]),
        gravity=np.zeros(3),
        stiffness=[100.0],
        rotor_inertia=[0.01],
        link_friction=[0.0],
        motor_friction=[0.0],
    )


@pytest.mark.parametrize("axis", ["x", "y", "z"])
@pytest.mark.parametrize("duration", [2.25, 22.5])
def test_one_joint_at_constant_velocity_has_no_torque(axis, duration):
    """A single joint turning at constant velocity needs no torque at all, so every λ > 0
    meets any torque limit: Λ = (0, ∞) at every duration. The Newton-Euler sums gave ~5e-20
    N·m of round-off at T = 2.25 s (but exactly 0 at 22.5 s), which a tiny limit turned into
    Λ = (0, 1.4e8]: the time-unit law broke (found by test_time_unit_invariance_many)."""
    robot = one_link_chain(axis)
    result = ds.scale(robot, ds.ConstantVelocity([0.0], [0.5], duration), [0.001], samples=41)
    assert result.feasible == ds.IntervalSet.positive()
    assert np.all(result.polynomials.torque == 0.0)


def test_printed_lambda_max_stays_in_a_narrow_island():
    """The planar 2R at constant velocity (K = 1e4, J = 0.01, no gravity or friction) has a
    narrow island of Λ near λ = 2000 T, where the elastic term cancels the Coriolis one.
    λ_max rounded down to 6 digits (1235.52) fell out of the island [1235.52880, 1235.52895]
    and broke the limits by a ratio of 122 (found by test_laws_many, ratio 2984 there):
    every printed λ_max, λ_min and end must stay in its interval."""
    robot = ds.planar_2r(
        gravity=False,
        stiffness=[1e4, 1e4],
        rotor_inertia=[0.01, 0.01],
        link_friction=[0.0, 0.0],
        motor_friction=[0.0, 0.0],
    )
    limits = np.array([0.0212, 0.0077])
    traj = ds.ConstantVelocity([0.0, 0.0], [0.5, 0.5], 0.6177644387040997)
    result = ds.scale(robot, traj, limits, samples=41)
    assert len(result.feasible) == 2 and result.feasible.sup < 1.01 * result.feasible.lo[1]
    check_printed(result, limits)
    lam = float(re.findall(r"λ_max = ([0-9.e+-]+)", str(result))[0])
    assert lam in result.feasible
    assert np.max(np.abs(result.scaled_torque(lam)) / limits) <= 1.0
    for e in result.ends:
        shown = re.findall(rf"{e.end} end ([0-9.e+-]+):", str(result))
        assert all(float(x) in result.feasible for x in shown)


def _one_link_torque_ratio(traj, lam, t, link, elastic, limit):
    """|u|/U of one z-axis joint (gravity along z or none: no gravity torque) in closed form
    (Spong's model): the link's inertia about the axis is M = Izz + m (cx² + cy²),
    τ = M q̈ + Fq q̇, θ = q + τ/K and u = J θ̈ + Fθ θ̇ + τ, with every derivative of order k
    scaled by λᵏ."""
    m, (cx, cy, _), inertia = link["mass"], link["com"], link["inertia"]
    big_m = inertia[2] + m * (cx * cx + cy * cy)
    k, j = elastic["stiffness"][0], elastic["rotor_inertia"][0]
    fq, ft = elastic["link_friction"][0], elastic["motor_friction"][0]
    d = np.asarray(traj.derivatives(np.atleast_1d(t)))[:, :, 0]
    q1, q2, q3, q4 = (d[h] * lam**h for h in range(1, 5))
    u = j * (q2 + (big_m * q4 + fq * q3) / k) + ft * (q1 + (big_m * q3 + fq * q2) / k)
    return np.abs(u + big_m * q2 + fq * q1) / limit


def _one_link_peak(traj, lam, link, elastic, limit):
    """The largest |u|/U of the closed form over the continuous motion: a grid of 20001
    points, then scipy's bounded search between the neighbours of its largest point."""
    grid = np.linspace(0.0, traj.duration, 20001)
    ratio = _one_link_torque_ratio(traj, lam, grid, link, elastic, limit)
    k = int(np.argmax(ratio))
    found = minimize_scalar(
        lambda t: -_one_link_torque_ratio(traj, lam, t, link, elastic, limit)[0],
        bounds=(grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]),
        method="bounded",
        options={"xatol": 1e-13},
    )
    return max(-found.fun, ratio[k])


def one_link_z(link, elastic):
    link = {**link, "axis": "z"}
    robot = ds.ElasticRobot.from_model(build_tree([[link]]), gravity=np.zeros(3), **elastic)
    return robot, link


def test_certified_end_holds_between_the_dense_points():
    """A 1-joint chain whose torque peaks between two points of the 16x dense check: the
    certified λ_max was 1.28e-6 (relative) above the true end of Λ, and its torque 2.46e-6
    above the limit on the continuous trajectory (2.42e-6 on the 100x grid of the law; found
    by test_certified_chains_hold_on_a_100x_denser_grid). The peaks are now refined on the
    continuous trajectory. Oracle: the torque in closed form, its peak in t by scipy's
    bounded search and the end λ* where that peak meets the limit by brentq."""
    link = {
        "axis": "z",
        "offset": [0.0, 0.0, 0.0],
        "mass": 1.5433485093917845,
        "com": [-0.17566309685533935, -0.03835166615288865, -0.02160602774907816],
        "inertia": [0.06199476870942299, 0.08371219837790575, 0.09382399132627851],
    }
    elastic = {
        "stiffness": [1903.2699444289403],
        "rotor_inertia": [0.001],
        "link_friction": [0.014818078825480677],
        "motor_friction": [0.018922288250321013],
    }
    robot, link = one_link_z(link, elastic)
    traj = ds.RestToRest([0.3546802023848067], [0.7049602118319007], 1.0349465143901706)
    limit = 0.08503
    # the closed form is the library's torque
    free = ds.scale(robot, traj, [limit], samples=101)
    oracle = _one_link_torque_ratio(traj, 0.4, free.times, link, elastic, limit)
    np.testing.assert_allclose(np.abs(free.scaled_torque(0.4)[:, 0]) / limit, oracle, rtol=1e-12)

    result = ds.scale_certified(robot, traj, [limit], rtol=1e-6)
    assert result.certified, result.certificate.message
    check_certified(robot, traj, np.array([limit]))
    assert _one_link_peak(traj, result.lambda_max, link, elastic, limit) <= 1.0 + 1e-6
    true_end = brentq(
        lambda lam: _one_link_peak(traj, lam, link, elastic, limit) - 1.0, 0.3, 0.5, xtol=1e-15
    )
    assert abs(result.lambda_max - true_end) <= 1e-6 * true_end, (result.lambda_max, true_end)


@pytest.mark.slow
@settings(
    max_examples=40, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(link(), elasticity(1), motion(1), log_uniform(0.05, 20.0))
def test_certified_ends_of_one_link_hold_on_the_continuous_motion(body, elastic, traj, factor):
    """At every finite end of a certified Λ of one z-axis link, the torque's peak over the
    continuous motion (the closed form and scipy's bounded search, no grid of dynscale's)
    is within 1 + 1e-6 of the limit."""
    robot, body = one_link_z(body, elastic)
    limit = float(torque_limits(robot, traj, factor)[0])
    result = ds.scale_certified(robot, traj, [limit], rtol=1e-6)
    assert result.certified, result.certificate.message
    for lam in result.feasible.finite_ends:
        if lam > 0:
            peak = _one_link_peak(traj, float(lam), body, elastic, limit)
            assert peak <= 1.0 + 1e-6, (lam, peak)


# -- chunking: the pieces a long run is computed in do not show in the result -------------


def _arrays(res: ds.ScalingResult) -> dict[str, np.ndarray]:
    """Every array of a result that the chunked stages write: polynomials, rows, row sets."""
    rows, poly = res.rows, res.polynomials
    out = {f"poly.{name}": getattr(poly, name) for name in NAMES}
    out |= {f"rows.{f}": getattr(rows, f) for f in ("coeffs", "lower", "upper", "sample", "joint")}
    out |= {f"sets.{f}": getattr(rows.sets, f) for f in ("lo", "hi", "valid", "lo_side", "hi_side")}
    return out


@FAST
@given(problem(), st.integers(2, 200), st.data())
def test_results_do_not_depend_on_the_chunks_or_threads(prob, samples, data):
    """Every chunked stage forced to tiny chunks (derivative pieces, polynomial blocks, jet
    and row tasks) and its tasks run on 2 threads: the same arrays, sets and ends, to the
    bit, as the defaults (one chunk, or a few, in the calling thread)."""
    robot, traj, limits = prob
    lims = [ds.MotorTorque(limits), ds.MotorVelocity(data.draw(log_uniform(0.5, 50.0)))]
    whole = ds.scale(robot, traj, lims, samples=samples)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(_problem, "PIECE_SAMPLES", data.draw(st.integers(1, 40), "piece"))
        mp.setattr(polynomials, "BLOCK_SAMPLES", data.draw(st.integers(1, 9), "block"))
        mp.setattr(jets, "CHUNK_SAMPLES", jets.LANES * data.draw(st.integers(1, 3), "lanes"))
        mp.setattr(feasible, "CHUNK_ROWS", data.draw(st.integers(7, 60), "rows"))
        mp.setattr(_numba, "thread_count", lambda: 2)
        chunked = ds.scale(robot, traj, lims, samples=samples)
    for name, value in _arrays(whole).items():
        other = _arrays(chunked)[name]
        assert value.shape == other.shape and value.dtype == other.dtype, name
        assert np.ascontiguousarray(value).tobytes() == np.ascontiguousarray(other).tobytes(), name
    assert str(chunked) == str(whole)
    assert chunked.feasible.lo.tobytes() == whole.feasible.lo.tobytes()
    assert chunked.feasible.hi.tobytes() == whole.feasible.hi.tobytes()
    assert chunked.ends == whole.ends
