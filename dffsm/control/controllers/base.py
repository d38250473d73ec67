"""The interface every controller implements, built-in or a user's plug-in.

Built-ins and plug-ins are made alike: ``Class(robot, reference, period,
**params)`` with the keys of the class's own scenario table
(:attr:`Controller.params_table`; a plug-in's is ``[controller_params]``), read
into :attr:`Controller.Params` when the class declares that dataclass, then
:meth:`~Controller.reset` on the first reading and :meth:`~Controller.step` at
every tick. A plug-in is a subclass in a file of one's own, named in a scenario
as ``controller = "path/to/file.py:Class"`` (relative to the scenario file) or
``"package.module:Class"``. See ``docs/extending.md`` and ``examples/``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from ... import registry
from ...measurement import Measurement
from ...params import member_fields
from ..hooks import CompiledHooks
from ..stability import StabilityFigure, StabilitySample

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
    params_table: ClassVar[str] = registry.CONTROLLERS.plugin_table
    #: The dataclass those keys are read into (None: any keywords the constructor takes).
    Params: ClassVar[type | None] = None
    #: Whether the controller takes a disturbance observer (``observer=`` keyword).
    uses_observer: ClassVar[bool] = False
    #: Whether it tracks a pose task's orientation rows (docs/pose.md): the task error
    #: there is the log map (``tick.e``), not ``x - x_d``. A class that leaves this False
    #: is refused on a pose task rather than handed rotation vectors it would subtract.
    tracks_orientation: ClassVar[bool] = False

    robot: Any
    h: float

    @classmethod
    def gain_tables(cls, options: Mapping[str, Any]) -> tuple[str, ...]:
        """The scenario tables whose numbers this controller's behaviour depends on.

        The tuner varies their keys. By default: the class's own table and the
        tables of the members its ``Params`` name (an adaptive law's, say).

        Args:
            options: The registry entry's options for the name being tuned.

        Returns:
            The table names.
        """
        tables = [cls.params_table]
        if cls.Params is not None:
            for name, family in member_fields(cls.Params).items():
                default = getattr(cls.Params, name)
                member, _ = registry.resolve(family, default)
                table = getattr(member, "params_table", "")
                if table and table not in tables:
                    tables.append(table)
        return tuple(tables)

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

    def stability(self, sample: StabilitySample) -> list[StabilityFigure]:
        """The per-tick factors of this controller's loops on its robot (``dffsm check``).

        A plug-in overrides this to report its own (see :mod:`dffsm.control.stability`);
        by default a controller reports none. Its observer reports its own.

        Args:
            sample: The inertias and speeds along the scenario's paths, and the period.

        Returns:
            The figures.
        """
        return []

    @property
    def delta_hat(self) -> np.ndarray | None:
        """Disturbance estimate used in the last step [N m], if any."""
        return None

    @property
    def theta_hat(self) -> np.ndarray | None:
        """Kinematic parameter estimate [m], if any."""
        return None
