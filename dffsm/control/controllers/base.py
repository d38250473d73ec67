"""The interface every controller implements."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from ...measurement import Measurement

__all__ = ["Controller"]


class Controller(ABC):
    """Maps measurements to joint torques; it never touches the plant's model."""

    #: Registry name (``"adsc-smdo"``, ``"ct-pd"``, ...).
    name: str = ""

    @abstractmethod
    def reset(self, measurement: Measurement) -> None:
        """Initialise the internal state from the first measurement.

        Args:
            measurement: Readings at the start.
        """

    @abstractmethod
    def step(self, t: float, measurement: Measurement) -> np.ndarray:
        """Torques to apply over the next control period.

        Args:
            t: Time [s].
            measurement: Readings at ``t``.

        Returns:
            Joint torques (n) [N m].
        """

    def applied(self, tau: np.ndarray) -> None:  # noqa: B027 - optional hook
        """Told the torque actually applied (after saturation), for internal models.

        Args:
            tau: Applied torques (n) [N m].
        """

    @property
    def delta_hat(self) -> np.ndarray | None:
        """Disturbance estimate used in the last step [N m], if any."""
        return None

    @property
    def theta_hat(self) -> np.ndarray | None:
        """Kinematic parameter estimate [m], if any."""
        return None
