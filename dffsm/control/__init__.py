"""Control: controllers, disturbance observers and adaptive laws, registered by name.

Each family has an interface (:class:`Controller`, :class:`Observer`) and
built-in members, one module each, under :mod:`~dffsm.control.controllers`
and :mod:`~dffsm.control.observers`. The names below are imported on first
use, so that reading the interfaces does not pull in numba.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_getattr

if TYPE_CHECKING:
    from .controllers import (  # noqa: F401 - for type checkers
        AdscController,
        AdscGains,
        ComputedTorqueGains,
        ComputedTorquePD,
        Controller,
    )
    from .observers import (  # noqa: F401 - for type checkers
        Observer,
        SlidingModeObserver,
        SmdoGains,
        coriolis_bound,
    )

_LAZY = {
    "AdscController": ".controllers",
    "AdscGains": ".controllers",
    "ComputedTorqueGains": ".controllers",
    "ComputedTorquePD": ".controllers",
    "Controller": ".controllers",
    "Observer": ".observers",
    "SlidingModeObserver": ".observers",
    "SmdoGains": ".observers",
    "coriolis_bound": ".observers",
}

__all__ = sorted(_LAZY)


__getattr__ = lazy_getattr(__name__, _LAZY, globals())
