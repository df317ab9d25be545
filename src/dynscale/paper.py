"""The three cases of Section 5 of De Luca and Farina (ICRA 2002), on the planar 2R arm."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the models load when a case is built, not when CASES is read
    from .limits import MotorTorque
    from .model import ElasticRobot
    from .trajectory import Trajectory

__all__ = ["CASES", "PaperCase", "paper_case"]


@dataclass(frozen=True, eq=False)
class PaperCase:
    """One numerical case of the paper.

    Attributes
    ----------
    name : str
        "I", "II" or "III".
    title : str
    robot : ElasticRobot
    trajectory : Trajectory
    limits : MotorTorque
    printed : dict
        The sets the paper prints, by model, as lists of [lo, hi] (None where held out).
    """

    name: str
    title: str
    robot: ElasticRobot
    trajectory: Trajectory
    limits: MotorTorque
    printed: dict


CASES = ("I", "II", "III")


def paper_case(name: str) -> PaperCase:
    """Build case I, II or III of Section 5.

    Examples
    --------
    >>> case = paper_case("II")
    >>> case.limits.upper.tolist(), case.robot.gravity.tolist()
    ([9.0, 3.0], [0.0, -9.81, 0.0])
    """
    import numpy as np

    from ._checks import choice
    from .limits import MotorTorque
    from .model import planar_2r
    from .trajectory import ConstantVelocity, RestToRest

    name = choice("case", name, CASES)
    rest = RestToRest(np.radians([-90.0, 0.0]), np.radians([30.0, 60.0]), 1.0)
    if name == "I":
        return PaperCase(
            "I",
            "no gravity, no friction, U = (90, 30) N·m, rest-to-rest",
            planar_2r(gravity=False),
            rest,
            MotorTorque(np.array([90.0, 30.0])),
            {"elastic": [[0.0, 2.530]], "rigid": [[0.0, 2.330]]},
        )
    if name == "II":
        return PaperCase(
            "II",
            "gravity, no friction, U = (9, 3) N·m, rest-to-rest",
            planar_2r(gravity=True),
            rest,
            MotorTorque(np.array([9.0, 3.0])),
            {"elastic": [[0.343, 0.474]], "rigid": None},
        )
    return PaperCase(
        "III",
        "no gravity, friction 0.005 N·m·s, U = (12, 3) N·m, constant velocity",
        planar_2r(gravity=False, link_friction=0.005, motor_friction=0.005),
        ConstantVelocity(np.zeros(2), np.radians([10.0, 60.0]), 1.0),
        MotorTorque(np.array([12.0, 3.0])),
        {"elastic": None, "rigid": None},
    )
