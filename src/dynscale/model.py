"""Elastic-joint robot models: a Pinocchio model plus per-joint elasticity.

The link side is a fixed-base kinematic tree of 1-DoF revolute and prismatic joints, read by
Pinocchio. Each joint carries a transmission of stiffness K, a motor of reflected inertia J,
and viscous friction Fq (link side) and Fθ (motor side), as in Spong's reduced model::

    M(q) q̈ + c(q, q̇) + Fq q̇ + g(q) = K (θ − q)
    J θ̈ + Fθ θ̇ + K (θ − q) = u
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
import pinocchio as pin

from ._checks import finite_array, per_joint
from .errors import InputError

__all__ = ["ElasticRobot", "KinematicTree", "UnsupportedJointError", "kinematic_tree"]

STANDARD_GRAVITY = 9.81


class UnsupportedJointError(InputError):
    """A joint type dynscale cannot handle (only 1-DoF revolute and prismatic joints)."""


_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


@dataclass(frozen=True, eq=False)
class KinematicTree:
    """Plain-array view of a Pinocchio model, the input of the jet Newton-Euler.

    Joints are numbered 0..n-1 in Pinocchio order (parents before children).

    Attributes
    ----------
    parent : ndarray, shape (n,), int
        Index of the parent joint, -1 for the base.
    prismatic : ndarray, shape (n,), bool
        True for prismatic joints, False for revolute.
    axis : ndarray, shape (n, 3)
        Unit joint axis in the joint frame.
    rotation, translation : ndarray, shape (n, 3, 3) and (n, 3)
        Placement of the joint frame in the parent joint frame at q = 0.
    mass : ndarray, shape (n,), kg
    com : ndarray, shape (n, 3), m
        Centre of mass in the joint frame.
    inertia : ndarray, shape (n, 3, 3), kg m²
        Rotational inertia about the centre of mass.
    """

    parent: np.ndarray
    prismatic: np.ndarray
    axis: np.ndarray
    rotation: np.ndarray
    translation: np.ndarray
    mass: np.ndarray
    com: np.ndarray
    inertia: np.ndarray

    @property
    def dof(self) -> int:
        return len(self.parent)


def _joint_kind(joint: pin.JointModel, name: str) -> tuple[bool, np.ndarray]:
    """(prismatic, axis) of a supported joint, else UnsupportedJointError."""
    short = joint.shortname()
    kind = short.removeprefix("JointModel")
    if kind in ("RX", "RY", "RZ", "PX", "PY", "PZ"):
        return kind[0] == "P", np.array(_AXES[kind[1]])
    if kind in ("RevoluteUnaligned", "PrismaticUnaligned"):
        axis = np.asarray(joint.extract().axis, dtype=float)
        return kind.startswith("Prismatic"), axis / np.linalg.norm(axis)
    raise UnsupportedJointError(
        f"joint {name!r}: expected a 1-DoF revolute or prismatic joint, got {short} "
        "(continuous, floating, planar, spherical and other joints are not supported)"
    )


def kinematic_tree(model: pin.Model) -> KinematicTree:
    """Extract the arrays the jet Newton-Euler needs from a Pinocchio model.

    Raises
    ------
    UnsupportedJointError
        For any joint other than 1-DoF revolute or prismatic.
    """
    n = model.njoints - 1
    kinds = [_joint_kind(model.joints[i], model.names[i]) for i in range(1, n + 1)]
    if model.nq != n or model.nv != n:
        raise UnsupportedJointError(
            f"model: expected one configuration variable per joint, got nq={model.nq}, "
            f"nv={model.nv} for {n} joints"
        )
    armature = np.asarray(model.armature, dtype=float)
    if np.any(armature != 0):
        raise InputError(
            f"model: expected zero armature (the rigid rotor inertia Pinocchio adds to M), got "
            f"{armature.tolist()}; give motor inertias as rotor_inertia instead"
        )
    placements = [model.jointPlacements[i] for i in range(1, n + 1)]
    inertias = [model.inertias[i] for i in range(1, n + 1)]
    return KinematicTree(
        parent=np.array([model.parents[i] - 1 for i in range(1, n + 1)], dtype=int),
        prismatic=np.array([k[0] for k in kinds], dtype=bool),
        axis=np.array([k[1] for k in kinds]),
        rotation=np.array([p.rotation for p in placements]),
        translation=np.array([p.translation for p in placements]),
        mass=np.array([y.mass for y in inertias]),
        com=np.array([y.lever for y in inertias]),
        inertia=np.array([y.inertia for y in inertias]),
    )


@dataclass(frozen=True, eq=False)
class ElasticRobot:
    """A fixed-base robot with elastic joints.

    Build one with :meth:`from_urdf`, :meth:`from_model`, :func:`dynscale.planar_2r` or
    :func:`dynscale.load_robot`.

    Attributes
    ----------
    model : pinocchio.Model
        Link-side rigid model (1-DoF revolute and prismatic joints only).
    stiffness : ndarray, shape (n,)
        Joint stiffness K, N·m/rad (N/m for prismatic joints), > 0.
    rotor_inertia : ndarray, shape (n,)
        Motor inertia J reflected through the gear, kg·m², > 0.
    link_friction : ndarray, shape (n,)
        Link-side viscous friction Fq, N·m·s/rad, ≥ 0.
    motor_friction : ndarray, shape (n,)
        Motor-side viscous friction Fθ, N·m·s/rad, ≥ 0.
    gravity : ndarray, shape (3,)
        Gravity acceleration in the base frame, m/s² (zeros when gravity is off).
    name : str
    tree : KinematicTree
        Plain arrays derived from ``model``.
    """

    model: pin.Model
    stiffness: np.ndarray
    rotor_inertia: np.ndarray
    link_friction: np.ndarray
    motor_friction: np.ndarray
    gravity: np.ndarray
    name: str = "robot"
    tree: KinematicTree = field(init=False, repr=False)

    def __post_init__(self) -> None:
        tree = kinematic_tree(self.model)
        n = tree.dof
        checked = {
            "stiffness": per_joint("stiffness", self.stiffness, n, positive=True),
            "rotor_inertia": per_joint("rotor_inertia", self.rotor_inertia, n, positive=True),
            "link_friction": per_joint("link_friction", self.link_friction, n, nonnegative=True),
            "motor_friction": per_joint("motor_friction", self.motor_friction, n, nonnegative=True),
            "gravity": finite_array("gravity", self.gravity, (3,)),
        }
        for name, value in checked.items():
            value = np.array(value, dtype=float)
            value.setflags(write=False)  # frozen means frozen: no edits in place
            object.__setattr__(self, name, value)
        object.__setattr__(self, "tree", tree)

    @property
    def dof(self) -> int:
        """Number of joints n."""
        return self.tree.dof

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(self.model.names[1:])

    @property
    def effort_limit(self) -> np.ndarray:
        """The model's effort limits (from the URDF), shape (n,)."""
        return np.array(self.model.effortLimit, dtype=float)

    @classmethod
    def from_model(
        cls,
        model: pin.Model,
        *,
        stiffness: object,
        rotor_inertia: object,
        link_friction: object = 0.0,
        motor_friction: object = 0.0,
        gravity: bool | object = True,
        name: str | None = None,
    ) -> ElasticRobot:
        """Attach elasticity data to a Pinocchio model.

        Parameters
        ----------
        model : pinocchio.Model
        stiffness, rotor_inertia : float or array_like, shape (n,)
            K > 0 and J > 0, one value for all joints or one per joint.
        link_friction, motor_friction : float or array_like, shape (n,)
            Fq ≥ 0 and Fθ ≥ 0.
        gravity : bool or array_like, shape (3,)
            True uses the model's gravity vector, False turns gravity off, or give the vector.
        name : str, optional

        Examples
        --------
        >>> import pinocchio as pin
        >>> robot = ElasticRobot.from_model(
        ...     pin.buildSampleModelManipulator(), stiffness=5000.0, rotor_inertia=0.1)
        >>> robot.dof
        6
        """
        if gravity is True:
            gvec: object = np.array(model.gravity.linear, dtype=float)
        elif gravity is False or gravity is None:
            gvec = np.zeros(3)
        else:
            gvec = gravity
        return cls(
            model=model,
            stiffness=stiffness,
            rotor_inertia=rotor_inertia,
            link_friction=link_friction,
            motor_friction=motor_friction,
            gravity=gvec,
            name=name or model.name or "robot",
        )

    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        *,
        locked_joints: tuple[str, ...] = (),
        **elasticity: object,
    ) -> ElasticRobot:
        """Load a URDF with Pinocchio and attach elasticity data.

        Parameters
        ----------
        path : str or Path
            URDF file.
        locked_joints : tuple of str
            Joints held at 0 (e.g. gripper fingers), removed from the model.
        **elasticity
            Keyword arguments of :meth:`from_model`.
        """
        path = Path(path)
        if not path.is_file():
            raise InputError(f"urdf: expected a readable URDF file, got {str(path)!r}")
        try:
            model = pin.buildModelFromUrdf(str(path))
        except (RuntimeError, ValueError) as e:
            raise InputError(f"urdf: could not parse {str(path)!r}: {e}") from e
        model = _lock(model, locked_joints)
        return cls.from_model(model, **elasticity)

    def with_gravity(self, on: bool) -> ElasticRobot:
        """The same robot with gravity on (standard vector of the model) or off."""
        gvec = np.array(self.model.gravity.linear, dtype=float) if on else np.zeros(3)
        return ElasticRobot(
            self.model,
            self.stiffness,
            self.rotor_inertia,
            self.link_friction,
            self.motor_friction,
            gvec,
            self.name,
        )


def _lock(model: pin.Model, names: tuple[str, ...]) -> pin.Model:
    if not names:
        return model
    ids = []
    for name in names:
        if not model.existJointName(name):
            raise InputError(f"locked_joints: no joint named {name!r} in the model")
        ids.append(model.getJointId(name))
    return pin.buildReducedModel(model, ids, pin.neutral(model))


def planar_2r(
    *,
    gravity: bool = False,
    stiffness: object = 100.0,
    rotor_inertia: object = 0.05,
    link_friction: object = 0.0,
    motor_friction: object = 0.0,
) -> ElasticRobot:
    """The planar 2R arm of De Luca and Farina (2002), Section 5.

    Links of 0.5 m and 1 kg, uniformly distributed, 0.0215 kg·m² about the centre of mass;
    motor 2 is a 0.1 kg point mass at the elbow; J = 0.05 kg·m² and K = 100 N·m/rad.
    Joint axes along z, gravity (when on) 9.81 m/s² along −y.

    Examples
    --------
    >>> robot = planar_2r(gravity=True)
    >>> robot.dof, robot.gravity.tolist()
    (2, [0.0, -9.81, 0.0])
    """
    source = resources.files("dynscale") / "data" / "planar_2r.urdf"
    with resources.as_file(source) as path:
        model = pin.buildModelFromUrdf(str(path))
    model.gravity.linear = np.array([0.0, -STANDARD_GRAVITY, 0.0])
    return ElasticRobot.from_model(
        model,
        stiffness=stiffness,
        rotor_inertia=rotor_inertia,
        link_friction=link_friction,
        motor_friction=motor_friction,
        gravity=gravity,
        name="planar_2r",
    )
