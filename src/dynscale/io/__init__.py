"""Input and output: job files, their tables and field validators, and trajectory files.

The core of dynscale never imports this package.

- :mod:`~dynscale.io.jobfile`: :func:`load_job` reads a TOML job file into a :class:`Job`,
  :func:`run_job` solves it;
- :mod:`~dynscale.io.tables`: the [robot], [payload], [trajectory] and [limits] tables;
- :mod:`~dynscale.io.structure`: the tables and fields a job file may have, checked
  without numpy (a mistyped field is reported at once);
- :mod:`~dynscale.io.fields`: the checks of single fields (messages name the field);
- :mod:`~dynscale.io.samples`: :func:`read_samples` reads sampled joint positions (CSV, NPY,
  NPZ) with their joint names; :mod:`~dynscale.io.ros` reads ROS JointTrajectory messages
  from YAML and bags;
- :mod:`~dynscale.io.export`: :func:`write_motion` writes a scaled or optimized motion as
  CSV, NPZ, ROS YAML or a ROS 2 bag.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_namespace

# Public name -> the module that defines it, loaded on first use (PEP 562): a job file's
# structure is checked (:mod:`~dynscale.io.structure`) before numpy or Pinocchio load.
_EXPORTS: dict[str, str] = {
    "TRAJECTORY_TYPES": "structure",
    "Job": "jobfile",
    "JobFileError": "fields",
    "JobFileTypeError": "fields",
    "JobResult": "jobfile",
    "PositionBounds": "tables",
    "Samples": "samples",
    "job_from_dict": "jobfile",
    "load_job": "jobfile",
    "read_samples": "samples",
    "run_job": "jobfile",
    "write_motion": "export",
}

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

__getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS, __all__)

if TYPE_CHECKING:  # the names for type checkers and IDEs
    from .export import write_motion
    from .fields import JobFileError, JobFileTypeError
    from .jobfile import Job, JobResult, job_from_dict, load_job, run_job
    from .samples import Samples, read_samples
    from .structure import TRAJECTORY_TYPES
    from .tables import PositionBounds
