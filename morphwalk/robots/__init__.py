"""Real robots: walk any MuJoCo model (MJCF) from a robot file (issue 11).

- :mod:`morphwalk.robots.file`: the robot file (TOML) and its validation;
- :mod:`morphwalk.robots.derive`: load the MJCF and derive the controller's parameters from the model;
- :mod:`morphwalk.robots.ik`: whole-body IK for any model (mink);
- :mod:`morphwalk.robots.physics`: the physics loop (estimation, stabilisation, IK, servos).

Built-in robot files: ``op3`` and ``t1`` (MuJoCo Menagerie, extra ``[robots]``) and ``humanoid``
(morphwalk's own). See ``docs/robots.md``.
"""

from .derive import LegJoint, Robot, load_robot
from .file import RobotFile, RobotFileError, builtin_robot_names, load_robot_file, loads_robot_file

__all__ = ["LegJoint", "Robot", "RobotFile", "RobotFileError", "builtin_robot_names", "load_robot",
           "load_robot_file", "loads_robot_file"]
