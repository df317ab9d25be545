"""Text reports of scaling and timing results (tables for the terminal and Markdown)."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any
from urllib.parse import quote

import numpy as np

from .result_text import comparison, end_text, markdown_table, result_table, verdict

if TYPE_CHECKING:
    from .scaling import ScalingResult

__all__ = [
    "markdown_report",
    "optimize_markdown",
    "optimize_text",
    "paper_case_text",
    "scaling_json",
    "toppra_text",
]


def _json_num(x: float) -> float | None:
    return None if np.isinf(x) else float(x)


def scaling_json(result: ScalingResult, joint_names: Sequence[str] | None = None) -> dict:
    """The JSON of one model's result in ``dynscale scale --json`` and ``paper --json``.

    :meth:`ScalingResult.to_dict <dynscale.scaling.ScalingResult.to_dict>` (the sets, λ_max,
    λ_min; None is +∞, and λ_max is None for an empty Λ), and: ``success`` and ``message``
    (an empty Λ's reason), ``duration`` (s, T of the trajectory scaled), ``fastest_time``
    and ``slowest_time`` (s, None for +∞), ``ends`` (per finite, non-zero end of Λ:
    ``end`` lower/upper, ``lam``, the limit ``kind`` and ``bound``, ``joint`` 0-based,
    ``joint_name``, ``time`` s of the original motion, ``sample`` and, for a robust Λ, the
    ``vertex`` model in words, else None), ``certificate``
    (``certified``, ``rtol``, ``samples``, ``check_samples``, ``max_violation``) and
    ``joint_names``; for a robust Λ also ``uncertainty`` (the box) and ``nominal`` (the sets
    and ends of the nominal robot, λ_max None when its Λ is empty).
    """
    names = list(joint_names) if joint_names is not None else None
    out: dict[str, Any] = dict(result.to_dict())
    out["success"] = bool(result.success)
    out["message"] = result.message
    if not result.success:  # an empty Λ has no largest λ (the API's 0.0 is not one)
        out["lambda_max"] = None
    if result.nominal is not None and not result.nominal.success:  # nor an empty nominal Λ
        out["nominal"]["lambda_max"] = None
    out["duration"] = float(result.duration)
    out["fastest_time"] = _json_num(result.fastest_time)
    out["slowest_time"] = _json_num(result.slowest_time)
    out["ends"] = [
        {
            "end": e.end,
            "lam": float(e.lam),
            "kind": e.kind,
            "bound": e.bound,
            "joint": int(e.joint),
            "joint_name": names[e.joint] if names else None,
            "time": float(e.time),
            "sample": int(e.sample),
            "vertex": e.vertex or None,
        }
        for e in result.ends
    ]
    cert = result.certificate
    out["certificate"] = {
        "certified": bool(cert.certified),
        "rtol": float(cert.rtol),
        "samples": int(cert.samples) if cert.samples else int(result.times.size),
        "check_samples": int(cert.check_samples),
        "max_violation": float(cert.max_violation),
    }
    out["joint_names"] = names
    return out


def paper_case_text(case, results: dict[str, ScalingResult]) -> str:
    """The report of one paper case."""
    head = f"Case {case.name}: {case.title}"
    notes = [r.message for r in results.values() if not r.success]
    table = result_table(results, case.printed, case.robot.joint_names)
    return "\n".join([head, table, *notes])


# -- jobs ----------------------------------------------------------------------------------


def _bound_text(value: object, dof: int, fmt: str) -> list[str]:
    if value is None:
        return ["-"] * dof
    if callable(value):
        return ["f(s)"] * dof
    arr = np.broadcast_to(np.asarray(value, dtype=float), (dof,))
    return [fmt.format(x) for x in arr]


def _limit_columns(job) -> list[tuple[str, list[str]]]:
    from .limits import UNITS as LIMIT_UNITS
    from .limits import MotorTorque, TorqueSpeed

    dof = job.robot.dof
    cols = []
    for lim in job.limits:
        head = f"{lim.kind} [{LIMIT_UNITS.get(lim.kind, '')}]"
        if isinstance(lim, MotorTorque):
            if lim.lower is None:
                cells = _bound_text(lim.upper, dof, "±{:g}")
            else:
                lo = _bound_text(lim.lower, dof, "{:g}")
                hi = _bound_text(lim.upper, dof, "{:g}")
                cells = [f"[{a}, {b}]" for a, b in zip(lo, hi, strict=True)]
        elif isinstance(lim, TorqueSpeed):
            stall = _bound_text(lim.stall, dof, "{:g}")
            slope = _bound_text(lim.slope, dof, "{:g}")
            cells = [f"{a} − {b}·\\|θ̇\\|" for a, b in zip(stall, slope, strict=True)]
        else:
            cells = _bound_text(getattr(lim, "maximum", None), dof, "±{:g}")
        cols.append((head, cells))
    return cols


def _spring_columns(robot) -> list[tuple[str, list[str]]]:
    """The nonlinear terms of the springs' compliance, where there are any."""
    if robot.compliance_degree == 1:
        return []
    c = robot.compliance
    return [
        ("c3 [rad/(N·m)³]", [f"{x:g}" for x in c[:, 1]]),
        ("c5 [rad/(N·m)⁵]", [f"{x:g}" for x in c[:, 2]]),
    ]


def _coulomb_columns(robot) -> list[tuple[str, list[str]]]:
    """The Coulomb friction columns of the joint table, where a robot has any."""
    return [
        (head, [f"{x:g}" for x in values])
        for head, values in (
            ("Fc,q [N·m]", robot.link_coulomb),
            ("Fc,θ [N·m]", robot.motor_coulomb),
        )
        if np.any(values)
    ]


def _joint_table(job) -> str:
    r = job.robot
    cols = [
        ("joint", [str(i + 1) for i in range(r.dof)]),
        ("name", [f"`{n}`" for n in r.joint_names]),
        ("K [N·m/rad]", [f"{x:g}" for x in r.stiffness]),
        *_spring_columns(r),
        ("J [kg·m²]", [f"{x:g}" for x in r.rotor_inertia]),
        ("Fq [N·m·s/rad]", [f"{x:g}" for x in r.link_friction]),
        ("Fθ [N·m·s/rad]", [f"{x:g}" for x in r.motor_friction]),
        *_coulomb_columns(r),
        *([("D [N·m·s/rad]", [f"{x:g}" for x in r.damping])] if np.any(r.damping) else []),
        *_limit_columns(job),
    ]
    lines = ["| " + " | ".join(h for h, _ in cols) + " |", "|" + "---|" * len(cols)]
    for i in range(r.dof):
        lines.append("| " + " | ".join(c[i] for _, c in cols) + " |")
    return "\n".join(lines)


def markdown_report(
    job,
    results: Mapping[str, ScalingResult],
    figures: Sequence[str | Path] = (),
    *,
    base: str | Path | None = None,
) -> str:
    """A Markdown report of a solved job: setup, sets, limiting ends, verdicts and figures.

    Parameters
    ----------
    job : dynscale.jobs.Job
    results : mapping of str to ScalingResult
        Model → result; a :class:`~dynscale.jobs.JobResult` also says how it was solved.
    figures : sequence of path
        PNG files to embed, e.g. from :func:`dynscale.plots.job_figures`.
    base : path, optional
        Folder of the report: figure links are made relative to it.

    Returns
    -------
    str

    Examples
    --------
    >>> from dynscale.jobs import job_from_dict
    >>> job = job_from_dict({
    ...     "robot": {"model": "planar_2r", "gravity": False},
    ...     "elasticity": {"stiffness": 100.0, "rotor_inertia": 0.05},
    ...     "trajectory": {"type": "rest_to_rest", "units": "deg",
    ...                    "q0": [-90, 0], "qf": [30, 60], "duration": 1.0},
    ...     "limits": {"torque": [90, 30]}, "samples": 51}, name="case1")
    >>> text = markdown_report(job, job.run())
    >>> text.splitlines()[0]
    '# dynscale report: case1'
    """
    mode = getattr(results, "mode", None)
    out = [f"# dynscale report: {job.name}", ""]
    if job.description:
        out += [job.description, ""]
    if job.path is not None:
        out += [f"Job file: `{job.path}`", ""]
    out += ["## Result", ""]
    out += [f"- {verdict(m, r)}" for m, r in results.items()]
    compared = comparison(results)
    if compared:
        out.append(f"- {compared}")
    names = job.robot.joint_names
    out += ["", markdown_table(results, None, names), ""]
    out += ["### What sets each end of Λ", ""]
    for m, r in results.items():
        if not r.ends:
            out.append(
                f"- {m} model: no finite, non-zero end" + ("" if r.success else f" ({r.message})")
            )
        for e in r.ends:
            out.append(
                f"- {m} model, {e.end} end λ = {r.format_end(e.lam, e.end)}: the "
                f"{end_text(e, names)}, "
                f"reached at t/λ = {e.time / e.lam:.4g} s of the scaled motion"
            )
    out += ["", "## Setup", "", "| | |", "|---|---|"]
    summary = job.summary()
    if mode:
        summary = [*summary[:-1], ("scaling", mode)]
    out += [f"| {label} | {text} |" for label, text in summary]
    for m, r in results.items():
        cert = getattr(r, "certificate", None)
        if cert is not None and getattr(cert, "certified", False):
            out.append(f"| {m} model | {cert.message} ({cert.samples} samples) |")
        elif cert is not None and float(getattr(cert, "rtol", 0.0)) > 0.0:
            out.append(f"| {m} model | not certified: {cert.message} |")
    out += ["", "### Joints", "", _joint_table(job), ""]
    if figures:
        from .plots.figures import captions, job_figure_plan

        plan = job_figure_plan({m: results[m] for m in results}, job.name, joint_names=names)
        out += ["## Figures", "", *_figure_lines(figures, captions(plan), base)]
    import dynscale

    out += ["---", f"Written by dynscale {dynscale.__version__}.", ""]
    return "\n".join(out)


def _figure_lines(
    figures: Sequence[str | Path], texts: Mapping[str, str], base: str | Path | None
) -> list[str]:
    """Each figure as a Markdown image with its caption (from the plots' table of figures)."""
    lines = []
    folder = Path(base) if base is not None else None
    for k, fig in enumerate(figures, start=1):
        path = Path(fig)
        link = os.path.relpath(path, folder) if folder is not None else str(path)
        caption = texts.get(path.stem, path.stem.replace("_", " "))
        # percent-encoded: a space or parenthesis (a job's name, a folder's) ends a link
        target = quote(Path(link).as_posix())
        lines += [f"![Figure {k}]({target})", "", f"**Figure {k}.** {caption}", ""]
    return lines


def _opt_num(x: float | None, fmt: str = ".6g") -> str:
    return "—" if x is None or not np.isfinite(x) else format(x, fmt)


def optimize_text(label: str, results: Mapping[str, Any], out: Mapping[str, Any]) -> str:
    """The terminal summary of ``dynscale optimize``: each timing, and TOPP-RA's.

    ``results`` maps model → :class:`~dynscale.timing.TimingResult`; ``out`` is the
    command's JSON summary (``"toppra"`` and, for the rigid model, ``"elastic_max_ratio"``).
    """
    lines = [f"{label}: non-uniform time-optimal timing"]
    for model, res in results.items():
        lines.append(str(res))
        nominal = out.get(model, {}).get("nominal")
        if nominal is not None:
            lines.append(f"  nominal (the robot alone): {nominal['message']}")
        if "elastic_max_ratio" in out.get(model, {}):
            lines.append(
                f"  the elastic robot on this rigid timing: max limit ratio "
                f"{out[model]['elastic_max_ratio']:.4g}"
            )
        if res.motion is not None:
            lines.append(
                f"  forward simulation: tracking error {res.tracking_error:.3g} rad, "
                f"final speed {res.final_velocity:.3g} rad/s"
            )
            spans = res.active_limits()
            if spans:
                lines.append(
                    "  active limits: "
                    + "; ".join(
                        f"{a['kind']} joint {a['joint']} [{a['start']:.4g}, {a['end']:.4g}] s"
                        + (f" at {a['vertex']}" if a.get("vertex") else "")
                        for a in spans[:8]
                    )
                    + (" …" if len(spans) > 8 else "")
                )
    lines.append(toppra_text(out.get("toppra", {})))
    return "\n".join(lines)


def toppra_text(topp: dict) -> str:
    """One paragraph on the TOPP-RA comparison.

    ``topp`` is the JSON summary of :func:`dynscale.timing.toppra_timing`
    (:func:`dynscale.timing.toppra_json`).
    """
    if not topp.get("available"):
        return "TOPP-RA: not installed (pip install toppra for the comparison)"
    if not topp.get("success"):
        return f"TOPP-RA: {topp.get('message', 'failed')}"
    fits = ", ".join(
        f"{r:.3g}× with a {n}-interval fit (fit error {e:.1e})"
        for n, e, _, r in topp.get("elastic_by_fit", [])
    )
    text = (
        f"TOPP-RA (rigid optimum on its grid): T = {topp['T']:.6g} s, rigid limit ratio "
        f"{topp['rigid_ratio']:.6g} on its grid and midpoints; the elastic motor torque "
        f"its timing would need: {fits} of the limit — unbounded in the limit, since its "
        "s̈ jumps (q⁽³⁾, q⁽⁴⁾ are impulses)"
    )
    if topp.get("capped_span", 0) > 0:
        text += (
            f"; ṡ capped at {topp['speed_cap']:.4g} 1/s where the path is at rest "
            f"(binding on {topp['capped_span']:.3g} of s)"
        )
    if topp.get("ignored"):
        text += "; limits not passed to TOPP-RA: " + ", ".join(topp["ignored"])
    return text


def optimize_markdown(
    label: str,
    results: Mapping[str, Any],
    out: Mapping[str, Any],
    figures: Sequence[str | Path] = (),
    *,
    base: str | Path | None = None,
    ratios: Mapping[str, Any] | None = None,
) -> str:
    """A Markdown report of ``dynscale optimize``: uniform against optimized, and TOPP-RA.

    Parameters
    ----------
    label : str
        Name of the problem.
    results : mapping of str to TimingResult
        Model → result of :func:`dynscale.timing.optimize_timing`.
    out : mapping
        The command's JSON summary (``"toppra"`` and, for the rigid model,
        ``"elastic_max_ratio"``).
    figures : sequence of path
        PNG files of :func:`dynscale.plots.optimize_figures`.
    base : path, optional
        Folder of the report: figure links are made relative to it.
    ratios : mapping, optional
        The normalized torques the figures drew (see
        :func:`dynscale.plots.optimize_figures`), for their captions.

    Returns
    -------
    str
    """
    lines = [
        f"# dynscale optimize: {label}",
        "",
        "Rest-to-rest timing of least total time along the path, against the uniform "
        "scaling of the same path, each certified by the core's dynamics on a dense grid.",
        "",
        "## Result",
        "",
        "| model | uniform T [s] | optimized T [s] | shorter by | max ratio (dense) "
        "| check points | certified | tracking error [rad] | final speed [rad/s] "
        "| time [s] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for model, res in results.items():
        imp = res.improvement
        lines.append(
            f"| {model} | {_opt_num(res.uniform_T)} | {_opt_num(res.T)} | "
            f"{'—' if not np.isfinite(imp) else f'{100 * imp:.1f} %'} | "
            f"{_opt_num(res.max_ratio, '.9g')} | {res.check_samples} | "
            f"{'yes' if res.certified else 'no'} | {_opt_num(res.tracking_error, '.2e')} | "
            f"{_opt_num(res.final_velocity, '.2e')} | {res.solve_time:.1f} |"
        )
    lines.append("")
    for model, res in results.items():
        lines.append(f"- {model} model: {res.message}.")
        extra = out.get(model, {})
        if isinstance(extra, Mapping) and "elastic_max_ratio" in extra:
            lines.append(
                f"  The elastic robot run on this rigid timing would reach "
                f"{extra['elastic_max_ratio']:.4g} × its limits."
            )
    lines += ["", f"- {toppra_text(out.get('toppra', {}))}.", ""]
    lines += [
        "## Refinement",
        "",
        "| model | intervals | points | solves | IPOPT iterations | status "
        "| NLP T [s] | certified T [s] | dense ratio | time [s] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for model, res in results.items():
        for lv in res.levels:
            lines.append(
                f"| {model} | {lv.intervals} | {lv.points} | {lv.exchanges} | "
                f"{lv.iterations} | {lv.status} | {_opt_num(lv.T)} | "
                f"{_opt_num(lv.certified_T)} | {_opt_num(lv.max_ratio, '.9g')} | "
                f"{lv.solve_time:.2f} |"
            )
        if res.timing is not None:  # after the continuous certificate, which may slow it
            lines.append(
                f"| {model} | final | | | | | | {_opt_num(res.T)} | "
                f"{_opt_num(res.max_ratio, '.9g')} | {res.solve_time:.2f} |"
            )
    stops = [f"{model}: {res.stop}" for model, res in results.items() if res.stop]
    if stops:
        lines += ["", "Stopped early: " + "; ".join(stops) + "."]
    lines += ["", "## Active limits", ""]
    for model, res in results.items():
        spans = res.active_limits()
        if not spans:
            lines.append(f"- {model} model: none within 0.1 %")
        for a in spans:
            lines.append(
                f"- {model} model: {a['kind']} of joint {a['joint']}, "
                f"t ∈ [{a['start']:.4g}, {a['end']:.4g}] s"
                + (f", vertex model {a['vertex']}" if a.get("vertex") else "")
            )
    if figures:
        from .plots.figures import captions, optimize_figure_plan

        plan = optimize_figure_plan(results, label, ratios)
        lines += ["", "## Figures", "", *_figure_lines(figures, captions(plan), base)]
    import dynscale

    lines += ["---", f"Written by dynscale {dynscale.__version__}.", ""]
    return "\n".join(lines)
