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
from .exceptions import (  # noqa: F401 - public names, listed in _EAGER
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
    from .control import Controller, Observer  # noqa: F401
    from .control.compiled import CompiledController, CompiledForm  # noqa: F401
    from .model.description import ArmMount, compose_robot, example_robot_data_dir  # noqa: F401
    from .model.reduced import ReducedDynamics  # noqa: F401
    from .model.robot import BUILTIN_ROBOTS, Body, FreeFloatingRobot, load_robot, robot_from_urdf  # noqa: F401
    from .playback import viz  # noqa: F401
    from .results import Result, ResultError, load_result  # noqa: F401
    from .scenario import Scenario, ScenarioError, load_scenario  # noqa: F401
    from .simulation.runner import SimulationDiverged, simulate  # noqa: F401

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

#: The errors, imported at once (they are the cheap base of everything).
_EAGER = (
    "DffsmError",
    "InertiaError",
    "InvalidOptionError",
    "InvalidParameterError",
    "RobotDescriptionError",
    "ShapeError",
    "UnknownNameError",
    "UnsupportedJointError",
    "UnsupportedRunError",
    "XacroArgumentError",
)
__all__ = sorted({*_EAGER, *_LAZY, *_LAZY_MODULES, "__version__"})
