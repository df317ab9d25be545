"""Deprecated alias of :mod:`dynscale.timing.compare` (TOPP-RA; kept so old imports work)."""

from .timing.compare import (
    ToppraResult,
    elastic_ratio,
    toppra_json,
    toppra_timing,
    toppra_torque_ratios,
)

_toppra_json = toppra_json  # the old private name, for callers not yet moved

__all__ = ["ToppraResult", "elastic_ratio", "toppra_json", "toppra_timing", "toppra_torque_ratios"]
