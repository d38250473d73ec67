"""The interface every disturbance observer implements, built-in or a user's plug-in.

A plug-in is a subclass of :class:`Observer` named in a scenario as
``[control] observer = "path/to/file.py:Class"`` (or ``"package.module:Class"``),
made as ``Class(robot, reference, period, **params)`` with the keys of the
scenario's ``[observer_params]`` table.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

if TYPE_CHECKING:
    from ..compiled import CompiledForm

__all__ = ["Observer"]


class Observer(ABC):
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

    def state(self) -> dict[str, Any]:
        """The internal state by name, for a loop that runs the step elsewhere (compiled).

        Returns:
            Name -> array; empty if there is none to hand over.
        """
        return {}

    def set_state(self, state: dict[str, Any]) -> None:  # noqa: B027 - optional hook
        """Take back a state of the form :meth:`state` returns.

        Args:
            state: Name -> array.
        """

    def compiled(self) -> CompiledForm | None:
        """The compiled form of the step for this run, or None (the object loop runs it).

        Define it, with :meth:`set_compiled_state`, to run on the fused loop; the
        signature of the step and the data it gets are in :mod:`dffsm.control.compiled`.
        A subclass that overrides the step but not this is run on the object loop.

        Returns:
            The form, or None.

        Raises:
            UnsupportedRunError: To say why there is none for this run (the reason
                goes to ``summary.json``'s ``loop``).
        """
        return None

    def set_compiled_state(self, state: np.ndarray) -> None:  # noqa: B027 - optional hook
        """Take back the state vector of :meth:`compiled` after a fused run.

        Args:
            state: The compiled step's state at the end of the run.
        """
