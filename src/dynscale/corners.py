"""Verification over a parameter box: simulate every vertex model and random interior points.

:func:`verify_corners` runs :func:`dynscale.verify` (the full elastic model simulated under its
feed-forward torque, every limit checked on a dense grid) for each vertex model of an
:class:`~dynscale.uncertainty.Uncertainty` and for random points inside the box, and reports
the worst ratio of each limit over all of them: a robust λ holds when every ratio is ≤ 1.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ._checks import is_int, positive_scalar
from ._problem import check_problem
from ._progress import Reporter, Throttle, reporter
from .errors import InputError
from .model import ElasticRobot
from .trajectory import Trajectory
from .uncertainty import Uncertainty, check_uncertainty, interior_model, vertex_models
from .verification import Verification, verify

__all__ = ["CornerCheck", "CornerVerification", "verify_corners"]


@dataclass(frozen=True, eq=False)
class CornerCheck:
    """One model of the box, verified.

    Attributes
    ----------
    label : str
        Which model: "vertex 3 (K = 0.8 K₀, J = 1.1 J₀, payload 3 kg)" or "interior 2 (...)".
    verification : Verification
    """

    label: str
    verification: Verification


@dataclass(frozen=True, eq=False)
class CornerVerification:
    """The outcome of :func:`verify_corners`.

    Attributes
    ----------
    lam : float
        Scaling factor λ checked.
    uncertainty : Uncertainty
    checks : tuple of CornerCheck
        The vertex models first, then the interior points.
    """

    lam: float
    uncertainty: Uncertainty
    checks: tuple[CornerCheck, ...]

    @property
    def worst(self) -> dict[str, tuple[float, str]]:
        """Per limit kind, the largest ratio over every model, joint and grid point, and the
        model where it is."""
        out: dict[str, tuple[float, str]] = {}
        for check in self.checks:
            for kind, ratios in check.verification.ratios.items():
                r = float(np.max(ratios))
                if kind not in out or r > out[kind][0]:
                    out[kind] = (r, check.label)
        return out

    @property
    def max_ratio(self) -> float:
        """The largest ratio of any limit in any model."""
        return max(check.verification.max_ratio for check in self.checks)

    @property
    def ok(self) -> bool:
        """Every model tracks and stays within every limit."""
        return all(check.verification.ok for check in self.checks)

    @property
    def tracking_error(self) -> float:
        """The largest link tracking error of any model, rad."""
        return max(check.verification.tracking_error for check in self.checks)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the verdict, the worst ratio per limit and each model's summary."""
        return {
            "lam": self.lam,
            "ok": self.ok,
            "uncertainty": self.uncertainty.to_dict(),
            "max_ratio": self.max_ratio,
            "tracking_error": self.tracking_error,
            "worst": {k: {"ratio": r, "model": label} for k, (r, label) in self.worst.items()},
            "models": [
                {
                    "model": c.label,
                    "ok": c.verification.ok,
                    "max_ratio": c.verification.max_ratio,
                    "tracking_error": c.verification.tracking_error,
                    "message": c.verification.message,
                }
                for c in self.checks
            ],
        }

    def __str__(self) -> str:
        verdict = "OK" if self.ok else "FAILED"
        vertices = sum(c.label.startswith("vertex") for c in self.checks)
        lines = [
            f"λ = {self.lam!r} over {self.uncertainty}: {verdict} ({vertices} vertex models, "
            f"{len(self.checks) - vertices} interior points; largest link tracking error "
            f"{self.tracking_error:.3g} rad)"
        ]
        lines += [
            f"  worst {kind} ratio {r:.8g} at {label}" for kind, (r, label) in self.worst.items()
        ]
        lines += [
            f"  {c.label}: {c.verification.message}" for c in self.checks if not c.verification.ok
        ]
        return "\n".join(lines)


def verify_corners(
    robot: ElasticRobot,
    trajectory: Trajectory,
    limits: object,
    lam: float,
    uncertainty: Uncertainty,
    *,
    interior: int = 4,
    seed: int = 0,
    model: str = "elastic",
    **options: Any,
) -> CornerVerification:
    """:func:`dynscale.verify` at every vertex model of the box and at random interior points.

    Parameters
    ----------
    robot, trajectory, limits, lam
        As for :func:`dynscale.verify`; ``robot`` is the nominal model the box scales.
    uncertainty : Uncertainty
    interior : int
        Random points inside the box (each factor and the payload mass uniform in its range,
        each joint's drawn on its own), ≥ 0.
    seed : int
        Seed of the points.
    model : {"elastic", "rigid"}
    **options
        Keyword arguments of :func:`dynscale.verify` (samples, rtol, mode, ...).

    Returns
    -------
    CornerVerification

    Examples
    --------
    >>> import numpy as np
    >>> import dynscale
    >>> traj = dynscale.RestToRest(np.radians([-90, 0]), np.radians([30, 60]), 1.0)
    >>> box = dynscale.Uncertainty(stiffness=[0.8, 1.2])
    >>> check = verify_corners(dynscale.planar_2r(), traj, [90.0, 30.0], 2.0, box,
    ...                        interior=1, samples=201)
    >>> check.ok, len(check.checks)
    (True, 3)
    """
    checked_model, _ = check_problem(robot, trajectory, limits, model)
    box = check_uncertainty(uncertainty, robot)
    positive_scalar("lam", lam)
    if not is_int(interior) or interior < 0:
        raise InputError(f"interior: expected an int >= 0, got {interior!r}", field="interior")
    if not is_int(seed):
        raise InputError(f"seed: expected an int, got {seed!r}", field="seed")
    models = [
        (f"vertex {k + 1} ({v.label})", v.robot)
        for k, v in enumerate(vertex_models(box, robot, checked_model))
    ]
    rng = np.random.default_rng(int(seed))
    for k in range(int(interior)):
        point, text = interior_model(box, robot, rng)
        models.append((f"interior {k + 1} ({text})", point))
    say = _model_progress(options.get("progress"))
    checks = []
    for k, (label, r) in enumerate(models):
        say(f"verify {label}: model {k + 1} of {len(models)}")
        check = verify(r, trajectory, limits, lam, model=model, **options)
        checks.append(CornerCheck(label, check))
    return CornerVerification(float(lam), box, tuple(checks))


def _model_progress(progress: bool | Reporter | None) -> Reporter:
    """A line per model checked: as ``progress`` of :func:`dynscale.verify` says (a callable
    or True: every line; None: once the check has run 2 s, then every line; False: none)."""
    if progress is None:
        gate, out = Throttle(every=0.0, after=2.0), reporter(True)
        return lambda line: out(line) if gate.due() else None
    return reporter(progress)
