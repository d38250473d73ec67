"""Joint torque disturbances ``d(t)`` [N m] added in the plant, one module per type.

The scenario's ``[disturbance]`` table names one by its registry name
(:data:`dffsm.registry.DISTURBANCES`).
"""

from .band_limited import BandLimitedDisturbance
from .base import Disturbance
from .constant import ConstantDisturbance
from .sinusoid import SinusoidalDisturbance

__all__ = [
    "BandLimitedDisturbance",
    "ConstantDisturbance",
    "Disturbance",
    "SinusoidalDisturbance",
]
