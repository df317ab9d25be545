"""Deprecated alias of :mod:`dynscale.plots`, kept so that ``dynscale.plotting`` imports work.

Import from :mod:`dynscale.plots` instead.
"""

from .plots import *  # noqa: F403
from .plots import __all__ as __all__
from .plots.panels import torque_panels as _torque_panels  # noqa: F401  (its former name)
