"""The registry of limited quantities (dynscale.quantities) is the one list every layer reads.

The polynomial dataclasses must spell their fields out (for types and docs), so a new
quantity cannot appear in them from the registry alone: these tests check every layer's list
and sizes against the registry instead, on real computations.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import dynscale
from dynscale import limits, quantities
from dynscale.io.samples import DERIVED_COLUMNS
from dynscale.motion import MOTION_ARRAYS
from dynscale.paper import paper_case
from dynscale.plots.panels import QUANTITY_LABELS
from dynscale.polynomials import LambdaPolynomials
from dynscale.quantities import NAMES, QUANTITIES, by_kind, by_name

MODELS = ("elastic", "rigid")


def _fields(cls: type, skip: set[str]) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(cls) if f.name not in skip)


def test_the_polynomial_dataclasses_have_one_field_per_quantity():
    from dynscale.timing import TimingPolynomials

    assert _fields(LambdaPolynomials, {"model"}) == NAMES
    assert _fields(TimingPolynomials, {"model", "s", "monomials"}) == NAMES


@pytest.mark.parametrize("model", MODELS)
def test_every_layer_sizes_and_names_the_quantities_as_the_registry(model):
    case = paper_case("I")
    result = dynscale.scale(case.robot, case.trajectory, case.limits, samples=21, model=model)
    for q in QUANTITIES:  # λ-polynomials of a real scaling
        assert getattr(result.polynomials, q.name).shape == (21, 2, q.width(model)), q.name
    from dynscale.timing import direct_quantities, path_derivatives, timing_polynomials

    s = np.linspace(0.0, 1.0, 13)
    path = path_derivatives(case.trajectory, s)
    timed = timing_polynomials(case.robot, path, model, s=s)
    uniform = timed.uniform(case.trajectory.duration)
    for q in QUANTITIES:  # the timing layer: twelve monomials, and back to λ
        assert getattr(timed, q.name).shape == (13, 2, 12), q.name
        assert getattr(uniform, q.name).shape[-1] == q.width(model), q.name
    assert tuple(direct_quantities(case.robot, path, model)) == NAMES


def test_limits_take_kinds_and_units_from_the_registry():
    bounded = {}
    for kind, make in limits.KINDS.items():
        bounded[kind] = by_name(make.quantity)  # type: ignore[attr-defined]
        assert limits.UNITS[kind] == bounded[kind].unit
    # every quantity has its limit, of the registry's kind
    for q in QUANTITIES:
        assert bounded[q.kind] is q
    assert set(limits.KINDS) == {q.kind for q in QUANTITIES} | {"torque_speed"}


def test_figures_label_every_quantity_from_the_registry():
    assert QUANTITY_LABELS == {q.kind: (q.words, f"{q.symbol} [{q.unit}]") for q in QUANTITIES}
    assert QUANTITY_LABELS["velocity"] == ("link velocity q̇", "q̇ [rad/s]")


def test_motion_arrays_and_the_columns_readers_skip_agree():
    assert DERIVED_COLUMNS == MOTION_ARRAYS[1:]


def test_a_new_quantity_in_the_registry_reaches_its_lookups(monkeypatch):
    extra = quantities.Quantity("snap", "snap", "rad/s⁴", 5, 5, "link snap q⁽⁴⁾", "q⁽⁴⁾")
    monkeypatch.setattr(quantities, "QUANTITIES", (*QUANTITIES, extra))
    assert by_kind("snap") is extra and by_name("snap").label == "q⁽⁴⁾ [rad/s⁴]"
    with pytest.raises(dynscale.InputError, match=r"kind: expected one of torque, .*snap"):
        by_kind("no_such_kind")


@pytest.mark.parametrize("q", QUANTITIES, ids=NAMES)
def test_job_files_take_every_quantity_as_a_limit_kind(q):
    from dynscale.jobs import job_from_dict

    job = job_from_dict(
        {
            "robot": {"model": "planar_2r"},
            "elasticity": {"stiffness": 100.0, "rotor_inertia": 0.05},
            "trajectory": {"type": "rest_to_rest", "q0": [0, 0], "qf": [1, 1], "duration": 1.0},
            "limits": {q.kind: [1e6, 1e6]},
            "samples": 21,
        }
    )
    ((lim,),) = [job.limits]
    assert (lim.kind, lim.quantity) == (q.kind, q.name)
    result = job.run().results["elastic"]  # the quantity's rows, of its width, are solved
    assert 1.0 in result.feasible and result.rows.kinds == (q.kind,)
