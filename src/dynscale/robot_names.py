"""The names of the robots a job file can name, without loading anything.

A job file's ``robot.model`` is checked against them before numpy or Pinocchio load
(:mod:`dynscale.io.structure`); :mod:`dynscale.robots` loads the robots.
"""

from __future__ import annotations

__all__ = ["BUILTIN_ROBOTS", "EXAMPLE_LOADERS", "EXAMPLE_ROBOTS"]

#: Arms of ``example-robot-data`` a job file can name, with the joints locked at 0 on load.
EXAMPLE_ROBOTS: dict[str, tuple[str, ...]] = {
    "panda": ("panda_finger_joint1", "panda_finger_joint2"),
    "ur3": (),
    "ur5": (),
    "ur10": (),
    "xarm7": (),
    "talos_arm": ("gripper_left_joint",),
}
#: The loader class of ``example_robot_data.robots_loader`` of each arm. Named here, not
#: taken from its ``ROBOTS`` table, which maps "ur3" to the UR5's loader (20.99 kg instead
#: of the UR3's 10.63 kg): a name loads that robot or nothing.
EXAMPLE_LOADERS: dict[str, str] = {
    "panda": "PandaLoader",
    "ur3": "UR3Loader",
    "ur5": "UR5Loader",
    "ur10": "UR10Loader",
    "xarm7": "xArm7Loader",
    "talos_arm": "TalosArmLoader",
}
#: Robots built into dynscale.
BUILTIN_ROBOTS = ("planar_2r",)
