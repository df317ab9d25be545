"""The arms of example-robot-data, read without their meshes, equal the loader's models;
each robot name loads that robot."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from dynscale.io.tables import read_robot
from dynscale.robots import BUILTIN_ROBOTS, EXAMPLE_LOADERS, EXAMPLE_ROBOTS, example_model

erd = pytest.importorskip("example_robot_data")
from example_robot_data import robots_loader  # noqa: E402

README = Path(__file__).resolve().parents[1] / "examples" / "README.md"

#: Moving joints and total mass (kg, the sum of the <mass> of every link) of each robot, read
#: from the URDF files (example-robot-data's ur3_robot.urdf, ur5_robot.urdf, ...; dynscale's
#: planar_2r.urdf), with the default locked joints removed (their links' mass stays).
EXPECTED = {
    "planar_2r": (2, 2.1),
    "panda": (7, 17.451901),  # 9 joints, the 2 fingers locked
    "ur3": (6, 10.63),
    "ur5": (6, 20.9939),
    "ur10": (6, 32.7),
    "xarm7": (7, 11.31706),
    "talos_arm": (6, 9.458441),  # talos_left_arm.urdf: 7 joints, the gripper locked
}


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
    _same(model, getattr(robots_loader, EXAMPLE_LOADERS[name])().robot.model)


def _reference_names() -> list[str]:
    """The robot names the job reference lists in its ``model`` row."""
    row = next(line for line in README.read_text().splitlines() if line.startswith("| `model`"))
    return re.findall(r'`"(\w+)"`', row)


def test_the_reference_lists_every_robot_name():
    assert sorted(_reference_names()) == sorted(EXPECTED)
    assert sorted((*BUILTIN_ROBOTS, *EXAMPLE_ROBOTS)) == sorted(EXPECTED)
    assert sorted(EXAMPLE_LOADERS) == sorted(EXAMPLE_ROBOTS)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_a_robot_name_loads_that_robot(name, tmp_path):
    """robot.model = "ur3" loaded the UR5 (example-robot-data maps the name so)."""
    robot, source, _fits = read_robot(
        {"model": name}, {"stiffness": 100.0, "rotor_inertia": 0.05}, tmp_path
    )
    joints, mass = EXPECTED[name]
    assert robot.dof == joints
    assert sum(i.mass for i in robot.model.inertias) == pytest.approx(mass, rel=1e-12)
    assert name in source or name == "planar_2r"
