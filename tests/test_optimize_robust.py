"""Robust time-optimal timing over a parameter box (issue 21), against independent oracles.

* brute force: the robust timing meets every limit at every model that puts each joint's K
  and J independently at either end of its range and the payload at either end of its range
  (2^(2n+1) = 32 models of the 2R arm), by the core's dynamics on a dense grid;
* each vertex model's own optimized timing is not slower than the robust one (the robust
  NLP holds the rows of all of them);
* a box shrunk to the nominal point gives the nominal optimized timing.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import dynscale as ds
from dynscale.timing import direct_quantities, driver, optimize_timing, torque_ratios
from dynscale.timing.robust import near_rows, robust_table
from dynscale.timing.rows import dense_check, row_table
from dynscale.uncertainty import vertex_models

pytest.importorskip("casadi")

PATH = ds.RestToRest(np.radians([-90, 0]), np.radians([30, 60]), 1.0)
ROBOT = ds.planar_2r(gravity=True, stiffness=[100.0, 80.0], rotor_inertia=[0.05, 0.04])
TORQUE = np.array([90.0, 40.0])
THETA_DOT = np.array([6.0, 8.0])
LIMITS = (ds.MotorTorque(TORQUE), ds.MotorVelocity(THETA_DOT))
BOX = ds.Uncertainty(
    stiffness=[[0.8, 1.2], [0.7, 1.1]],
    rotor_inertia=[0.9, 1.1],
    payload_mass=[0.0, 1.5],
    payload_com=[0.25, 0.0, 0.0],
)
#: One level of few intervals: the properties hold at any level, the test stays fast.
OPTS = dict(levels=1, initial_intervals=8)


@pytest.fixture(scope="module")
def robust():
    return optimize_timing(ROBOT, PATH, LIMITS, uncertainty=BOX, **OPTS)


def corner_robots():
    """Every corner of the box with each joint's K and J on its own (not the vertex models)."""
    k, j = BOX.factors("stiffness", 2), BOX.factors("rotor_inertia", 2)
    for ends in itertools.product((0, 1), repeat=4):
        kf = np.array([k[0, ends[0]], k[1, ends[1]]])
        jf = np.array([j[0, ends[2]], j[1, ends[3]]])
        base = ROBOT.with_parameters(
            stiffness=np.asarray(ROBOT.stiffness) * kf,
            rotor_inertia=np.asarray(ROBOT.rotor_inertia) * jf,
        )
        for mass in BOX.payload_mass:
            robot = base
            if mass > 0:
                robot = ds.with_payload(base, float(mass), com=BOX.payload_com)
            yield robot


def test_robust_timing_meets_every_limit_at_every_corner(robust):
    assert robust.success and robust.certified and robust.vertices == 8
    t = np.linspace(0.0, robust.T, 20001)
    derivs = robust.motion.derivatives(t)
    worst = 0.0
    for robot in corner_robots():
        values = direct_quantities(robot, derivs, "elastic")
        ratio = max(
            float(np.max(np.abs(values["torque"]) / TORQUE)),
            float(np.max(np.abs(values["motor_velocity"]) / THETA_DOT)),
        )
        worst = max(worst, ratio)
    assert worst <= 1.0 + 1e-6
    assert worst >= 1.0 - 1e-3  # a limit is active somewhere: the timing is not merely slow
    assert robust.max_ratio == pytest.approx(worst, abs=1e-6)
    # simulated at every vertex model, and the robust uniform optimum beside it
    assert robust.tracking_error <= 1e-6
    uniform = ds.scale_certified(ROBOT, PATH, LIMITS, uncertainty=BOX)
    assert robust.uniform_T == pytest.approx(PATH.duration / uniform.lambda_max, rel=1e-12)
    assert robust.T < robust.uniform_T


@pytest.mark.slow
def test_no_vertex_model_is_slower_on_its_own(robust):
    for v in vertex_models(BOX, ROBOT, "elastic"):
        own = optimize_timing(v.robot, PATH, LIMITS, simulate=False, **OPTS)
        assert own.certified
        assert own.T <= robust.T * (1.0 + 1e-6), v.label
    nominal = optimize_timing(ROBOT, PATH, LIMITS, simulate=False, **OPTS)
    assert nominal.T < robust.T


def test_the_check_of_every_vertex_is_each_vertex_checked_alone(robust):
    """dense_check(vertices=) shares the motion and the link jets between the vertices: the
    same numbers, bit for bit, as checking each vertex model on its own."""
    vertices = vertex_models(BOX, ROBOT, "elastic")
    t = np.linspace(0.0, robust.T, 3001)
    both = dense_check(ROBOT, robust.motion, LIMITS, "elastic", t, vertices)
    alone = [dense_check(v.robot, robust.motion, LIMITS, "elastic", t) for v in vertices]
    assert np.array_equal(both.ratio, np.concatenate([a.ratio for a in alone], axis=1))
    assert both.kinds == sum((a.kinds for a in alone), ())


def test_the_torque_band_is_the_worst_of_all_corners(robust):
    """The figures' band over the box is the least and greatest normalized torque over all
    32 corners (each joint's K and J on its own), evaluated here directly; the nominal line
    lies in it."""
    series = torque_ratios(robust, samples=801)
    t, band = series["box"]
    assert band.shape == (801, 2, 2) and np.array_equal(t, series["optimized"][0])
    derivs = robust.motion.derivatives(t)
    each = np.stack(
        [direct_quantities(r, derivs, "elastic")["torque"] / TORQUE for r in corner_robots()]
    )
    np.testing.assert_allclose(band[..., 0], each.min(axis=0), rtol=0, atol=1e-9)
    np.testing.assert_allclose(band[..., 1], each.max(axis=0), rtol=0, atol=1e-9)
    nominal = series["optimized"][1]
    assert np.all(band[..., 0] <= nominal + 1e-12) and np.all(nominal <= band[..., 1] + 1e-12)
    assert np.max(band[..., 1] - band[..., 0]) > 0.05  # the box is visible


def test_the_torque_figure_draws_the_band_under_the_nominal_line(robust):
    from matplotlib.collections import PolyCollection

    from dynscale.plots import plot_torque_ratios

    drawn = plot_torque_ratios(torque_ratios(robust, samples=201), 1, color="tab:blue")
    bands = [c for c in drawn.ax.collections if isinstance(c, PolyCollection)]
    assert [b.get_label() for b in bands] == ["over the box"]
    assert drawn.lines["optimized"].get_label().startswith("optimized, nominal")
    assert "uniform" in drawn.lines


def test_active_limits_name_the_vertex_model_whose_limit_it_is(robust):
    spans = robust.active_limits()
    assert spans and all(a["vertex"] for a in spans)  # θ̇ depends on K and the payload
    vertices = vertex_models(BOX, ROBOT, "elastic")
    t = robust.check.times
    for a in spans:
        joint = a["joint"] - 1
        named = [v for v in vertices if v.describe(joint, a["kind"]) == a["vertex"]]
        inside = (t >= a["start"]) & (t <= a["end"])
        # the vertex named has the limit active over the span, each checked on its own
        best = 0.0
        for v in named:
            alone = dense_check(v.robot, robust.motion, LIMITS, "elastic", t[inside])
            mine = [k == a["kind"] for k in alone.kinds] & (alone.joints == joint)
            best = max(best, float(alone.ratio[:, mine].min()))
        assert best >= 1.0 - 1e-3, a
    assert len({tuple(a.items()) for a in spans}) == len(spans)  # no span twice


def test_a_box_of_the_nominal_point_gives_the_nominal_timing():
    point = ds.Uncertainty(stiffness=[1.0, 1.0], rotor_inertia=[1.0, 1.0])
    one = optimize_timing(ROBOT, PATH, LIMITS, uncertainty=point, simulate=False, **OPTS)
    nominal = optimize_timing(ROBOT, PATH, LIMITS, simulate=False, **OPTS)
    assert one.vertices == 1 and one.uncertainty is point
    # The same optimum; the box's NLPs start from its near rows, the nominal one's from
    # every row, so IPOPT's iterates differ: to its tolerance on T (ipopt.tol 1e-7;
    # measured 7.1e-8 apart, 4.6e-12 at ipopt.tol 1e-9).
    assert one.T == pytest.approx(nominal.T, rel=2e-7)
    assert one.uniform_T == pytest.approx(nominal.uniform_T, rel=1e-12)


def test_rows_equal_at_two_vertices_are_stacked_once():
    vertices = vertex_models(BOX, ROBOT, "elastic")
    table, vertex = robust_table(vertices, PATH, LIMITS, "elastic", 201, 0.0)
    # torque rows: 8 distinct models; θ̇ = q̇ + τ̇/K does not depend on J: 4 of them
    torque = [k == "torque" for k in table.kinds]
    assert sum(torque) == 8 * 2 and len(table.kinds) - sum(torque) == 4 * 2
    for k, v in enumerate(vertices):  # each kept row is its vertex's own, untouched
        own = row_table(v.robot, PATH, LIMITS, "elastic", 201, 0.0)
        mine = np.flatnonzero(vertex == k)
        for r in mine:
            same = [
                c
                for c in range(own.coeffs.shape[1])
                if own.kinds[c] == table.kinds[r] and own.joints[c] == table.joints[r]
            ]
            assert np.array_equal(own.coeffs[:, same[0]], table.coeffs[:, r])


def test_a_bad_box_is_refused_naming_the_argument():
    with pytest.raises(ds.InputError, match=r"uncertainty: expected a dynscale\.Uncertainty"):
        optimize_timing(ROBOT, PATH, LIMITS, uncertainty={"stiffness": [0.8, 1.2]}, **OPTS)
    with pytest.raises(ds.InputError, match="stiffness: expected 1 or 2 ranges"):
        optimize_timing(ROBOT, PATH, LIMITS, uncertainty=ds.Uncertainty(stiffness=[[1, 1]] * 3))


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.1, 1.5))
def test_the_nlp_keeps_each_groups_worst_row_where_it_nears_its_bound(seed, near):
    rng = np.random.default_rng(seed)
    kinds = ("torque",) * 6 + ("motor_velocity",) * 3
    joints = np.array([0, 1, 0, 1, 0, 1, 0, 0, 0])
    ratio = rng.uniform(0.0, 2.0, (30, len(kinds)))
    keep = set(near_rows(ratio, kinds, joints, near).tolist())
    want = set()  # by brute force: point by point, group by group
    for p in range(ratio.shape[0]):
        for group in {(k, j) for k, j in zip(kinds, joints, strict=True)}:
            cols = [r for r in range(len(kinds)) if (kinds[r], joints[r]) == group]
            best = max(cols, key=lambda r: ratio[p, r])
            if ratio[p, best] >= near:
                want.add(best)
    assert keep == want


def every_row(ratio, kinds, joints, near=None):
    return np.arange(ratio.shape[1])


def test_the_row_exchange_gives_the_timing_of_every_row(robust, monkeypatch):
    monkeypatch.setattr(driver, "near_rows", every_row)  # the NLP holds every row
    full = optimize_timing(ROBOT, PATH, LIMITS, uncertainty=BOX, simulate=False, **OPTS)
    assert full.certified and robust.certified
    assert robust.T == pytest.approx(full.T, rel=1e-6)


def start_with_one_row(ratio, kinds, joints, near=None):
    """The NLP's start (``near`` left at its default) is joint 1's torque at the first
    vertex; the rows violated after a solve are those of near_rows."""
    return np.array([0]) if near is None else near_rows(ratio, kinds, joints, near)


def test_a_row_left_out_that_the_law_violates_joins_the_nlp(robust, monkeypatch):
    monkeypatch.setattr(driver, "near_rows", start_with_one_row)
    lines: list[str] = []
    one = optimize_timing(
        ROBOT, PATH, LIMITS, uncertainty=BOX, simulate=False, progress=lines.append, **OPTS
    )
    counts = [int(line.split()[0]) for line in lines if line.endswith("rows in the NLP")]
    assert counts[0] == 1 and counts[-1] > 1 and counts == sorted(counts)
    assert one.certified
    # the same optimum, to what the last rounds leave to slowing (driver.SLOWED_EXCESS):
    # the runs stop their rounds at other points
    assert one.T == pytest.approx(robust.T, rel=driver.SLOWED_EXCESS)


def test_the_certified_robust_set_of_a_steep_law_holds_between_its_dense_points():
    """The optimized rigid law starts and ends steep; its torque peaks there are µs wide.
    scale_certified did not refine the peaks between its dense points for a box: its
    robust λ_max was 3e-5 above what every vertex model, each a robot of its own scaled on
    a grid of 0.5 µs over the first and last 3 ms, meets; and a box of one point gave 3e-5
    more than that robot's own certified set."""
    robot, limits = ds.planar_2r(), [90.0, 30.0]
    law = optimize_timing(robot, PATH, limits, model="rigid", simulate=False).motion
    ends = np.linspace(0.0, 3e-3, 6001)
    times = np.unique(np.r_[ends, np.linspace(0.0, law.duration, 2001), law.duration - ends])
    box = ds.Uncertainty(rotor_inertia=[0.9, 1.1], payload_mass=[0.0, 0.5])
    cert = ds.scale_certified(robot, law, limits, model="rigid", uncertainty=box, rtol=1e-6)
    assert cert.certified, cert.certificate.message
    brute = np.inf
    for factor, mass in itertools.product((0.9, 1.1), (0.0, 0.5)):
        corner = robot.with_parameters(rotor_inertia=np.asarray(robot.rotor_inertia) * factor)
        corner = ds.with_payload(corner, mass) if mass else corner
        brute = min(brute, ds.scale(corner, law, limits, model="rigid", samples=times).lambda_max)
    assert brute * (1 - 1e-5) <= cert.lambda_max <= brute * (1 + 1e-6)
    point = ds.Uncertainty(rotor_inertia=[1.0, 1.0])
    one = ds.scale_certified(robot, law, limits, model="rigid", uncertainty=point, rtol=1e-6)
    plain = ds.scale_certified(robot, law, limits, model="rigid", rtol=1e-6)
    assert one.lambda_max == pytest.approx(plain.lambda_max, rel=1e-6)
