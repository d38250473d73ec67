"""Disturbance observers: estimate the lumped joint disturbance from the reduced model."""

from .base import Observer
from .smdo import SlidingModeObserver, SmdoGains, coriolis_bound

__all__ = ["Observer", "SlidingModeObserver", "SmdoGains", "coriolis_bound"]
