"""Task-space controllers for free-floating dual-arm robots, behind one base class.

The members are imported on first use, so the interface (``.base``) costs no
numba, and :mod:`dffsm.control.compiled`, which the members build on, can
import it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..._lazy import lazy_getattr

if TYPE_CHECKING:
    from .adsc import AdscController, AdscGains  # noqa: F401 - for type checkers
    from .base import Controller  # noqa: F401 - for type checkers
    from .ct_pd import ComputedTorqueGains, ComputedTorquePD  # noqa: F401 - for type checkers

_LAZY = {
    "AdscController": ".adsc",
    "AdscGains": ".adsc",
    "ComputedTorqueGains": ".ct_pd",
    "ComputedTorquePD": ".ct_pd",
    "Controller": ".base",
}

__all__ = sorted(_LAZY)


__getattr__ = lazy_getattr(__name__, _LAZY, globals())
