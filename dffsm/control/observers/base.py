"""The interface every disturbance observer implements."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

__all__ = ["Observer"]


class Observer(ABC):
    """Estimates ``delta`` in ``M0* ddq + C0* dq = tau + delta`` from joint rates."""

    @abstractmethod
    def reset(self, dq: np.ndarray) -> None:
        """Start from the joint rates at the first tick.

        Args:
            dq: Joint rates (n) [rad/s].
        """

    @property
    @abstractmethod
    def estimate(self) -> np.ndarray:
        """Current estimate ``delta_hat`` (n) [N m]."""

    @abstractmethod
    def advance(
        self, dq: np.ndarray, M0: np.ndarray, C0: np.ndarray, tau: np.ndarray, h: float
    ) -> None:
        """Advance the observer over one control period.

        Args:
            dq: Joint rates at the tick (n) [rad/s].
            M0: Nominal reduced inertia at the tick (n x n).
            C0: Nominal reduced Coriolis matrix at the tick (n x n).
            tau: Torque applied over the period (n) [N m].
            h: Period [s].
        """
