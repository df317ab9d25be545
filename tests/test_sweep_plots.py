"""Sweep figures draw the table's numbers: one parameter, a heat map, a motion library."""

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

from dynscale.jobs import load_sweep
from dynscale.plots.sweep import plot_heatmap, plot_one_parameter, plot_slowdown, sweep_figures
from dynscale.sweep import run_sweep
from dynscale.sweep.analysis import worst_motions
from test_sweep import GRID, write_sweep
from test_uncertainty_cli import JOB

ONE = """
base = "job.toml"
samples = 51
target_time = 0.5
[vary]
"trajectory.duration" = {start = 0.4, stop = 1.2, num = 5}
"""
TWO = """
base = "job.toml"
samples = 51
target_time = 0.45
[vary]
"elasticity.stiffness" = {start = 30, stop = 3000, num = 4, scale = "log"}
"limits.torque" = {factor = [0.5, 0.75, 1.0]}
"""


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("plots")


def test_one_parameter(folder):
    sweep = load_sweep(write_sweep(folder, ONE, "one.toml"))
    table = run_sweep(sweep, workers=0)
    art = plot_one_parameter(table, "trajectory.duration", target_time=sweep.target_time)
    for model in ("elastic", "rigid"):
        rows = table[table["model"] == model].sort_values("trajectory.duration")
        assert np.array_equal(art.lam[model].get_xdata(), rows["trajectory.duration"])
        assert np.array_equal(art.lam[model].get_ydata(), rows["lambda_max"])
        assert np.array_equal(art.time[model].get_ydata(), rows["fastest_time"])
    # uniform scaling: the fastest time does not depend on the duration given
    assert np.allclose(art.time["rigid"].get_ydata(), art.time["rigid"].get_ydata()[0])
    files = sweep_figures(table, sweep, folder / "one")
    assert [f.name for f in files] == ["sweep_lambda.png"] and files[0].stat().st_size > 0


def test_heatmap_and_target_contour(folder):
    sweep = load_sweep(write_sweep(folder, TWO, "two.toml"))
    table = run_sweep(sweep, workers=0)
    rows = table[table["model"] == "elastic"]
    art = plot_heatmap(rows, "elasticity.stiffness", "limits.torque", target_time=0.45)
    z = art.mesh.get_array().reshape(3, 4)  # (torque factors, stiffnesses)
    for _, r in rows.iterrows():
        i = [0.5, 0.75, 1.0].index(r["limits.torque:factor"])
        j = int(np.argmin(np.abs(np.geomspace(30, 3000, 4) - r["elasticity.stiffness"])))
        assert z[i, j] == r["fastest_time"]
    assert art.contour is not None and list(art.contour.levels) == [0.45]
    assert art.ax.get_xscale() == "log" and art.ax.get_yscale() == "linear"
    assert rows["fastest_time"].min() < 0.45 < rows["fastest_time"].max()
    files = sweep_figures(table, sweep, folder / "two")
    assert sorted(f.name for f in files) == ["sweep_heatmap_elastic.png", "sweep_heatmap_rigid.png"]


def test_three_axes_heat_map_at_the_first_value(folder, monkeypatch):
    import dynscale.plots.sweep as module

    drawn = []  # every heat map sweep_figures draws, with the rows it was given

    def recording(rows, x, y, **kwargs):
        drawn.append((rows, module_plot(rows, x, y, **kwargs)))
        return drawn[-1][1]

    module_plot = module.plot_heatmap
    monkeypatch.setattr(module, "plot_heatmap", recording)
    sweep = load_sweep(write_sweep(folder, GRID, "three.toml"))
    table = run_sweep(sweep, workers=0)
    files = sweep_figures(table, sweep, folder / "three")
    assert sorted(f.name for f in files) == ["sweep_heatmap_elastic.png", "sweep_heatmap_rigid.png"]
    assert len(drawn) == 2
    stiffness = np.geomspace(50, 5000, 3)  # x, as in GRID
    inertia = [0.05, 0.2]  # y: the first joint's rotor inertia, as in GRID
    for rows, art in drawn:
        (model,) = set(rows["model"])
        # the third axis at its first value (0.6 s in GRID): 3 × 2 cells, one row each
        mine = table[(table["model"] == model) & (table["trajectory.duration"] == 0.6)]
        assert len(mine) == 6 and set(rows["trajectory.duration"]) == {0.6}
        assert sorted(rows.index) == sorted(mine.index)
        z = art.mesh.get_array().reshape(2, 3)
        for _, r in mine.iterrows():
            i = inertia.index(r["elasticity.rotor_inertia"][0])
            j = int(np.argmin(np.abs(stiffness - r["elasticity.stiffness"])))
            assert z[i, j] == r["fastest_time"], (model, i, j)
        assert "trajectory.duration at its first value" in art.ax.get_title()


def test_library_slowdown_and_worst_motions(folder):
    import pandas as pd

    table = pd.DataFrame(
        {
            "trajectory.file": ["a.csv", "b.csv", "c.csv", "d.csv"] * 2,
            "model": ["elastic"] * 4 + ["rigid"] * 4,
            "status": ["ok", "ok", "empty", "ok"] * 2,
            "lambda_max": [2.0, 0.5, 0.0, 0.8, 2.5, 0.4, 0.0, 1.0],
            "fastest_time": [0.5, 2.0, np.inf, 1.25, 0.4, 2.5, np.inf, 1.0],
        }
    )
    art = plot_slowdown(table)
    counts, _, _ = art.bars["elastic"]
    assert counts.sum() == 3  # the empty set is counted in the label, not the bars
    assert "1 with no feasible scaling" in art.ax.get_legend().get_texts()[0].get_text()
    worst = worst_motions(table[table["model"] == "elastic"], n=2)
    assert worst["trajectory.file"].tolist() == ["c.csv", "b.csv"]
    assert worst["slowdown"].tolist() == [np.inf, 2.0]


BOX_JOB = JOB + "[uncertainty]\nrotor_inertia = [0.9, 1.1]\n"  # a 2R arm with friction
HALF_WIDTH = """
base = "box.toml"
models = ["elastic"]
samples = 51
[vary]
"uncertainty.stiffness" = [[1.0, 1.0], [0.9, 1.1], [0.7, 1.3]]
"""


def test_uncertainty_half_width_axis(folder):
    """How much uncertainty the motion takes: robust λ_max against the box's half-width,
    each point the robust λ_max of its own box (scaled on its own here)."""
    import dynscale as ds
    from dynscale.jobs import load_job

    (folder / "box.toml").write_text(BOX_JOB, encoding="utf-8")
    (folder / "half.toml").write_text(HALF_WIDTH, encoding="utf-8")
    sweep = load_sweep(folder / "half.toml")
    table = run_sweep(sweep, workers=0)
    art = plot_one_parameter(table, "uncertainty.stiffness")
    assert art.lam["elastic"].get_xdata().tolist() == pytest.approx([0.0, 0.1, 0.3])
    assert "half-width" in art.axes[1].get_xlabel()
    job = load_job(folder / "box.toml")
    for half, lam in zip([0.0, 0.1, 0.3], art.lam["elastic"].get_ydata(), strict=True):
        box = ds.Uncertainty(stiffness=[1 - half, 1 + half], rotor_inertia=[0.9, 1.1])
        want = ds.scale(job.robot, job.trajectory, job.limits, samples=51, uncertainty=box)
        assert lam == pytest.approx(want.lambda_max, rel=1e-12)
    assert np.all(np.diff(art.lam["elastic"].get_ydata()) < 0)  # more uncertainty: slower
    files = sweep_figures(table, sweep, folder / "half")
    assert [f.name for f in files] == ["sweep_lambda.png"]
