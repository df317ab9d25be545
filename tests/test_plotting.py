"""Tests of dynscale.plots: the artists carry the computed data, and the paper's files."""

import subprocess
import sys

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.figure import Figure

import dynscale
from dynscale import plots
from dynscale.paper import paper_case


def _results(name: str, samples: int = 51) -> tuple:
    case = paper_case(name)
    res = {
        m: dynscale.scale(case.robot, case.trajectory, case.limits, samples=samples, model=m)
        for m in ("elastic", "rigid")
    }
    return case, res


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _axes():
    return Figure().add_subplot()


def _finite(x: float) -> bool:
    return bool(np.isfinite(x) and x > 0.0)


def test_import_does_not_import_matplotlib():
    code = "import sys, dynscale.plots; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


# -- plot_torques -----------------------------------------------------------------------------


@pytest.mark.parametrize("lam", [1.0, 2.0])
def test_torques_lines_carry_scaled_torque(models_i, lam):
    _, res = models_i
    r = res["elastic"]
    drawn = plots.plot_torques(r, lam)
    assert drawn.ax.figure is not None
    u, t = r.scaled_torque(lam), r.scaled_times(lam)
    assert len(drawn.torques) == 2
    for j, line in enumerate(drawn.torques):
        np.testing.assert_array_equal(line.get_xdata(), t)
        np.testing.assert_array_equal(line.get_ydata(), u[:, j])
    assert drawn.torques[0].get_linestyle() == "-"
    assert drawn.torques[1].get_linestyle() == "--"


def test_torques_limits_at_plus_minus_u(models_i):
    case, res = models_i
    ax = _axes()
    drawn = plots.plot_torques(res["rigid"], 1.5, ax=ax)
    assert drawn.ax is ax
    upper = case.limits.upper
    for j in range(2):
        (lo,), (hi,) = drawn.lower[j], drawn.upper[j]
        np.testing.assert_array_equal(lo.get_ydata(), [-upper[j]] * 2)
        np.testing.assert_array_equal(hi.get_ydata(), [upper[j]] * 2)
        assert lo.get_color() == hi.get_color() == drawn.torques[j].get_color()
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "joint 1" in labels and "joint 2" in labels
    assert "N·m" in ax.get_ylabel() and "[s]" in ax.get_xlabel()


def test_torques_shift_gravity(models_ii):
    case, res = models_ii
    r = res["elastic"]
    ax = _axes()
    drawn = plots.plot_torques(r, 1.0, ax=ax, shift_gravity=True)
    g = r.polynomials.torque[..., 0]
    assert np.any(g != 0.0)
    u = r.scaled_torque(1.0)
    upper = case.limits.upper
    for j in range(2):
        np.testing.assert_allclose(drawn.torques[j].get_ydata(), u[:, j] - g[:, j])
        (lo,), (hi,) = drawn.lower[j], drawn.upper[j]
        np.testing.assert_allclose(lo.get_ydata(), -upper[j] - g[:, j])
        np.testing.assert_allclose(hi.get_ydata(), upper[j] - g[:, j])
        np.testing.assert_array_equal(hi.get_xdata(), r.scaled_times(1.0))
        assert hi.get_linestyle() == "-."


def test_torques_rejects_bad_lambda(models_i):
    _, res = models_i
    for lam in (0.0, -1.0, np.inf, np.nan):
        with pytest.raises(ValueError, match="lam"):
            plots.plot_torques(res["elastic"], lam, ax=_axes())


def test_torque_bounds(models_ii):
    case, res = models_ii
    ((lower, upper),) = plots.torque_bounds(res["elastic"])
    assert upper.shape == (51, 2)
    np.testing.assert_array_equal(upper, np.broadcast_to(case.limits.upper, (51, 2)))
    np.testing.assert_array_equal(lower, -upper)


def test_torque_bounds_asymmetric_and_along_the_path(models_i):
    case, _ = models_i
    limits = [
        dynscale.MotorTorque([90.0, 30.0], lower=[-90.0, -1.0]),
        dynscale.MotorTorque(lambda s: np.column_stack([100.0 - 10 * s, 40.0 + 0 * s])),
        dynscale.MotorVelocity(5.0),
    ]
    r = dynscale.scale(case.robot, case.trajectory, limits, samples=11)
    (lo1, hi1), (lo2, hi2) = plots.torque_bounds(r)
    np.testing.assert_array_equal(lo1, [[-90.0, -1.0]] * 11)
    np.testing.assert_array_equal(hi1, [[90.0, 30.0]] * 11)
    s = np.linspace(0.0, 1.0, 11)
    np.testing.assert_allclose(hi2[:, 0], 100.0 - 10 * s)
    np.testing.assert_array_equal(lo2, -hi2)


def test_torque_panels_peak_share_asymmetric(models_i):
    """'peak % of limit' is limit_ratio: 100 % at λ_max for joint 2, whose bounds are
    [-1, 30] N·m (not max |u|/min(|lower|, |upper|) = 148 %)."""
    case, _ = models_i
    lim = dynscale.MotorTorque([90.0, 30.0], lower=[-90.0, -1.0])
    r = dynscale.scale(case.robot, case.trajectory, lim)
    u = r.scaled_torque(r.lambda_max)
    # Independent of limit_ratio: joint 2 at its lower bound -1 N·m, far from its upper one,
    # while its largest |u| is 1.48 N·m.
    assert u[:, 1].min() == pytest.approx(-1.0, rel=1e-9)
    assert u[:, 1].max() == pytest.approx(1.485, abs=1e-3)
    fig = plots.torque_panels(r, r.lambda_max, "heading")
    titles = [ax.get_title() for ax in fig.axes if ax.get_visible()]
    share1 = 100 * max(u[:, 0].max() / 90.0, u[:, 0].min() / -90.0)
    assert titles == [f"joint 1, peak {share1:.0f} % of limit", "joint 2, peak 100 % of limit"]


# -- plot_intervals ---------------------------------------------------------------------------


def _expected_segments(r, joint, lo_ax, hi_ax):
    out = []
    for t, s in zip(r.times, r.sample_sets(joint), strict=True):
        for lo, hi in s:
            out.append([[t, np.clip(lo, lo_ax, hi_ax)], [t, np.clip(hi, lo_ax, hi_ax)]])
    return np.array(out)


@pytest.mark.parametrize(("which", "joint"), [("I", 1), ("II", 0)])
def test_intervals_segments_are_the_sample_sets(models_i, models_ii, which, joint):
    _, res = models_i if which == "I" else models_ii
    r = res["elastic"]
    drawn = plots.plot_intervals(r, joint)
    ax = drawn.ax
    assert ax.get_yscale() == "log"
    lo_ax, hi_ax = drawn.lam_range
    assert ax.get_ylim() == pytest.approx((lo_ax, hi_ax))
    assert plots.LAM_AXIS_CLIP[0] <= lo_ax < hi_ax <= plots.LAM_AXIS_CLIP[1]
    got = np.array(drawn.segments.get_segments())
    np.testing.assert_allclose(got, _expected_segments(r, joint, lo_ax, hi_ax))
    # The joint's final set: lines at its finite ends, one band per interval.
    final = r.per_joint[joint]
    ends = [e for pair in final for e in pair if _finite(e)]
    assert [line.get_ydata()[0] for line in drawn.joint_ends] == pytest.approx(ends)
    assert len(drawn.bands) == len(final)
    for e in ends:
        assert lo_ax < e < hi_ax


def test_intervals_given_axes_and_range(models_i):
    _, res = models_i
    r = res["elastic"]
    ax = _axes()
    drawn = plots.plot_intervals(r, 1, ax=ax, lam_range=(0.5, 5.0))
    assert drawn.ax is ax
    assert ax.get_ylim() == pytest.approx((0.5, 5.0))
    got = np.array(drawn.segments.get_segments())
    np.testing.assert_allclose(got, _expected_segments(r, 1, 0.5, 5.0))
    assert got[..., 1].min() >= 0.5 and got[..., 1].max() <= 5.0


def test_intervals_overall_ends_when_different(models_i):
    _, res = models_i
    r = res["elastic"]
    # Joint 1's own set (0, 2.67425] is wider than Λ = (0, 2.53654] in case I (joint 2 sets
    # λ_max): the overall end is drawn too, and only for joint 1.
    assert r.per_joint[0].hi[-1] == pytest.approx(2.67425, abs=1e-5)
    assert r.feasible.hi[-1] == pytest.approx(2.53654, abs=1e-5)
    drawn = plots.plot_intervals(r, 0, ax=_axes())
    assert [line.get_ydata()[0] for line in drawn.feasible_ends] == pytest.approx(
        [2.53654], abs=1e-5
    )
    assert plots.plot_intervals(r, 1, ax=_axes()).feasible_ends == []


def test_intervals_rejects_bad_input(models_i):
    _, res = models_i
    with pytest.raises(ValueError, match="joint"):
        plots.plot_intervals(res["elastic"], 2, ax=_axes())
    with pytest.raises(ValueError, match="lam_range"):
        plots.plot_intervals(res["elastic"], 0, ax=_axes(), lam_range=(1.0, 0.5))


# -- plot_sets ------------------------------------------------------------------------------------


def test_sets_bars(models_i):
    _, res = models_i
    drawn = plots.plot_sets(res)
    lo_ax, hi_ax = drawn.lam_range
    assert drawn.ax.get_xscale() == "log"
    for label, r in res.items():
        for row, s in [*enumerate(r.per_joint), (None, r.feasible)]:
            lines = drawn.bars[(label, row)]
            assert len(lines) == len(s)
            for line, (lo, hi) in zip(lines, s, strict=True):
                x = line.get_xdata()
                assert x[0] == pytest.approx(np.clip(lo, lo_ax, hi_ax))
                assert x[-1] == pytest.approx(np.clip(hi, lo_ax, hi_ax))


def test_sets_legend_names_every_result_when_its_sets_are_empty():
    # The legend named a result by its bar of the overall Λ: with Λ empty it had no entry,
    # and nothing said which colour was which model.
    case = dynscale.paper_case("II")
    weak = dynscale.MotorTorque([1.0, 30.0])  # joint 1 cannot hold the arm against gravity
    res = {
        m: dynscale.scale(case.robot, case.trajectory, weak, samples=11, model=m)
        for m in ("elastic", "rigid")
    }
    assert all(r.feasible.is_empty for r in res.values())
    drawn = plots.plot_sets(res, ax=_axes())
    handles, labels = drawn.ax.get_legend_handles_labels()
    assert labels == list(res)
    for handle, label in zip(handles, labels, strict=True):  # each in its bars' colour
        bars = [line for (name, _), lines in drawn.bars.items() if name == label for line in lines]
        assert bars and {line.get_color() for line in bars} == {handle.get_color()}


# -- paper_figures ----------------------------------------------------------------------------


def test_paper_figures_case_i(models_i, tmp_path):
    case, res = models_i
    out = tmp_path / "figs"
    files = plots.paper_figures(case, res, out)
    names = [f.name for f in files]
    # λ_min = 0 in case I: no figure at λ_min.
    assert names == [
        "fig01_caseI_torques_before.png",
        "fig02_caseI_intervals_joint2.png",
        "fig03_caseI_torques_lambda_max.png",
        "caseI_sets.png",
    ]
    for f in files:
        assert f.parent == out
        assert f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_paper_figures_case_ii(models_ii, tmp_path):
    case, res = models_ii
    files = plots.paper_figures(case, res, str(tmp_path))
    names = [f.name for f in files]
    assert names == [
        "fig04_caseII_torques_before.png",
        "fig05_caseII_intervals_joint1.png",
        "fig06_caseII_torques_lambda_max.png",
        "fig07_caseII_torques_lambda_min.png",
        "caseII_sets.png",
    ]
    assert all(f.is_file() and f.stat().st_size > 1000 for f in files)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(names)


def test_paper_figures_needs_both_models(models_i, tmp_path):
    case, res = models_i
    with pytest.raises(ValueError, match="rigid"):
        plots.paper_figures(case, {"elastic": res["elastic"]}, tmp_path)


def test_paper_figures_case_iii(tmp_path):
    case, res = _results("III", samples=21)
    files = plots.paper_figures(case, res, tmp_path)
    names = [f.name for f in files]
    # Λ = (0, 8.9074] ∪ [41.7903, 43.5723] at 21 samples: Figs. 9 (λ = c) and 10 (λ = a).
    assert names == [
        "fig08_caseIII_intervals_joint1.png",
        "fig09_caseIII_torques_lambda_max.png",
        "fig10_caseIII_torques_first_top.png",
        "caseIII_sets.png",
    ]


def test_paper_figures_skips_scaled_figures_when_empty(tmp_path):
    # With gravity, bounds below the gravity torque fail at every λ: Λ is empty.
    case = paper_case("II")
    tiny = dynscale.MotorTorque(np.array([0.1, 0.1]))
    res = {
        m: dynscale.scale(case.robot, case.trajectory, tiny, samples=11, model=m)
        for m in ("elastic", "rigid")
    }
    assert not res["elastic"].success
    names = [f.name for f in plots.paper_figures(case, res, tmp_path)]
    assert names == [
        "fig04_caseII_torques_before.png",
        "fig05_caseII_intervals_joint1.png",
        "caseII_sets.png",
    ]


def test_many_samples_draw_the_union_of_each_runs_sets() -> None:
    # Beyond 4,000 samples, Λ(i, t) is drawn per run of 6 consecutive samples (at 6,000
    # samples): the oracle is the union of the run's sets by IntervalSet's own |, clipped
    # to the axis, at the run's first time; the empty markers stay at every empty sample.
    from functools import reduce

    case = paper_case("III")
    r = dynscale.scale(case.robot, case.trajectory, case.limits, samples=6000)
    drawn = plots.plot_intervals(r, 1, lam_range=(0.05, 50.0))
    sets = r.sample_sets(1)
    want = []
    for i in range(0, 6000, 6):
        for lo, hi in reduce(lambda a, b: a | b, sets[i : i + 6]):
            want.append(((r.times[i], min(max(lo, 0.05), 50.0)), (r.times[i], min(hi, 50.0))))
    np.testing.assert_allclose(np.array(drawn.segments.get_segments()), np.array(want))
    empty = [t for t, s in zip(r.times, sets, strict=True) if s.is_empty]
    got = [] if drawn.empty is None else list(drawn.empty.get_xdata())
    np.testing.assert_array_equal(got, empty)
    plt.close("all")
