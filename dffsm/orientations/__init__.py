"""Desired end-effector orientations for pose tasks, one module per type.

A path's ``[paths.orientation]`` table names its type
(:data:`dffsm.registry.ORIENTATIONS`); each type is a frozen dataclass of its
parameters whose ``evaluate(t)`` gives the desired orientation as a rotation
vector (spatial) or a yaw (planar), with the world angular velocity and
acceleration (docs/math.md section 11).
"""

from .base import Orientation
from .fixed import FixedOrientation
from .spin import SpinOrientation
from .waypoints import WaypointOrientation

__all__ = ["FixedOrientation", "Orientation", "SpinOrientation", "WaypointOrientation"]
