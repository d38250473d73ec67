"""Task-space controllers for free-floating dual-arm robots, behind one base class.

The members are imported on first use: :mod:`dffsm.control.compiled` needs
:class:`Controller` (from ``.base``) while the built-ins need the compiled
form, so importing them all here would be a cycle.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..._lazy import lazy_getattr

if TYPE_CHECKING:
    from .adsc import AdscController, AdscGains
    from .base import Controller
    from .ct_pd import ComputedTorqueGains, ComputedTorquePD

_LAZY = {
    "AdscController": ".adsc",
    "AdscGains": ".adsc",
    "ComputedTorqueGains": ".ct_pd",
    "ComputedTorquePD": ".ct_pd",
    "Controller": ".base",
}

__all__ = [
    "AdscController",
    "AdscGains",
    "ComputedTorqueGains",
    "ComputedTorquePD",
    "Controller",
]


__getattr__ = lazy_getattr(__name__, _LAZY, globals())
