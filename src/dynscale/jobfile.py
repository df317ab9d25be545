"""Deprecated alias of :mod:`dynscale.io` (job files), kept so that old imports work.

Examples
--------
>>> from dynscale.jobfile import load_job
>>> from dynscale import io
>>> load_job is io.load_job
True
"""

from .io.fields import JobFileError, JobFileTypeError
from .io.jobfile import Job, JobResult, job_from_dict, load_job, run_job
from .io.tables import TRAJECTORY_TYPES
from .robots import EXAMPLE_ROBOTS
from .trajectory import FIT_TOLERANCE, SampledTrajectory, fit_samples

__all__ = [
    "EXAMPLE_ROBOTS",
    "FIT_TOLERANCE",
    "TRAJECTORY_TYPES",
    "Job",
    "JobFileError",
    "JobFileTypeError",
    "JobResult",
    "SampledTrajectory",
    "fit_samples",
    "job_from_dict",
    "load_job",
    "run_job",
]
