"""Input and output: job files, their field validators, and trajectory files.

The core of dynscale never imports this package. :func:`load_job` reads a TOML job file into
a :class:`Job`; :func:`read_samples` reads sampled joint positions (CSV, NPY, NPZ).
"""

from .fields import JobFileError, JobFileTypeError
from .jobfile import TRAJECTORY_TYPES, Job, JobResult, job_from_dict, load_job, run_job
from .samples import read_samples

__all__ = [
    "TRAJECTORY_TYPES",
    "Job",
    "JobFileError",
    "JobFileTypeError",
    "JobResult",
    "job_from_dict",
    "load_job",
    "read_samples",
    "run_job",
]
