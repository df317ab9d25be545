"""Robot loading: URDF files, arms of ``example-robot-data``, the armature split, payloads.

These functions return Pinocchio models (or :class:`~dynscale.model.ElasticRobot` for
:func:`with_payload`); job files (:mod:`dynscale.io`) build robots from them. Messages name
the argument, e.g. ``locked_joints: no joint named 'finger' in the model``.
"""

from __future__ import annotations

import dataclasses
import functools
import os
from pathlib import Path

import numpy as np
import pinocchio as pin

from ._checks import as_float_array, finite_array, positive_scalar
from .errors import InputError, InputTypeError
from .model import ElasticRobot, UrdfParseError, lock_joints, quiet_output, read_urdf
from .robot_names import BUILTIN_ROBOTS, EXAMPLE_LOADERS, EXAMPLE_ROBOTS

__all__ = [
    "BUILTIN_ROBOTS",
    "EXAMPLE_LOADERS",
    "EXAMPLE_ROBOTS",
    "example_model",
    "inertia_matrix",
    "last_link",
    "split_armature",
    "urdf_model",
    "with_payload",
]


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
    stat = path.stat()
    try:
        model = _loaded_urdf(str(path), (stat.st_size, stat.st_mtime_ns), tuple(locked))
    except UrdfParseError as e:
        raise InputError(
            f"urdf: expected a URDF file Pinocchio can parse, got {str(path)!r}: {e.reason}"
        ) from e
    return model.copy()


# Loading a model takes up to a second (the Panda's meshes and URDF): a process that builds
# many jobs of the same robot (a sweep's worker) loads each once. Callers get copies.
@functools.lru_cache(maxsize=32)
def _loaded_example(name: str) -> pin.Model:
    """The arm's kinematic and inertial model, as its loader's ``robot.model`` has it.

    The loader also builds the visual and collision geometry, which no stage uses (for
    the Panda 0.7 s and 85 MB of meshes): the URDF is read alone, with the rotor
    parameters of the SRDF where the loader reads them, as its own loader does.
    """
    from example_robot_data import robots_loader

    loader = getattr(robots_loader, EXAMPLE_LOADERS[name])
    if not loader.urdf_filename or loader.free_flyer:  # not an arm: the loader's own way
        return loader().robot.model
    relative = os.path.join(loader.path, loader.urdf_subpath, loader.urdf_filename)
    root = loader.model_path or robots_loader.getModelPath(relative)
    with quiet_output():
        model = pin.buildModelFromUrdf(os.path.join(root, relative))
        if loader.srdf_filename and loader.has_rotor_parameters:
            srdf = os.path.join(root, loader.path, loader.srdf_subpath, loader.srdf_filename)
            pin.loadRotorParameters(model, srdf, False)
    return model


@functools.lru_cache(maxsize=32)
def _loaded_urdf(path: str, stamp: tuple[int, int], locked: tuple[str, ...]) -> pin.Model:
    return read_urdf(path, locked_joints=locked)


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
        import example_robot_data  # noqa: F401  (a clear message when it is missing)
    except ImportError as e:
        raise InputError(
            f"model: {name!r} needs the example-robot-data-loaders package "
            "(pip install 'dynscale[robots]'), which is not installed"
        ) from e
    try:
        model = _loaded_example(name).copy()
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


def inertia_matrix(inertia: object, name: str = "inertia") -> np.ndarray:
    """3 (diagonal), 6 (ixx, ixy, ixz, iyy, iyz, izz as in URDF) or 3 × 3 values, as the
    checked 3 × 3 matrix (messages name the argument ``name``)."""
    arr = as_float_array(name, inertia)
    if arr.shape == (3,):
        arr = np.diag(arr)
    elif arr.shape == (6,):
        ixx, ixy, ixz, iyy, iyz, izz = arr
        arr = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    if arr.shape != (3, 3) or not np.isfinite(arr).all():
        raise InputError(
            f"{name}: expected 3 (diagonal), 6 (ixx, ixy, ixz, iyy, iyz, izz) or 3 × 3 finite "
            f"values, kg·m², got shape {arr.shape}"
        )
    if not np.allclose(arr, arr.T, rtol=0, atol=1e-12 * max(1.0, np.abs(arr).max())):
        raise InputError(f"{name}: expected a symmetric matrix, got an asymmetric one")
    eig = np.linalg.eigvalsh(arr)
    tol = 1e-12 * max(1.0, float(np.abs(eig).max()))
    if eig.min() < -tol or 2 * eig.max() > eig.sum() + tol:
        raise InputError(
            f"{name}: expected principal moments ≥ 0 that meet the triangle inequality "
            f"(each at most the sum of the others), got {', '.join(f'{x:g}' for x in eig)}"
        )
    return arr


def last_link(model: pin.Model) -> str:
    """The link of the model's last joint: where a payload goes by default."""
    last = model.njoints - 1
    for frame in model.frames:
        if frame.type == pin.FrameType.BODY and frame.parentJoint == last:
            return str(frame.name)
    return str(model.names[last])


def with_payload(
    robot: ElasticRobot,
    mass: float,
    *,
    com: object = (0.0, 0.0, 0.0),
    inertia: object = (0.0, 0.0, 0.0),
    frame: str | None = None,
) -> ElasticRobot:
    """The robot carrying a rigid payload fixed to one of its frames (a new robot).

    Parameters
    ----------
    robot : ElasticRobot
    mass : float
        kg, > 0.
    com : array_like, shape (3,)
        Centre of mass in the frame, m.
    inertia : array_like, shape (3,), (6,) or (3, 3)
        Inertia about the centre of mass, axes of the frame, kg·m²: the diagonal, the six
        URDF values (ixx, ixy, ixz, iyy, iyz, izz), or the matrix. Default a point mass.
    frame : str, optional
        A link or joint frame of the model; default :func:`last_link`.

    Returns
    -------
    ElasticRobot
        The same elasticity, friction and gravity; the payload's inertia added to the link
        of the frame's joint.

    Examples
    --------
    >>> import dynscale
    >>> robot = dynscale.planar_2r()
    >>> loaded = with_payload(robot, 0.5, com=[0.5, 0.0, 0.0])  # 0.5 kg at the tip
    >>> round(loaded.model.inertias[2].mass - robot.model.inertias[2].mass, 12)
    0.5
    """
    if not isinstance(robot, ElasticRobot):
        raise InputTypeError(f"robot: expected an ElasticRobot, got {type(robot).__name__}")
    m = positive_scalar("mass", mass)
    c = finite_array("com", com, (3,))
    matrix = inertia_matrix(inertia)
    model = robot.model.copy()
    name = last_link(model) if frame is None else frame
    if not isinstance(name, str) or not model.existFrame(name):
        known = ", ".join(f.name for f in model.frames if f.type == pin.FrameType.BODY)
        raise InputError(f"frame: expected a link of the model ({known}), got {name!r}")
    f = model.frames[model.getFrameId(name)]
    if f.parentJoint == 0:
        raise InputError(f"frame: expected a link that moves, got {name!r} (fixed to the base)")
    payload = f.placement.act(pin.Inertia(m, c, matrix))
    model.inertias[f.parentJoint] = model.inertias[f.parentJoint] + payload
    return dataclasses.replace(robot, model=model)  # every other parameter as it was
