"""Parameter boxes: Λ that holds for every stiffness, inertia, friction and payload in a range.

An :class:`Uncertainty` gives, per joint or for all joints, a range of factors of the robot's
stiffness K, rotor inertia J, motor friction Fθ and link friction Fq, and a range of payload
mass (kg) at a fixed frame and centre of mass. The *robust* Λ is the set of λ that meet every
limit for every parameter in the box.

Why vertices suffice. For a fixed λ and sample, joint i's limited quantities of Spong's reduced
model (see :mod:`dynscale.polynomials`)

* u_i = τ_L,i + J_i q̈_i + Fθ_i q̇_i + J_i K_i⁻¹ τ̈_L,i + Fθ_i K_i⁻¹ τ̇_L,i, with
  τ_L = M q̈ + c + g + Fq q̇,
* θ̇_i = q̇_i + K_i⁻¹ τ̇_L,i, the deflection K_i⁻¹ τ_L,i and the spring torque τ_L,i

are affine in each of J_i, K_i⁻¹, Fθ_i, Fq_i and the payload mass m separately (τ_L is linear
in m at a fixed centre of mass and inertia per kg, and no parameter is squared): they are
multi-affine, so their largest and smallest values over a box are taken at vertices (K ∈ [a, b]
is K⁻¹ ∈ [1/b, 1/a]: the same vertices). Joint i sees only its own J_i, K_i, Fθ_i, Fq_i and
the common m, so the 2^p *vertex models* with every joint at the same corner (p uncertain
kinds) hold every joint's corners: robust Λ = ∩ over the vertex models of their Λ, exactly.

A range of the payload's centre of mass is not multi-affine (it enters the inertia
quadratically, m c cᵀ) and is refused.

The solve (:func:`robust_rows`) first solves one model of the box, whose per-joint sets bound
the robust ones, Λ(i) ⊂ (0, B_i]: the nominal robot when the box holds it (:func:`dynscale.scale`
has solved it already, for the result beside the robust one), else the *heaviest* vertex
(K low, J, Fθ, Fq and m high). A row of a vertex model is left out before the root solves
when, on [0, B_i], each of its bounds is either never reached or implied by another model's
row of the same (limit, sample, joint): its Bernstein coefficients on [0, B_i] lie below
(above) the other's, which is then the larger (smaller) polynomial on the whole of [0, B_i].
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass, field, replace
from math import comb
from typing import Any

import numpy as np

from ._checks import as_float_array, finite_array
from ._numba import njit
from ._problem import check_finite, sample_derivatives, sampled_polynomials
from ._rows import Rows, solved_rows, stacked_coeffs, stacked_rows
from .errors import InputError, InputTypeError
from .feasible import RowSets, intersect_rows, solve_compact
from .jets import dynamics_jets
from .limits import Limit
from .model import ElasticRobot
from .polynomials import (
    LambdaPolynomials,
    Model,
    empty_polynomials,
    fill_polynomials,
    polyval,
    without_roundoff,
)
from .quantities import NAMES
from .robots import inertia_matrix, with_payload
from .trajectory import Trajectory

__all__ = [
    "FACTOR_KINDS",
    "Uncertainty",
    "Vertex",
    "check_uncertainty",
    "interior_model",
    "nominal_vertex",
    "robust_rows",
    "vertex_models",
    "vertex_values",
]

#: The parameters a factor range can scale, as :class:`~dynscale.model.ElasticRobot` names them.
FACTOR_KINDS: tuple[str, ...] = ("stiffness", "rotor_inertia", "motor_friction", "link_friction")

_SYMBOLS = {"stiffness": "K", "rotor_inertia": "J", "motor_friction": "Fθ", "link_friction": "Fq"}
_POSITIVE = {"stiffness": True, "rotor_inertia": True}

#: Which uncertain parameters each limit kind's quantity depends on (the vertex an end of Λ
#: names says only these); a kind not listed depends on all (torque, torque_speed).
_DEPENDS = {
    "transmission_torque": ("link_friction", "payload_mass"),
    "deflection": ("stiffness", "link_friction", "payload_mass"),
    "motor_velocity": ("stiffness", "link_friction", "payload_mass"),
    "velocity": (),
    "acceleration": (),
    "jerk": (),
}


def _range(name: str, value: object, *, positive: bool) -> np.ndarray | None:
    """A factor range [lo, hi] for all joints, shape (2,), or one per joint, shape (n, 2)."""
    if value is None:
        return None
    arr = as_float_array(name, value)
    if arr.ndim not in (1, 2) or arr.shape[-1] != 2 or arr.size == 0:
        raise InputError(
            f"{name}: expected a range [lo, hi] or one range per joint [[lo, hi], ...], got "
            f"{np.asarray(value).tolist()}",
            field=name,
        )
    lo, hi = arr[..., 0], arr[..., 1]
    sign = "positive" if positive else "non-negative"
    if not np.isfinite(arr).all() or np.any(lo <= 0 if positive else lo < 0):
        raise InputError(f"{name}: expected {sign} finite factors, got {arr.tolist()}", field=name)
    if np.any(lo > hi):
        raise InputError(f"{name}: expected ranges with lo <= hi, got {arr.tolist()}", field=name)
    out = np.array(arr, dtype=float)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class Uncertainty:
    """A box of robot parameters: the model is known only to lie somewhere in it.

    Parameters
    ----------
    stiffness, rotor_inertia, motor_friction, link_friction : array_like, optional
        Factor ranges of the robot's K, J, Fθ and Fq: ``[lo, hi]`` (or ``[[lo, hi]]``) for
        every joint, or one range per joint ``[[lo, hi], ...]`` (shape (n, 2)).
        ``[0.8, 1.2]`` is ±20 %. Factors of K and J are > 0, of the frictions ≥ 0 (a
        friction that is zero stays zero).
        None (the default) is the robot's own value.
    payload_mass : array_like, optional
        ``[lo, hi]`` kg, 0 ≤ lo ≤ hi: a payload of unknown mass in addition to the robot's
        own links (and any payload already attached).
    payload_com : array_like, shape (3,)
        Its centre of mass in ``payload_frame``, m: one point (a range is not supported, see
        the module's notes).
    payload_inertia : array_like, shape (3,), (6,) or (3, 3)
        Its inertia about the centre of mass at the largest mass ``hi``, kg·m², scaled with
        the mass (a payload of fixed shape); default a point mass. As in
        :func:`dynscale.with_payload`.
    payload_frame : str, optional
        The link or joint frame it is fixed to; default the link of the last joint.

    Examples
    --------
    >>> box = Uncertainty(stiffness=[0.8, 1.2], rotor_inertia=[0.9, 1.1], payload_mass=[0, 3])
    >>> print(box)
    K ∈ [0.8, 1.2] K₀, J ∈ [0.9, 1.1] J₀, payload ∈ [0, 3] kg
    """

    # array_like when given, stored as read-only float arrays (None where not given)
    stiffness: Any = None
    rotor_inertia: Any = None
    motor_friction: Any = None
    link_friction: Any = None
    payload_mass: Any = None
    payload_com: Any = (0.0, 0.0, 0.0)
    payload_inertia: Any = (0.0, 0.0, 0.0)
    payload_frame: str | None = None

    def __post_init__(self) -> None:
        for kind in FACTOR_KINDS:
            value = _range(kind, getattr(self, kind), positive=_POSITIVE.get(kind, False))
            object.__setattr__(self, kind, value)
        mass = self.payload_mass
        if mass is not None:
            mass = finite_array("payload_mass", mass, (2,))
            if not 0.0 <= mass[0] <= mass[1]:
                raise InputError(
                    f"payload_mass: expected [lo, hi] kg with 0 <= lo <= hi, got {mass.tolist()}",
                    field="payload_mass",
                )
            mass.setflags(write=False)
        object.__setattr__(self, "payload_mass", mass)
        com = as_float_array("payload_com", self.payload_com)
        if com.ndim == 2:
            raise InputError(
                f"payload_com: expected one centre of mass (3 values, m), got a range of shape "
                f"{com.shape}: the centre of mass enters the dynamics quadratically (m c cᵀ in "
                "the inertia), so the vertices of its range do not bound the limits; give one "
                "point, or run one box per centre of mass",
                field="payload_com",
            )
        object.__setattr__(self, "payload_com", finite_array("payload_com", com, (3,)))
        object.__setattr__(
            self, "payload_inertia", inertia_matrix(self.payload_inertia, "payload_inertia")
        )
        if self.payload_frame is not None and not isinstance(self.payload_frame, str):
            raise InputTypeError(
                f"payload_frame: expected the name of a frame, got {self.payload_frame!r}",
                field="payload_frame",
            )

    def factors(self, kind: str, dof: int) -> np.ndarray:
        """The factor range of ``kind`` per joint, shape (dof, 2) ([1, 1] when not given)."""
        value = getattr(self, kind)
        if value is None:
            return np.ones((dof, 2))
        return np.broadcast_to(value, (dof, 2))

    def check(self, robot: ElasticRobot) -> None:
        """Refuse a box that does not fit the robot (per-joint ranges, the payload frame).

        Raises
        ------
        InputError
            Naming the field, e.g. ``stiffness: expected 1 or 7 ranges [lo, hi], got 2``.
        """
        for kind in FACTOR_KINDS:
            value = getattr(self, kind)
            # [[lo, hi]] is one range, as the message offers: it holds for every joint
            if value is not None and value.ndim == 2 and value.shape[0] not in (1, robot.dof):
                raise InputError(
                    f"{kind}: expected 1 or {robot.dof} ranges [lo, hi] (one per joint), got "
                    f"{value.shape[0]}",
                    field=kind,
                )
        if self.payload_mass is not None:
            _payload_robot(self, robot, float(self.payload_mass[1]) or 1.0)

    @property
    def is_point(self) -> bool:
        """Whether every range is a single value (the box is one model)."""
        ranges = [getattr(self, k) for k in (*FACTOR_KINDS, "payload_mass")]
        return all(r is None or np.all(r[..., 0] == r[..., 1]) for r in ranges)

    def to_dict(self) -> dict:
        """JSON-ready: the ranges given (factors; payload in kg, m, kg·m²)."""
        out: dict = {
            k: getattr(self, k).tolist() for k in FACTOR_KINDS if getattr(self, k) is not None
        }
        if self.payload_mass is not None:
            out["payload_mass"] = self.payload_mass.tolist()
            out["payload_com"] = np.asarray(self.payload_com).tolist()
            out["payload_inertia"] = np.asarray(self.payload_inertia).tolist()
            out["payload_frame"] = self.payload_frame
        return out

    def __str__(self) -> str:
        parts = []
        for kind in FACTOR_KINDS:
            value = getattr(self, kind)
            if value is None:
                continue
            sym = _SYMBOLS[kind]
            if value.size == 2:  # [lo, hi] or [[lo, hi]]: every joint's
                lo, hi = value.ravel()
                parts.append(f"{sym} ∈ [{lo:g}, {hi:g}] {sym}₀")
            else:
                each = ", ".join(f"[{lo:g}, {hi:g}]" for lo, hi in value)
                parts.append(f"{sym} ∈ ({each}) {sym}₀ per joint")
        if self.payload_mass is not None:
            lo, hi = self.payload_mass
            parts.append(f"payload ∈ [{lo:g}, {hi:g}] kg")
        return ", ".join(parts) or "no uncertainty"


def check_uncertainty(uncertainty: object, robot: ElasticRobot) -> Uncertainty:
    """The ``uncertainty=`` argument of scale and scale_certified, checked against the robot."""
    if not isinstance(uncertainty, Uncertainty):
        raise InputTypeError(
            f"uncertainty: expected a dynscale.Uncertainty, got {type(uncertainty).__name__}",
            field="uncertainty",
        )
    uncertainty.check(robot)
    # The vertex argument holds for the linear spring and viscous friction of the reduced
    # model; a nonlinear φ or a sign term is not multi-affine in the parameters.
    if robot.compliance_degree > 1:
        raise InputError(
            "uncertainty: expected linear springs (c3 = c5 = 0) for a parameter box, got a "
            f"compliance of degree {robot.compliance_degree}",
            field="uncertainty",
        )
    if robot.link_coulomb.any() or robot.motor_coulomb.any():
        raise InputError(
            "uncertainty: expected no Coulomb friction (link_coulomb, motor_coulomb all 0) "
            "for a parameter box, got some",
            field="uncertainty",
        )
    if robot.damping.any():  # the damped filter is not multi-affine in K and D either
        raise InputError(
            "uncertainty: expected no dampers (damping all 0) for a parameter box, got some",
            field="uncertainty",
        )
    return uncertainty


@functools.lru_cache(maxsize=8)
def _payload_robot(box: Uncertainty, robot: ElasticRobot, mass: float) -> ElasticRobot:
    """The robot with the box's payload of ``mass`` kg (the robot itself at 0 kg).

    Kept for the last few (box, robot) pairs, both immutable and keyed by identity (held
    here, so their ids stay theirs): checking a box and building its vertex models asks
    for the same loaded robot."""
    if mass == 0.0:
        return robot
    hi = float(box.payload_mass[1])
    inertia = np.asarray(box.payload_inertia) * (mass / hi if hi > 0 else 1.0)
    try:
        return with_payload(
            robot, mass, com=box.payload_com, inertia=inertia, frame=box.payload_frame
        )
    except InputError as e:
        raise type(e)(f"payload_{e}", field=f"payload_{e.field}" if e.field else None) from e


@dataclass(frozen=True, eq=False)
class Vertex:
    """One vertex model of a box: every uncertain parameter at one end of its range.

    Attributes
    ----------
    robot : ElasticRobot
        The robot with the vertex's parameters (and payload).
    high : dict of str to bool
        Per uncertain kind, whether the vertex is at the upper end of its range.
    factors : dict of str to ndarray, shape (n,)
        The factor of each kind per joint at this vertex.
    mass : float
        Payload mass, kg (0 without a payload range).
    jets_robot : ElasticRobot
        The robot whose link dynamics (jets) this vertex shares: the payload robot.
    """

    robot: ElasticRobot
    high: dict[str, bool]
    factors: dict[str, np.ndarray]
    mass: float
    jets_robot: ElasticRobot = field(repr=False)

    @property
    def label(self) -> str:
        """The vertex in words, e.g. "K = 0.8 K₀, J = 1.1 J₀, payload 3 kg" (per-joint
        factors as "K low" or "K high"); "nominal" without uncertain kinds."""
        parts = []
        for k, high in self.high.items():
            if k == "payload_mass":
                parts.append(f"payload {self.mass:g} kg")
                continue
            sym, f = _SYMBOLS[k], self.factors[k]
            same = bool(np.all(f == f[0]))
            end = "high" if high else "low"
            parts.append(f"{sym} = {f[0]:g} {sym}₀" if same else f"{sym} {end}")
        return ", ".join(parts) or "nominal"

    def describe(self, joint: int, kind: str = "torque") -> str:
        """The vertex in words for one joint, e.g. "K = 0.8 K₀, J = 1.2 J₀, payload 3 kg".

        Only the parameters that the quantity bounded by ``kind`` depends on are named.
        """
        depends = _DEPENDS.get(kind, (*FACTOR_KINDS, "payload_mass"))
        parts = []
        for k in self.high:
            if k not in depends:
                continue
            if k == "payload_mass":
                parts.append(f"payload {self.mass:g} kg")
            else:
                sym = _SYMBOLS[k]
                parts.append(f"{sym} = {self.factors[k][joint]:g} {sym}₀")
        return ", ".join(parts)


def interior_model(
    box: Uncertainty, robot: ElasticRobot, rng: np.random.Generator
) -> tuple[ElasticRobot, str]:
    """A random model inside the box (each joint's factors and the payload mass uniform in
    their ranges, drawn independently) and its parameters in words."""
    dof = robot.dof
    mass = 0.0
    if box.payload_mass is not None:
        mass = float(rng.uniform(*box.payload_mass))
    base = _payload_robot(box, robot, mass)
    values, parts = {}, []
    for k in FACTOR_KINDS:
        f = box.factors(k, dof)
        factor = rng.uniform(f[:, 0], f[:, 1])
        values[k] = np.asarray(getattr(robot, k)) * factor
        if getattr(box, k) is not None:
            shown = ", ".join(f"{x:.3g}" for x in factor)
            parts.append(f"{_SYMBOLS[k]} = [{shown}] {_SYMBOLS[k]}₀")
    if box.payload_mass is not None:
        parts.append(f"payload {mass:.3g} kg")
    return base.with_parameters(**values), ", ".join(parts)


def _active(box: Uncertainty, robot: ElasticRobot, kind: str, model: Model) -> bool:
    """Whether ``kind``'s range can change any limited quantity (else one corner suffices)."""
    if kind == "payload_mass":
        m = box.payload_mass
        return m is not None and m[0] < m[1]
    if kind == "stiffness" and model == "rigid":
        return False  # the rigid model has no K
    f = box.factors(kind, robot.dof)
    moves = f[:, 0] < f[:, 1]
    return bool(np.any(moves & (np.asarray(getattr(robot, kind)) != 0)))


#: The end of each kind's range that loads the robot most (the first vertex solved).
_HEAVY = {"stiffness": 0, "rotor_inertia": 1, "motor_friction": 1, "link_friction": 1}


def vertex_models(box: Uncertainty, robot: ElasticRobot, model: Model) -> tuple[Vertex, ...]:
    """The 2^p vertex models of the box (p kinds whose range changes something), the
    heaviest first: K low, J, Fθ, Fq and the payload high.

    A kind whose range is a single value, scales a parameter that is zero, or (K) does not
    enter the model contributes one corner: the box ``[1, 1]`` everywhere is the robot itself.
    The box must fit the robot (:func:`check_uncertainty`).
    """
    dof = robot.dof
    kinds = [k for k in (*FACTOR_KINDS, "payload_mass") if _active(box, robot, k, model)]
    masses = (0.0, 0.0) if box.payload_mass is None else tuple(map(float, box.payload_mass))
    jets_robots: dict[float, ElasticRobot] = {}
    out = []
    # corner 0 of every kind is its heavy end (payload: the largest mass), so the first
    # vertex is the heaviest
    heavy = {**_HEAVY, "payload_mass": 1}
    ranges = {k: box.factors(k, dof) for k in FACTOR_KINDS}
    for corner in itertools.product((0, 1), repeat=len(kinds)):
        end = {k: heavy[k] if c == 0 else 1 - heavy[k] for k, c in zip(kinds, corner, strict=True)}
        high = {k: bool(end[k]) for k in kinds}
        mass = masses[end.get("payload_mass", 1)]
        if mass not in jets_robots:
            jets_robots[mass] = _payload_robot(box, robot, mass)
        base = jets_robots[mass]
        factors, values = {}, {}
        for k in FACTOR_KINDS:
            f = ranges[k]
            factors[k] = np.array(f[:, end[k]] if k in end else f[:, 0])
            values[k] = np.asarray(getattr(robot, k)) * factors[k]
        vrobot = base.with_parameters(**values)
        out.append(Vertex(vrobot, high, factors, mass, base))
    return tuple(out)


def vertex_values(
    box: Uncertainty,
    robot: ElasticRobot,
    trajectory: Trajectory,
    times: np.ndarray,
    model: Model,
    name: str,
    lam: float,
) -> np.ndarray:
    """The quantity ``name`` (a field of :class:`~dynscale.polynomials.LambdaPolynomials`,
    e.g. "torque") of the motion scaled by λ at every vertex model, shape (V, S, n).

    Its least and greatest over the vertices at each sample are those over the whole box
    (the quantity is multi-affine in the parameters): the robust envelope the figures draw.
    """
    return np.stack(
        [
            polyval(getattr(sampled_polynomials(v.robot, trajectory, times, model), name), lam)
            for v in vertex_models(box, robot, model)
        ]
    )


# -- the robust rows -------------------------------------------------------------------------

#: Rows of all vertex models held at once while choosing which to solve (bounds the memory:
#: 24 MB of coefficients).
_PIECE_ROWS = 600_000


def nominal_vertex(
    box: Uncertainty, robot: ElasticRobot, vertices: tuple[Vertex, ...]
) -> Vertex | None:
    """The nominal robot as a model of the box (every factor 1, no payload), or None when
    the box does not hold it: its Λ then bounds the robust one like a vertex's does."""
    ranges = [box.factors(k, robot.dof) for k in FACTOR_KINDS]
    if not all(np.all((f[:, 0] <= 1.0) & (1.0 <= f[:, 1])) for f in ranges):
        return None
    if box.payload_mass is not None and box.payload_mass[0] > 0:
        return None
    kinds = vertices[0].high if vertices else {}
    ones = {k: np.ones(robot.dof) for k in FACTOR_KINDS}
    return Vertex(robot, dict.fromkeys(kinds, False), ones, 0.0, robot)


def robust_rows(
    vertices: tuple[Vertex, ...],
    trajectory: Trajectory,
    lims: tuple[Limit, ...],
    times: np.ndarray,
    model: Model,
    first: tuple[Rows, LambdaPolynomials] | None = None,
) -> tuple[Rows, LambdaPolynomials]:
    """The rows of every vertex model at the times, solved, but those implied by others;
    and the polynomials of the first vertex.

    The first vertex's rows are all solved (as :func:`dynscale.scale` solves one model's;
    ``first`` gives them when they are solved already, e.g. the nominal model's): its
    per-joint sets bound the robust ones, Λ(i) ⊂ (0, B_i]. The other vertices' rows are
    computed piece by piece (the jets once per payload mass) and a row is solved only where
    :func:`_needed` cannot show it implied on [0, B_i]. ``rows.vertex`` tells each row's
    vertex.
    """
    dof = vertices[0].robot.dof
    s = times / trajectory.duration
    if first is None:
        poly = sampled_polynomials(vertices[0].robot, trajectory, times, model)
        rows = solved_rows([r for lim in lims for r in lim.rows(poly, s)], trajectory.duration)
    else:
        rows, poly = first
    first_rows = replace(rows, vertex=np.zeros(rows.coeffs.shape[0], dtype=np.int32))
    if len(vertices) == 1:
        return first_rows, poly
    bounds = intersect_rows(rows.sets, rows.joint, dof)
    reach = np.array([0.0 if b.set.is_empty else b.set.sup for b in bounds])
    per_sample = max(1, rows.coeffs.shape[0] // max(times.size, 1))
    step = max(16, _PIECE_ROWS // (per_sample * len(vertices)))
    parts = [
        _kept_rows(vertices, trajectory, lims, times, s, start, step, reach, model)
        for start in range(0, times.size, step)
    ]
    return _joined(first_rows, parts, trajectory.duration), poly


def _kept_rows(
    vertices: tuple[Vertex, ...],
    trajectory: Trajectory,
    lims: tuple[Limit, ...],
    times: np.ndarray,
    s: np.ndarray,
    start: int,
    step: int,
    reach: np.ndarray,
    model: Model,
) -> tuple[np.ndarray, ...]:
    """The unsolved rows of samples ``start:start + step`` of the vertices but the first
    that :func:`_needed` keeps: coeffs, lower, upper, kind, sample, joint, vertex."""
    piece = slice(start, start + step)
    derivs = sample_derivatives(trajectory, times[piece])
    c, stacked = _vertex_coeffs(vertices, derivs, lims, s[piece], model)
    if not np.isfinite(c).all():
        for v in vertices:  # which vertex overflows, said as for one model
            check_finite(sampled_polynomials(v.robot, trajectory, times[piece], model), 1.0)
    lower, upper, kind, sample, joint = (np.asarray(x) for x in stacked[1:6])
    keep = _needed(c, lower, upper, reach[joint])
    keep[0] = False  # the first vertex's rows are solved already
    v_idx, r_idx = np.nonzero(keep)
    return (
        c[v_idx, :, r_idx],
        lower[r_idx],
        upper[r_idx],
        kind[r_idx],
        sample[r_idx] + np.int32(start),
        joint[r_idx],
        v_idx.astype(np.int32),
    )


def _vertex_coeffs(
    vertices: tuple[Vertex, ...],
    derivs: np.ndarray,
    lims: tuple[Limit, ...],
    s: np.ndarray,
    model: Model,
) -> tuple[np.ndarray, tuple]:
    """Every vertex's rows at the samples of ``derivs`` (5, S, n): their coefficient planes
    (V, D + 1, R) and the rest of the rows (:func:`~dynscale._rows.stacked_rows`: the same
    at every vertex).

    Vertex by vertex into one set of polynomials, zeroed again for each (cheaper than new
    ones), the link dynamics once per payload mass (cleaned once): one vertex's
    polynomials stay in the cache while its rows are copied, which measured faster than
    filling all vertices side by side and reading their rows at once.
    """
    jets = {}
    poly = empty_polynomials(derivs.shape[1], vertices[0].robot.dof, model)
    arrays = [getattr(poly, name) for name in NAMES]
    c: np.ndarray = np.array(())
    stacked: tuple = ()
    for k, v in enumerate(vertices):
        if v.mass not in jets:
            raw = dynamics_jets(v.jets_robot, derivs)
            jets[v.mass] = without_roundoff(v.jets_robot, derivs, raw)
        for x in arrays if k else ():
            x[...] = 0.0
        fill_polynomials(poly, 0, v.robot, derivs, jets[v.mass], clean=False)
        blocks = [r for lim in lims for r in lim.rows(poly, s)]
        if k == 0:  # the rows' bounds, samples and joints: the same for every vertex
            stacked = stacked_rows(blocks)  # (its coefficients may be a view of poly's)
            c = np.zeros((len(vertices), stacked[0].shape[1], stacked[0].shape[0]))
        stacked_coeffs(blocks, c[k].T)  # the blocks' planes copied whole
    return c, stacked


def _needed(c: np.ndarray, lower: np.ndarray, upper: np.ndarray, reach: np.ndarray) -> np.ndarray:
    """Which rows (V, R) of the vertices must be solved, of the coefficient planes ``c``
    (V, D + 1, R): not those whose both bounds are implied on [0, B] (B = ``reach`` of each
    row's joint).

    A polynomial whose Bernstein coefficients on [0, B] are all ≥ 0 is ≥ 0 there. So a row's
    upper bound is implied where its coefficients are all ≤ the bound (never reached), or
    all ≤ those of the vertex whose polynomial is largest at B, which is then the larger on
    all of [0, B] (and whose own upper bound is solved, or never reached itself); the lower
    bound likewise. For B = ∞ (a joint whose first vertex's rows hold for every λ) the
    comparison of two vertices holds of the coefficients in powers of λ, but never reached
    is a constant term within the bound and no higher power growing towards it (not every
    coefficient within the bound). Joints whose first vertex has an empty set (B = 0) need
    no other row.
    """
    keep = np.empty((c.shape[0], c.shape[2]), dtype=np.bool_)
    w = _bernstein_matrix(c.shape[1] - 1)
    lower = np.ascontiguousarray(lower, dtype=float)
    upper = np.ascontiguousarray(upper, dtype=float)
    reach = np.ascontiguousarray(reach, dtype=float)
    _needed_kernel(np.ascontiguousarray(c, dtype=float), w, lower, upper, reach, keep)
    return keep


def _bernstein_matrix(degree: int) -> np.ndarray:
    """W with b = W (a_j B^j): the Bernstein coefficients on [0, B] of Σ a_j λ^j."""
    w = np.zeros((degree + 1, degree + 1))
    for k in range(degree + 1):
        for j in range(k + 1):
            w[k, j] = comb(k, j) / comb(degree, j)
    return w


#: Rows of the planes whose Bernstein coefficients :func:`_needed_kernel` holds at once.
_CHUNK = 64


@njit()
def _needed_kernel(c, w, lower, upper, reach, keep):
    """:func:`_needed` on the coefficient planes ``c`` (V, D + 1, R), in chunks of rows,
    each plane read along its rows.

    First a cheap test of whole rows: on [0, B], p(λ) lies between c₀ + Σ min(c_j B^j, 0)
    and c₀ + Σ max(c_j B^j, 0) (j ≥ 1); a row none of whose vertices can leave its bounds
    so needs none of them (the Bernstein test would say the same: b_i = c₀ + Σ w_ij c_j B^j
    with 0 ≤ w_ij ≤ 1). The other rows: the Bernstein coefficients of every vertex on
    [0, B] (c itself for B = ∞), then the tests against the bounds and against the
    vertices largest and smallest at B (the last Bernstein coefficient).
    """
    n_v, k, n_r = c.shape
    b = np.empty((_CHUNK, n_v, k))
    power = np.empty((_CHUNK, k))
    cheap = np.empty(_CHUNK, dtype=np.bool_)
    for r0 in range(0, n_r, _CHUNK):
        size = min(_CHUNK, n_r - r0)
        for x in range(size):
            big = reach[r0 + x]
            cheap[x] = not big > 0.0 or np.isfinite(big)  # B = 0: no vertex needed
            p = 1.0
            for j in range(k):
                power[x, j] = p
                p *= big
        for v in range(n_v):
            for x in range(size):
                r = r0 + x
                if not cheap[x] or not reach[r] > 0.0:
                    continue
                hi = c[v, 0, r]
                lo = hi
                for j in range(1, k):
                    t = c[v, j, r] * power[x, j]
                    if t > 0.0:
                        hi += t
                    else:
                        lo += t
                if hi > upper[r] or lo < lower[r]:
                    cheap[x] = False
        for v in range(n_v):
            for x in range(size):
                if cheap[x]:
                    continue
                r = r0 + x
                if not np.isfinite(reach[r]):
                    for i in range(k):
                        b[x, v, i] = c[v, i, r]
                    continue
                for i in range(k):
                    acc = 0.0
                    for j in range(i + 1):
                        acc += w[i, j] * c[v, j, r] * power[x, j]
                    b[x, v, i] = acc
        for x in range(size):
            r = r0 + x
            if cheap[x]:
                for v in range(n_v):
                    keep[v, r] = False
                continue
            finite = np.isfinite(reach[r])
            bx = b[x]
            top = 0
            bottom = 0
            for v in range(n_v):
                if bx[v, k - 1] > bx[top, k - 1]:
                    top = v
                if bx[v, k - 1] < bx[bottom, k - 1]:
                    bottom = v
            for v in range(n_v):
                keep[v, r] = not (
                    _side(bx, v, top, upper[r], 1.0, finite)
                    and _side(bx, v, bottom, lower[r], -1.0, finite)
                )


@njit(inline="always")
def _side(b, v, extreme, bound, sign, finite):
    """Whether vertex v's bound on one side (upper: sign 1, lower: -1) is implied: never
    reached, or every Bernstein coefficient within the extreme vertex's (v not it).

    Never reached: on [0, B] every Bernstein coefficient within the bound (they sum the
    basis, which is 1, so p − bound has the coefficients b − bound); on [0, ∞) the
    constant term within the bound and every higher power's coefficient ≤ 0 (≥ 0 for a
    lower bound): coefficients within the bound still grow past it, 0.5 + 0.5 λ exceeds 1
    at λ > 1.
    """
    within = True
    for i in range(b.shape[1]):
        if sign * b[v, i] > (sign * bound if finite or i == 0 else 0.0):
            within = False
            break
    if within:
        return True
    if v == extreme:
        return False
    for i in range(b.shape[1]):
        if sign * b[v, i] > sign * b[extreme, i]:
            return False
    return True


def _joined(first: Rows, parts: list[tuple[np.ndarray, ...]], lam_unit: float) -> Rows:
    """The first vertex's solved rows followed by the kept rows of the others, solved."""
    fields = [np.concatenate([p[k] for p in parts]) for k in range(7)]
    coeffs, lower, upper, kind, sample, joint, vertex = fields
    sets = solve_compact(coeffs, lower, upper, lam_unit=lam_unit)
    width = max(first.sets.lo.shape[1], sets.lo.shape[1])
    joined = RowSets(
        *(
            np.concatenate(
                [_widened(getattr(first.sets, f), width), _widened(getattr(sets, f), width)]
            )
            for f in ("lo", "hi", "valid", "lo_side", "hi_side")
        )
    )
    return Rows(
        np.concatenate([first.coeffs, coeffs]),
        np.concatenate([first.lower, lower]),
        np.concatenate([first.upper, upper]),
        np.concatenate([np.asarray(first.kind, dtype=np.int32), kind.astype(np.int32)]),
        np.concatenate([first.sample, sample]).astype(np.int32),
        np.concatenate([first.joint, joint]).astype(np.int32),
        first.kinds,
        joined,
        vertex=np.concatenate([np.asarray(first.vertex, dtype=np.int32), vertex]),
    )


def _widened(x: np.ndarray, width: int) -> np.ndarray:
    """Padded interval columns (R, M) widened to ``width`` with entries that hold nothing."""
    if x.shape[1] == width:
        return x
    fill = {"f": np.nan, "b": False}.get(x.dtype.kind, -1)
    out = np.full((x.shape[0], width), fill, dtype=x.dtype)
    out[:, : x.shape[1]] = x
    return out
