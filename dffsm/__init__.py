"""dffsm: dual-arm free-floating space manipulators on Pinocchio.

Load a robot with :func:`load_robot`; its :meth:`~FreeFloatingRobot.reduced_dynamics`
gives the base-eliminated model that the controllers and observers use.
:func:`simulate` runs a scenario (:func:`load_scenario`) in closed loop.
"""

from __future__ import annotations

# _cache first: it points numba's disk cache at a folder per version of the sources
from . import _cache, _compat  # noqa: F401 - _cache configures numba when imported
from .control import Controller, Observer
from .control.compiled import CompiledController, CompiledForm
from .exceptions import (
    DffsmError,
    InertiaError,
    InvalidOptionError,
    InvalidParameterError,
    RobotDescriptionError,
    ShapeError,
    UnknownNameError,
    UnsupportedJointError,
    UnsupportedRunError,
    XacroArgumentError,
)
from .model.description import ArmMount, compose_robot, example_robot_data_dir
from .model.reduced import ReducedDynamics
from .model.robot import BUILTIN_ROBOTS, Body, FreeFloatingRobot, load_robot, robot_from_urdf
from .results import Result, ResultError, load_result
from .scenario import Scenario, ScenarioError, load_scenario
from .simulation.runner import SimulationDiverged, simulate

# the module paths before the subpackage layout, as aliases that warn once
_compat.install()

__version__ = "0.1.0"

__all__ = [
    "BUILTIN_ROBOTS",
    "ArmMount",
    "Body",
    "CompiledController",
    "CompiledForm",
    "Controller",
    "DffsmError",
    "FreeFloatingRobot",
    "InertiaError",
    "InvalidOptionError",
    "InvalidParameterError",
    "Observer",
    "ReducedDynamics",
    "Result",
    "ResultError",
    "Scenario",
    "ScenarioError",
    "SimulationDiverged",
    "RobotDescriptionError",
    "ShapeError",
    "UnknownNameError",
    "UnsupportedJointError",
    "UnsupportedRunError",
    "XacroArgumentError",
    "__version__",
    "compose_robot",
    "example_robot_data_dir",
    "load_result",
    "load_robot",
    "load_scenario",
    "robot_from_urdf",
    "simulate",
]
