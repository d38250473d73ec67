"""Control: controllers, disturbance observers and adaptive laws, registered by name.

Each family has an interface (:class:`Controller`, :class:`Observer`) and
built-in members, one module each, under :mod:`~dffsm.control.controllers`
and :mod:`~dffsm.control.observers`.
"""

from .controllers import (
    AdscController,
    AdscGains,
    ComputedTorqueGains,
    ComputedTorquePD,
    Controller,
)
from .observers import Observer, SlidingModeObserver, SmdoGains, coriolis_bound

__all__ = [
    "AdscController",
    "AdscGains",
    "ComputedTorqueGains",
    "ComputedTorquePD",
    "Controller",
    "Observer",
    "SlidingModeObserver",
    "SmdoGains",
    "coriolis_bound",
]
