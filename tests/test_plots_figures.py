"""Tests of dynscale.plots: the table of figures, end markers, joint names, panel grids,
the deflection and comparison figures, and the old dynscale.plotting alias."""

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from matplotlib.figure import Figure

import dynscale
from dynscale import plots, plotting
from dynscale.paper import paper_case
from dynscale.polynomials import polyval


@pytest.fixture(scope="module")
def case_ii():
    case = paper_case("II")
    res = {
        m: dynscale.scale(case.robot, case.trajectory, case.limits, samples=51, model=m)
        for m in ("elastic", "rigid")
    }
    return case, res


def test_alias_module_keeps_the_names():
    for name in plots.__all__:
        assert getattr(plotting, name) is getattr(plots, name)
    assert plotting._torque_panels is plots.torque_panels


@pytest.mark.parametrize("n", range(1, 11))
def test_panel_grid_has_no_empty_panels(n):
    fig = Figure()
    axes = plots.style.panel_grid(fig, n)
    assert len(axes) == n == len(fig.axes)
    assert all(ax.get_visible() for ax in fig.axes)
    # every row is centred: the panels of a row span the same width
    spans = {ax.get_subplotspec().colspan.stop - ax.get_subplotspec().colspan.start for ax in axes}
    assert spans == {2}


def test_torques_mark_the_end_at_lambda_max(case_ii):
    case, res = case_ii
    r = res["elastic"]
    (end,) = [e for e in r.ends if e.end == "upper"]
    drawn = plots.plot_torques(r, r.lambda_max, ax=Figure().add_subplot())
    (mark,) = drawn.ends
    x, y = mark.get_xdata()[0], mark.get_ydata()[0]
    assert x == pytest.approx(end.time / r.lambda_max)
    # at λ_max the limiting joint is on its bound: u = +U there (an independent number)
    bound = case.limits.upper[end.joint]
    assert y == pytest.approx(bound if end.bound == "upper" else -bound, rel=1e-6)
    texts = [t.get_text() for t in drawn.ax.texts]
    assert any("λ_max: torque upper bound of joint 2" in t for t in texts)
    # no end is set at λ = 1 (outside Λ)
    assert plots.plot_torques(r, 1.0, ax=Figure().add_subplot()).ends == []


def test_joint_names_in_figures(case_ii):
    _, res = case_ii
    names = ["shoulder", "elbow"]
    drawn = plots.plot_torques(res["rigid"], 1.0, ax=Figure().add_subplot(), joint_names=names)
    assert [line.get_label() for line in drawn.torques] == [
        "joint 1 (shoulder)",
        "joint 2 (elbow)",
    ]
    sets = plots.plot_sets(res, ax=Figure().add_subplot(), joint_names=names)
    labels = [t.get_text() for t in sets.ax.get_yticklabels()]
    assert labels == ["Λ(joint 1 (shoulder))", "Λ(joint 2 (elbow))", "Λ (all)"]
    assert "λ > 1" in sets.ax.get_xlabel()
    drawn = plots.plot_intervals(res["elastic"], 0, ax=Figure().add_subplot())
    assert "λ > 1" in drawn.ax.get_ylabel()


def test_deflection_panels_draw_theta_minus_q(case_ii):
    _, res = case_ii
    r = res["elastic"]
    fig = plots.torque_panels(r, r.lambda_max, "h", "deflection")
    want = polyval(r.polynomials.deflection, r.lambda_max)
    # independent check of the physics: K (θ − q) is the transmission torque
    spring = polyval(r.polynomials.transmission_torque, r.lambda_max)
    np.testing.assert_allclose(100.0 * want, spring, rtol=1e-9, atol=1e-12)
    for j, ax in enumerate(fig.axes):
        np.testing.assert_allclose(ax.lines[0].get_ydata(), want[:, j])
        assert "θ − q" in ax.get_ylabel() or j > 0


def test_compare_panels_hold_both_models(case_ii):
    _, res = case_ii
    fig = plots.compare_torque_panels(res, 1.0, "h")
    assert len(fig.axes) == 2
    for j, ax in enumerate(fig.axes):
        el, ri = ax.lines[0], ax.lines[1]
        np.testing.assert_allclose(el.get_ydata(), res["elastic"].scaled_torque(1.0)[:, j])
        np.testing.assert_allclose(ri.get_ydata(), res["rigid"].scaled_torque(1.0)[:, j])
        assert el.get_linestyle() == "-" and ri.get_linestyle() == "--"
        # the motion is the same, the torques differ: the springs' share
        assert not np.allclose(el.get_ydata(), ri.get_ydata())


def test_job_figures_follow_their_plan_and_captions(case_ii, tmp_path):
    _, res = case_ii
    names = ["shoulder", "elbow"]
    plan = plots.job_figure_plan(res, "c2", joint_names=names)
    files = plots.job_figures(res, tmp_path, name="c2", joint_names=names)
    assert [f.stem for f in files] == [p.stem for p in plan]
    assert len({p.stem for p in plan}) == len(plan)
    assert {p.key for p in plan} <= set(plots.FIGURES)
    stems = [p.stem for p in plan]
    for want in (
        "c2_sets",
        "c2_elastic_torques_lambda_max",
        "c2_elastic_torques_lambda_min",
        "c2_elastic_deflection_lambda_max",
        "c2_torques_compared",
        "c2_elastic_intervals_joint2",
    ):
        assert want in stems
    caption = plots.captions(plan)["c2_elastic_torques_lambda_max"]
    assert "torque upper bound of joint 2 (elbow)" in caption
    assert f"{res['elastic'].lambda_max:.4g}" in caption
    assert all(f.read_bytes()[:4] == b"\x89PNG" for f in files)


def test_report_reads_captions_from_the_table(tmp_path):
    from dynscale.jobfile import job_from_dict
    from dynscale.report import markdown_report

    job = job_from_dict(
        {
            "robot": {"model": "planar_2r", "gravity": True},
            "elasticity": {"stiffness": 100.0, "rotor_inertia": 0.05},
            "trajectory": {
                "type": "rest_to_rest",
                "units": "deg",
                "q0": [-90, 0],
                "qf": [30, 60],
                "duration": 1.0,
            },
            "limits": {"torque": [9, 3]},
            "samples": 21,
        },
        name="c2",
    )
    result = job.run()
    files = plots.job_figures(result.results, tmp_path, name="c2")
    text = markdown_report(job, result, files, base=tmp_path)
    plan = plots.job_figure_plan(dict(result.results), "c2")
    for k, p in enumerate(plan, start=1):
        assert f"**Figure {k}.** {p.caption}" in text


def test_zero_joints_refused(tmp_path):
    import pinocchio as pin

    one = np.ones(0)
    robot = dynscale.ElasticRobot.from_model(pin.Model(), stiffness=one, rotor_inertia=one)
    traj = dynscale.RestToRest(one, one, 1.0)
    res = {"elastic": dynscale.scale(robot, traj, dynscale.MotorTorque(one), samples=5)}
    with pytest.raises(dynscale.InputError, match="at least one joint"):
        plots.job_figures(res, tmp_path)
    with pytest.raises(dynscale.InputError, match="at least one result"):
        plots.job_figures({}, tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_optimize_figures_draw_only_what_is_given(tmp_path):
    files = plots.optimize_figures({}, tmp_path, stem="x")
    assert [f.name for f in files] == ["x_sdot.png"]


def test_figure_names_cannot_leave_the_folder(case_ii, tmp_path):
    _, res = case_ii
    with pytest.raises(dynscale.InputError, match="path separators"):
        plots.job_figures(res, tmp_path / "in", name="../out")
    assert not list(tmp_path.rglob("*.png"))
