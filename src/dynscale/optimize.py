"""Deprecated alias of the optimizer in :mod:`dynscale.timing` (kept so old imports work).

Import from :mod:`dynscale.timing` instead: ``from dynscale.timing import optimize_timing``.
"""

from .timing.driver import bounds_on_timing, optimize_timing
from .timing.options import RESTS, TimingOptions
from .timing.result import LevelStats, TimingResult, torque_ratios
from .timing.rows import DenseCheck, dense_check
from .timing.spline import uniform_law

__all__ = [
    "RESTS",
    "DenseCheck",
    "LevelStats",
    "TimingOptions",
    "TimingResult",
    "bounds_on_timing",
    "dense_check",
    "optimize_timing",
    "torque_ratios",
    "uniform_law",
]
