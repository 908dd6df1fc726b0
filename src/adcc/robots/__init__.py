"""Robot models: a Pinocchio-backed :class:`Robot`, the built-in registry and a URDF loader."""

from adcc.robots.registry import ROBOTS, describe_robots, load_robot, load_urdf, robot_names
from adcc.robots.robot import Robot, scale_masses, task_rows

__all__ = ["ROBOTS", "Robot", "describe_robots", "load_robot", "load_urdf", "robot_names",
           "scale_masses", "task_rows"]  # fmt: skip
