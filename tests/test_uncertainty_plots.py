"""The figures of a robust result (issue 21): the envelope over the box beside the nominal.

The oracle of the envelope is brute force: the motion scaled by λ evaluated by the core's
dynamics at every corner of the box with each joint's K and J on its own (32 models of the
2R arm), its least and greatest value at each sample.
"""

from __future__ import annotations

import itertools

import matplotlib
import numpy as np
import pytest

import dynscale as ds
from dynscale.plots.panels import interval_panels, torque_panels
from dynscale.plots.scaling import plot_intervals, plot_torques, robust_envelope
from dynscale.timing import direct_quantities

matplotlib.use("Agg")

TRAJ = ds.RestToRest(np.radians([-90, 0]), np.radians([30, 60]), 1.0)
ROBOT = ds.planar_2r(gravity=True, stiffness=[100.0, 80.0], rotor_inertia=[0.05, 0.04])
LIMITS = (ds.MotorTorque([90.0, 40.0]), ds.MotorVelocity([6.0, 8.0]))
BOX = ds.Uncertainty(
    stiffness=[[0.8, 1.2], [0.7, 1.1]],
    rotor_inertia=[0.9, 1.1],
    payload_mass=[0.0, 1.5],
    payload_com=[0.25, 0.0, 0.0],
)


@pytest.fixture(scope="module")
def robust():
    return ds.scale(ROBOT, TRAJ, LIMITS, samples=61, uncertainty=BOX)


def brute_force(times: np.ndarray, lam: float, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Least and greatest of a quantity over the 32 corners, the motion scaled by λ."""
    derivs = np.asarray(TRAJ.derivatives(times)) * lam ** np.arange(5)[:, None, None]
    k, j = BOX.factors("stiffness", 2), BOX.factors("rotor_inertia", 2)
    values = []
    for ends in itertools.product((0, 1), repeat=4):
        base = ROBOT.with_parameters(
            stiffness=np.asarray(ROBOT.stiffness) * [k[0, ends[0]], k[1, ends[1]]],
            rotor_inertia=np.asarray(ROBOT.rotor_inertia) * [j[0, ends[2]], j[1, ends[3]]],
        )
        for mass in BOX.payload_mass:
            robot = ds.with_payload(base, float(mass), com=BOX.payload_com) if mass else base
            values.append(direct_quantities(robot, derivs, "elastic")[name])
    stack = np.stack(values)
    return stack.min(axis=0), stack.max(axis=0)


@pytest.mark.parametrize("kind", ["torque", "motor_velocity"])
def test_the_envelope_is_the_worst_corner_at_each_sample(robust, kind):
    lam = robust.lambda_max
    lo, hi = robust_envelope(robust, lam, kind)
    want_lo, want_hi = brute_force(robust.times, lam, kind)
    scale = float(np.abs(want_hi).max())
    assert np.abs(lo - want_lo).max() <= 1e-9 * scale
    assert np.abs(hi - want_hi).max() <= 1e-9 * scale
    # at λ_max the envelope touches a torque or θ̇ bound (that is what sets λ_max)
    bound = {"torque": 90.0, "motor_velocity": 6.0}[kind]
    if robust.ends[-1].kind == kind and robust.ends[-1].joint == 0:
        assert max(-lo[:, 0].min(), hi[:, 0].max()) == pytest.approx(bound, rel=1e-6)


def test_no_envelope_without_a_box():
    nominal = ds.scale(ROBOT, TRAJ, LIMITS, samples=21)
    assert robust_envelope(nominal, 1.0) is None
    assert plot_torques(nominal).envelopes == []


def test_torque_figure_draws_the_band_and_the_nominal_line(robust):
    lam = robust.lambda_max
    drawn = plot_torques(robust, lam)
    lo, hi = robust_envelope(robust, lam)
    assert len(drawn.envelopes) == 2
    for j, band in enumerate(drawn.envelopes):
        y = band.get_paths()[0].vertices[:, 1]
        assert y.min() == pytest.approx(lo[:, j].min()) and y.max() == pytest.approx(hi[:, j].max())
        # the line is the nominal robot's torque
        line = drawn.torques[j].get_ydata()
        assert np.allclose(line, robust.nominal.scaled_torque(lam)[:, j], rtol=0, atol=1e-12)
        assert "nominal" in drawn.torques[j].get_label()
    # the circle of λ_max sits on the band's edge, where the vertex reaches its bound
    end = robust.ends[-1]
    if end.kind == "torque":
        y = drawn.ends[0].get_ydata()[0]
        assert abs(y) == pytest.approx(90.0 if end.joint == 0 else 40.0, rel=1e-6)
    matplotlib.pyplot.close("all")


def test_panels_and_intervals_draw_both_sets(robust):
    fig = torque_panels(robust, robust.lambda_max, "robust", "motor_velocity")
    assert all(len(ax.collections) == 1 for ax in fig.axes[:2])  # one band per joint
    drawn = plot_intervals(robust, 0)
    labels = [c.get_label() for c in drawn.ax.collections]
    assert any(lab.startswith("nominal Λ(1, t)") for lab in labels)
    # the nominal segments behind hold the robust ones (the box holds the nominal robot)
    nominal = robust.nominal.sample_sets(0)
    for own, behind in zip(robust.sample_sets(0), nominal, strict=True):
        assert (own & behind).isclose(own)
    fig = interval_panels(robust, "robust")
    assert any("nominal" in t.get_text() for t in fig.legends[0].get_texts())
    matplotlib.pyplot.close("all")


def test_a_certified_robust_result_draws_its_nominal_at_the_nominal_samples():
    """scale_certified refines the robust and the nominal samples apart: each is drawn at
    its own (the lines drew the nominal polynomials at the robust samples: a crash)."""
    robust = ds.scale_certified(ROBOT, TRAJ, LIMITS, uncertainty=BOX)
    assert robust.times.size != robust.nominal.times.size
    lam = robust.lambda_max
    drawn = plot_torques(robust, lam)
    assert np.array_equal(drawn.torques[0].get_xdata(), robust.nominal.scaled_times(lam))
    band = drawn.envelopes[0].get_paths()[0].vertices[:, 0]
    assert band.max() == pytest.approx(robust.scaled_times(lam)[-1])
    fig = torque_panels(robust, lam, "certified", "torque")
    assert len(fig.axes[0].lines) >= 1
    matplotlib.pyplot.close("all")
