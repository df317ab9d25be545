"""Write the README's figure: Case II between samples, sampled against certified λ_max.

Run with ``.venv/bin/python docs/make_figures.py``; writes docs/certified_case2.png.
"""

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

import dynscale as ds


def main() -> Path:
    case = ds.paper_case("II")
    sampled = ds.scale(case.robot, case.trajectory, case.limits, samples=51)
    certified = ds.scale_certified(case.robot, case.trajectory, case.limits)
    dense = ds.scale(case.robot, case.trajectory, case.limits, samples=np.linspace(0, 1, 4001))
    joint = [e for e in sampled.ends if e.end == "upper"][-1].joint
    limit = case.limits.upper[joint]
    fig = Figure(figsize=(7, 4), layout="constrained")
    ax = fig.add_subplot()
    for lam, result, style, label in (
        (sampled.lambda_max, sampled, "-", f"51-sample λ_max = {sampled.lambda_max:.6f}"),
        (certified.lambda_max, certified, "--", f"certified λ_max = {certified.lambda_max:.6f}"),
    ):
        u = dense.scaled_torque(lam)[:, joint]
        (line,) = ax.plot(dense.times, u, style, label=label)
        ax.plot(
            result.times, result.scaled_torque(lam)[:, joint], "o", ms=3, color=line.get_color()
        )
    ax.axhline(limit, color="k", lw=0.8)
    ax.set_xlim(0.40, 0.50)
    ax.set_ylim(limit * 0.985, limit * 1.004)
    ax.set_xlabel("original time t (s); the scaled motion reaches it at t/λ")
    ax.set_ylabel(f"motor torque u{joint + 1} (N·m)")
    ax.set_title(f"Case II, joint {joint + 1}: the 51-sample end exceeds the limit between samples")
    ax.legend(loc="lower left")
    out = Path(__file__).with_name("certified_case2.png")
    fig.savefig(out, dpi=120)
    return out


if __name__ == "__main__":
    print(main())
