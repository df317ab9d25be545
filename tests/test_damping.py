"""Visco-elastic joints (issue 22, item 3): the damped model's values and feasible sets against
a numerically integrated filter (tests/oracles/damped.py), the laws D → 0 (elastic) and
K → ∞ (rigid), the soundness of the interval enclosures, the simulation of the damped plant
at λ_max, the job file and the refusals."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import dynscale as ds
from clirun import run_cli
from dynscale._problem import sample_derivatives
from dynscale.damping import DAMPED, damped_series, damped_values
from dynscale.errors import InputError
from dynscale.jobs import load_job
from dynscale.paper import paper_case
from oracles import damped as oracle

EXAMPLE = Path(__file__).parent.parent / "examples" / "case1_damped.toml"


def damped_case(name: str, ratio: float, stiffness: float = 100.0):
    """Paper case ``name`` with joint dampers D = ratio · K (ratio in s)."""
    case = paper_case(name)
    robot = case.robot.with_parameters(stiffness=[stiffness, stiffness])
    robot = dataclasses.replace(robot, damping=np.array([ratio * stiffness] * 2))
    return case, robot


@pytest.mark.slow
def test_values_equal_integrated_filter():
    # Case II (gravity) with D/K = 0.1 s, at a λ inside Λ: every damped quantity as the
    # Radau integration of K δ + D δ̇ = τ_L (relative 1e-8; the input is interpolated
    # differently in both: quintic Hermite pieces between the samples vs a fine spline)
    case, robot = damped_case("II", 0.1)
    times = np.linspace(0.0, 1.0, 51)
    lam = 0.42
    got = damped_values(robot, case.trajectory, times, lam)
    want = oracle.damped_values(robot, case.trajectory, times, lam)
    for name in DAMPED:
        scale = np.max(np.abs(want[name]))
        assert np.max(np.abs(got[name] - want[name])) <= 1e-8 * scale, name
    result = ds.scale(robot, case.trajectory, case.limits, samples=times)
    np.testing.assert_allclose(result.scaled_torque(lam), want["torque"], rtol=0, atol=1e-8 * 9)


@pytest.mark.parametrize(
    ("name", "ratio"), [("I", 0.1), pytest.param("II", 0.5, marks=pytest.mark.slow)]
)
def test_ends_against_oracle(name, ratio):
    # each finite end of Λ: the oracle's margin changes sign across it (λ ∓ 1e-5 relative)
    case, robot = damped_case(name, ratio)
    result = ds.scale(robot, case.trajectory, case.limits, samples=51)
    assert result.certificate.message.startswith("damped joints: limits imposed at the samples")
    ends = result.feasible.finite_ends
    assert ends.size >= 1
    for end in ends:
        inside = result.feasible.contains(np.array([end * (1 - 1e-5)]))[0]
        below = oracle.margin(
            robot, case.trajectory, result.times, end * (1 - 1e-5), case.limits.upper
        )
        above = oracle.margin(
            robot, case.trajectory, result.times, end * (1 + 1e-5), case.limits.upper
        )
        assert (below > 0) == bool(inside) and (above > 0) != bool(inside), (end, below, above)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["I", "II", "III"])
@pytest.mark.parametrize("ratio", [0.01, 0.1, 0.5])
def test_sets_against_oracle_scan(name, ratio):
    # a dense λ scan of the integrated damped model (D from 0.01 to 0.5 K·s; D → 0 is the
    # law test below: the oracle's δ̇ = (τ_L − K δ) / D is round-off there) decides every λ
    # the oracle is sure of (|margin| > 1e-6) as Λ does
    case, robot = damped_case(name, ratio)
    result = ds.scale(robot, case.trajectory, case.limits, samples=51)
    top = 1.3 * result.feasible.sup if np.isfinite(result.feasible.sup) else 50.0
    lams = np.linspace(0.02 * top, top, 40)
    margins = [
        oracle.margin(robot, case.trajectory, result.times, x, case.limits.upper) for x in lams
    ]
    sure = np.abs(margins) > 1e-6
    assert sure.sum() >= 0.9 * lams.size
    got = result.feasible.contains(lams[sure])
    assert np.array_equal(got, np.array(margins)[sure] > 0), result.feasible


@pytest.mark.parametrize("name", ["I", "II", "III"])
def test_small_damping_gives_elastic_sets(name):
    # D → 0: D/K = 1e-9 s gives the elastic Λ, every end to 1e-6 relative (III: an island
    # too, whose ends move first order in D: by 1.3e-6 at D/K = 1e-7 s)
    case, robot = damped_case(name, 1e-9)
    damped = ds.scale(robot, case.trajectory, case.limits, samples=51)
    elastic = ds.scale(case.robot, case.trajectory, case.limits, samples=51)
    assert len(damped.feasible) == len(elastic.feasible)
    np.testing.assert_allclose(damped.feasible.lo, elastic.feasible.lo, rtol=1e-6, atol=0)
    np.testing.assert_allclose(damped.feasible.hi, elastic.feasible.hi, rtol=1e-6)
    assert [e.describe() for e in damped.ends] == [e.describe() for e in elastic.ends]


def test_stiff_damped_joint_gives_rigid_sets():
    # K → ∞ with D/K → 0: K = 1e8 N·m/rad and D = 1e4 N·m·s/rad give the rigid Λ (1e-5)
    case, robot = damped_case("II", 1e-4, stiffness=1e8)
    damped = ds.scale(robot, case.trajectory, case.limits, samples=51)
    rigid = ds.scale(case.robot, case.trajectory, case.limits, samples=51, model="rigid")
    np.testing.assert_allclose(damped.feasible.lo, rigid.feasible.lo, rtol=1e-5)
    np.testing.assert_allclose(damped.feasible.hi, rigid.feasible.hi, rtol=1e-5)


def test_zero_damping_is_the_elastic_path_bit_for_bit():
    case = paper_case("III")
    zero = dataclasses.replace(case.robot, damping=np.zeros(2))
    a = ds.scale(case.robot, case.trajectory, case.limits, samples=51)
    b = ds.scale(zero, case.trajectory, case.limits, samples=51)
    assert b.rows.damped is None
    assert np.array_equal(a.feasible.lo, b.feasible.lo)
    assert np.array_equal(a.feasible.hi, b.feasible.hi)
    assert np.array_equal(a.rows.coeffs, b.rows.coeffs)


def test_damped_rigid_model_unchanged():
    # the rigid model (K → ∞) has no deflection for the damper to act on
    case, robot = damped_case("I", 0.1)
    a = ds.scale(case.robot, case.trajectory, case.limits, samples=51, model="rigid")
    b = ds.scale(robot, case.trajectory, case.limits, samples=51, model="rigid")
    assert np.array_equal(a.feasible.hi, b.feasible.hi)


@settings(max_examples=25, deadline=None)
@given(
    ratio=st.floats(1e-4, 0.5),
    a=st.floats(0.0, 3.0),
    width=st.floats(1e-6, 1.0),
    where=st.floats(0.0, 1.0),
    thinned=st.booleans(),
)
def test_enclosures_hold_the_values(ratio, a, width, where, thinned):
    # soundness of the certificate: on any λ-cell the interval enclosure of every damped
    # quantity holds its exact value at any λ of the cell; also with samples between the
    # filter's knots (81 samples, knots 0.05 s apart)
    case, robot = damped_case("II", ratio)
    times = np.linspace(0.0, 1.0, 81 if thinned else 21)
    derivs = sample_derivatives(case.trajectory, times)
    series = damped_series(robot, derivs, times, 0.05 if thinned else 0.0)
    lam = a + where * width
    values = series.values(lam)
    cell_a, cell_b = np.array([a]), np.array([a + width])
    for name in DAMPED:
        lo, hi = series.enclose(name, cell_a, cell_b)
        assert np.all(lo[0] <= values[name]) and np.all(values[name] <= hi[0]), name


@settings(max_examples=25, deadline=None)
@given(ratio=st.floats(1e-3, 0.5), lam=st.floats(0.05, 3.0))
def test_rows_met_where_their_sets_say(ratio, lam):
    # soundness of the refinement's kernels: every row whose certified set holds λ meets
    # its bounds there, by the model's own values at λ (the series, not the enclosures)
    case, robot = damped_case("II", ratio)
    res = ds.scale(robot, case.trajectory, case.limits, samples=21)
    rows = res.rows
    inside = np.array([lam in rows.sets.row(r) for r in range(rows.sets.n_rows)])
    values = rows.damped.values(lam)
    met = (values >= rows.lower) & (values <= rows.upper)
    assert np.all(met[inside]), np.flatnonzero(inside & ~met)
    assert lam not in res.feasible or np.all(met)


def test_simulation_at_lambda_max_within_limits():
    # the damped plant (pinocchio's forward dynamics with the damper beside the spring),
    # driven by the damped feed-forward at λ_max, tracks the path and meets every limit
    case, robot = damped_case("I", 0.1)
    result = ds.scale(robot, case.trajectory, case.limits, samples=201)
    check = ds.verify(robot, case.trajectory, case.limits, result.lambda_max, samples=1001)
    assert check.simulation.tracking_error < 1e-8
    assert check.max_ratio <= 1.0 + 1e-4  # between the 201 samples the torque peaks a bit
    # the elastic feed-forward on the damped plant does not track: the damper matters
    sim = ds.simulate(case.robot, case.trajectory, result.lambda_max, samples=1001, plant=robot)
    assert sim.tracking_error > 1e-4


@pytest.mark.slow
@pytest.mark.parametrize(("name", "ratio"), [("II", 0.5), ("III", 0.1)])
def test_simulation_at_lambda_max_slow(name, ratio):
    case, robot = damped_case(name, ratio)
    result = ds.scale(robot, case.trajectory, case.limits, samples=201)
    check = ds.verify(robot, case.trajectory, case.limits, result.lambda_max, samples=4001)
    assert check.simulation.tracking_error < 1e-8
    assert check.max_ratio <= 1.0 + 1e-4


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"compliance": [0.01, 1e-5, 0.0]}, "damping"),
        ({"motor_coulomb": 1.0}, "damping"),
    ],
)
def test_refused_drive_combinations(change, field):
    case = paper_case("I")
    kwargs = {"stiffness": None if "compliance" in change else 100.0, "rotor_inertia": 0.05}
    with pytest.raises(InputError, match=r"^damping: expected 0") as e:
        ds.ElasticRobot.from_model(case.robot.model, damping=1.0, **kwargs, **change)
    assert e.value.field == field


def test_refused_limits_and_box():
    case, robot = damped_case("I", 0.1)
    with pytest.raises(InputError, match=r"^limits: expected limits of kinds") as e:
        ds.scale(robot, case.trajectory, [ds.TorqueSpeed(90.0, 1.0)], samples=11)
    assert e.value.field == "torque_speed"
    box = ds.Uncertainty(stiffness=(0.9, 1.1))
    with pytest.raises(InputError, match=r"^uncertainty: expected no parameter box") as e:
        ds.scale(robot, case.trajectory, case.limits, samples=11, uncertainty=box)
    from dynscale.timing import optimize_timing

    with pytest.raises(InputError, match=r"^damping: expected 0 .* for optimize"):
        optimize_timing(robot, case.trajectory, case.limits)


def test_negative_damping_refused_in_job_file(tmp_path):
    text = EXAMPLE.read_text().replace("damping = 10.0", "damping = [10.0, -1.0]")
    job = tmp_path / "bad.toml"
    job.write_text(text)
    code, _, err = run_cli(["scale", str(job), "--samples", "11"])
    assert code == 2
    assert "elasticity.damping: expected 2 non-negative values, got [10, -1]" in err


def test_example_job_from_the_cli():
    # the example job as a subprocess: the damped λ_max of scale() and its end
    run = subprocess.run(
        [sys.executable, "-m", "dynscale.cli", "scale", str(EXAMPLE), "--samples", "51", "--json"],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)["cases"]["case1_damped"]
    _, robot = damped_case("I", 0.1)
    case = paper_case("I")
    want = ds.scale(robot, case.trajectory, case.limits, samples=51).lambda_max
    assert out["elastic"]["lambda_max"] == pytest.approx(want, rel=1e-12)
    assert out["elastic"]["lambda_max"] == pytest.approx(2.35982, abs=1e-5)


def test_damped_motion_export_refused_and_drive_record_names_the_dampers(tmp_path):
    # the motion file would carry the undamped spring's θ, θ̇, u: refused, nothing written
    target = tmp_path / "motion.csv"
    code, _, err = run_cli(["scale", str(EXAMPLE), "--samples", "11", "--export", str(target)])
    assert code == 2
    assert "motion: expected a robot without dampers" in err
    assert not target.exists()
    from dynscale.io.drives import drive_from_json, drive_json

    _, robot = damped_case("I", 0.1)
    record = drive_json(robot)
    assert record["damping"] == [10.0, 10.0]
    assert drive_from_json(record, 2)["damping"].tolist() == [10.0, 10.0]
    del record["damping"]  # a record written before dampers existed: none
    assert "damping" not in drive_from_json(record, 2)


def test_damped_quantities_in_figures_and_refusals_elsewhere():
    # the deflection a figure draws is the damped filter's, not the undamped polynomial's
    case, robot = damped_case("I", 0.1)
    res = ds.scale(robot, case.trajectory, case.limits, samples=21)
    lam = 0.5 * res.lambda_max
    want = damped_values(robot, case.trajectory, res.times, lam)["deflection"]
    assert np.array_equal(res.scaled_quantity(lam, "deflection"), want)
    undamped = ds.polynomials.polyval(res.polynomials.deflection, lam)
    assert np.max(np.abs(want - undamped)) > 1e-6  # the damper matters here
    from dynscale.timing import timing_polynomials
    from dynscale.uncertainty import check_uncertainty

    with pytest.raises(InputError, match=r"^damping: expected 0 .* timing rows"):
        timing_polynomials(robot, np.zeros((5, 3, 2)))
    with pytest.raises(InputError, match=r"^uncertainty: expected no dampers"):
        check_uncertainty(ds.Uncertainty(stiffness=(0.9, 1.1)), robot)


def test_scaled_quantities_use_the_stored_series(monkeypatch):
    # a result's damped torque, deflection and motor velocity come from the series its rows
    # were solved with (the filter is not run again per call), the same values bit for bit;
    # a result whose times are not the rows' runs the filter at its own times
    case, robot = damped_case("I", 0.1)
    res = ds.scale(robot, case.trajectory, case.limits, samples=21)
    lam = 0.5 * res.lambda_max
    want = damped_values(robot, case.trajectory, res.times, lam)
    calls = []

    def counted(*args):
        calls.append(args[2])
        return damped_values(*args)

    monkeypatch.setattr("dynscale.scaling.damped_values", counted)
    assert np.array_equal(res.scaled_torque(lam), want["torque"])
    for name in ("deflection", "motor_velocity"):
        assert np.array_equal(res.scaled_quantity(lam, name), want[name])
    assert calls == []
    other = dataclasses.replace(res, times=np.linspace(0.0, 1.0, 11))
    got = other.scaled_torque(lam)
    assert len(calls) == 1 and np.array_equal(calls[0], other.times)
    assert np.array_equal(got, damped_values(robot, case.trajectory, other.times, lam)["torque"])


@pytest.mark.parametrize("budget", [60, 300, 1500])
def test_spent_cell_budget_gives_sets_from_inside(monkeypatch, budget):
    # a refinement stopped by its cell budget keeps its open cells: its Λ, per-joint and row
    # sets lie inside those of the finished refinement (dropped cells used to join their
    # neighbours' runs: case III with D/K = 0.5 s at 201 samples claimed (0, 101.6], the
    # oracle's margin is negative from 8.74 on)
    case, robot = damped_case("III", 0.1)
    full = ds.scale(robot, case.trajectory, case.limits, samples=51)
    assert full.rows.damped.enclosed
    monkeypatch.setattr("dynscale.damping._MAX_CELLS", budget)
    cut = ds.scale(robot, case.trajectory, case.limits, samples=51)
    assert not cut.rows.damped.enclosed
    pairs = [(cut.feasible, full.feasible), *zip(cut.per_joint, full.per_joint, strict=True)]
    rows = cut.rows.sets
    pairs += [(rows.row(r), full.rows.sets.row(r)) for r in range(rows.n_rows)]
    for small, large in pairs:
        assert (small & large) == small, (small, large)


@pytest.mark.parametrize("name", ["I", "II"])
def test_the_sets_do_not_depend_on_how_many_cells_are_enclosed_at_once(monkeypatch, name):
    # ρ's enclosures are held for a block of cells at a time (every cell at once took 5 GB
    # at 20,001 samples): one cell at a time must give the same row sets, bit for bit,
    # with the same side named at every end, on a refinement that cuts cells many times
    case, robot = damped_case(name, 0.3)
    whole = ds.scale(robot, case.trajectory, case.limits, samples=101)
    monkeypatch.setattr("dynscale.damping._RHO_VALUES", 1)
    single = ds.scale(robot, case.trajectory, case.limits, samples=101)
    assert whole.rows.damped.enclosed == single.rows.damped.enclosed
    for field in dataclasses.fields(whole.rows.sets):  # NaN where a row has fewer intervals
        np.testing.assert_array_equal(
            getattr(single.rows.sets, field.name), getattr(whole.rows.sets, field.name)
        )
    assert whole.feasible == single.feasible and whole.ends == single.ends


def test_fine_grid_is_enclosed_tightly():
    # 201 samples of case I with D/K = 0.1 s (spacing 0.005 s, 20 times finer than the
    # filter): once not enclosed, now every end to 1e-9, the model's own values (the
    # series at one λ) meeting every limit just below λ_max and breaking one just above
    case, robot = damped_case("I", 0.1)
    result = ds.scale(robot, case.trajectory, case.limits, samples=201)
    assert result.rows.damped.enclosed
    rows, end = result.rows, result.lambda_max
    for lam, inside in ((end * (1 - 3e-9), True), (end * (1 + 3e-9), False)):
        values = rows.damped.values(lam)
        met = np.all((values >= rows.lower) & (values <= rows.upper))
        assert met == inside, lam


@pytest.mark.slow
def test_fine_grid_is_enclosed():
    # 1,001 samples of case I with D/K = 0.1 s: a spacing 100 times finer than the filter's
    # time constant, whose tails' round-off used to leave the ends open (λ_max 2.26591, 4 %
    # short); now enclosed, its end where the integrated filter's margin changes sign
    case, robot = damped_case("I", 0.1)
    result = ds.scale(robot, case.trajectory, case.limits, samples=1001)
    assert result.rows.damped.enclosed
    end = result.lambda_max
    for lam, inside in ((end * (1 - 1e-5), True), (end * (1 + 1e-5), False)):
        margin = oracle.margin(robot, case.trajectory, result.times, lam, case.limits.upper)
        assert (margin > 0) == inside, (lam, margin)


def test_a_certified_run_says_which_model_it_could_not_certify(monkeypatch):
    # The text said "scaling: certified" while the elastic (damped) certificate was not
    # reached, so its set was given from inside only. The example is certified now: a cell
    # budget too small to enclose its sets stands in for a job that is not.
    monkeypatch.setattr("dynscale.damping._MAX_CELLS", 60)
    code, out, _ = run_cli(["scale", str(EXAMPLE)])
    result = load_job(EXAMPLE).run()
    cert = result.results["elastic"].certificate
    assert code == 0 and cert is not None and not cert.certified  # the oracle: the result
    line = next(line for line in out.splitlines() if line.startswith("  scaling: "))
    assert line.startswith("  scaling: certified, rtol = 1e-06; elastic: not certified (")
    assert cert.message in line and "rigid" not in line  # the rigid model's is certified
    assert result.results["rigid"].certificate.certified
    # a sampled run certifies nothing, and says only how it sampled
    _, out, _ = run_cli(["scale", str(EXAMPLE), "--samples", "51"])
    assert "  scaling: 51 equally spaced samples\n" in out


@pytest.mark.parametrize("samples", [2001, 10001])
def test_grids_finer_than_the_knots_keep_the_sets_of_the_coarse_grid(samples):
    # 10,001 samples of case I with D/K = 0.1 s: the pieces' higher derivatives were
    # round-off, no cell could be decided, and after 50 s Λ came out from inside at
    # (0, 1.268] against 2.357, its end named at t = 0.9996 s where no limit is near. The
    # filter's input now goes through knots no closer than 1/2000 of the duration or 1/1000
    # of its time constant at the undamped model's largest end: enclosed,
    # the end is where the integrated filter's margin changes sign, at the sample of the
    # coarse grid's end, and λ_max within 1e-6 of the 2001 samples' (the input through the
    # knots is within O(h⁶) of the samples')
    case, robot = damped_case("I", 0.1)
    coarse = ds.scale(robot, case.trajectory, case.limits, samples=2001)
    result = ds.scale(robot, case.trajectory, case.limits, samples=samples)
    assert result.rows.damped.enclosed
    assert result.lambda_max == pytest.approx(coarse.lambda_max, rel=1e-6)
    end = result.ends[-1]
    assert (end.joint, end.kind) == (1, "torque") and abs(end.time - 0.3105) < 1e-3
    near = result.times[np.abs(result.times - end.time) < 0.02]
    for lam, inside in (
        (result.lambda_max * (1 - 1e-5), True),
        (result.lambda_max * (1 + 1e-5), False),
    ):
        margin = oracle.margin(robot, case.trajectory, near, lam, case.limits.upper)
        assert (margin > 0) == inside, (lam, margin)


@pytest.mark.parametrize("factor", [1e-2, 7.0, 1e3])
def test_the_knots_keep_the_sets_proportional_to_the_duration(factor):
    # Λ(c T) = c Λ(T) on a grid finer than the knots: they are spaced relative to the
    # duration, and so is everything the damper does (its time constant meets λ).
    case, robot = damped_case("I", 0.1)
    traj = case.trajectory
    slow = ds.RestToRest(traj.q0, traj.qf, factor * traj.duration)
    a = ds.scale(robot, traj, case.limits, samples=5001)
    b = ds.scale(robot, slow, case.limits, samples=5001)
    assert a.rows.damped.enclosed and b.rows.damped.enclosed
    for sa, sb in zip([a.feasible, *a.per_joint], [b.feasible, *b.per_joint], strict=True):
        assert len(sa) == len(sb) and sb.isclose(
            ds.IntervalSet(factor * sa.lo, factor * sa.hi), rtol=1e-8
        )


def test_a_move_before_a_long_hold_keeps_the_moves_sets():
    # Knots spaced by the duration alone were 0.5 s apart for a 1 s move before a 999 s
    # hold: the interpolant missed the move, and λ_max 2.36809 was enclosed and certified
    # where the integrated filter breaks the torque limit by 0.9 % (λ_max of the move
    # alone 2.35695). The filter's time constant now spaces them too.
    from dynscale.trajectory import PathChain

    case, robot = damped_case("I", 0.1)
    move = case.trajectory
    hold = PathChain((move, ds.RestToRest(move.qf, move.qf, 999.0)))
    times = np.union1d(np.linspace(0.0, 1.0, 2001), np.linspace(1.0, 1000.0, 2001))
    result = ds.scale(robot, hold, case.limits, samples=times)
    alone = ds.scale(robot, move, case.limits, samples=2001)
    assert result.rows.damped.enclosed
    assert result.lambda_max == pytest.approx(alone.lambda_max, rel=1e-9)
    near = np.linspace(0.25, 0.37, 241)
    for lam, inside in (
        (result.lambda_max * (1 - 1e-5), True),
        (result.lambda_max * (1 + 1e-5), False),
    ):
        margin = oracle.margin(robot, move, near, lam, case.limits.upper)
        assert (margin > 0) == inside, (lam, margin)
