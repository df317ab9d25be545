"""The job figures' axes of every joint together: the normalized lines are the quantity over
its limits, the blocks of Λ(i, t) are each joint's sample sets, and the figures hold what
their plan says, each on one axes per quantity."""

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from matplotlib.figure import Figure

import dynscale
from dynscale import plots
from dynscale.plots import figures
from dynscale.polynomials import polyval


def _axes():
    return Figure().add_subplot()


def test_normalized_torque_is_u_over_its_limit(models_ii):
    case, res = models_ii
    r = res["elastic"]
    lam = r.lambda_max
    drawn = plots.plot_ratios(r, lam, ax=_axes())
    u, limit = r.scaled_torque(lam), np.asarray(case.limits.upper)  # U = (9, 3) N·m
    assert limit.tolist() == [9.0, 3.0]
    assert drawn.normalized and len(drawn.lines) == 2
    for j, line in enumerate(drawn.lines):
        np.testing.assert_allclose(line.get_ydata(), u[:, j] / limit[j], rtol=1e-12)
        np.testing.assert_allclose(line.get_xdata(), r.times / lam)
    assert sorted(line.get_ydata()[0] for line in drawn.limits) == [-1.0, 1.0]
    # λ_max is set where a joint reaches its bound: the circle sits at ±1
    (mark,) = drawn.ends
    assert abs(mark.get_ydata()[0]) == pytest.approx(1.0, rel=1e-6)
    # the peak shares: max |u|/U of each joint (symmetric bounds), one of them 1 at λ_max
    want = np.abs(u).max(axis=0) / limit
    assert drawn.peaks == pytest.approx(want.tolist(), rel=1e-12)
    assert max(drawn.peaks) == pytest.approx(1.0, rel=1e-6)


def test_asymmetric_bounds_map_to_plus_minus_one(models_i):
    case, _ = models_i
    lim = dynscale.MotorTorque([90.0, 30.0], lower=[-90.0, -1.0])
    r = dynscale.scale(case.robot, case.trajectory, lim, samples=41)
    drawn = plots.plot_ratios(r, r.lambda_max, ax=_axes())
    u = r.scaled_torque(r.lambda_max)
    # joint 2: [-1, 30] N·m onto [-1, 1], written out by hand
    np.testing.assert_allclose(drawn.lines[1].get_ydata(), (2 * u[:, 1] - 29.0) / 31.0)
    np.testing.assert_allclose(drawn.lines[0].get_ydata(), u[:, 0] / 90.0)
    # joint 2 reaches its lower bound -1 N·m (limit_ratio 1) while its |u| reaches 1.48
    assert drawn.peaks[1] == pytest.approx(1.0, rel=1e-6)


def test_an_unlimited_deflection_is_drawn_in_its_unit(models_ii):
    _, res = models_ii
    r = res["elastic"]
    drawn = plots.plot_ratios(r, r.lambda_max, "deflection", ax=_axes())
    want = polyval(r.polynomials.deflection, r.lambda_max)
    # K (θ − q) is the transmission torque, K = 100 N·m/rad (independent of the plot)
    spring = polyval(r.polynomials.transmission_torque, r.lambda_max)
    np.testing.assert_allclose(100.0 * want, spring, rtol=1e-9, atol=1e-12)
    assert not drawn.normalized and drawn.limits == [] and drawn.peaks == []
    for j, line in enumerate(drawn.lines):
        np.testing.assert_allclose(line.get_ydata(), want[:, j])
    assert "θ − q" in drawn.ax.get_ylabel()


def test_joint_intervals_are_each_joints_sample_sets(models_i):
    _, res = models_i
    r = res["elastic"]
    drawn = plots.plot_joint_intervals(r, ax=_axes())
    lo_ax, hi_ax = drawn.lam_range
    assert drawn.ax.get_yscale() == "log"
    assert len(drawn.segments) == 2 and drawn.offsets[0] == 0.0
    span = r.times[-1] - r.times[0]
    assert drawn.offsets[1] >= span  # the blocks do not overlap
    for j, collection in enumerate(drawn.segments):
        x0 = drawn.offsets[j] - r.times[0]
        want = [
            [[t + x0, np.clip(lo, lo_ax, hi_ax)], [t + x0, np.clip(hi, lo_ax, hi_ax)]]
            for t, s in zip(r.times, r.sample_sets(j), strict=True)
            for lo, hi in s
        ]
        np.testing.assert_allclose(np.array(collection.get_segments()), np.array(want))
    # Λ(i)'s finite ends over each block, and Λ's across all: case I, (0, 2.67425] for
    # joint 1, (0, 2.53654] for joint 2 and the arm
    ends = [seg[0][1] for seg in drawn.joint_ends.get_segments()]
    assert ends == pytest.approx([2.67425, 2.53654], abs=1e-5)
    assert [line.get_ydata()[0] for line in drawn.feasible_ends] == pytest.approx(
        [2.53654], abs=1e-5
    )
    labels = [t.get_text() for t in drawn.ax.get_xticklabels()]
    assert labels == ["joint 1", "joint 2"]


def test_the_figure_at_lambda_max_has_an_axes_per_quantity(models_ii):
    _, res = models_ii
    r = res["elastic"]
    fig = figures._limits_figure(r, r.lambda_max, "h", ["torque", "deflection"], ["a", "b"])
    torque, deflection = fig.axes
    want = polyval(r.polynomials.deflection, r.lambda_max)
    np.testing.assert_allclose(deflection.lines[0].get_ydata(), want[:, 0])
    np.testing.assert_allclose(torque.lines[1].get_ydata(), r.scaled_torque(r.lambda_max)[:, 1] / 3)
    assert "peak % of limit" in torque.get_title("left")
    assert "peak" not in deflection.get_title("left")
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels[:2] == ["joint 1 (a)", "joint 2 (b)"]
    assert "where the end of Λ is set" in labels


def test_compared_torques_hold_both_models(models_ii):
    case, res = models_ii
    fig = figures._compare_figure(res, "h", None)
    (ax,) = fig.axes
    limit = np.asarray(case.limits.upper)
    lines = [line for line in ax.lines if line.get_gid() != "limits" and len(line.get_xdata()) > 2]
    assert len(lines) == 4  # two joints, two models
    for k, model in enumerate(("elastic", "rigid")):
        for j in range(2):
            line = lines[2 * k + j]
            np.testing.assert_allclose(
                line.get_ydata(), res[model].scaled_torque(1.0)[:, j] / limit[j]
            )
            assert line.get_linestyle() == ("-" if model == "elastic" else "--")
    # the motion is the same, the torques differ: the springs' share
    assert not np.allclose(lines[0].get_ydata(), lines[2].get_ydata())


def test_plan_of_both_models_compares_their_torques_once(models_ii):
    _, res = models_ii
    stems = [p.stem for p in plots.job_figure_plan(res, "c2")]
    assert "c2_torques_compared" in stems
    assert not [s for s in stems if s.endswith("torques_lambda1")]  # in the compared one
    one = [p.stem for p in plots.job_figure_plan({"rigid": res["rigid"]}, "c2")]
    assert one[:2] == ["c2_sets", "c2_rigid_torques_lambda1"]
    assert "c2_torques_compared" not in one
