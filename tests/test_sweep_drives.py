"""Sweeps over the drive models (issue 22, item 4): axes over the springs' compliance and the
Coulomb friction, run by ``dynscale sweep`` on a local Dask cluster (a worker process, slow)
and in process; each row's λ_max equals ``scale`` of the robot built directly with those
values."""

from __future__ import annotations

import numpy as np
import pytest

import dynscale as ds
from clirun import run_cli

pytest.importorskip("distributed")

SWEEP = """
name = "arm_drives"
samples = 41
combine = "zip"
[base]
name = "arm"
models = ["elastic"]
[base.robot]
model = "planar_2r"
[base.elasticity]
rotor_inertia = 0.05
compliance = [0.01, 0.0, 0.0]
[base.trajectory]
type = "rest_to_rest"
q0 = [0.0, 0.0]
qf = [1.0, 1.5]
duration = 1.0
[base.limits]
torque = [20.0, 10.0]
[vary]
"elasticity.compliance" = [[0.01, 0.0, 0.0], [0.01, 0.0, 0.0], [0.01, 5e-5, 0.0], [0.01, 1e-4, 0.0]]
"elasticity.motor_coulomb" = [[0.0, 0.0], [0.5, 0.25], [0.0, 0.0], [0.0, 0.0]]
"""


@pytest.mark.parametrize(
    "workers",
    [
        "0",  # in this process: the sweep machinery, fast
        pytest.param("1", marks=pytest.mark.slow),  # a worker process (measured 60 s)
    ],
)
def test_sweep_over_compliance_and_coulomb(tmp_path, workers):
    """The local cluster (``--workers 1``: a scheduler and a worker process) and in-process
    runs give the same rows, each the direct ``scale`` of its robot."""
    from dynscale.sweep import read_results

    path = tmp_path / "sweep.toml"
    path.write_text(SWEEP, encoding="utf-8")
    out = tmp_path / "out"
    code, _, err = run_cli(["sweep", str(path), "--workers", workers, "--out", str(out), "--quiet"])
    assert code == 0, err
    table = read_results(out).sort_values("index")
    assert table["status"].tolist() == ["ok"] * 4
    traj = ds.RestToRest([0.0, 0.0], [1.0, 1.5], 1.0)
    got = []
    for c, fc, lam in zip(
        table["elasticity.compliance"],
        table["elasticity.motor_coulomb"],
        table["lambda_max"],
        strict=True,
    ):
        robot = ds.ElasticRobot.from_model(
            ds.planar_2r().model,
            rotor_inertia=0.05,
            compliance=np.asarray(c, dtype=float),
            motor_coulomb=np.asarray(fc, dtype=float),
        )
        want = ds.scale(robot, traj, [20.0, 10.0], samples=41).lambda_max
        assert lam == pytest.approx(want, rel=1e-12)
        got.append(lam)
    # the values matter: the friction and the stiffening springs each move λ_max
    assert len(set(np.round(got, 9))) == 4
