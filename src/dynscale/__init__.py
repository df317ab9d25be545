"""dynscale: dynamic time scaling of robot trajectories, for rigid and elastic-joint robots.

The public namespace, in pipeline order: robot models, trajectories, limits, the scaling
entry point and its results. Submodules whose names start with an underscore are private.

Examples
--------
>>> import numpy as np
>>> import dynscale
>>> robot = dynscale.planar_2r()
>>> traj = dynscale.RestToRest(np.radians([-90, 0]), np.radians([30, 60]), duration=1.0)
>>> result = dynscale.scale(robot, traj, [90.0, 30.0])
>>> print(result.feasible)
(0, 2.53654]
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ._lazy import lazy_namespace

__version__ = "0.1.0"

# Public name -> the module that defines it. The modules load on first use (PEP 562), so
# ``import dynscale`` (and the command line's --help) does not pay for numpy, Pinocchio,
# numba or scipy.
_EXPORTS: dict[str, str] = {
    "scale_certified": "certify",
    "DynscaleError": "errors",
    "InputError": "errors",
    "InputTypeError": "errors",
    "IntervalSet": "intervals",
    "DynamicsJets": "jets",
    "dynamics_jets": "jets",
    "Acceleration": "limits",
    "Deflection": "limits",
    "Jerk": "limits",
    "Limit": "limits",
    "MotorTorque": "limits",
    "MotorVelocity": "limits",
    "PathProfile": "limits",
    "TorqueSpeed": "limits",
    "TransmissionTorque": "limits",
    "Velocity": "limits",
    "ElasticRobot": "model",
    "UnsupportedJointError": "model",
    "planar_2r": "model",
    "TimingOptions": "timing",
    "TimingResult": "timing",
    "ToppraResult": "timing",
    "optimize_timing": "timing",
    "paper_case": "paper",
    "LambdaPolynomials": "polynomials",
    "lambda_polynomials": "polynomials",
    "Certificate": "scaling",
    "LimitingEnd": "scaling",
    "ScalingResult": "scaling",
    "scale": "scaling",
    "Simulation": "simulation",
    "simulate": "simulation",
    "SplineTiming": "timing",
    "TimedPath": "timing",
    "TimingPolynomials": "timing",
    "path_derivatives": "timing",
    "timing_polynomials": "timing",
    "ConstantVelocity": "trajectory",
    "RestToRest": "trajectory",
    "SplineTrajectory": "trajectory",
    "Trajectory": "trajectory",
    "Verification": "verification",
    "verify": "verification",
    "with_payload": "robots",
    "Motion": "motion",
    "OutputError": "errors",
    "Uncertainty": "uncertainty",
}

__all__ = [
    "Acceleration",
    "Certificate",
    "ConstantVelocity",
    "Deflection",
    "DynamicsJets",
    "DynscaleError",
    "ElasticRobot",
    "InputError",
    "InputTypeError",
    "IntervalSet",
    "Jerk",
    "LambdaPolynomials",
    "Limit",
    "LimitingEnd",
    "Motion",
    "MotorTorque",
    "MotorVelocity",
    "OutputError",
    "PathProfile",
    "RestToRest",
    "ScalingResult",
    "Simulation",
    "SplineTiming",
    "SplineTrajectory",
    "TimedPath",
    "TimingOptions",
    "TimingPolynomials",
    "TimingResult",
    "ToppraResult",
    "TorqueSpeed",
    "Trajectory",
    "TransmissionTorque",
    "Uncertainty",
    "UnsupportedJointError",
    "Velocity",
    "Verification",
    "dynamics_jets",
    "lambda_polynomials",
    "optimize_timing",
    "paper_case",
    "path_derivatives",
    "planar_2r",
    "scale",
    "scale_certified",
    "simulate",
    "timing_polynomials",
    "verify",
    "with_payload",
]


__getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS, __all__)


if TYPE_CHECKING:  # the names for type checkers and IDEs
    from .certify import scale_certified
    from .errors import DynscaleError, InputError, InputTypeError, OutputError
    from .intervals import IntervalSet
    from .jets import DynamicsJets, dynamics_jets
    from .limits import (
        Acceleration,
        Deflection,
        Jerk,
        Limit,
        MotorTorque,
        MotorVelocity,
        PathProfile,
        TorqueSpeed,
        TransmissionTorque,
        Velocity,
    )
    from .model import ElasticRobot, UnsupportedJointError, planar_2r
    from .motion import Motion
    from .paper import paper_case
    from .polynomials import LambdaPolynomials, lambda_polynomials
    from .robots import with_payload
    from .scaling import Certificate, LimitingEnd, ScalingResult, scale
    from .simulation import Simulation, simulate
    from .timing import (
        SplineTiming,
        TimedPath,
        TimingOptions,
        TimingPolynomials,
        TimingResult,
        ToppraResult,
        optimize_timing,
        path_derivatives,
        timing_polynomials,
    )
    from .trajectory import ConstantVelocity, RestToRest, SplineTrajectory, Trajectory
    from .uncertainty import Uncertainty
    from .verification import Verification, verify
