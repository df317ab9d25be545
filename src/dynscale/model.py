"""Elastic-joint robot models: a Pinocchio model plus per-joint elasticity.

The link side is a fixed-base kinematic tree of 1-DoF revolute and prismatic joints, read by
Pinocchio. Each joint carries a transmission of stiffness K, a motor of reflected inertia J,
and viscous friction Fq (link side) and Fθ (motor side), as in Spong's reduced model::

    M(q) q̈ + c(q, q̇) + Fq q̇ + g(q) = K (θ − q)
    J θ̈ + Fθ θ̇ + K (θ − q) = u

plus, optionally, Coulomb friction Fc,q sign(q̇) on the link side and Fc,θ sign(θ̇) on the
motor side (see :mod:`dynscale.coulomb`).
"""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import functools
import os
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ._checks import finite_array, per_joint
from .compliance import check_compliance, compliance_degree
from .errors import InputError, InputTypeError

__all__ = [
    "ElasticRobot",
    "KinematicTree",
    "UnsupportedJointError",
    "UrdfParseError",
    "check_urdf",
    "joint_kinds",
    "kinematic_tree",
    "lock_joints",
    "quiet_output",
    "read_urdf",
]

STANDARD_GRAVITY = 9.81

#: Tolerance of the inertia checks (positive semi-definite, triangle inequality): relative,
#: of the largest entry (URDF files print inertias with a few digits), plus an absolute
#: kg m² floor for round-off on zero inertias (CAD exports write 2e-35 for 0).
INERTIA_RTOL = 1e-6
INERTIA_ATOL = 1e-15


class UrdfParseError(InputError):
    """Pinocchio's URDF parser refused a file; ``reason`` is what it said."""

    def __init__(self, message: str, *, reason: str):
        super().__init__(message)
        self.reason = reason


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
        norm = float(np.linalg.norm(axis))
        if not np.isfinite(norm) or norm == 0.0:
            raise InputError(
                f"joint {name!r}: expected a joint axis of nonzero length, got {axis.tolist()}"
            )
        return kind.startswith("Prismatic"), axis / norm
    raise UnsupportedJointError(
        f"joint {name!r}: expected a 1-DoF revolute or prismatic joint, got {short} "
        "(continuous, floating, planar, spherical and other joints are not supported)"
    )


def inertia_problem(mass: float, inertia: np.ndarray, *, triangle: bool = True) -> str | None:
    """What is physically wrong with a body's mass (kg) and rotational inertia (kg m², about
    its centre of mass), or None.

    The mass must be finite and ≥ 0; the inertia finite, symmetric, positive semi-definite,
    and (when ``triangle``) its principal moments must satisfy the triangle inequality (each
    at most the sum of the other two), both within :data:`INERTIA_RTOL` of the largest entry
    plus :data:`INERTIA_ATOL`. A point mass (zero inertia) is valid.

    Examples
    --------
    >>> inertia_problem(1.0, np.diag([0.5, 0.01, 0.01]))
    'expected principal moments that satisfy the triangle inequality, got [0.01, 0.01, 0.5] kg m²'
    >>> inertia_problem(1.0, np.zeros((3, 3))) is None
    True
    """
    if not np.isfinite(mass) or mass < 0:
        return f"expected a finite mass ≥ 0 kg, got {mass:g}"
    inertia = np.asarray(inertia, dtype=float)
    if not np.isfinite(inertia).all():
        return "expected a finite inertia, got " + _show_matrix(inertia)
    scale = float(np.max(np.abs(inertia)))
    tol = INERTIA_RTOL * scale + INERTIA_ATOL
    if np.max(np.abs(inertia - inertia.T)) > tol:
        return "expected a symmetric inertia, got " + _show_matrix(inertia)
    moments = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
    shown = "[" + ", ".join(f"{x:.6g}" for x in moments) + "] kg m²"
    if moments[0] < -tol:
        return f"expected a positive semi-definite inertia, got principal moments {shown}"
    if triangle and moments[2] > moments[0] + moments[1] + tol:
        return f"expected principal moments that satisfy the triangle inequality, got {shown}"
    return None


def _show_matrix(x: np.ndarray) -> str:
    return "[" + ", ".join(f"{v:g}" for v in x.ravel()) + "]"


def _body_name(model: pin.Model, joint: int) -> str:
    """The first link (body frame) carried by a joint, for messages."""
    for frame in model.frames:
        if frame.parentJoint == joint and frame.type == pin.FrameType.BODY:
            return str(frame.name)
    return str(model.names[joint])


def check_inertias(model: pin.Model) -> None:
    """Refuse a model with a body of invalid mass or inertia, naming its joint and link.

    What makes the dynamics meaningless is refused: a mass that is negative or not finite, an
    inertia that is not finite or not positive semi-definite (the mass matrix could then be
    singular or indefinite). The triangle inequality, which a rigid body's principal moments
    satisfy but the equations of motion do not need, is checked on URDF files
    (:func:`check_urdf`), not here: a model built in code may use any positive semi-definite
    inertia.

    Raises
    ------
    InputError
        See :func:`inertia_problem`.
    """
    bodies = [model.inertias[i] for i in range(1, model.njoints)]
    _check_bodies(model, *_body_arrays(bodies))


def _body_arrays(bodies: list[pin.Inertia]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Masses (n,), centres of mass (n, 3) and inertias (n, 3, 3) of the bodies."""
    mass = np.array([y.mass for y in bodies], dtype=float)
    lever = np.array([y.lever for y in bodies], dtype=float).reshape(-1, 3)
    inertia = np.array([y.inertia for y in bodies], dtype=float).reshape(-1, 3, 3)
    return mass, lever, inertia


def _check_bodies(
    model: pin.Model, mass: np.ndarray, lever: np.ndarray, inertia: np.ndarray
) -> None:
    """:func:`check_inertias` of the bodies' arrays: the tests of :func:`inertia_problem`
    (without the triangle inequality) and a finite centre of mass on all bodies at once (one
    stacked eigvalsh, a seventh of the body-by-body loop's time for the Panda, which a sweep
    builds a robot of per task); where one fails, the loop names the first invalid body."""
    if _all_valid(mass, lever, inertia):
        return
    for i in range(1, model.njoints):
        problem = inertia_problem(float(mass[i - 1]), inertia[i - 1], triangle=False)
        if problem is None and not np.isfinite(lever[i - 1]).all():
            problem = f"expected a finite centre of mass, got {lever[i - 1].tolist()}"
        if problem is not None:
            raise InputError(f"joint {model.names[i]!r} (link {_body_name(model, i)!r}): {problem}")


def _all_valid(mass: np.ndarray, lever: np.ndarray, inertia: np.ndarray) -> bool:
    if not (np.isfinite(mass).all() and np.isfinite(inertia).all() and np.isfinite(lever).all()):
        return False
    if not mass.size:
        return True
    tol = INERTIA_RTOL * np.abs(inertia).max(axis=(1, 2)) + INERTIA_ATOL
    asym = np.abs(inertia - inertia.transpose(0, 2, 1)).max(axis=(1, 2))
    if (mass < 0).any() or (asym > tol).any():
        return False
    moments = np.linalg.eigvalsh(0.5 * (inertia + inertia.transpose(0, 2, 1)))
    return bool((moments[:, 0] >= -tol).all())


def joint_kinds(model: pin.Model) -> list[tuple[bool, np.ndarray]]:
    """Each joint's (prismatic, unit axis): the joints of ``model`` checked, not its bodies.

    Raises
    ------
    UnsupportedJointError
        For any joint other than 1-DoF revolute or prismatic.
    InputError
        For a joint axis of zero length.
    """
    n = model.njoints - 1
    kinds = [_joint_kind(model.joints[i], model.names[i]) for i in range(1, n + 1)]
    if model.nq != n or model.nv != n:
        raise UnsupportedJointError(
            f"model: expected one configuration variable per joint, got nq={model.nq}, "
            f"nv={model.nv} for {n} joints"
        )
    return kinds


def kinematic_tree(model: pin.Model) -> KinematicTree:
    """Extract the arrays the jet Newton-Euler needs from a Pinocchio model.

    Raises
    ------
    UnsupportedJointError
        For any joint other than 1-DoF revolute or prismatic.
    InputError
        For a joint axis of zero length, or a body of invalid mass or inertia (see
        :func:`inertia_problem`).
    """
    kinds = joint_kinds(model)
    n = len(kinds)
    armature = np.asarray(model.armature, dtype=float)
    if np.any(armature != 0):
        raise InputError(
            f"model: expected zero armature (the rigid rotor inertia Pinocchio adds to M), got "
            f"{armature.tolist()}; give motor inertias as rotor_inertia instead"
        )
    mass, com, inertia = _body_arrays([model.inertias[i] for i in range(1, n + 1)])
    _check_bodies(model, mass, com, inertia)
    placements = [model.jointPlacements[i] for i in range(1, n + 1)]
    return KinematicTree(
        parent=np.array([model.parents[i] - 1 for i in range(1, n + 1)], dtype=int),
        prismatic=np.array([k[0] for k in kinds], dtype=bool),
        axis=np.array([k[1] for k in kinds]),
        rotation=np.array([p.rotation for p in placements]),
        translation=np.array([p.translation for p in placements]),
        mass=mass,
        com=com,
        inertia=inertia,
    )


@dataclass(frozen=True, eq=False)
class ElasticRobot:
    """A fixed-base robot with elastic joints.

    Build one with :meth:`from_urdf`, :meth:`from_model`, :func:`dynscale.planar_2r`,
    :func:`dynscale.with_payload` or from a job file (:func:`dynscale.jobs.load_job`).

    Attributes
    ----------
    model : pinocchio.Model
        Link-side rigid model (1-DoF revolute and prismatic joints only): a copy of the
        model given, taken at construction (do not modify it in place: ``tree`` is derived
        from it once).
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
    compliance : ndarray, shape (n, 3)
        Spring deflection δ = c1 τ + c3 τ³ + c5 τ⁵ of the spring torque τ, per joint
        [c1, c3, c5] (see :mod:`dynscale.compliance`); c1 = 1/K. Given as None (linear
        springs) it is [1/K, 0, 0]; given, its c1 must be 1/K (:meth:`from_model` derives
        K from it).
    link_coulomb : ndarray, shape (n,)
        Link-side Coulomb friction Fc,q (the term Fc,q sign(q̇) of the link equation), N·m
        (N for prismatic joints), ≥ 0; default 0.
    motor_coulomb : ndarray, shape (n,)
        Motor-side Coulomb friction Fc,θ (Fc,θ sign(θ̇) in the motor equation), N·m, ≥ 0;
        default 0.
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
    compliance: Any = None
    link_coulomb: np.ndarray = field(default_factory=lambda: np.zeros(()))
    motor_coulomb: np.ndarray = field(default_factory=lambda: np.zeros(()))
    damping: np.ndarray = field(default_factory=lambda: np.zeros(()))
    tree: KinematicTree = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.model, pin.Model):
            raise InputTypeError(
                f"model: expected a pinocchio.Model, got {type(self.model).__name__}"
            )
        # A private copy: the caller may change its model afterwards; the jets (from the
        # tree) and the simulation (from the model) must both keep the values of now.
        object.__setattr__(self, "model", pin.Model(self.model))
        tree = kinematic_tree(self.model)
        n = tree.dof
        springs = None
        if self.compliance is not None:
            springs = check_compliance("compliance", self.compliance, n)
        stiffness = self.stiffness
        if stiffness is None:  # K = 1/c1 of the compliance
            if springs is None:
                raise InputError(
                    "stiffness: expected K > 0 (or compliance), got neither", field="stiffness"
                )
            stiffness = 1.0 / springs[:, 0]
        checked = {
            "stiffness": per_joint("stiffness", stiffness, n, sign="positive"),
            "rotor_inertia": per_joint("rotor_inertia", self.rotor_inertia, n, sign="positive"),
            "link_friction": per_joint("link_friction", self.link_friction, n, sign="nonnegative"),
            "motor_friction": per_joint(
                "motor_friction", self.motor_friction, n, sign="nonnegative"
            ),
            "link_coulomb": per_joint("link_coulomb", self.link_coulomb, n, sign="nonnegative"),
            "motor_coulomb": per_joint("motor_coulomb", self.motor_coulomb, n, sign="nonnegative"),
            "damping": per_joint("damping", self.damping, n, sign="nonnegative"),
            "gravity": finite_array("gravity", self.gravity, (3,)),
        }
        for name, value in checked.items():
            value = np.array(value, dtype=float)
            value.setflags(write=False)  # frozen means frozen: no edits in place
            object.__setattr__(self, name, value)
        object.__setattr__(self, "compliance", self._springs(springs, n))
        object.__setattr__(self, "tree", tree)
        if self.compliance_degree > 1 and (self.link_coulomb.any() or self.motor_coulomb.any()):
            # The friction terms (dynscale.coulomb) shift the spring torque of a linear
            # spring; through a nonlinear φ they would not be a shift: not built yet.
            # The message names the friction that was given (job files rename by it).
            given = "link_coulomb" if self.link_coulomb.any() else "motor_coulomb"
            raise InputError(
                f"{given}: expected 0 (no Coulomb friction) with a nonlinear compliance "
                f"(c3 or c5 not 0), got {getattr(self, given).tolist()}",
                field=given,
            )
        self._check_damping()

    def _check_damping(self) -> None:
        """Refuse the drive models a damper does not combine with yet (dynscale.damping):
        its filter is linear in the spring torque, which a nonlinear spring or a Coulomb
        step is not."""
        if not self.damping.any():
            return
        if self.compliance_degree > 1:
            raise InputError(
                "damping: expected 0 (no damper) with a nonlinear compliance (c3 or c5 not "
                "0), got both",
                field="damping",
            )
        if self.link_coulomb.any() or self.motor_coulomb.any():
            raise InputError(
                "damping: expected 0 (no damper) with Coulomb friction (link_coulomb or "
                "motor_coulomb not 0), got both",
                field="damping",
            )

    def _springs(self, springs: np.ndarray | None, n: int) -> np.ndarray:
        """The (n, 3) compliance (checked), [1/K, 0, 0] when None; its c1 must be 1/K."""
        k = self.stiffness
        if springs is None:
            c = np.zeros((n, 3))
            c[:, 0] = self.inverse_stiffness
        else:
            c = np.array(springs)
            off = np.abs(c[:, 0] * k - 1.0) > 1e-12
            if off.any():
                j = int(np.flatnonzero(off)[0])
                raise InputError(
                    f"compliance: expected c1 = 1/stiffness = {1.0 / k[j]:g} rad/(N·m) for "
                    f"joint {j + 1}, got {c[j, 0]:g}",
                    field="compliance",
                )
        c.setflags(write=False)
        return c

    @property
    def compliance_degree(self) -> int:
        """Degree of the springs' deflection in their torque: 1 (linear), 3 or 5."""
        return compliance_degree(self.compliance)

    def with_parameters(
        self,
        *,
        stiffness: object = None,
        rotor_inertia: object = None,
        link_friction: object = None,
        motor_friction: object = None,
    ) -> ElasticRobot:
        """The same links with other joint parameters (None keeps the robot's own).

        The link model and its tree are shared, not copied or derived again (both are
        read-only): cheap enough for the many models of a parameter box.

        Examples
        --------
        >>> robot = planar_2r()
        >>> robot.with_parameters(stiffness=[80.0, 120.0]).stiffness.tolist()
        [80.0, 120.0]
        """
        if stiffness is not None and self.compliance_degree > 1:
            raise InputError(
                "stiffness: expected linear springs (c3 = c5 = 0) to take another stiffness, "
                f"got a compliance of degree {self.compliance_degree}",
                field="stiffness",
            )
        new = object.__new__(ElasticRobot)
        for f in fields(self):  # every field shared (read-only), then the new parameters
            object.__setattr__(new, f.name, getattr(self, f.name))
        n = self.dof
        given = (
            ("stiffness", stiffness, "positive"),
            ("rotor_inertia", rotor_inertia, "positive"),
            ("link_friction", link_friction, "nonnegative"),
            ("motor_friction", motor_friction, "nonnegative"),
        )
        for name, value, sign in given:
            if value is not None:
                checked = np.array(per_joint(name, value, n, sign=sign), dtype=float)
                checked.setflags(write=False)
                object.__setattr__(new, name, checked)
        if stiffness is not None:  # the linear springs' compliance [1/K, 0, 0] follows K
            object.__setattr__(new, "compliance", new._springs(None, n))
        return new

    @property
    def dof(self) -> int:
        """Number of joints n."""
        return self.tree.dof

    @property
    def inverse_stiffness(self) -> np.ndarray:
        """1/K per joint, rad/(N·m): the one inversion of the stiffness (K > 0, checked)."""
        return 1.0 / self.stiffness

    @functools.cached_property
    def joint_names(self) -> tuple[str, ...]:
        """The joints' names (of the private model, never changed: read once; Pinocchio's
        names cost 40 µs to convert, and each scale() of a sweep task asked)."""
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
        stiffness: object = None,
        rotor_inertia: object,
        link_friction: object = 0.0,
        motor_friction: object = 0.0,
        gravity: bool | object = True,
        name: str | None = None,
        compliance: object = None,
        link_coulomb: object = 0.0,
        motor_coulomb: object = 0.0,
        damping: object = 0.0,
    ) -> ElasticRobot:
        """Attach elasticity data to a Pinocchio model.

        Parameters
        ----------
        model : pinocchio.Model
        stiffness, rotor_inertia : float or array_like, shape (n,)
            K > 0 and J > 0, one value for all joints or one per joint. K may be left out
            when ``compliance`` is given (K = 1/c1).
        compliance : array_like, shape (3,) or (n, 3), optional
            [c1, c3, c5] of nonlinear springs (see :mod:`dynscale.compliance`), for all
            joints or per joint; linear springs of stiffness K when None.
        link_friction, motor_friction : float or array_like, shape (n,)
            Fq ≥ 0 and Fθ ≥ 0.
        link_coulomb, motor_coulomb : float or array_like, shape (n,)
            Coulomb friction Fc,q ≥ 0 and Fc,θ ≥ 0 (0: none).
        damping : float or array_like, shape (n,)
            Joint damping D ≥ 0 in parallel with the spring, N·m·s/rad (0: none).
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
        # Checked and converted to arrays by __post_init__ (K from the compliance when None).
        values: dict[str, Any] = {
            "stiffness": stiffness,
            "rotor_inertia": rotor_inertia,
            "link_friction": link_friction,
            "motor_friction": motor_friction,
            "gravity": gvec,
            "compliance": compliance,
            "link_coulomb": link_coulomb,
            "motor_coulomb": motor_coulomb,
            "damping": damping,
        }
        return cls(model=model, name=name or model.name or "robot", **values)

    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        *,
        locked_joints: tuple[str, ...] = (),
        **elasticity: Any,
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

        Raises
        ------
        InputError
            For a file that is missing, cannot be parsed or describes invalid physics (see
            :func:`read_urdf`).
        """
        model = read_urdf(path, locked_joints=locked_joints)
        return cls.from_model(model, **elasticity)

    def with_gravity(self, on: bool) -> ElasticRobot:
        """The same robot with gravity on (standard vector of the model) or off."""
        gvec = np.array(self.model.gravity.linear, dtype=float) if on else np.zeros(3)
        return dataclasses.replace(self, gravity=gvec)


# -- URDF files --------------------------------------------------------------------------------

_MOVABLE = ("revolute", "continuous", "prismatic")


def _numbers(text: str | None, count: int, default: str) -> np.ndarray | None:
    """``count`` finite numbers from a URDF attribute (None when it is not that)."""
    try:
        values = np.array([float(x) for x in (default if text is None else text).split()])
    except ValueError:
        return None
    if values.size != count or not np.isfinite(values).all():
        return None
    return values


def _origin_problem(element: ET.Element) -> str | None:
    origin = element.find("origin")
    if origin is None:
        return None
    for key in ("xyz", "rpy"):
        if _numbers(origin.get(key), 3, "0 0 0") is None:
            return f"expected 3 finite numbers in origin {key}, got {origin.get(key)!r}"
    return None


def _link_problem(link: ET.Element) -> str | None:
    inertial = link.find("inertial")
    if inertial is None:
        return None
    mass = inertial.find("mass")
    inertia = inertial.find("inertia")
    if mass is None or inertia is None:
        return "expected <mass> and <inertia> in <inertial>, got " + (
            "neither" if mass is None and inertia is None else "only one"
        )
    m = _numbers(mass.get("value"), 1, "")
    if m is None or m[0] < 0:
        return f"expected a finite mass ≥ 0 kg, got {mass.get('value')!r}"
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    parsed = [_numbers(inertia.get(key), 1, "") for key in keys]
    bad = [key for key, v in zip(keys, parsed, strict=True) if v is None]
    if bad:
        got = ", ".join(f"{key}={inertia.get(key)!r}" for key in bad)
        return f"expected finite inertia values ixx, ixy, ixz, iyy, iyz, izz, got {got}"
    xx, xy, xz, yy, yz, zz = (float(v[0]) for v in parsed if v is not None)
    matrix = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    return inertia_problem(float(m[0]), matrix) or _origin_problem(inertial)


def _joint_problem(joint: ET.Element, locked: tuple[str, ...]) -> str | None:
    kind = joint.get("type", "")
    if kind == "fixed":
        return _origin_problem(joint)
    mimic = joint.find("mimic")
    if mimic is not None:
        leader = mimic.get("joint", "")
        if joint.get("name") not in locked or leader not in locked:
            return (
                f"expected independent joints, got a <mimic> joint that follows {leader!r}; "
                "dynscale cannot couple joints: lock both with locked_joints, or remove the "
                "mimic"
            )
    if kind in _MOVABLE:
        element = joint.find("axis")
        text = None if element is None else element.get("xyz")
        axis = _numbers(text, 3, "1 0 0")
        if axis is None:
            return f"expected a joint axis of 3 finite numbers, got {text!r}"
        if not np.any(axis):
            return f"expected a joint axis of nonzero length, got {text!r}"
    return _origin_problem(joint)


def check_urdf(path: str | Path, *, locked_joints: tuple[str, ...] = ()) -> None:
    """Refuse a URDF file that describes invalid physics, naming the link or joint.

    Checked before Pinocchio reads the file, which accepts some of these silently (a mass
    that is not a number drops the link's inertia): every ``<inertial>`` of a link has a
    finite mass ≥ 0 and a valid inertia (see :func:`inertia_problem`); every movable joint
    has an axis of nonzero length and no ``<mimic>`` (dynscale's joints are independent; a
    mimic joint is accepted only when it and the joint it follows are both locked); origins
    are finite.

    A file that is not well-formed XML passes: Pinocchio's parser reports it.

    Raises
    ------
    InputError
        For a missing file, or invalid physics.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"urdf: expected a readable URDF file, got {str(path)!r}")
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError, UnicodeDecodeError):
        return  # not well-formed: Pinocchio's parser says why
    for tag, check in (
        ("link", _link_problem),
        ("joint", lambda el: _joint_problem(el, tuple(locked_joints))),
    ):
        for element in root.findall(tag):
            problem = check(element)
            if problem is not None:
                name = element.get("name", "?")
                raise InputError(f"urdf: {tag} {name!r} in {str(path)!r}: {problem}")


@contextlib.contextmanager
def quiet_output() -> Iterator[None]:
    """Send what C++ code prints to stdout and stderr (file descriptors 1, 2) to a sink.

    Pinocchio's URDF parser (urdfdom) writes multi-line diagnostics there that Python's
    ``sys.stdout``/``sys.stderr`` redirection cannot catch. Does nothing when the
    descriptors are not open.
    """
    try:
        saved = (os.dup(1), os.dup(2))
    except OSError:
        yield
        return
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    try:
        with tempfile.TemporaryFile() as sink:
            os.dup2(sink.fileno(), 1)
            os.dup2(sink.fileno(), 2)
            try:
                yield
            finally:
                with contextlib.suppress(Exception):
                    ctypes.CDLL(None).fflush(None)  # C stdio buffers go to the sink too
                os.dup2(saved[0], 1)
                os.dup2(saved[1], 2)
    finally:
        os.close(saved[0])
        os.close(saved[1])


def read_urdf(path: str | Path, *, locked_joints: tuple[str, ...] = ()) -> pin.Model:
    """A Pinocchio model of a URDF file, checked (see :func:`check_urdf`) and read quietly.

    Parameters
    ----------
    path : str or Path
        URDF file.
    locked_joints : tuple of str
        Joints held at 0 (e.g. gripper fingers), removed from the model.

    Raises
    ------
    InputError
        For a missing file, a file Pinocchio cannot parse, or invalid physics.
    """
    check_urdf(path, locked_joints=locked_joints)
    try:
        with quiet_output():
            model = pin.buildModelFromUrdf(str(path))
    except (RuntimeError, ValueError) as e:
        raise UrdfParseError(f"urdf: could not parse {str(path)!r}: {e}", reason=str(e)) from e
    return lock_joints(model, locked_joints)


def lock_joints(model: pin.Model, names: tuple[str, ...]) -> pin.Model:
    """The model with the named joints held at 0 (removed from its joints).

    Raises
    ------
    InputError
        For a name that is not a joint of the model or a joint named twice (InputTypeError
        for a string instead of a tuple of names).

    Examples
    --------
    >>> model = lock_joints(pin.buildSampleModelManipulator(), ("wrist1_joint",))
    >>> model.nq
    5
    """
    if isinstance(names, str):  # a tuple of its letters otherwise
        raise InputTypeError(
            f"locked_joints: expected a tuple of joint names, got a string ({names!r})"
        )
    if not names:
        return model
    names = tuple(names)
    twice = sorted({name for name in names if names.count(name) > 1})
    if twice:  # Pinocchio refuses repeated joints with a message of its own indexes
        raise InputError(
            f"locked_joints: expected each joint once, got {', '.join(map(repr, twice))} "
            "more than once"
        )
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
    link_coulomb: object = 0.0,
    motor_coulomb: object = 0.0,
    damping: object = 0.0,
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
        model = read_urdf(path)
    model.gravity.linear = np.array([0.0, -STANDARD_GRAVITY, 0.0])
    return ElasticRobot.from_model(
        model,
        stiffness=stiffness,
        rotor_inertia=rotor_inertia,
        link_friction=link_friction,
        motor_friction=motor_friction,
        gravity=gravity,
        name="planar_2r",
        link_coulomb=link_coulomb,
        motor_coulomb=motor_coulomb,
        damping=damping,
    )
