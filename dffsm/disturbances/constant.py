"""A constant joint torque."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..params import MAX_TORQUE, param
from .base import Disturbance

__all__ = ["ConstantDisturbance"]


@dataclass(frozen=True)
class ConstantDisturbance(Disturbance):
    """A torque per joint that never changes: a bias for an observer to learn.

    Attributes:
        value: Torque per joint [N m].
    """

    #: The field ``disturbance.scale`` multiplies in a sweep.
    amplitude_field: ClassVar[str] = "value"

    value: tuple[float, ...] = param(unit="N m", bound=MAX_TORQUE)

    def __post_init__(self) -> None:
        """Only the bound [N m]: the torques' count is checked against the robot's later."""
        super().__post_init__()

    def evaluate(self, t: float) -> np.ndarray:
        """``value`` at any ``t`` [N m], a new array each call."""
        return np.asarray(self.value, dtype=float)
