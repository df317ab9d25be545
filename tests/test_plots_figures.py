"""Tests of dynscale.plots: the table of figures, end markers, joint names, panel grids,
the deflection and comparison figures."""

import dataclasses
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from matplotlib.figure import Figure

import dynscale
from dynscale import plots
from dynscale.plots import style
from dynscale.polynomials import polyval


@pytest.mark.parametrize("n", range(1, 11))
def test_panel_grid_has_no_empty_panels(n):
    fig = Figure()
    axes = style.panel_grid(fig, n)
    assert len(axes) == n == len(fig.axes)
    assert all(ax.get_visible() for ax in fig.axes)
    # every row is centred: the panels of a row span the same width
    spans = {ax.get_subplotspec().colspan.stop - ax.get_subplotspec().colspan.start for ax in axes}
    assert spans == {2}


def test_torques_mark_the_end_at_lambda_max(models_ii):
    case, res = models_ii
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


def test_joint_names_in_figures(models_ii):
    _, res = models_ii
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


def test_deflection_panels_draw_theta_minus_q(models_ii):
    _, res = models_ii
    r = res["elastic"]
    fig = plots.torque_panels(r, r.lambda_max, "h", "deflection")
    want = polyval(r.polynomials.deflection, r.lambda_max)
    # independent check of the physics: K (θ − q) is the transmission torque
    spring = polyval(r.polynomials.transmission_torque, r.lambda_max)
    np.testing.assert_allclose(100.0 * want, spring, rtol=1e-9, atol=1e-12)
    for j, ax in enumerate(fig.axes):
        np.testing.assert_allclose(ax.lines[0].get_ydata(), want[:, j])
        assert "θ − q" in ax.get_ylabel() or j > 0


def test_compare_panels_hold_both_models(models_ii):
    _, res = models_ii
    fig = plots.compare_torque_panels(res, 1.0, "h")
    assert len(fig.axes) == 2
    for j, ax in enumerate(fig.axes):
        el, ri = ax.lines[0], ax.lines[1]
        np.testing.assert_allclose(el.get_ydata(), res["elastic"].scaled_torque(1.0)[:, j])
        np.testing.assert_allclose(ri.get_ydata(), res["rigid"].scaled_torque(1.0)[:, j])
        assert el.get_linestyle() == "-" and ri.get_linestyle() == "--"
        # the motion is the same, the torques differ: the springs' share
        assert not np.allclose(el.get_ydata(), ri.get_ydata())


def test_job_figures_follow_their_plan_and_captions(models_ii, tmp_path):
    _, res = models_ii
    names = ["shoulder", "elbow"]
    plan = plots.job_figure_plan(res, "c2", joint_names=names)
    files = plots.job_figures(res, tmp_path, name="c2", joint_names=names)
    assert [f.stem for f in files] == [p.stem for p in plan]
    assert len({p.stem for p in plan}) == len(plan)
    assert {p.key for p in plan} <= set(plots.FIGURES)
    stems = [p.stem for p in plan]
    for want in (
        "c2_sets",
        "c2_elastic_lambda_max",
        "c2_elastic_torques_lambda_min",
        "c2_torques_compared",
        "c2_elastic_intervals",
    ):
        assert want in stems
    # the joint setting λ_max is named in the caption of Λ(i, t), not drawn again alone
    assert not any("intervals_joint" in stem for stem in stems)
    assert "Λ(2) of joint 2 (elbow) sets λ_max" in plots.captions(plan)["c2_elastic_intervals"]
    caption = plots.captions(plan)["c2_elastic_lambda_max"]
    assert "torque upper bound of joint 2 (elbow)" in caption
    # one axes per quantity: the torque, and the deflection θ − q no limit bounds
    (at_max,) = [p for p in plan if p.stem == "c2_elastic_lambda_max"]
    assert at_max.kind == "torque,deflection"
    assert "spring deflection θ − q: no limit, in its unit" in caption
    assert res["elastic"].format_end(res["elastic"].lambda_max, "upper") in caption
    assert all(f.read_bytes()[:4] == b"\x89PNG" for f in files)


def _captions(text: str) -> dict[str, str]:
    """File stem → caption of every figure of a Markdown report, in order (numbered 1, 2, …)."""
    out = {}
    for k, block in enumerate(text.split("![Figure ")[1:], start=1):
        head, _, rest = block.partition("\n\n")
        number, _, link = head.partition("](")
        assert number == str(k)
        caption = rest.split("\n\n")[0]
        assert caption.startswith(f"**Figure {k}.** ")
        out[Path(link.removesuffix(")")).stem] = caption.removeprefix(f"**Figure {k}.** ")
    return out


def test_report_reads_captions_from_the_table(tmp_path, monkeypatch):
    from dynscale.jobs import job_from_dict
    from dynscale.plots.figures import FIGURES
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
    found = _captions(markdown_report(job, result, files, base=tmp_path))
    assert list(found) == [f.stem for f in files]  # every file, in order, once
    # The expected words are written here; the numbers are the scaling's (not the plots').
    res = result.results["elastic"]
    top = next(e for e in res.ends if e.end == "upper" and e.lam == res.lambda_max)
    low = next(e for e in res.ends if e.end == "lower" and e.lam == res.lambda_min)
    assert (top.joint, low.joint) == (1, 0)  # λ_max set by joint 2, λ_min by joint 1
    top = res.format_end(res.lambda_max, "upper")  # as the table prints it
    expected = {
        "c2_elastic_lambda_max": f"The elastic model at λ_max = {top}, the "
        "fastest feasible scaling, one axes per quantity with every joint drawn together: "
        "motor torque u, spring deflection θ − q, each normalized to its limits (±1, dotted) "
        "(spring deflection θ − q: no limit, in its unit); the circle marks where λ_max is "
        "set: the torque upper bound of joint 2.",
        "c2_elastic_torques_lambda_min": f"Motor torques of the elastic model at λ_min = "
        f"{res.format_end(res.lambda_min, 'lower')}, the slowest feasible scaling, normalized "
        "to their limits (±1, dotted); the circle marks where λ_min is set: the torque upper "
        "bound of joint 1.",
        "c2_elastic_intervals": "Λ(i, t), the feasible λ of each joint at each sample, "
        "elastic model (λ > 1 is faster), the joints side by side on one λ axis; shaded: "
        "Λ(i), their intersection over t, its upper end written; dashed: the ends of Λ. "
        f"Λ(2) of joint 2 sets λ_max = {top}.",
    }
    assert {stem: found[stem] for stem in expected} == expected
    # The table is where the report reads them: a caption changed there is changed in it.
    changed = dataclasses.replace(FIGURES["sets"], caption="Changed caption of {name}.")
    monkeypatch.setitem(FIGURES, "sets", changed)
    again = _captions(markdown_report(job, result, files, base=tmp_path))
    assert again["c2_sets"] == "Changed caption of c2."


def test_report_links_every_figure_whatever_its_folder_and_job_are_named(tmp_path):
    # A space or a parenthesis in a link ends it: the report showed no figure of a job
    # named "case 1 (test)", nor of figures in a folder "my figs".
    markdown_it = pytest.importorskip("markdown_it")
    from dynscale.cli import main

    job = tmp_path / "job.toml"
    source = Path(__file__).resolve().parents[1] / "examples" / "case1.toml"
    job.write_text(source.read_text().replace('name = "case1"', 'name = "case 1 (test)"'))
    report = tmp_path / "the report" / "r.md"
    figures = tmp_path / "my figs"
    argv = ["scale", str(job), "--samples", "21", "--report", str(report), "--plots"]
    assert main([*argv, str(figures)]) == 0
    tokens = markdown_it.MarkdownIt("commonmark").parse(report.read_text())
    images = [
        child.attrs["src"]
        for t in tokens
        if t.type == "inline"
        for child in t.children or []
        if child.type == "image"
    ]
    from urllib.parse import unquote

    linked = [(report.parent / unquote(str(src))).resolve() for src in images]
    written = sorted(figures.iterdir())
    assert len(written) == 6 and all(f.name.startswith("case 1 (test)_") for f in written)
    assert sorted(linked) == [f.resolve() for f in written]


@pytest.mark.parametrize("which", ["models_i", "models_ii"])
def test_job_captions_and_headings_print_feasible_numbers(which, request):
    # Rounded to nearest, case I's λ_max 2.536540 was written 2.537 and its fastest time
    # 0.3942378 s as 0.3942 s: neither is feasible, unlike the table's numbers.
    import re

    case, res = request.getfixturevalue(which)
    plan = plots.job_figure_plan(res, "c", joint_names=case.robot.joint_names)
    checked = 0
    for p in plan:
        if p.model is None or p.key not in ("limits_max", "torques_min", "intervals"):
            continue
        r = res[p.model]
        for text in (p.caption, p.heading):
            for lam in re.findall(r"λ(?:_max|_min)? = ([0-9]+(?:\.[0-9]+)?)", text):
                assert float(lam) in r.feasible, (lam, text)  # the oracle: Λ itself
                checked += 1
            for t in re.findall(r"T = ([0-9]+(?:\.[0-9]+)?) s", text):
                assert r.duration / float(t) in r.feasible, (t, text)
                checked += 1
    assert checked >= 6


def test_sets_figure_draws_the_line_its_caption_names():
    # With every end of Λ above 16 the axis began above λ = 1, and the dashed line at
    # λ = 1 the caption names was left out.
    from dynscale.plots.figures import FIGURES, _sets_figure

    case = dynscale.paper_case("I")
    q0 = np.array([-1.5, 0.0])
    slight = dynscale.RestToRest(q0, q0 + 1e-4, 1.0)  # a tiny move: λ_max in the hundreds
    res = {
        m: dynscale.scale(case.robot, slight, case.limits, samples=11, model=m)
        for m in ("elastic", "rigid")
    }
    assert all(r.lambda_max > 20 for r in res.values())  # the case: no end near 1
    assert "the dashed line λ = 1" in FIGURES["sets"].caption
    (ax,) = _sets_figure(res, "t", None).axes
    lo, hi = ax.get_xlim()
    assert lo < 1.0 < hi
    dashed = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    assert [list(ln.get_xdata()) for ln in dashed] == [[1.0, 1.0]]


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


def test_figure_names_cannot_leave_the_folder(models_ii, tmp_path):
    _, res = models_ii
    with pytest.raises(dynscale.InputError, match="path separators"):
        plots.job_figures(res, tmp_path / "in", name="../out")
    assert not list(tmp_path.rglob("*.png"))
