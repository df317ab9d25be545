"""The CPUs this process may run on: one count for the kernels' threads and a sweep's workers.

Kept apart from :mod:`dynscale._numba` (which imports numba) so that a sweep's client counts
its workers without loading numba.
"""

from __future__ import annotations

import os

__all__ = ["cpus"]


def cpus() -> int:
    """The CPUs this process may run on: its affinity mask where the system has one (a
    container, ``taskset``), else every CPU of the machine."""
    getaffinity = getattr(os, "sched_getaffinity", None)
    if getaffinity is None:
        return os.cpu_count() or 1
    return len(getaffinity(0))
