"""The interface every controller implements, built-in or a user's plug-in.

A plug-in is a subclass of :class:`Controller` in a file of one's own, named
in a scenario as ``controller = "path/to/file.py:Class"`` (relative to the
scenario file) or ``"package.module:Class"``. It is made as
``Class(robot, reference, period, **params)`` with the keys of the
scenario's ``[controller_params]`` table, then :meth:`~Controller.reset` on
the first reading and :meth:`~Controller.step` at every tick. See
``docs/architecture.md`` and ``examples/``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np

from ...measurement import Measurement
from ..hooks import CompiledHooks

__all__ = ["Controller"]


class Controller(CompiledHooks, ABC):
    """Maps measurements to joint torques; it never touches the plant's model.

    Attributes:
        robot: The controller's nominal :class:`~dffsm.model.robot.FreeFloatingRobot`.
        h: The control period [s].
    """

    #: Registry name (``"adsc-smdo"``, ``"ct-pd"``, ...), or the plug-in's spec.
    name: str = ""
    #: The scenario table whose keys are the constructor's keyword parameters.
    params_table: ClassVar[str] = "controller_params"
    #: Whether the controller takes a disturbance observer (``observer=`` keyword).
    uses_observer: ClassVar[bool] = False

    robot: Any
    h: float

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
