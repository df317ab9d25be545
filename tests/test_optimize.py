"""Tests of dynscale.timing: the twelve-monomial polynomial and the optimizer."""

import json

import numpy as np
import pytest

import dynscale
from dynscale.jets import dynamics_jets
from dynscale.paper import paper_case
from dynscale.polynomials import lambda_polynomials
from dynscale.quantities import NAMES
from dynscale.timing import (
    MONOMIALS,
    WEIGHTS,
    SplineTiming,
    TimedPath,
    TimingOptions,
    chain_rule,
    dense_check,
    direct_quantities,
    monomial_values,
    optimize_timing,
    path_derivatives,
    timing_polynomials,
)

pytest.importorskip("casadi")

#: Knot intervals of the first refinement level by default.
FIRST = TimingOptions().initial_intervals

QUANTITIES = NAMES  # every limited quantity (tests/test_quantities.py: every layer's list)


# --- the twelve-monomial polynomial -------------------------------------------------------


def test_monomials_are_the_twelve_of_weighted_degree_at_most_4():
    assert len(MONOMIALS) == 12 and len(set(MONOMIALS)) == 12
    assert sorted(WEIGHTS.tolist()) == [0, 1, 2, 2, 3, 3, 3, 4, 4, 4, 4, 4]


@pytest.mark.parametrize("name", ["I", "II", "III"])
@pytest.mark.parametrize("model", ["elastic", "rigid"])
def test_polynomial_equals_direct_dynamics_at_random_timing(name, model):
    case = paper_case(name)
    rng = np.random.default_rng(7)
    s = rng.uniform(0.0, 1.0, 40)
    path = path_derivatives(case.trajectory, s)
    poly = timing_polynomials(case.robot, path, model, s=s)
    timing = rng.normal(size=(4, s.size)) * np.array([[3.0], [20.0], [300.0], [5000.0]])
    direct = direct_quantities(case.robot, chain_rule(path, timing), model)
    for q in QUANTITIES:
        ref = direct[q]
        scale = max(float(np.abs(ref).max()), 1e-300)
        assert np.abs(poly.evaluate(q, timing) - ref).max() <= 1e-10 * scale, q


def test_polynomial_on_a_general_robot():
    import pinocchio as pin

    robot = dynscale.ElasticRobot.from_model(
        pin.buildSampleModelManipulator(),
        stiffness=3000.0,
        rotor_inertia=0.2,
        link_friction=0.01,
        motor_friction=0.02,
    )
    traj = dynscale.RestToRest(np.zeros(6), np.linspace(0.3, 1.1, 6), 0.8)
    rng = np.random.default_rng(3)
    s = rng.uniform(0.0, 1.0, 25)
    path = path_derivatives(traj, s)
    poly = timing_polynomials(robot, path, "elastic")
    timing = rng.normal(size=(4, s.size)) * np.array([[2.0], [8.0], [60.0], [400.0]])
    ref = direct_quantities(robot, chain_rule(path, timing), "elastic")["torque"]
    assert np.abs(poly.evaluate("torque", timing) - ref).max() <= 1e-10 * np.abs(ref).max()


@pytest.mark.parametrize("name", ["II", "III"])
def test_uniform_timing_reduces_to_the_lambda_polynomial(name):
    case = paper_case(name)
    traj = case.trajectory
    s = np.linspace(0.0, 1.0, 31)
    poly = timing_polynomials(case.robot, path_derivatives(traj, s), "elastic")
    derivs = traj.derivatives(s * traj.duration)
    lam = lambda_polynomials(case.robot, derivs, dynamics_jets(case.robot, derivs), "elastic")
    uni = poly.uniform(traj.duration)
    for q in QUANTITIES:
        ref = getattr(lam, q)
        assert np.allclose(getattr(uni, q), ref, rtol=1e-10, atol=1e-10 * np.abs(ref).max())


def test_monomial_values_checks_shape():
    with pytest.raises(ValueError, match="timing: expected shape"):
        monomial_values(np.zeros((3, 2)))


def test_timed_path_is_the_chain_rule_of_its_parts():
    case = paper_case("I")
    law = SplineTiming([0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1], [0, 0, 0.3, 0.7, 1, 1], 5, 0.5)
    motion = TimedPath(case.trajectory, law)
    t = np.linspace(0.0, 0.5, 7)
    h = 1e-5
    q = motion.derivatives(t[1:-1])
    fd = (motion.derivatives(t[1:-1] + h)[0] - motion.derivatives(t[1:-1] - h)[0]) / (2 * h)
    assert np.allclose(q[1], fd, rtol=1e-6, atol=1e-8)


# --- the optimizer (fast variants) --------------------------------------------------------


@pytest.fixture(scope="module")
def case_i_fast():
    case = paper_case("I")
    return case, optimize_timing(
        case.robot, case.trajectory, case.limits, levels=1, initial_intervals=8
    )


def test_fast_case_i_is_certified_and_faster_than_uniform(case_i_fast):
    _, res = case_i_fast
    assert res.success and res.certified
    assert res.max_ratio <= 1.0 + 1e-6
    assert res.T <= res.uniform_T  # the warm start is never worse than the uniform timing
    assert res.T < 0.30  # 27 % below the uniform 0.3943 s already at 8 intervals
    assert abs(res.uniform_T - 0.39434) < 1e-4
    assert res.tracking_error <= 1e-7 and res.final_velocity <= 1e-6
    assert res.check_samples >= 100 * res.levels[-1].points
    assert [lv.intervals for lv in res.levels] == [8]
    assert res.levels[0].status == "Solve_Succeeded"


def test_fast_case_i_is_rest_to_rest_and_monotone(case_i_fast):
    case, res = case_i_fast
    ends = res.motion.derivatives(np.array([0.0, res.T]))
    assert np.abs(ends[1:]).max() < 1e-12  # q̇ … q⁽⁴⁾ vanish at both ends
    assert np.allclose(ends[0], case.trajectory.derivatives([0.0, 1.0])[0], atol=1e-12)
    t = np.linspace(0.0, res.T, 20001)
    sd = res.timing.derivatives(t)
    assert sd[0][0] == 0.0 and abs(sd[0][-1] - 1.0) < 1e-14
    assert sd[1].min() >= -1e-12 and np.all(np.diff(sd[0]) >= -1e-15)
    assert np.all(np.diff(res.timing.coefficients) >= 0)


def test_dense_check_is_independent_of_the_nlp(case_i_fast):
    case, res = case_i_fast
    # 50 000 points with the core's dynamics, unrelated to the collocation grid.
    t = np.linspace(0.0, res.T, 50_001)
    check = dense_check(case.robot, res.motion, (case.limits,), "elastic", t)
    assert check.max_ratio <= 1.0 + 1e-6
    u = direct_quantities(case.robot, res.motion.derivatives(t), "elastic")["torque"]
    assert np.isclose(np.abs(u / case.limits.upper).max(), check.max_ratio, rtol=1e-12)
    # and a limit is active somewhere: the timing is tight
    assert check.max_ratio > 1.0 - 1e-4
    assert res.active_limits()


def test_rest_timing_mode_zeroes_the_timing_derivatives():
    case = paper_case("I")
    res = optimize_timing(
        case.robot,
        case.trajectory,
        case.limits,
        levels=1,
        initial_intervals=8,
        rest="timing",
        simulate=False,
    )
    assert res.certified
    sd = res.timing.derivatives(np.array([0.0, res.T]))
    assert np.abs(sd[1:]).max() < 1e-9
    # the uniform timing s = t/T is outside this spline space: at 8 intervals the flat ends
    # cost more than the non-uniform timing gains (see the report); the start is kept feasible
    assert np.isfinite(res.T)


def test_samples_and_csv(case_i_fast, tmp_path):
    _, res = case_i_fast
    data = res.samples(51)
    assert data["q"].shape == (5, 51, 2) and data["u"].shape == (51, 2)
    assert data["theta"].shape == (51, 2) and data["theta_dot"].shape == (51, 2)
    path = res.to_csv(tmp_path / "timing.csv", count=21)
    header = path.read_text().splitlines()[0].split(",")
    assert header[:6] == ["t", "s", "s_d1", "s_d2", "s_d3", "s_d4"]
    assert "q_d4_2" in header and "u_1" in header and "theta_dot_2" in header
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    assert table.shape == (21, len(header))
    assert np.isclose(table[-1, 0], res.T)
    d = res.to_dict()
    assert d["certified"] and d["levels"][0]["intervals"] == 8 and d["T"] == res.T


def test_rigid_model_fast():
    case = paper_case("I")
    res = optimize_timing(case.robot, case.trajectory, case.limits, model="rigid", levels=1)
    assert res.certified and res.T <= res.uniform_T
    assert res.tracking_error <= 1e-7


def test_infeasible_job_is_reported_with_the_reason():
    robot = dynscale.planar_2r(gravity=True)
    traj = dynscale.RestToRest([0.0, 0.0], [0.5, 0.5], 1.0)  # arm horizontal at rest
    res = optimize_timing(robot, traj, [2.0, 2.0], levels=1)
    assert not res.success and not res.certified
    assert res.timing is None and res.T == float("inf")
    assert "no feasible timing" in res.message and "gravity" in res.message
    assert "joint 1" in res.message
    with pytest.raises(ValueError, match="samples: expected a result with a timing"):
        res.samples()


def test_solver_failure_is_reported_with_ipopt_status():
    case = paper_case("I")
    res = optimize_timing(
        case.robot, case.trajectory, case.limits, levels=1, max_iter=1, simulate=False
    )
    assert res.status == "Maximum_Iterations_Exceeded"
    assert "Maximum_Iterations_Exceeded" in res.message
    assert res.levels[0].status == "Maximum_Iterations_Exceeded"
    # what is returned is the certified uniform start, not the failed iterate
    assert res.certified and abs(res.T - res.uniform_T) <= 1e-6 * res.uniform_T


def test_bad_arguments():
    case = paper_case("I")
    with pytest.raises(ValueError, match="degree: expected 5 or 7"):
        optimize_timing(case.robot, case.trajectory, case.limits, degree=6)
    with pytest.raises(ValueError, match="rest: expected one of"):
        optimize_timing(case.robot, case.trajectory, case.limits, rest="never")
    with pytest.raises(ValueError, match="model: expected one of"):
        optimize_timing(case.robot, case.trajectory, case.limits, model="soft")


def test_cli_json(capsys):
    from dynscale.cli import main

    code = main(["optimize", "--case", "I", "--levels", "1", "--json", "--quiet"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    for model in ("elastic", "rigid"):
        for key in ("T", "certified", "max_ratio", "tracking_error"):
            assert key in out[model]
        assert out[model]["certified"] is True
        assert out["uniform"][model]["T"] > out[model]["T"]
    assert out["rigid"]["elastic_max_ratio"] > 1.0  # the elastic arm cannot follow it


def test_cli_bad_input(capsys):
    from dynscale.cli import main

    assert main(["optimize", "does-not-exist.toml", "--quiet"]) == 2


def test_warm_started_exchange_rounds_give_the_same_timing_in_fewer_iterations():
    case = paper_case("I")
    kw = dict(levels=1, simulate=False)
    cold = optimize_timing(case.robot, case.trajectory, case.limits, warm_start=False, **kw)
    warm = optimize_timing(case.robot, case.trajectory, case.limits, **kw)
    assert cold.certified and warm.certified
    assert abs(warm.T - cold.T) <= 1e-6 * cold.T
    assert warm.levels[0].iterations < cold.levels[0].iterations


def test_target_stops_the_refinement():
    case = paper_case("I")
    res = optimize_timing(
        case.robot, case.trajectory, case.limits, levels=3, target=0.30, simulate=False
    )
    assert [lv.intervals for lv in res.levels] == [FIRST]
    assert res.certified and res.T <= 0.30


def test_path_dependent_bounds_are_read_at_the_path_parameter(case_i_fast):
    from dynscale.limits import MotorTorque
    from dynscale.scaling import solve_at
    from dynscale.timing import bounds_on_timing

    case, res = case_i_fast

    def upper(s):
        return np.outer(1.2 - 0.4 * np.asarray(s), [90.0, 30.0])

    lim = MotorTorque(upper)
    composed = bounds_on_timing((lim,), res.timing)[0]
    tau = np.linspace(0.0, 1.0, 9)
    assert np.allclose(composed.upper(tau), upper(res.timing.normalized(tau)[0]))
    # The core's scaling of the motion with the composed limit agrees with the dense check
    # (which reads s from the timing): slowed by its λ_max, the motion just meets the bound.
    t = np.linspace(0.0, res.T, 2001)
    check = dense_check(case.robot, res.motion, (lim,), "elastic", t)
    scaled = solve_at(case.robot, res.motion, (composed,), t, "elastic")
    naive = solve_at(case.robot, res.motion, (lim,), t, "elastic")
    lam = scaled.lambda_max
    assert check.max_ratio > 1.0 and lam < 1.0  # the bound falls to 0.8 × the limit at s = 1
    assert naive.lambda_max != pytest.approx(lam, rel=1e-6)  # read at t/T: another answer
    slow = TimedPath(case.trajectory, res.timing.with_duration(res.T / lam))
    t_slow = t / lam
    assert dense_check(case.robot, slow, (lim,), "elastic", t_slow).max_ratio == (
        pytest.approx(1.0, abs=1e-6)
    )


def test_path_dependent_bound_end_to_end():
    from dynscale.limits import MotorTorque

    case = paper_case("I")
    lim = MotorTorque(lambda s: np.outer(1.2 - 0.4 * np.asarray(s), [90.0, 30.0]))
    res = optimize_timing(case.robot, case.trajectory, lim, levels=1, simulate=False)
    assert res.certified and res.continuous and res.max_ratio <= 1.0 + 1e-6
    assert res.T < res.uniform_T


def test_toppra_comparison():
    pytest.importorskip("toppra")
    from dynscale.timing import toppra_json, toppra_timing

    case = paper_case("I")
    topp = toppra_timing(case.robot, case.trajectory, case.limits)
    assert topp["success"], topp["message"]
    # TOPP-RA's rigid optimum is below the rigid uniform optimum (0.4292 s) and below the
    # smooth rigid optimum of optimize_timing at 16 intervals (0.2809 s)
    assert 0.25 < topp["T"] < 0.2809
    assert topp["rigid_ratio"] <= 1.01  # within its interpolation discretization
    # the elastic torque its timing would need: far above the limit, growing with the fit
    (n1, e1, _, r1), (n2, e2, _, r2) = topp["elastic_by_fit"]
    assert n1 < n2 and e2 < e1 and r2 > r1 > 10.0
    assert topp["capped_span"] < 0.05 and not topp["ignored"]
    json.dumps(toppra_json(topp))


def test_toppra_missing_is_reported(monkeypatch):
    import builtins

    from dynscale.report import toppra_text
    from dynscale.timing import toppra_json, toppra_timing

    real = builtins.__import__

    def no_toppra(name, *args, **kwargs):
        if name.startswith("toppra"):
            raise ImportError(name)
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_toppra)
    case = paper_case("I")
    assert toppra_timing(case.robot, case.trajectory, case.limits) is None
    assert "not installed" in toppra_text(toppra_json(None))


def test_cli_report(tmp_path, capsys):
    from dynscale.cli import main

    report = tmp_path / "case1.md"
    code = main(
        [
            "optimize",
            "--case",
            "I",
            "--levels",
            "1",
            "--model",
            "elastic",
            "--report",
            str(report),
            "--quiet",
        ]
    )
    assert code == 0
    text = report.read_text()
    assert text.startswith("# dynscale optimize: case_I")
    assert "| elastic | 0.39434 |" in text and "## Refinement" in text
    assert "## Figures" in text and "TOPP-RA" in text
    figures = sorted((tmp_path / "case1_figures").glob("*.png"))
    assert [f.name for f in figures] == ["case_I_elastic_torque.png", "case_I_sdot.png"]
    assert "wrote" in capsys.readouterr().out


# --- acceptance (slow) ----------------------------------------------------------------------


@pytest.mark.slow
def test_case_i_acceptance():
    case = paper_case("I")
    res = optimize_timing(case.robot, case.trajectory, case.limits, levels=3)
    assert res.certified and res.T <= 0.290
    assert res.max_ratio <= 1.0 + 1e-6 and res.tracking_error <= 1e-7
    assert res.final_velocity <= 1e-6


@pytest.mark.slow
def test_case_ii_acceptance():
    case = paper_case("II")
    res = optimize_timing(case.robot, case.trajectory, case.limits, levels=4)
    assert res.certified and res.T <= 0.985
    assert abs(res.uniform_T - 2.1167) < 1e-3
    assert res.max_ratio <= 1.0 + 1e-6 and res.tracking_error <= 1e-7


@pytest.mark.slow
def test_case_ii_default_run_stops_at_the_levels_rate_near_the_finer_optimum():
    # Issue 20: the rule "stop at a gain < level_rtol" ran Case II to 384 intervals (35.8 s).
    # The gains 48 -> 96 -> 192 fall at a rate of 0.26, which leaves about 0.16 % (0.24 %
    # with the rule's margin) < 0.3 %: the run ends at 192. The oracle is the 384-interval
    # level measured before (0.965812 s; the finer optimum is below it, so the default
    # stays within 0.3 % of it only if the prediction holds).
    case = paper_case("II")
    res = optimize_timing(case.robot, case.trajectory, case.limits)
    assert res.certified and res.continuous and res.simulation is not None
    assert res.stop.endswith("converged") and res.levels[-1].intervals == 192
    assert 0.965812 * (1 - 1e-6) <= res.T <= 0.965812 * 1.003
    assert res.tracking_error <= 1e-7


@pytest.mark.slow
def test_panda_cli_default_run_is_near_the_converged_optimum(capsys):
    # The best certified T of examples/panda.toml known: long runs at 384 intervals
    # (levels = 6, level_rtol = 0), elastic and rigid. The default run (levels until one
    # gains less than 0.3 %) ends 0.07-0.30 % above both, certified; this guards that, with
    # room for another machine's IPOPT (not below, nor 0.5 % above). The job's wall-clock
    # limit is lifted: on a loaded machine it ends the run early, and the answer must not
    # depend on the load.
    from pathlib import Path

    from dynscale.cli import main

    job = Path(__file__).resolve().parents[1] / "examples" / "panda.toml"
    code = main(["optimize", str(job), "--json", "--quiet", "--time-limit", "3600"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    for model, finest in (("elastic", 0.232398), ("rigid", 0.230543)):
        assert out[model]["certified"]
        assert finest * (1 - 1e-6) <= out[model]["T"] <= finest * 1.005


# --- options, edge cases, the NLP against the core's dynamics -------------------------------


def test_options_object_and_keyword_overrides():
    from dynscale.timing import TimingOptions

    case = paper_case("I")
    opts = TimingOptions(levels=1, simulate=False)
    res = optimize_timing(case.robot, case.trajectory, case.limits, opts)
    same = optimize_timing(case.robot, case.trajectory, case.limits, levels=1, simulate=False)
    assert res.T == same.T and [lv.intervals for lv in res.levels] == [FIRST]
    with pytest.raises(ValueError, match="time_limit: expected a finite number > 0"):
        TimingOptions(time_limit=0.0)
    with pytest.raises(ValueError, match="time_limit"):
        TimingOptions(time_limit=float("nan"))
    with pytest.raises(ValueError, match="levels: expected an int >= 1"):
        TimingOptions(levels=0)
    with pytest.raises(TypeError, match="options"):
        optimize_timing(case.robot, case.trajectory, case.limits, {"levels": 1})
    with pytest.raises(TypeError, match="unexpected keyword"):
        optimize_timing(case.robot, case.trajectory, case.limits, level=1)


def test_finer_levels_never_end_worse():
    case = paper_case("I")
    runs = [
        optimize_timing(case.robot, case.trajectory, case.limits, levels=k, simulate=False)
        for k in (1, 2)
    ]
    # The oracles: the certified uniform scaling, and the core's dense check of each law.
    uniform = dynscale.scale_certified(case.robot, case.trajectory, case.limits).fastest_time
    tau = np.linspace(0.0, 1.0, 4001)
    for res in runs:
        assert res.success and res.certified
        check = dense_check(case.robot, res.motion, (case.limits,), "elastic", tau * res.T)
        assert check.max_ratio <= 1.0 + 1e-6
        assert res.T < 0.9 * uniform  # the optimizer's gain is kept, not the start
    one, two = runs  # measured: 0.2909 s and 0.2865 s against 0.3943 s uniform
    assert two.T <= one.T * (1 + 1e-6)  # the continuous certificate may slow it by ~rtol
    # what a level reports is its own certified time or an earlier, better one
    assert two.levels[-1].certified_T == pytest.approx(two.T, rel=1e-6)


def test_nlp_rows_equal_the_core_dynamics_at_its_points(case_i_fast):
    # The NLP's constraint values at the result's control points against the dense check
    # (core dynamics) at the same points: equal up to the table's interpolation.
    from dynscale.timing.nlp import NormalizedRows, SlotNlp, Slots, monotone_rows
    from dynscale.timing.rows import row_table

    case, res = case_i_fast
    law = res.timing
    table = row_table(case.robot, case.trajectory, (case.limits,), "elastic", 4001, 0.0)
    slots = Slots(8)
    slots.add(np.linspace(0.0, 1.0, 33))
    nlp = SlotNlp(NormalizedRows(table), 8, law.degree, (1, 1), slots.caps, {})
    tau = slots.layout()
    z = np.r_[law.coefficients[1:-1], 1.0 / law.duration]
    g = np.asarray(nlp.constraints(z, nlp.params(law.knots, law.degree, tau))).ravel()
    rows = g[monotone_rows(nlp.nfree) :].reshape(-1, 2)
    check = dense_check(case.robot, res.motion, (case.limits,), "elastic", tau * law.duration)
    # normalized rows: |row| is the limit ratio of a symmetric bound
    assert np.abs(np.abs(rows) - check.ratio).max() < 1e-6


def test_a_cold_solve_of_every_row_starts_at_its_law_at_fine_knots(case_i_fast):
    # The solved law of 8 intervals, exactly on 256 (control points near the ends about
    # 4e-3 apart, closer than IPOPT's bound push of 1e-2), slowed 1 %: feasible at every
    # point, so IPOPT's first iterate is feasible too when nothing moves the control
    # points (their monotone chain from 0 to 1 is rows, with slacks). Pushed inside bounds
    # [0, 1], the start violated its rows (measured 4e+02 on the Panda tour at 390).
    from dynscale.timing.nlp import NormalizedRows, SlotNlp, Slots, monotone_rows
    from dynscale.timing.options import IPOPT_OPTIONS
    from dynscale.timing.rows import row_table
    from dynscale.timing.spline import free_points, refine, uniform_knots

    case, res = case_i_fast
    law, fixed = res.timing, (1, 1)
    knots = uniform_knots(256, law.degree)
    coef = refine(law.knots, law.coefficients, law.degree, knots, fixed)
    table = row_table(case.robot, case.trajectory, (case.limits,), "elastic", 4001, 0.0)
    slots = Slots(256)
    slots.add(np.linspace(0.0, 1.0, 1025))
    nlp = SlotNlp(NormalizedRows(table), 256, law.degree, fixed, slots.caps, IPOPT_OPTIONS)
    free, lam = free_points(coef, fixed), 0.99 / law.duration
    params = nlp.params(knots, law.degree, slots.layout())
    g = np.asarray(nlp.constraints(np.r_[free, lam], params)).ravel()
    head = monotone_rows(free.size)
    np.testing.assert_array_equal(g[:head], np.diff(np.r_[0.0, free, 1.0]))
    assert np.abs(g[head:]).max() < 1.0  # the start is feasible
    out = nlp.solve(free, lam, params)
    assert out[3], out[2]
    first = nlp.solver.stats()["iterations"]["inf_pr"][0]
    assert first < 0.05  # at most the slacks' own push (1e-2) inside the rows' bounds
    assert 1.0 / out[1] <= law.duration / 0.99  # no slower than its feasible start


def test_nlp_jacobian_equals_finite_differences(case_i_fast):
    # The constraint callback's own Jacobian, chained by CasADi with the basis matrices,
    # against central differences of the constraint values (the whole NLP, sparsity too).
    from dynscale.timing.nlp import NormalizedRows, SlotNlp, Slots
    from dynscale.timing.rows import row_table

    case, res = case_i_fast
    law = res.timing
    table = row_table(case.robot, case.trajectory, (case.limits,), "elastic", 4001, 0.0)
    slots = Slots(8)
    slots.add(np.random.default_rng(3).uniform(0.0, 1.0, 40))
    nlp = SlotNlp(NormalizedRows(table), 8, law.degree, (1, 1), slots.caps, {})
    tau = slots.layout()
    par = nlp.params(law.knots, law.degree, tau)
    z = np.r_[law.coefficients[1:-1], 1.0 / law.duration]
    jac = nlp.constraints.factory("dg", ["i0", "i1"], ["jac:o0:i0"])
    exact = np.asarray(jac(z, par)).reshape(-1, z.size)
    step = 1e-6
    fd = np.column_stack(
        [
            (
                np.asarray(nlp.constraints(z + e, par)) - np.asarray(nlp.constraints(z - e, par))
            ).ravel()
            / (2 * step)
            for e in step * np.eye(z.size)
        ]
    )
    assert np.abs(exact - fd).max() < 1e-6 * max(1.0, np.abs(fd).max())
    assert np.abs(exact[:, -1]).max() > 0.1  # λ enters the rows


def test_coarse_first_scans_do_not_change_the_optimum(monkeypatch):
    # Exchange rounds far from the end are decided on a 10x coarser scan; with the coarse
    # scan disabled every round scans the certificate grid. Same T, both certified (each
    # exchanged to 1e-6: the default 1e-4 leaves T to about 1e-4).
    from dynscale.timing import driver

    case = paper_case("I")
    kw = dict(levels=2, initial_intervals=8, simulate=False, exchange_tol=1e-6)
    monkeypatch.setattr(driver, "SLOWED_EXCESS", 0.0)  # rounds to 1e-6 (see test_optimize_slowed)
    two = optimize_timing(case.robot, case.trajectory, case.limits, **kw)
    monkeypatch.setattr(driver, "COARSE_SCAN", 10**9)
    fine = optimize_timing(case.robot, case.trajectory, case.limits, **kw)
    assert two.certified and fine.certified
    assert abs(two.T - fine.T) <= 1e-5 * fine.T


def test_early_exchange_rounds_scan_the_coarse_grid(monkeypatch):
    # A spy on the scans of a default run: the first rounds of a level (far from the end)
    # take the 10x coarser grid, the last round of the level the certificate's grid.
    from dynscale.timing import driver

    grids: list[tuple[int, int]] = []  # (scan points, constraint points)
    scan = driver._scan

    def spy(prob, law, points, tol, **kw):
        out = scan(prob, law, points, tol, **kw)
        grids.append((out[0].size, points))
        return out

    monkeypatch.setattr(driver, "_scan", spy)
    case = paper_case("I")
    optimize_timing(case.robot, case.trajectory, case.limits, levels=2, simulate=False)
    coarse = [size == 10 * points + 1 for size, points in grids]
    assert any(coarse) and not coarse[-1]
    assert all(size in (10 * points + 1, 100 * points + 1) for size, points in grids)


def test_cli_first_level_has_the_library_default(capsys):
    # The CLI cannot import TimingOptions for its --intervals default (start-up time):
    # the two must agree.
    from dynscale.cli import main

    args = ["optimize", "--case", "I", "--model", "elastic", "--levels", "1", "--json"]
    assert main([*args, "--quiet"]) == 0
    out = json.loads(capsys.readouterr().out)["elastic"]
    assert [lv["intervals"] for lv in out["levels"]] == [FIRST]


def test_slots_remap_moves_each_points_multipliers_to_its_new_slot():
    from dynscale.timing.nlp import Slots

    slots = Slots(4)
    slots.add(np.array([0.1, 0.3, 0.6, 0.9]))
    old = list(slots.caps)  # one point per interval
    head, rows = 3, 2
    lam_g = np.arange(head + 4 * rows, dtype=float) + 1.0  # every multiplier distinct
    slots.add(np.array([0.35, 0.05, 0.3 + 1e-14]))  # two new points; one is a duplicate
    assert slots.caps == [2, 2, 1, 1]
    new = slots.remap(old, lam_g, head, rows)
    tau = slots.layout()
    np.testing.assert_array_equal(tau, [0.1, 0.05, 0.3, 0.35, 0.6, 0.9])
    np.testing.assert_array_equal(new[:head], lam_g[:head])
    by_slot = new[head:].reshape(-1, rows)
    old_by_point = dict(zip([0.1, 0.3, 0.6, 0.9], lam_g[head:].reshape(-1, rows), strict=True))
    for t, mult in zip(tau, by_slot, strict=True):
        np.testing.assert_array_equal(mult, old_by_point.get(t, np.zeros(rows)))


def test_unbounded_feasible_set_is_refused_in_words():
    robot = dynscale.planar_2r()
    still = dynscale.RestToRest([0.3, 0.2], [0.3, 0.2], 1.0)
    with pytest.raises(ValueError, match="the path does not move"):
        optimize_timing(robot, still, [2.0, 2.0], levels=1)
    traj = dynscale.RestToRest([0.0, 0.0], [0.5, 0.5], 1.0)
    with pytest.raises(ValueError, match="no limit bounds its speed"):
        optimize_timing(robot, traj, dynscale.Deflection(0.1), model="rigid", levels=1)


def test_constant_velocity_path_gets_a_rest_to_rest_timing():
    case = paper_case("III")
    res = optimize_timing(case.robot, case.trajectory, case.limits, levels=1, simulate=False)
    assert res.certified and np.isfinite(res.T)
    ends = res.motion.derivatives(np.array([0.0, res.T]))
    assert np.abs(ends[1]).max() < 1e-9  # starts and ends at rest, unlike the path itself
    assert "not comparable" in res.message


def test_cli_refuses_bad_time_limits(capsys):
    from dynscale.cli import main

    for value in ("0", "-1", "nan"):
        assert main(["optimize", "--case", "I", "--quiet", "--time-limit", value]) == 2
        assert f"--time-limit: expected a finite number > 0 or None, got {float(value)}" in (
            capsys.readouterr().err
        )


@pytest.mark.parametrize(
    ("flag", "value", "expected"),
    [
        ("--intervals", "2", "--intervals: expected an int >= 4, got 2"),
        ("--levels", "0", "--levels: expected an int >= 1, got 0"),
        ("--level-rtol", "nan", "--level-rtol: expected a finite number >= 0, got nan"),
        ("--rest", "never", "--rest: expected one of 'timing', 'auto', got 'never'"),
        ("--coulomb", "x", "--coulomb: expected one of 'signed', 'conservative', got 'x'"),
    ],
)
def test_cli_option_errors_name_the_flag(capsys, flag, value, expected):
    from dynscale.cli import main

    assert main(["optimize", "--case", "I", "--quiet", flag, value]) == 2
    err = capsys.readouterr().err
    assert err.strip() == f"dynscale: error: {expected}"


@pytest.mark.parametrize(
    ("field", "value", "expected"),
    [
        ("degree", 5.0, "degree: expected 5 or 7, got 5.0"),
        ("simulate", "no", "simulate: expected True or False, got 'no'"),
        ("warm_start", "no", "warm_start: expected True or False, got 'no'"),
        ("time_limit", True, "time_limit: expected a finite number > 0 or None, got True"),
        ("level_rtol", True, "level_rtol: expected a finite number >= 0, got True"),
        ("rtol", 0, "rtol: expected a number in (0, 1), got 0"),
        ("rtol", 1.5, "rtol: expected a number in (0, 1), got 1.5"),
    ],
)
def test_options_of_the_wrong_type_are_refused_naming_the_field(field, value, expected):
    """A float degree crashed inside the spline code, a string "no" simulated, True was a
    time limit of 1 s: each is refused before any solve, with the field and the value."""
    with pytest.raises(dynscale.InputError) as info:
        TimingOptions(**{field: value})
    assert str(info.value) == expected and info.value.field == field


def test_toppra_result_is_a_frozen_dataclass():
    pytest.importorskip("toppra")
    import dataclasses

    from dynscale.timing import ToppraResult, toppra_timing

    case = paper_case("I")
    topp = toppra_timing(case.robot, case.trajectory, case.limits)
    assert isinstance(topp, ToppraResult) and topp.success
    assert topp["T"] == topp.T and "timing" in topp
    with pytest.raises(dataclasses.FrozenInstanceError):
        topp.T = 1.0  # type: ignore[misc]
    assert set(topp.to_dict()) >= {"T", "rigid_ratio", "elastic_by_fit", "ignored"}


def test_coarse_levels_end_at_the_same_optimum_as_tight_ones(monkeypatch):
    # The levels before the last are exchanged to coarse_tol only: they give the last level
    # its start and points. The last level is exchanged to exchange_tol either way, and the
    # runs must agree on T (the same local optimum of the same NLP) and both be certified.
    from dynscale.timing import driver

    monkeypatch.setattr(driver, "SLOWED_EXCESS", 0.0)  # rounds to 1e-6 (see test_optimize_slowed)
    case = paper_case("I")
    kw = dict(levels=2, simulate=False)
    tight = optimize_timing(case.robot, case.trajectory, case.limits, coarse_tol=1e-6, **kw)
    coarse = optimize_timing(case.robot, case.trajectory, case.limits, **kw)
    assert tight.certified and coarse.certified
    assert abs(coarse.T - tight.T) <= 1e-5 * tight.T
    first, second = (lv.intervals for lv in coarse.levels)
    assert (first, second) == (FIRST, 2 * FIRST)
    # The coarse first level stops early: fewer exchange rounds.
    assert coarse.levels[0].exchanges < tight.levels[0].exchanges
    from dynscale.timing import TimingOptions

    with pytest.raises(ValueError, match="coarse_tol: expected a finite number >= 0"):
        TimingOptions(coarse_tol=-1.0)


def test_a_target_reached_by_a_coarse_level_is_certified_after_exchanging_it_on():
    case = paper_case("I")
    res = optimize_timing(
        case.robot, case.trajectory, case.limits, levels=3, target=0.2886, simulate=False
    )
    assert res.certified and res.T <= 0.2886
    first, second = (lv.intervals for lv in res.levels)
    assert (first, second) == (FIRST, 2 * FIRST)
    assert res.levels[-1].max_ratio <= 1.0 + TimingOptions().exchange_tol  # not slowed


def test_a_coarse_level_is_certified_when_it_could_beat_the_best():
    # Coarse levels are certified only when their NLP T is below the best certified T
    # (a law is certified at its NLP's T or slower): here the best is the uniform start,
    # so the coarse law must be certified and win; against a faster best it is skipped.
    from types import SimpleNamespace

    from dynscale.timing import TimingOptions
    from dynscale.timing.driver import _best_with_coarse, _Candidate

    case = paper_case("I")
    run = optimize_timing(
        case.robot, case.trajectory, case.limits, levels=1, simulate=False, exchange_tol=1e-2
    )
    law, points = run.timing, run.levels[0].points
    prob = SimpleNamespace(
        robot=case.robot,
        path=case.trajectory,
        lims=tuple(run.limits),
        model="elastic",
        opts=TimingOptions(),
        vertices=(),  # no parameter box
    )
    slow = _Candidate(True, law.with_duration(run.uniform_T), run.check)
    won = _best_with_coarse(prob, slow, [(law, points)])
    assert won is not slow and won.certified and law.duration <= won.T < run.uniform_T
    assert won.check.max_ratio <= 1.0 + 1e-6  # certified on the dense grid
    fast = _Candidate(True, law.with_duration(0.5 * law.duration), run.check)
    assert _best_with_coarse(prob, fast, [(law, points)]) is fast


def test_row_spline_scan_equals_the_core_dynamics(case_i_fast):
    # The exchange scans read the tabulated rows (numpy splines of the NLP's table); the
    # core's dense check is the oracle: equal up to the table's interpolation and its
    # bounds' margin of rtol / 2.
    from dynscale.timing.rows import RowSpline, row_table

    case, res = case_i_fast
    lims = tuple(res.limits)
    table = row_table(case.robot, case.trajectory, lims, "elastic", 4001, 0.5e-6)
    tau = np.linspace(0.0, 1.0, 501)
    scan = RowSpline.of(table).ratio(res.timing, tau)
    core = dense_check(case.robot, res.motion, lims, "elastic", tau * res.T).ratio
    assert scan.shape == core.shape == (501, 2)
    assert np.max(np.abs(scan - core)) <= 2e-6
    assert np.max(core) > 0.99  # the optimized law runs at its limits: a real comparison


def test_row_spline_ratio_where_equals_the_full_ratio_at_its_marks(case_i_fast):
    # The oracle: the full scan of every row at every point; marked at random.
    from dynscale.timing.rows import RowSpline, row_table

    case, res = case_i_fast
    table = row_table(case.robot, case.trajectory, tuple(res.limits), "elastic", 4001, 0.5e-6)
    rows = RowSpline.of(table)
    tau = np.linspace(0.0, 1.0, 20001)  # more than one block of the scan
    hot = np.random.default_rng(3).random((tau.size, rows.rows)) < 0.3
    hot[5000:14000] = False  # a whole block with no mark
    part = rows.ratio_where(res.timing, tau, hot)
    full = rows.ratio(res.timing, tau)
    assert np.all(np.isnan(part[~hot]))
    assert np.max(np.abs(part[hot] - full[hot])) <= 1e-12 * np.max(np.abs(full))


@pytest.mark.parametrize("model", ["elastic", "rigid"])
def test_fine_scan_near_the_bounds_equals_the_full_scan(model):
    # The fine scan of an exchange round evaluates a row only where the coarse grid finds
    # it near its bound; the oracle is the full fine scan: the same values wherever a row
    # reaches 0.9, the same max and the same exchange points, at an optimized law (rows at
    # their bounds) and at it run 1 % faster (rows over them).
    from dynscale.timing import driver

    case = paper_case("I")
    res = optimize_timing(
        case.robot, case.trajectory, case.limits, model=model, levels=1, simulate=False
    )
    opts = driver._options(None, {})
    prob = driver._problem(
        case.robot, case.trajectory, tuple(res.limits), model, opts, lambda line: None
    )
    points = res.levels[-1].points
    for law in (res.timing, res.timing.with_duration(0.99 * res.T)):
        scan, ratio = driver._scan(prob, law, points, 1e-6, fine_only=True)
        full = prob.rows.ratio(law, scan)
        assert scan.size == opts.scan_density * points + 1
        near = full >= driver.HOT_RATIO
        assert near.any() and not near.all()
        assert np.max(np.abs(ratio[near] - full[near])) <= 1e-12
        assert np.all(ratio[~near] < driver.HOT_RATIO)
        assert ratio.max() == pytest.approx(full.max(), abs=1e-12)
        found = [driver._exchange_points(r, scan, 1.0 + 5e-7, 10**6) for r in (ratio, full)]
        assert found[0].size > 0 or law is res.timing
        assert np.array_equal(*found)


def test_a_result_no_shorter_than_the_uniform_optimum_says_so():
    # A table of 8 points leaves the NLP nothing to gain: the result is the uniform law,
    # certified at its own T (or a hair slower), which the message gave as "-0.0 % shorter".
    case = paper_case("I")
    res = optimize_timing(
        case.robot, case.trajectory, case.limits, levels=1, table_samples=8, simulate=False
    )
    uniform = dynscale.scale_certified(case.robot, case.trajectory, case.limits).fastest_time
    assert res.certified and res.T >= uniform * (1 - 1e-9)
    assert "no shorter than the uniform optimum" in res.message and "-0.0" not in res.message
