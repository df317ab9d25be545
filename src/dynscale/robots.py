"""Robot loading: URDF files, arms of ``example-robot-data``, the armature split, payloads.

These functions return Pinocchio models (or :class:`~dynscale.model.ElasticRobot` for
:func:`with_payload`); job files (:mod:`dynscale.io`) build robots from them. Messages name
the argument, e.g. ``locked_joints: no joint named 'finger' in the model``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from .errors import InputError

__all__ = [
    "BUILTIN_ROBOTS",
    "EXAMPLE_ROBOTS",
    "example_model",
    "lock_joints",
    "split_armature",
    "urdf_model",
]

#: Arms of ``example-robot-data`` a job file can name, with the joints locked at 0 on load.
EXAMPLE_ROBOTS: dict[str, tuple[str, ...]] = {
    "panda": ("panda_finger_joint1", "panda_finger_joint2"),
    "ur3": (),
    "ur5": (),
    "ur10": (),
    "xarm7": (),
    "talos_arm": ("gripper_left_joint",),
}
#: Robots built into dynscale.
BUILTIN_ROBOTS = ("planar_2r",)


def lock_joints(model: pin.Model, names: tuple[str, ...]) -> pin.Model:
    """The model with the named joints held at 0 (removed from its joints).

    Examples
    --------
    >>> model = lock_joints(pin.buildSampleModelManipulator(), ("wrist1_joint",))
    >>> model.nq
    5
    """
    if not names:
        return model
    ids = []
    for name in names:
        if not model.existJointName(name):
            raise InputError(f"locked_joints: no joint named {name!r} in the model")
        ids.append(model.getJointId(name))
    return pin.buildReducedModel(model, ids, pin.neutral(model))


def urdf_model(path: str | Path, locked: tuple[str, ...] = ()) -> pin.Model:
    """A Pinocchio model from a URDF file, with joints ``locked`` at 0.

    Raises
    ------
    InputError
        ``urdf: ...`` for a missing or unparsable file, ``locked_joints: ...`` for an
        unknown joint name.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(
            f"urdf: expected a readable URDF file, got {str(path)!r}, which does not exist"
        )
    try:
        model = pin.buildModelFromUrdf(str(path))
    except (RuntimeError, ValueError) as e:
        raise InputError(
            f"urdf: expected a URDF file Pinocchio can parse, got {str(path)!r}: {e}"
        ) from e
    return lock_joints(model, locked)


def example_model(name: str, locked: tuple[str, ...] | None = None) -> tuple[pin.Model, str]:
    """An arm of ``example-robot-data`` and a description of where it came from.

    Parameters
    ----------
    name : str
        A key of :data:`EXAMPLE_ROBOTS`.
    locked : tuple of str, optional
        Joints held at 0; default :data:`EXAMPLE_ROBOTS` ``[name]`` (the gripper fingers).
    """
    try:
        import example_robot_data as erd
    except ImportError as e:
        raise InputError(
            f"model: {name!r} needs the example-robot-data-loaders package "
            "(pip install 'dynscale[robots]'), which is not installed"
        ) from e
    try:
        model = erd.load(name).model
    except Exception as e:  # any loader failure means a robot the user cannot have
        raise InputError(
            f"model: expected an arm example-robot-data can load, got {name!r} ({e})"
        ) from e
    lock = EXAMPLE_ROBOTS.get(name, ()) if locked is None else locked
    model = lock_joints(model, lock)
    source = f"example-robot-data {name!r}"
    if lock:
        source += ", locked: " + ", ".join(lock)
    return model, source


def split_armature(model: pin.Model) -> tuple[pin.Model, np.ndarray]:
    """The model without armature, and the armature it had.

    Pinocchio's armature is a rotor inertia added rigidly to M(q); in the elastic model the
    rotor sits behind the spring, its inertia is J on the motor side, so it must leave M(q).
    """
    armature = np.array(model.armature, dtype=float)
    if not np.any(armature):
        return model, armature
    model = model.copy()
    model.armature = np.zeros_like(armature)
    return model, armature
