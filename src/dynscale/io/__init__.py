"""Input and output: the tables and fields of job files, trajectory files, exported motions.

This package only reads and writes: a job file's tables become dynscale objects here, and
:mod:`dynscale.jobs` makes them a job and runs it. The core of dynscale never imports it.

- :mod:`~dynscale.io.tables`: the [robot], [payload], [trajectory] and [limits] tables;
- :mod:`~dynscale.io.structure`: the tables and fields a job file may have, checked
  without numpy (a mistyped field is reported at once);
- :mod:`~dynscale.io.fields`: the checks of single fields (messages name the field);
- :mod:`~dynscale.io.samples`: :func:`read_samples` reads sampled joint positions (CSV, NPY,
  NPZ, and ROS files through :mod:`~dynscale.io.ros`) into :class:`Samples`
  (:mod:`~dynscale.io.sampled`);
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
    "JobFileError": "fields",
    "JobFileTypeError": "fields",
    "PositionBounds": "tables",
    "Samples": "sampled",
    "read_samples": "samples",
    "write_motion": "export",
}

__all__ = [
    "TRAJECTORY_TYPES",
    "JobFileError",
    "JobFileTypeError",
    "PositionBounds",
    "Samples",
    "read_samples",
    "write_motion",
]

__getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS, __all__)

if TYPE_CHECKING:  # the names for type checkers and IDEs
    from .export import write_motion
    from .fields import JobFileError, JobFileTypeError
    from .sampled import Samples
    from .samples import read_samples
    from .structure import TRAJECTORY_TYPES
    from .tables import PositionBounds
