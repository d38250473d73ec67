"""A constant joint torque."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..params import MAX_TORQUE, check_bounded
from .base import Disturbance

__all__ = ["ConstantDisturbance"]


@dataclass(frozen=True)
class ConstantDisturbance(Disturbance):
    """A constant torque.

    Attributes:
        value: Torque per joint [N m].
    """

    value: tuple[float, ...]

    def __post_init__(self) -> None:
        """Check the torques."""
        check_bounded("value", self.value, MAX_TORQUE, "N m")

    def evaluate(self, t: float) -> np.ndarray:
        """See :meth:`Disturbance.evaluate`."""
        return np.asarray(self.value, dtype=float)
