"""Task-space controllers for free-floating dual-arm robots, behind one base class.

The members are imported on first use: :mod:`dffsm.control.compiled` needs
:class:`Controller` (from ``.base``) while the built-ins need the compiled
form, so importing them all here would be a cycle.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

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


def __getattr__(name: str) -> Any:
    """Import a public name's module on first use (PEP 562)."""
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(_LAZY[name], __name__), name)
    globals()[name] = value
    return value
