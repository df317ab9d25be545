"""Benchmark rows of the row solver on rows of degree 4, 8 and 12 (nonlinear springs).

``python benchmarks/bench_roots.py`` prints the rows; :func:`bench_roots` returns them as
``run.Row`` objects for ``benchmarks/run.py``. The rows are the Panda's motor-torque rows of
the bench's rest-to-rest motion at 1000 samples with ±effort limits (``run.bench_feasible``'s
rows): with linear springs (K = 5000 N·m/rad, degree 4 in λ), with a cubic spring (c3 > 0,
degree 8) and with the quintic fitted to a datasheet's harmonic drive (K1 < K2 < K3,
degree 12). Each is the median time of :func:`dynscale.feasible.solve_rows` on all 7000
rows, measured in the same run; the target of issue 22 is degree-8 rows at most 3 times
the cost of degree-4 rows. The sets are compared with a per-row ``numpy.roots`` solution
on a subset of the rows.
"""

from __future__ import annotations

import sys

import numpy as np

TARGET = 3.0  # degree-8 rows at most this many times the cost of degree-4 rows
SAMPLES = 1000
C3 = 2.0e-7  # rad/(N·m)³: the deflection of a 30 N·m torque is doubled (c1 = 2e-4)
#: A datasheet-style harmonic drive of the bench's stiffness (N·m/rad, N·m).
DATASHEET = {"k1": 3000.0, "k2": 5000.0, "k3": 7000.0, "t1": 10.0, "t2": 40.0}


def torque_rows(compliance) -> tuple[np.ndarray, np.ndarray]:
    """The Panda's motor-torque rows (S * 7, D + 1) and their effort limits (S * 7,)."""
    from dynscale.jets import dynamics_jets
    from dynscale.polynomials import lambda_polynomials
    from run import derivatives, panda

    robot, model = panda()
    if compliance is not None:
        robot = robot.from_model(model, rotor_inertia=robot.rotor_inertia, compliance=compliance)
    d = derivatives(SAMPLES)
    poly = lambda_polynomials(robot, d, dynamics_jets(robot, d), "elastic")
    upper = np.tile(np.asarray(model.effortLimit, dtype=float), SAMPLES)
    return poly.torque.reshape(-1, poly.torque.shape[-1]), upper


def measure(repeats: int = 11, check: int = 300) -> dict[int, float]:
    """Per degree of the rows, the median seconds of solve_rows on all of them."""
    from dynscale.compliance import fit_datasheet
    from dynscale.feasible import solve_rows
    from run import median_time, roots_row, same_set

    quintic = fit_datasheet(**DATASHEET).coefficients
    out = {}
    for compliance in (None, [2.0e-4, C3, 0.0], quintic):
        coeffs, upper = torque_rows(compliance)
        # the solver's round-off rule (leading coefficients below 1e-14 of the row's largest
        # are dropped) applied first, so that numpy.roots solves the same polynomials
        small = np.abs(coeffs) <= 1e-14 * np.abs(coeffs).max(axis=1, keepdims=True)
        coeffs = np.where(small, 0.0, coeffs)
        sets = solve_rows(coeffs, -upper, upper)
        for r in np.linspace(0, coeffs.shape[0] - 1, check).astype(int):
            want = roots_row(coeffs[r], -upper[r], upper[r])
            assert same_set(list(sets.row(r)), want), f"row {r}: {sets.row(r)} vs {want}"
        degree = coeffs.shape[1] - 1
        out[degree] = median_time(lambda c=coeffs, u=upper: solve_rows(c, -u, u), repeats)
    return out


def bench_roots(repeats: int = 11) -> list:
    """The rows of the run's table: degree 8 and 12 against degree 4."""
    from run import Row, fmt_time

    times = measure(repeats)
    base = times[4]
    rows = []
    for degree in (8, 12):
        ratio = times[degree] / base
        target = f"≤ {TARGET:g}× degree 4" if degree == 8 else "(no target)"
        rows.append(
            Row(
                f"feasible: degree-{degree} rows",
                fmt_time(times[degree]),
                fmt_time(base),
                f"{ratio:.2f}× the degree-4 rows",
                target,
                degree != 8 or ratio <= TARGET,
                f"solve_rows on the Panda's {SAMPLES} × 7 motor-torque rows, ±effort limits; "
                f"baseline the same rows with linear springs (degree 4); "
                + ("cubic spring c3 = 2e-7 rad/(N·m)³" if degree == 8 else "datasheet quintic")
                + "; sets checked against numpy.roots on 300 rows",
            )
        )
    return rows


if __name__ == "__main__":
    from run import table

    print(table(bench_roots(int(sys.argv[1]) if len(sys.argv) > 1 else 11)))
