"""Input and output: job files, their tables and field validators, and trajectory files.

The core of dynscale never imports this package.

- :mod:`~dynscale.io.jobfile`: :func:`load_job` reads a TOML job file into a :class:`Job`,
  :func:`run_job` solves it;
- :mod:`~dynscale.io.tables`: the [robot], [payload], [trajectory] and [limits] tables;
- :mod:`~dynscale.io.fields`: the checks of single fields (messages name the field);
- :mod:`~dynscale.io.samples`: :func:`read_samples` reads sampled joint positions (CSV, NPY,
  NPZ) with their joint names; :mod:`~dynscale.io.ros` reads ROS JointTrajectory messages
  from YAML and bags;
- :mod:`~dynscale.io.export`: :func:`write_motion` writes a scaled or optimized motion as
  CSV, NPZ, ROS YAML or a ROS 2 bag.
"""

from .export import write_motion
from .fields import JobFileError, JobFileTypeError
from .jobfile import Job, JobResult, job_from_dict, load_job, run_job
from .samples import Samples, read_samples
from .tables import TRAJECTORY_TYPES, PositionBounds

__all__ = [
    "TRAJECTORY_TYPES",
    "Job",
    "JobFileError",
    "JobFileTypeError",
    "JobResult",
    "PositionBounds",
    "Samples",
    "job_from_dict",
    "load_job",
    "read_samples",
    "run_job",
    "write_motion",
]
