"""Write the figures of the README and the documentation site into docs/.

Run with ``.venv/bin/python docs/make_figures.py`` (the last figure needs CasADi, the
``optimize`` extra). Writes certified_case2.png (the README's figure), intervals_case1.png,
island_case3.png, polynomial_case3.png and timing_case1.png.
"""

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

import dynscale as ds
from dynscale import plots

FOLDER = Path(__file__).parent


def _save(fig: Figure, name: str) -> Path:
    out = FOLDER / name
    fig.savefig(out, dpi=120)
    return out


def certified_case2() -> Path:
    """Case II between samples: the 51-sample λ_max against the certified one."""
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
    return _save(fig, "certified_case2.png")


def intervals_case1() -> Path:
    """Λ(2, t) of Case I at 51 samples (the paper's Fig. 2)."""
    case = ds.paper_case("I")
    result = ds.scale(case.robot, case.trajectory, case.limits, samples=51)
    fig = Figure(figsize=(7, 3.6), layout="constrained")
    ax = fig.add_subplot()
    plots.plot_intervals(result, 1, ax=ax)
    ax.set_title("Case I, elastic model: Λ(2, t) at 51 samples")
    return _save(fig, "intervals_case1.png")


def island_case3() -> Path:
    """Case III: the elastic model's second interval (the island) next to the rigid set."""
    case = ds.paper_case("III")
    results = {
        model: ds.scale(case.robot, case.trajectory, case.limits, samples=51, model=model)
        for model in ("elastic", "rigid")
    }
    fig = Figure(figsize=(7, 3.2), layout="constrained")
    ax = fig.add_subplot()
    plots.plot_sets(results, ax=ax)
    ax.set_title("Case III at 51 samples: Λ per joint and overall")
    return _save(fig, "island_case3.png")


def polynomial_case3() -> Path:
    """u₁(λ) at one sample of Case III: a quartic that re-enters the torque band."""
    case = ds.paper_case("III")
    result = ds.scale(case.robot, case.trajectory, case.limits, samples=51)
    coeffs = result.polynomials.torque[:, 0, :]  # joint 1, (samples, 5), ascending powers
    lam = np.geomspace(1, 100, 2000)
    u = np.polynomial.polynomial.polyval(lam, coeffs.T)  # (samples, λ)
    sample = result.ends[0].sample  # the sample that sets the end of the first interval
    bound = case.limits.upper[0]
    fig = Figure(figsize=(7, 3.6), layout="constrained")
    ax = fig.add_subplot()
    for k in range(0, len(coeffs), 10):
        ax.plot(lam, u[k], color="0.75", lw=0.8)
    ax.plot(lam, u[sample], color="C0", lw=1.6, label=f"u₁(λ) at t = {result.times[sample]:.2f} s")
    ax.axhspan(-bound, bound, color="C2", alpha=0.12, label=f"|u₁| ≤ {bound:g} N·m")
    for lo, hi in result.feasible:
        ax.axvspan(lo if lo > 0 else lam[0], min(hi, lam[-1]), color="C1", alpha=0.15)
    ax.set_xscale("log")
    ax.set_ylim(-6 * bound, 6 * bound)
    ax.set_xlabel("λ")
    ax.set_ylabel("motor torque u₁ (N·m)")
    ax.set_title("Case III, joint 1: u₁(λ) at every 10th sample; Λ shaded")
    ax.legend(loc="lower left")
    return _save(fig, "polynomial_case3.png")


def timing_case1() -> Path:
    """Case I: the optimized non-uniform timing (default options) against the best uniform
    scaling."""
    case = ds.paper_case("I")
    result = ds.optimize_timing(case.robot, case.trajectory, case.limits)
    uniform = ds.scale_certified(case.robot, case.trajectory, case.limits)
    t = np.linspace(0.0, result.T, 2001)
    tu = np.linspace(0.0, uniform.fastest_time, 2001)
    fig = Figure(figsize=(10, 3.6), layout="constrained")
    speed, torque = fig.subplots(1, 2)
    speed.plot(t, result.timing.derivatives(t)[1], label=f"optimized, T = {result.T:.4f} s")
    speed.plot(
        tu,
        np.full_like(tu, 1 / uniform.fastest_time),
        "--",
        label=f"uniform, T = {uniform.fastest_time:.4f} s",
    )
    speed.set(xlabel="time (s)", ylabel="path speed ds/dt (1/s)", title="timing laws")
    speed.legend()
    dense = ds.scale(case.robot, result.motion, case.limits, samples=t)
    ratio = np.abs(dense.scaled_torque(1.0)) / case.limits.upper
    for j in range(ratio.shape[1]):
        torque.plot(t, ratio[:, j], label=f"joint {j + 1}")
    torque.axhline(1.0, color="k", lw=0.8)
    torque.set(xlabel="time (s)", ylabel="|u| / U", title="optimized: motor torque ratios")
    torque.legend()
    return _save(fig, "timing_case1.png")


def main() -> list[Path]:
    return [
        f()
        for f in (certified_case2, intervals_case1, island_case3, polynomial_case3, timing_case1)
    ]


if __name__ == "__main__":
    for path in main():
        print(path)
