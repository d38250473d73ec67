"""The interface every disturbance observer implements, built-in or a user's plug-in.

A plug-in is a subclass of :class:`Observer` named in a scenario as
``[control] observer = "path/to/file.py:Class"`` (or ``"package.module:Class"``),
made as ``Class(robot, reference, period, **params)`` with the keys of the
scenario's ``[observer_params]`` table.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np

from ..hooks import CompiledHooks

__all__ = ["Observer"]


class Observer(CompiledHooks, ABC):
    """Estimates ``delta`` in ``M0* ddq + C0* dq = tau + delta`` from joint rates."""

    #: The scenario table whose keys are the constructor's keyword parameters.
    params_table: ClassVar[str] = "observer_params"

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
