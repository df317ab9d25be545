"""The limited quantities: one table that every layer reads.

Each row names a quantity (the field of :class:`~dynscale.polynomials.LambdaPolynomials` and
of :class:`~dynscale.timing.TimingPolynomials`), the kind of the limit that bounds it, its
unit, the number of λ-coefficients it has in each model, and its words and symbol for
figures. The polynomials size their arrays from it, the limits take their kinds and units
from it, the timing layer evaluates its quantities and the figures label their axes with it.
Adding a quantity is one row here, one field in each polynomial dataclass, and its formula
in :mod:`dynscale.polynomials` (a test checks that every layer's list is this one).

Examples
--------
>>> from dynscale.quantities import QUANTITIES, by_kind, by_name
>>> [q.name for q in QUANTITIES][:3]
['torque', 'transmission_torque', 'deflection']
>>> by_kind("velocity").name, by_kind("velocity").label
('link_velocity', 'q̇ [rad/s]')
>>> by_kind("velocity").width("elastic")
2
>>> by_name("torque").width("elastic"), by_name("torque").width("elastic", compliance_degree=3)
(5, 9)
"""

from __future__ import annotations

from dataclasses import dataclass

from .errors import InputError

__all__ = ["NAMES", "QUANTITIES", "Quantity", "by_kind", "by_name"]


@dataclass(frozen=True)
class Quantity:
    """One limited quantity.

    Attributes
    ----------
    name : str
        Field of the polynomial dataclasses, e.g. "link_velocity".
    kind : str
        Kind of the limit that bounds it, e.g. "velocity" (job files' [limits] key).
    unit : str
        Unit of its values and bounds (revolute joints).
    elastic, rigid : int
        Number of λ-coefficients (λ-degree + 1) stored in the elastic and the rigid model
        with linear springs; the rigid motor torque keeps the elastic's five, the top two
        zero.
    words, symbol : str
        What it is in words, and its symbol on an axis.
    spring : int
        λ-degrees the elastic model's quantity gains per odd power of a nonlinear compliance
        δ = φ(τ) above the first: φ(τ_L) (deflection), φ'(τ_L) τ̇_L (motor velocity) and
        φ'(τ_L) τ̈_L + φ''(τ_L) τ̇_L² (in the motor torque) gain 2 with each power of τ_L,
        itself of degree 2 in λ.
    """

    name: str
    kind: str
    unit: str
    elastic: int
    rigid: int
    words: str
    symbol: str
    spring: int = 0

    def width(self, model: str, compliance_degree: int = 1) -> int:
        """Number of λ-coefficients in ``model`` ("elastic" or "rigid") for springs whose
        compliance is a polynomial of degree ``compliance_degree`` (1, 3 or 5) in the torque.
        """
        if model != "elastic":
            return self.rigid
        return self.elastic + self.spring * (compliance_degree - 1)

    @property
    def label(self) -> str:
        """Axis label: symbol and unit."""
        return f"{self.symbol} [{self.unit}]"


QUANTITIES: tuple[Quantity, ...] = (
    Quantity("torque", "torque", "N·m", 5, 5, "motor torque u", "u", spring=2),
    Quantity(
        "transmission_torque",
        "transmission_torque",
        "N·m",
        3,
        3,
        "transmission torque K(θ − q)",
        "K(θ − q)",
    ),
    Quantity("deflection", "deflection", "rad", 3, 3, "spring deflection θ − q", "θ − q", spring=2),
    Quantity("motor_velocity", "motor_velocity", "rad/s", 4, 2, "motor velocity θ̇", "θ̇", spring=2),
    Quantity("link_velocity", "velocity", "rad/s", 2, 2, "link velocity q̇", "q̇"),
    Quantity("link_acceleration", "acceleration", "rad/s²", 3, 3, "link acceleration q̈", "q̈"),
    Quantity("link_jerk", "jerk", "rad/s³", 4, 4, "link jerk q⁽³⁾", "q⁽³⁾"),
)

#: The quantities' names, in the order of :data:`QUANTITIES`.
NAMES: tuple[str, ...] = tuple(q.name for q in QUANTITIES)


def by_name(name: str) -> Quantity:
    """The quantity called ``name`` (a field name, e.g. "link_velocity")."""
    for q in QUANTITIES:
        if q.name == name:
            return q
    raise InputError(f"quantity: expected one of {', '.join(NAMES)}, got {name!r}")


def by_kind(kind: str) -> Quantity:
    """The quantity that limits of ``kind`` bound (e.g. "velocity" → link_velocity)."""
    for q in QUANTITIES:
        if q.kind == kind:
            return q
    kinds = ", ".join(q.kind for q in QUANTITIES)
    raise InputError(f"kind: expected one of {kinds}, got {kind!r}")
