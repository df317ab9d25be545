"""Text of scaling results: the table of sets and ends per model, and verdicts in words.

The terminal and Markdown tables of :func:`result_table` and :func:`markdown_table` are read
by every layer that shows results: a job's own text (:class:`dynscale.jobs.JobResult`), the
reports of :mod:`dynscale.report` and the command line.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from ._checks import joint_label
from .intervals import IntervalSet, format_inward

if TYPE_CHECKING:
    from .scaling import LimitingEnd, ScalingResult

__all__ = [
    "comparison",
    "durations",
    "end_text",
    "markdown_table",
    "result_table",
    "verdict",
]


def _printed(pairs: list[list[float]] | None) -> str:
    if pairs is None:
        return "held out"
    return str(IntervalSet.from_pairs([(p[0], p[1]) for p in pairs]))


def result_table(
    results: dict[str, ScalingResult],
    printed: dict | None = None,
    joint_names: Sequence[str] | None = None,
) -> str:
    """A plain-text table: one column per model, rows for the sets, λ ends and times.

    Joints are named by their number and, where it says more, the model's joint name.
    """
    models = list(results)
    rows = _table_rows(results, printed, joint_names)
    width0 = max(len(r[0]) for r in rows)
    widths = [max(len(m), *(len(r[1][k]) for r in rows)) for k, m in enumerate(models)]
    head = (
        " " * width0 + " | " + " | ".join(m.ljust(w) for m, w in zip(models, widths, strict=True))
    )
    lines = [head, "-" * len(head)]
    for label, cells in rows:
        lines.append(
            label.ljust(width0)
            + " | "
            + " | ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True))
        )
    return "\n".join(lines)


def _table_rows(
    results: dict[str, ScalingResult],
    printed: dict | None = None,
    names: Sequence[str] | None = None,
) -> list[tuple[str, list[str]]]:
    """(label, one cell per model) rows of :func:`result_table` and :func:`markdown_table`."""
    models = list(results)
    rows: list[tuple[str, list[str]]] = []
    first = results[models[0]]
    rows.append(("Λ", [str(results[m].feasible) for m in models]))
    if printed is not None:
        rows.append(("Λ printed in the paper", [_printed(printed.get(m)) for m in models]))
    for i in range(len(first.per_joint)):
        name = joint_label(i, names)[len(f"joint {i + 1}") :].strip(" ()")
        label = f"Λ(joint {i + 1})" + (f" {name}" if name else "")
        rows.append((label, [str(results[m].per_joint[i]) for m in models]))
    rows += _end_rows([results[m] for m in models])
    ends = {
        m: {
            e.end: e
            for e in results[m].ends
            if e.lam in (results[m].lambda_max, results[m].lambda_min)
        }
        for m in models
    }
    rows.append(("λ_max set by", [_end(ends[m].get("upper"), names) for m in models]))
    rows.append(("λ_min set by", [_end(ends[m].get("lower"), names) for m in models]))
    nominal = {m: results[m].nominal for m in models}
    if all(r is not None for r in nominal.values()):  # robust results: the nominal beside
        rows.append(("nominal Λ", [str(r.feasible) for r in nominal.values() if r]))
        rows.append(
            (
                "nominal λ_max",
                [
                    r.format_end(r.lambda_max, "upper") if r.success else "none"
                    for r in nominal.values()
                    if r
                ],
            )
        )
    return rows


def _end_rows(results: Sequence[ScalingResult]) -> list[tuple[str, list[str]]]:
    """The rows of λ_max, λ_min and their times; "none" for an empty Λ, which has no end
    (the API's λ_max = 0 and λ_min = ∞ stand for that, they are no λ of Λ)."""

    def cells(text) -> list[str]:
        return [text(r) if r.success else "none" for r in results]

    # Rounded so that the printed value is feasible: λ_max and the slowest time down, λ_min
    # and the fastest time up.
    return [
        ("λ_max", cells(lambda r: r.format_end(r.lambda_max, "upper"))),
        ("λ_min", cells(lambda r: r.format_end(r.lambda_min, "lower"))),
        ("fastest T/λ_max [s]", cells(lambda r: format_inward(r.fastest_time, "lower"))),
        ("slowest T/λ_min [s]", cells(lambda r: format_inward(r.slowest_time, "upper"))),
    ]


def end_text(end: LimitingEnd, joint_names: Sequence[str] | None = None) -> str:
    """What sets an end of Λ, e.g. "torque upper bound of joint 2 (elbow) at t = 0.45 s"."""
    text = (
        f"{end.kind} {end.bound} bound of {joint_label(end.joint, joint_names)} "
        f"at t = {end.time:.4g} s"
    )
    return f"{text}, {end.vertex}" if end.vertex else text


def _end(end: LimitingEnd | None, names: Sequence[str] | None = None) -> str:
    return "-" if end is None else end_text(end, names)


def _md(text: str) -> str:
    """A Markdown table cell: sets and numbers in code spans, pipes escaped."""
    text = text.replace("|", "\\|")
    if text[:1] in "([∅" or text[:1].isdigit() or text == "∞":
        return f"`{text}`"
    return text


def markdown_table(
    results: Mapping[str, ScalingResult],
    printed: dict | None = None,
    joint_names: Sequence[str] | None = None,
) -> str:
    """The rows of :func:`result_table` as a Markdown table, one column per model."""
    models = list(results)
    rows = _table_rows({m: results[m] for m in results}, printed, joint_names)
    lines = [
        "| | " + " | ".join(f"{m} model" for m in models) + " |",
        "|---|" + "---|" * len(models),
    ]
    lines += [f"| {label} | " + " | ".join(_md(c) for c in cells) + " |" for label, cells in rows]
    return "\n".join(lines)


def _seconds(x: float) -> str:
    return f"{x:.4g} s"


def durations(result: ScalingResult) -> str:
    """The feasible motion times T/λ for λ ∈ Λ, in words, e.g. "T ≥ 0.3867 s"."""
    if not result.success:
        return "none"
    parts = []
    for lo, hi in reversed(list(result.feasible)):
        fast = result.duration / hi if hi < np.inf else 0.0
        slow = result.duration / lo if lo > 0 else np.inf
        # Rounded inward, so that every time in the text is feasible.
        low, high = format_inward(fast, "lower", 4), format_inward(slow, "upper", 4)
        if fast == 0.0 and slow == np.inf:
            parts.append("any T")
        elif slow == np.inf:
            parts.append(f"T ≥ {low} s")
        elif fast == 0.0:
            parts.append(f"T ≤ {high} s")
        elif fast == slow:
            parts.append(f"T = {_seconds(fast)}")
        else:
            parts.append(f"{low} s ≤ T ≤ {high} s")
    return " or ".join(parts)


def verdict(model: str, result: ScalingResult) -> str:
    """One sentence: is the motion as given feasible, and which durations are."""
    given = f"the motion as given (T = {_seconds(result.duration)}, λ = 1)"
    if not result.success:
        return f"{model} model: no uniform scaling is feasible: {result.message.rstrip('.')}."
    ok = 1.0 in result.feasible
    return (
        f"{model} model: {given} {'meets' if ok else 'breaks'} the limits; feasible "
        f"durations: {durations(result)}."
    )


def comparison(results: Mapping[str, ScalingResult]) -> str | None:
    el, ri = results.get("elastic"), results.get("rigid")
    if el is None or ri is None or not (el.success and ri.success):
        return None
    a, b = el.lambda_max, ri.lambda_max
    if not (np.isfinite(a) and np.isfinite(b)) or b == 0:
        return None
    return (
        f"Joint elasticity changes λ_max by {100 * (a / b - 1):+.2f} % (elastic "
        f"{format_inward(a, 'upper')}, rigid {format_inward(b, 'upper')}): fastest times "
        f"{format_inward(el.fastest_time, 'lower', 4)} s and "
        f"{format_inward(ri.fastest_time, 'lower', 4)} s."  # rounded up: still feasible
    )
