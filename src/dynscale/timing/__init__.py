"""Non-uniform timing laws along a path: polynomials, spline space, NLP, driver, TOPP-RA.

The stages, one module each:

* :mod:`~dynscale.timing.polynomials`: every limited quantity as a polynomial in the twelve
  timing monomials of ṡ, s̈, s⁽³⁾, s⁽⁴⁾ (the core's dynamics, no optional library);
* :mod:`~dynscale.timing.spline`: timing laws s(t) = σ(t/T), σ a B-spline, and the nested
  spline spaces of the refinement levels;
* :mod:`~dynscale.timing.rows`: the limit rows tabulated on the path, and the dense check of a
  motion by the core's dynamics;
* :mod:`~dynscale.timing.options`: :class:`TimingOptions` and the IPOPT options;
* :mod:`~dynscale.timing.nlp`: the NLP of one level (CasADi + IPOPT);
* :mod:`~dynscale.timing.driver`: :func:`optimize_timing`, levels, exchange rounds and
  certificates;
* :mod:`~dynscale.timing.result`: :class:`TimingResult` with its CSV and JSON output;
* :mod:`~dynscale.timing.compare`: TOPP-RA's rigid optimum (:func:`toppra_timing`).

CasADi and toppra are imported only when a function needs them.
"""

from .compare import (
    ToppraResult,
    elastic_ratio,
    toppra_json,
    toppra_rigid,
    toppra_timing,
    toppra_torque_ratios,
)
from .driver import bounds_on_timing, optimize_timing
from .options import IPOPT_OPTIONS, IPOPT_WARM_OPTIONS, RESTS, TimingOptions
from .polynomials import (
    MONOMIAL_NAMES,
    MONOMIALS,
    WEIGHTS,
    TimingPolynomials,
    chain_rule,
    direct_quantities,
    monomial_table,
    monomial_values,
    path_derivatives,
    timing_polynomials,
)
from .result import LevelStats, TimingResult, torque_ratios
from .rows import DenseCheck, dense_check
from .spline import SplineTiming, TimedPath, uniform_law

__all__ = [
    "IPOPT_OPTIONS",
    "IPOPT_WARM_OPTIONS",
    "MONOMIALS",
    "MONOMIAL_NAMES",
    "RESTS",
    "WEIGHTS",
    "DenseCheck",
    "LevelStats",
    "SplineTiming",
    "TimedPath",
    "TimingOptions",
    "TimingPolynomials",
    "TimingResult",
    "ToppraResult",
    "bounds_on_timing",
    "chain_rule",
    "dense_check",
    "direct_quantities",
    "elastic_ratio",
    "monomial_table",
    "monomial_values",
    "optimize_timing",
    "path_derivatives",
    "timing_polynomials",
    "toppra_json",
    "toppra_rigid",
    "toppra_timing",
    "toppra_torque_ratios",
    "torque_ratios",
    "uniform_law",
]
