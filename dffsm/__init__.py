"""dffsm: dual-arm free-floating space manipulators on Pinocchio.

Load a robot with :func:`load_robot`; its :meth:`~FreeFloatingRobot.reduced_dynamics`
gives the base-eliminated model that the controllers and observers use.
"""

from __future__ import annotations

from .description import ArmMount, compose_robot, example_robot_data_dir
from .exceptions import (
    DffsmError,
    InertiaError,
    InvalidOptionError,
    InvalidParameterError,
    RobotDescriptionError,
    ShapeError,
    UnknownNameError,
    UnsupportedJointError,
    XacroArgumentError,
)
from .model import ReducedDynamics
from .robot import BUILTIN_ROBOTS, Body, FreeFloatingRobot, load_robot, robot_from_urdf

__version__ = "0.1.0"

__all__ = [
    "BUILTIN_ROBOTS",
    "ArmMount",
    "Body",
    "DffsmError",
    "FreeFloatingRobot",
    "InertiaError",
    "InvalidOptionError",
    "InvalidParameterError",
    "ReducedDynamics",
    "RobotDescriptionError",
    "ShapeError",
    "UnknownNameError",
    "UnsupportedJointError",
    "XacroArgumentError",
    "__version__",
    "compose_robot",
    "example_robot_data_dir",
    "load_robot",
    "robot_from_urdf",
]
