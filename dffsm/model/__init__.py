"""The model: robot descriptions, the base-eliminated dynamics and the kinematic parameters.

- :mod:`~dffsm.model.description`: URDF/xacro reading, arm composition;
- :mod:`~dffsm.model.robot`: :func:`load_robot` (and :class:`FreeFloatingRobot`, defined in
  :mod:`~dffsm.model.free_floating`);
- :mod:`~dffsm.model.reduced`: ``M*``, ``C*``, ``J_g`` by momentum reduction;
- :mod:`~dffsm.model.kinematics`: the virtual-manipulator parameters ``theta_k``, ``Y_k``;
- :mod:`~dffsm.model.identities`: the self-check residuals; :mod:`~dffsm.model.mjcf`: MJCF export.
"""

from .reduced import ReducedDynamics, ReducedModel
from .robot import BUILTIN_ROBOTS, Body, FreeFloatingRobot, load_robot, robot_from_urdf

__all__ = [
    "BUILTIN_ROBOTS",
    "Body",
    "FreeFloatingRobot",
    "ReducedDynamics",
    "ReducedModel",
    "load_robot",
    "robot_from_urdf",
]
