"""Write panda_toppra.csv: a TOPP-RA time-optimal Panda trajectory sampled at 500 Hz.

TOPP-RA times a path through four waypoints within the Panda's joint velocity limits and
acceleration limits; its output has jumps in acceleration (bang-bang), so an elastic joint
cannot follow it as timed. ``panda_path.toml`` reads the file as a path instead.

    python examples/make_planner_path.py        # needs toppra (pip install 'dynscale[toppra]')
"""

from pathlib import Path

import numpy as np
import toppra as ta
import toppra.algorithm as algo
import toppra.constraint as constraint

NAMES = [f"panda_joint{i}" for i in range(1, 8)]
WAYPOINTS = np.array(
    [
        [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
        [0.4, -0.4, 0.3, -2.0, 0.2, 1.8, 0.9],
        [0.9, -0.2, 0.5, -1.6, 0.3, 2.0, 1.2],
        [1.2, -0.5, 0.6, -1.9, 0.1, 2.2, 1.5],
    ]
)
VELOCITY = np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])  # rad/s (Franka data)
ACCELERATION = np.array([15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0]) / 4  # rad/s², gentle
RATE = 500.0  # Hz


def main() -> Path:
    path = ta.SplineInterpolator(np.linspace(0.0, 1.0, len(WAYPOINTS)), WAYPOINTS)
    limits = [
        constraint.JointVelocityConstraint(np.column_stack([-VELOCITY, VELOCITY])),
        constraint.JointAccelerationConstraint(np.column_stack([-ACCELERATION, ACCELERATION])),
    ]
    result = algo.TOPPRA(limits, path, parametrizer="ParametrizeConstAccel").compute_trajectory()
    t = np.arange(0.0, result.duration, 1.0 / RATE)
    t = np.append(t, result.duration) if result.duration - t[-1] > 1e-9 else t
    q = result(t)
    out = Path(__file__).with_name("panda_toppra.csv")
    with out.open("w") as f:
        f.write(f"# TOPP-RA timed Panda motion, {RATE:g} Hz, made by make_planner_path.py\n")
        f.write("t," + ",".join(NAMES) + "\n")
        for ti, qi in zip(t, q, strict=True):
            f.write(f"{ti:.6f}," + ",".join(f"{x:.10f}" for x in qi) + "\n")
    return out


if __name__ == "__main__":
    print(f"wrote {main()}")
