"""The spring characteristic figure (issue 22, item 4): the operating points it draws are the
motion's (checked by Pinocchio's RNEA and φ written out), the curves are φ and K δ, and
``--plots`` writes it for nonlinear springs only."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pinocchio as pin
import pytest

import dynscale as ds
from clirun import run_cli
from dynscale.plots import FIGURES, job_figure_plan, plot_spring, save_figure, spring_panels

C = [0.01, 5e-5, 0.0]
TRAJ = ds.RestToRest([0.0, 0.0], [1.0, 1.5], 1.0)


@pytest.fixture(scope="module")
def result():
    robot = ds.ElasticRobot.from_model(
        ds.planar_2r().model, rotor_inertia=0.05, compliance=C, link_friction=[0.02, 0.0]
    )
    return ds.scale(robot, TRAJ, [20.0, 10.0], samples=31)


@pytest.mark.parametrize("joint", [0, 1])
def test_points_are_the_motion_by_direct_inverse_dynamics(result, joint):
    robot, lam = result.robot, result.lambda_max
    drawn = plot_spring(result, joint, lam)
    data = robot.model.createData()
    d = np.asarray(TRAJ.derivatives(result.times))
    tau = (
        np.array(
            [
                pin.rnea(robot.model, data, q, lam * v, lam**2 * a)
                for q, v, a in zip(*d[:3], strict=True)
            ]
        )[:, joint]
        + robot.link_friction[joint] * lam * d[1][:, joint]
    )
    delta = C[0] * tau + C[1] * tau**3
    got = np.asarray(drawn.points.get_offsets())
    np.testing.assert_allclose(got[:, 1], tau, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(got[:, 0], delta, rtol=1e-10, atol=1e-12)
    x, y = drawn.curve.get_data()
    np.testing.assert_allclose(x, C[0] * y + C[1] * y**3, rtol=1e-12)
    assert np.max(np.abs(y)) == pytest.approx(1.15 * np.max(np.abs(tau)))
    lx, ly = drawn.linear.get_data()
    np.testing.assert_allclose(ly, lx / C[0], rtol=1e-12)
    assert drawn.ax.figure is not None


def test_bad_joint_and_rigid_result_are_refused(result):
    with pytest.raises(ds.InputError, match=r"joint: expected 0 to 1, got 2"):
        plot_spring(result, 2, 1.0)
    rigid = ds.scale(result.robot, TRAJ, [20.0, 10.0], samples=11, model="rigid")
    with pytest.raises(ds.InputError, match=r"result: expected the elastic model's"):
        plot_spring(rigid, 0, 1.0)


def test_plan_has_the_spring_figure_for_nonlinear_springs_only(result, tmp_path):
    plan = job_figure_plan({"elastic": result}, "arm")
    assert [p.stem for p in plan if p.key == "spring"] == ["arm_elastic_spring_lambda_max"]
    linear = ds.scale(ds.planar_2r(), TRAJ, [20.0, 10.0], samples=11)
    assert not [p for p in job_figure_plan({"elastic": linear}, "arm") if p.key == "spring"]
    assert "spring" in FIGURES
    fig = spring_panels(result, result.lambda_max, "arm")
    assert len(fig.axes) == 2 and save_figure(fig, tmp_path, "arm").stat().st_size > 10_000


@pytest.mark.slow
def test_scale_plots_write_the_spring_figure(tmp_path):
    job = tmp_path / "job.toml"
    job.write_text(
        'name = "arm"\nmodels = ["elastic"]\nsamples = 21\n[robot]\nmodel = "planar_2r"\n'
        "[elasticity]\nrotor_inertia = 0.05\ncompliance = [0.01, 5e-5, 0.0]\n"
        '[trajectory]\ntype = "rest_to_rest"\nq0 = [0.0, 0.0]\nqf = [1.0, 1.5]\nduration = 1.0\n'
        "[limits]\ntorque = [20.0, 10.0]\n",
        encoding="utf-8",
    )
    code, _, err = run_cli(["scale", str(job), "--plots", str(tmp_path / "fig")])
    assert code == 0, err
    assert (tmp_path / "fig" / "arm_elastic_spring_lambda_max.png").stat().st_size > 10_000
