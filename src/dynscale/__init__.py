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

from .certify import scale_certified
from .errors import InputError, InputTypeError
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
from .optimize import TimingResult, optimize_timing
from .paper import paper_case
from .polynomials import LambdaPolynomials, lambda_polynomials
from .robots import with_payload
from .scaling import Certificate, LimitingEnd, ScalingResult, scale
from .simulate import Simulation, simulate
from .timing import (
    SplineTiming,
    TimedPath,
    TimingPolynomials,
    path_derivatives,
    timing_monomials,
    timing_polynomials,
)
from .trajectory import ConstantVelocity, RestToRest, SplineTrajectory, Trajectory
from .verify import Verification, verify

__version__ = "0.1.0"

__all__ = [
    "Acceleration",
    "Certificate",
    "ConstantVelocity",
    "Deflection",
    "DynamicsJets",
    "ElasticRobot",
    "InputError",
    "InputTypeError",
    "IntervalSet",
    "Jerk",
    "LambdaPolynomials",
    "Limit",
    "LimitingEnd",
    "MotorTorque",
    "MotorVelocity",
    "PathProfile",
    "RestToRest",
    "ScalingResult",
    "Simulation",
    "SplineTiming",
    "SplineTrajectory",
    "TimedPath",
    "TimingPolynomials",
    "TimingResult",
    "TorqueSpeed",
    "Trajectory",
    "TransmissionTorque",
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
    "timing_monomials",
    "timing_polynomials",
    "verify",
    "with_payload",
]
