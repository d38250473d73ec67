"""Disturbance observers: estimate the lumped joint disturbance from the reduced model.

The members are imported on first use, so the interface (``.base``) costs no numba.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..._lazy import lazy_getattr

if TYPE_CHECKING:
    from .base import Observer  # noqa: F401 - for type checkers
    from .smdo import SlidingModeObserver, SmdoGains, coriolis_bound  # noqa: F401 - for type checkers

_LAZY = {
    "Observer": ".base",
    "SlidingModeObserver": ".smdo",
    "SmdoGains": ".smdo",
    "coriolis_bound": ".smdo",
}
__all__ = sorted(_LAZY)
__getattr__ = lazy_getattr(__name__, _LAZY, globals())
