"""The interface every disturbance observer implements, built-in or a user's plug-in.

Built-ins and plug-ins are made alike: ``Class(robot, reference, period,
**params)`` with the keys of the class's own scenario table (:attr:`Observer.params_table`;
a plug-in's is ``[observer_params]``), read into :attr:`Observer.Params` when the
class declares that dataclass. A plug-in is named in a scenario as
``[control] observer = "path/to/file.py:Class"`` (or ``"package.module:Class"``).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np

from ... import registry
from ..hooks import CompiledHooks
from ..stability import StabilityFigure, StabilitySample

__all__ = ["Observer"]


class Observer(CompiledHooks, ABC):
    """Estimates ``delta`` in ``M0* ddq + C0* dq = tau + delta`` from joint rates."""

    #: The scenario table whose keys are the constructor's keyword parameters.
    params_table: ClassVar[str] = registry.OBSERVERS.plugin_table
    #: The dataclass those keys are read into (None: any keywords the constructor takes).
    Params: ClassVar[type | None] = None

    @abstractmethod
    def reset(self, dq: np.ndarray) -> None:
        """Start from the joint rates at the first tick.

        Args:
            dq: Joint rates (n) [rad/s].
        """

    def stability(self, sample: StabilitySample) -> list[StabilityFigure]:
        """The per-tick factors of this observer's loops (``dffsm check``); none by default.

        Args:
            sample: The inertias and speeds along the scenario's paths, and the period.

        Returns:
            The figures.
        """
        return []

    @property
    @abstractmethod
    def estimate(self) -> np.ndarray:
        """Current estimate ``delta_hat`` (n) [N m]."""

    @abstractmethod
    def advance(
        self, dq: np.ndarray, M0: np.ndarray, C0: np.ndarray, tau: np.ndarray, h: float
    ) -> None:
        """Integrate over one period, driven by the torque applied (after saturation, not before).

        Args:
            dq: Joint rates at the tick (n) [rad/s].
            M0: Nominal reduced inertia at the tick (n x n).
            C0: Nominal reduced Coriolis matrix at the tick (n x n).
            tau: Torque applied over the period (n) [N m].
            h: Period [s].
        """
