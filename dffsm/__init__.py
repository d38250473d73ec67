"""dffsm: dual-arm free-floating space manipulators on Pinocchio.

Load a robot with :func:`load_robot`; its :meth:`~FreeFloatingRobot.reduced_dynamics`
gives the base-eliminated model that the controllers and observers use.
:func:`simulate` runs a scenario (:func:`load_scenario`) in closed loop.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

# _cache first: it points numba's disk cache at a folder per version of the sources (it
# sets the environment only, so numba itself is imported by the first module that needs it)
from . import _cache  # noqa: F401 - _cache configures numba when imported
from ._lazy import lazy_getattr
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

if TYPE_CHECKING:
    from .control import Controller, Observer
    from .control.compiled import CompiledController, CompiledForm
    from .model.description import ArmMount, compose_robot, example_robot_data_dir
    from .model.reduced import ReducedDynamics
    from .model.robot import BUILTIN_ROBOTS, Body, FreeFloatingRobot, load_robot, robot_from_urdf
    from .playback import viz
    from .results import Result, ResultError, load_result
    from .scenario import Scenario, ScenarioError, load_scenario
    from .simulation.runner import SimulationDiverged, simulate

# Public name -> the module that defines it, imported on first use: `import dffsm` stays
# cheap (no numba, scipy or Pinocchio), and a command pays only for what it touches.
_LAZY = {
    "Controller": ".control",
    "Observer": ".control",
    "CompiledController": ".control.compiled",
    "CompiledForm": ".control.compiled",
    "ArmMount": ".model.description",
    "compose_robot": ".model.description",
    "example_robot_data_dir": ".model.description",
    "ReducedDynamics": ".model.reduced",
    "BUILTIN_ROBOTS": ".model.robot",
    "Body": ".model.robot",
    "FreeFloatingRobot": ".model.robot",
    "load_robot": ".model.robot",
    "robot_from_urdf": ".model.robot",
    "Result": ".results",
    "ResultError": ".results",
    "load_result": ".results",
    "Scenario": ".scenario",
    "ScenarioError": ".scenario",
    "load_scenario": ".scenario",
    "SimulationDiverged": ".simulation.runner",
    "simulate": ".simulation.runner",
}
#: Attribute -> module, for modules reachable as attributes (``dffsm.viz.show(result)``).
_LAZY_MODULES = {"viz": ".playback.viz"}


__getattr__ = lazy_getattr(__name__, _LAZY, globals(), _LAZY_MODULES)


def __dir__() -> list[str]:
    """The module's names, the lazy ones included."""
    return sorted({*globals(), *_LAZY, *_LAZY_MODULES})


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
    "viz",
]
