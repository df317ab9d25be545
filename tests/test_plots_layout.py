"""The fixed layout of the figures of many panels: margins where they are asked, and no text
cut off at the figure's edge or drawn over another panel (what constrained layout gave)."""

import matplotlib

matplotlib.use("Agg")

import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from dynscale import plots
from dynscale.jobs import job_from_dict
from dynscale.plots import style


@pytest.fixture(scope="module")
def arm7():
    """Both models of a 7-joint arm (the Panda), plainly sampled: the job figures' grid of
    3 × 3 panels with a centred last row."""
    job = job_from_dict(
        {
            "robot": {"model": "panda"},
            "elasticity": {"stiffness": [1.2e4] * 4 + [3e3] * 3, "rotor_inertia": 0.2},
            "trajectory": {
                "type": "rest_to_rest",
                "units": "deg",
                "q0": [0, 0, 0, -90, 0, 90, 45],
                "qf": [15, 20, 0, -75, 10, 100, 60],
                "duration": 0.35,
            },
            "limits": {"torque": "urdf", "motor_velocity": "urdf"},
            "samples": 41,
        },
        name="arm",
    )
    return job.run().results, job.robot.joint_names


def test_fixed_figure_places_the_grid_in_inches():
    fig = style.fixed_figure((10.0, 8.0), 2, 3, left=1.0, right=0.5, top=0.8, bottom=1.2)
    axes = [fig.add_subplot(2, 3, k + 1) for k in range(6)]
    x0, y0, x1, y1 = (v for v in axes[3].get_position().extents)  # lower left panel
    assert (x0 * 10.0, y0 * 8.0) == pytest.approx((1.0, 1.2))
    x0, y0, x1, y1 = (v for v in axes[2].get_position().extents)  # upper right panel
    assert ((1 - x1) * 10.0, (1 - y1) * 8.0) == pytest.approx((0.5, 0.8))
    # gaps of 0.6 in between panels (the default)
    gap = axes[1].get_position().x0 - axes[0].get_position().x1
    assert gap * 10.0 == pytest.approx(0.6)
    assert fig.get_layout_engine() is None  # drawn once per save, not twice


def _drawn_ticklabels(axis):
    """The labels of the ticks within the view (the others are not drawn)."""
    lo, hi = sorted(axis.get_view_interval())
    slack = 1e-9 * (hi - lo)
    return [t.label1 for t in axis.get_major_ticks() if lo - slack <= t.get_loc() <= hi + slack]


def _text_boxes(fig):
    """(owner, bbox) of every visible, non-empty text: owner is the axes, or None for the
    figure's own texts (heading, legend)."""
    renderer = FigureCanvasAgg(fig).get_renderer()
    fig.draw(renderer)
    out = []
    for ax in fig.axes:
        texts = [ax.title, ax.xaxis.label, ax.yaxis.label, ax.yaxis.offsetText, *ax.texts]
        texts += _drawn_ticklabels(ax.xaxis) + _drawn_ticklabels(ax.yaxis)
        for t in texts:
            if t.get_visible() and t.get_text():
                out.append((ax, t.get_window_extent(renderer)))
    for t in [*fig.texts, *(text for legend in fig.legends for text in legend.get_texts())]:
        if t.get_visible() and t.get_text():
            out.append((None, t.get_window_extent(renderer)))
    return out, renderer


def _check_layout(fig):
    boxes, _ = _text_boxes(fig)
    assert boxes
    edge = fig.bbox
    for owner, box in boxes:
        # inside the figure (a pixel of slack for antialiasing)
        assert box.x0 >= edge.x0 - 1 and box.x1 <= edge.x1 + 1, box
        assert box.y0 >= edge.y0 - 1 and box.y1 <= edge.y1 + 1, box
        for ax in fig.axes:
            if ax is not owner:  # never over another panel
                assert not box.overlaps(ax.bbox), (owner, ax, box)
    for k, (a, box) in enumerate(boxes):
        for b, other in boxes[k + 1 :]:
            if a is not b:  # texts of different panels (or the figure's) apart
                assert not box.overlaps(other), (box, other)


def test_panel_figures_hold_their_texts(arm7):
    results, names = arm7
    el = results["elastic"]
    figures = [
        plots.torque_panels(el, el.lambda_max, "arm, elastic model: torques", joint_names=names),
        plots.torque_panels(el, el.lambda_max, "deflection", "deflection", joint_names=names),
        plots.compare_torque_panels(results, 1.0, "both models", joint_names=names),
        plots.interval_panels(el, "arm, elastic model: Λ(i, t)", joint_names=names),
    ]
    for fig in figures:
        assert len(fig.axes) == 7
        _check_layout(fig)


def test_job_figures_written_once_each(arm7, tmp_path, monkeypatch):
    """Every figure of the job is laid out without a layout engine (one draw per save) and
    holds its texts; the sets figure's left margin is as wide as its row labels."""
    from dynscale.plots import figures

    results, names = arm7
    saved = []
    real = figures.save_figure

    def keep(fig, folder, stem, **kw):
        saved.append((stem, fig))
        return real(fig, folder, stem, **kw)

    monkeypatch.setattr(figures, "save_figure", keep)
    one = {"elastic": results["elastic"]}  # the rigid model's figures are of the same kinds
    files = plots.job_figures(one, tmp_path, name="arm", joint_names=names)
    assert [f.stem for f in files] == [stem for stem, _ in saved]
    # sets, torques at λ = 1, at λ_max (torque, motor velocity, deflection), Λ(i, t)
    assert [len(fig.axes) for _, fig in saved] == [1, 1, 3, 1]
    for stem, fig in saved:
        assert fig.get_layout_engine() is None, stem
        _check_layout(fig)
