"""The drive model of a robot as a result file records it: springs, Coulomb friction, dampers.

A result says what it was computed with: the JSON of ``scale``, ``verify`` and ``optimize``
(``--json``), the exported ``.npz`` motion and the text header of a job carry the springs'
compliance δ = c1 τ + c3 τ³ + c5 τ⁵ per joint (c1 = 1/K), the datasheet a compliance was
fitted to with the fit's error, the Coulomb friction of both sides and the dampers.
:func:`drive_from_json` reads the record back into the keyword arguments of
:meth:`dynscale.ElasticRobot.from_model`, checked and named.

Examples
--------
>>> import dynscale as ds
>>> record = drive_json(ds.planar_2r(motor_coulomb=0.5))
>>> record["springs"], record["compliance"][0], record["motor_coulomb"]
('linear', [0.01, 0.0, 0.0], [0.5, 0.5])
>>> sorted(drive_from_json(record, 2))
['compliance', 'damping', 'link_coulomb', 'motor_coulomb']
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .._checks import per_joint
from ..compliance import DatasheetFit, check_compliance
from ..errors import InputError
from ..model import ElasticRobot

__all__ = [
    "DRIVE_ARRAYS",
    "OPTIONAL_DRIVE_ARRAYS",
    "drive_arrays",
    "drive_from_json",
    "drive_json",
    "drive_summary",
]

#: Arrays a drive record must hold, (n, 3), (n,), (n,); an exported ``.npz`` holds them too.
DRIVE_ARRAYS = ("compliance", "link_coulomb", "motor_coulomb")
#: Drive arrays a record may lack: records written before dampers existed have none.
OPTIONAL_DRIVE_ARRAYS = ("damping",)

#: The datasheet's fields in a record, as the job file names them.
_SHEET = ("K1", "K2", "K3", "T1", "T2")


def _sheet_json(fit: DatasheetFit) -> dict:
    """One joint's datasheet segments and how close the fitted quintic is to them."""
    return {
        **dict(zip(_SHEET, fit.segments, strict=True)),
        "span": fit.span,
        "max_error": fit.max_error,
        "relative_error": fit.relative_error,
    }


def drive_json(robot: ElasticRobot, datasheet: Sequence[DatasheetFit] = ()) -> dict:
    """The robot's drive model as plain JSON values.

    Parameters
    ----------
    robot : ElasticRobot
    datasheet : sequence of DatasheetFit, optional
        One per joint when the compliance was fitted to a datasheet (a job's
        ``datasheet``): recorded with the fits' errors.

    Returns
    -------
    dict
        ``springs`` ("linear" or "nonlinear"), ``stiffness`` (K = 1/c1, per joint),
        ``compliance`` ([c1, c3, c5] per joint), ``datasheet`` (per joint K1 … T2, ``span``,
        ``max_error`` in rad and ``relative_error``; None when not fitted, or when the
        robot's compliance is no longer the fit's), ``link_coulomb``, ``motor_coulomb``
        and ``damping`` (per joint).
    """
    fitted = bool(datasheet) and np.array_equal(
        robot.compliance, [f.coefficients for f in datasheet]
    )  # a compliance changed since (a sweep's) is no longer the datasheet's
    return {
        "springs": "linear" if robot.compliance_degree == 1 else "nonlinear",
        "stiffness": robot.stiffness.tolist(),
        "compliance": robot.compliance.tolist(),
        "datasheet": [_sheet_json(f) for f in datasheet] if fitted else None,
        "link_coulomb": robot.link_coulomb.tolist(),
        "motor_coulomb": robot.motor_coulomb.tolist(),
        "damping": robot.damping.tolist(),
    }


def drive_from_json(record: object, dof: int, name: str = "drive") -> dict:
    """Keyword arguments of :meth:`~dynscale.ElasticRobot.from_model` from a record of
    :func:`drive_json` (``compliance``, ``link_coulomb``, ``motor_coulomb``), checked.

    Raises
    ------
    InputError
        Naming the field (``name.compliance`` …) of a record that is not one.
    """
    if not isinstance(record, dict):
        raise InputError(f"{name}: expected a drive record (a mapping), got {record!r}")
    missing = [key for key in DRIVE_ARRAYS if key not in record]
    if missing:
        raise InputError(
            f"{name}: expected the fields {', '.join(DRIVE_ARRAYS)}, got no {missing[0]}"
        )
    keys = [*DRIVE_ARRAYS[1:], *(k for k in OPTIONAL_DRIVE_ARRAYS if k in record)]
    return {
        "compliance": check_compliance(f"{name}.compliance", record["compliance"], dof),
        **{key: per_joint(f"{name}.{key}", record[key], dof, sign="nonnegative") for key in keys},
    }


def drive_arrays(robot: ElasticRobot) -> dict[str, np.ndarray]:
    """The arrays :data:`DRIVE_ARRAYS` and :data:`OPTIONAL_DRIVE_ARRAYS` of the robot, for an
    ``.npz`` beside its motion."""
    keys = (*DRIVE_ARRAYS, *OPTIONAL_DRIVE_ARRAYS)
    return {key: np.array(getattr(robot, key), dtype=float) for key in keys}


def drive_summary(robot: ElasticRobot, datasheet: Sequence[DatasheetFit] = ()) -> list:
    """(label, text) pairs of a job's description for a drive model beyond linear springs
    and viscous friction: the springs' terms (and the datasheet fit's worst error), the
    Coulomb friction.

    Examples
    --------
    >>> import dynscale as ds
    >>> drive_summary(ds.planar_2r(link_coulomb=[1.0, 0.0]))
    [('Coulomb friction', 'Fc,q = [1, 0] N·m, Fc,θ = [0, 0] N·m')]
    """
    out = []
    if robot.compliance_degree > 1:
        c = robot.compliance
        text = (
            f"δ = c1 τ + c3 τ³ + c5 τ⁵, c1 = {_values(c[:, 0])} rad/(N·m), "
            f"c3 = {_values(c[:, 1])} rad/(N·m)³, c5 = {_values(c[:, 2])} rad/(N·m)⁵"
        )
        if drive_json(robot, datasheet)["datasheet"]:
            worst = max(datasheet, key=lambda f: f.relative_error)
            text += (
                f"; fitted to the datasheet within {worst.max_error:.3g} rad "
                f"({100 * worst.relative_error:.2g} % of the deflection at 2 T2)"
            )
        out.append(("springs", text))
    if np.any(robot.link_coulomb) or np.any(robot.motor_coulomb):
        text = (
            f"Fc,q = {_values(robot.link_coulomb)} N·m, Fc,θ = {_values(robot.motor_coulomb)} N·m"
        )
        out.append(("Coulomb friction", text))
    if np.any(robot.damping):
        out.append(("dampers", f"D = {_values(robot.damping)} N·m·s/rad beside the springs"))
    return out


def _values(x: object) -> str:
    return "[" + ", ".join(f"{float(v):.6g}" for v in np.asarray(x).ravel()) + "]"
