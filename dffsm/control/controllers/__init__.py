"""Task-space controllers for free-floating dual-arm robots, behind one base class."""

from .adsc import AdscController, AdscGains
from .base import Controller
from .ct_pd import ComputedTorqueGains, ComputedTorquePD

__all__ = [
    "AdscController",
    "AdscGains",
    "ComputedTorqueGains",
    "ComputedTorquePD",
    "Controller",
]
