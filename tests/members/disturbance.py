"""A torque step: zero, then ``value`` from ``t0`` on."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from dffsm.disturbances.base import Disturbance
from dffsm.params import MAX_TIME, MAX_TORQUE, Params, param


@dataclass(frozen=True)
class StepDisturbance(Disturbance, Params):
    """A step.

    Attributes:
        value: Torque per joint after the step [N m].
        t0: Time of the step [s].
    """

    amplitude_field: ClassVar[str] = "value"

    value: tuple[float, ...] = param(unit="N m", bound=MAX_TORQUE)
    t0: float = param(0.1, unit="s", low=0.0, high=MAX_TIME)

    def evaluate(self, t: float) -> np.ndarray:
        return np.asarray(self.value, dtype=float) * (t >= self.t0)
