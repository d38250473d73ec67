"""An observer in NumPy with a table of its own: a low-pass estimate of ``M0 ddq + C0 dq - tau``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from dffsm.control.observers.base import Observer
from dffsm.params import Params, param


@dataclass(frozen=True)
class LowPassGains(Params):
    """Gains of the low-pass observer (``[low_pass]``).

    Attributes:
        tau_f: Filter time constant [s].
    """

    table = "low_pass"

    tau_f: float = param(0.05, unit="s", low=0.0, above=True)


class LowPassObserver(Observer):
    """Filters the disturbance the reduced model sees from two rate readings."""

    params_table = "low_pass"
    Params = LowPassGains

    def __init__(self, robot: Any, reference: Any, period: float, **gains: Any) -> None:
        self.gains = LowPassGains(**gains)
        self.n = robot.n
        self._dq: np.ndarray | None = None
        self._estimate = np.zeros(self.n)

    def reset(self, dq: np.ndarray) -> None:
        self._dq = np.array(dq, dtype=float)
        self._estimate = np.zeros(self.n)

    @property
    def estimate(self) -> np.ndarray:
        return self._estimate

    def advance(self, dq, M0, C0, tau, h) -> None:  # type: ignore[no-untyped-def]
        ddq = (np.asarray(dq) - self._dq) / h if self._dq is not None else np.zeros(self.n)
        raw = M0 @ ddq + C0 @ dq - tau
        self._estimate = self._estimate + h / self.gains.tau_f * (raw - self._estimate)
        self._dq = np.array(dq, dtype=float)
