"""The arms of example-robot-data, read without their meshes, equal the loader's models."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from dynscale.robots import EXAMPLE_ROBOTS, example_model

erd = pytest.importorskip("example_robot_data")


def _same(a: pin.Model, b: pin.Model) -> None:
    assert a.nq == b.nq and a.nv == b.nv and list(a.names) == list(b.names)
    for name in ("lowerPositionLimit", "upperPositionLimit", "velocityLimit", "effortLimit"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    np.testing.assert_array_equal(a.armature, b.armature)
    np.testing.assert_array_equal(a.rotorInertia, b.rotorInertia)
    np.testing.assert_array_equal(a.rotorGearRatio, b.rotorGearRatio)
    for ia, ib in zip(a.inertias, b.inertias, strict=True):
        np.testing.assert_array_equal(ia.toDynamicParameters(), ib.toDynamicParameters())
    for pa, pb in zip(a.jointPlacements, b.jointPlacements, strict=True):
        np.testing.assert_array_equal(pa.homogeneous, pb.homogeneous)
    q = pin.neutral(a)
    rng = np.random.default_rng(0)
    v, acc = rng.standard_normal(a.nv), rng.standard_normal(a.nv)
    np.testing.assert_array_equal(
        pin.rnea(a, a.createData(), q, v, acc), pin.rnea(b, b.createData(), q, v, acc)
    )


@pytest.mark.parametrize("name", sorted(EXAMPLE_ROBOTS))
def test_example_arm_equals_the_loaders_model(name):
    model, _ = example_model(name, locked=())
    _same(model, erd.load(name).model)
