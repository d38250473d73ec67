"""Desired end-effector paths, one module per type, and the stacked task reference.

Each path type is a frozen dataclass of its parameters with a closed-form
``evaluate(t) -> (x, x_dot, x_ddot)``; the scenario's ``[[paths]]`` tables name
them by their registry name (:data:`dffsm.registry.PATHS`).
"""

from .base import Path
from .circle import CirclePath
from .constant import ConstantPath
from .line import LinePath
from .minimum_jerk import MinimumJerkPath
from .reference import TaskReference
from .sinusoid import SinusoidPath

__all__ = [
    "CirclePath",
    "ConstantPath",
    "LinePath",
    "MinimumJerkPath",
    "Path",
    "SinusoidPath",
    "TaskReference",
]
