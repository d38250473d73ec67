"""What every joint disturbance is: a torque ``d(t)`` [N m] in closed form.

A disturbance is added to the plant's joint torques; it is evaluated at the
RK4 stage times, not only at control ticks. The scenario's ``[disturbance]``
table names its type (:data:`dffsm.registry.DISTURBANCES`) and gives its fields.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..params import Params, build_table

__all__ = ["Disturbance"]


class Disturbance(Params):
    """A joint torque disturbance ``d(t)`` [N m].

    A disturbance type is a frozen dataclass of its parameters, read from the
    ``[disturbance]`` table by :meth:`from_table`.
    """

    @classmethod
    def from_table(
        cls, table: Mapping[str, Any], where: str, n: int | None, seed: int
    ) -> Disturbance:
        """The disturbance a scenario's table describes.

        Args:
            table: The table's keys, without ``type``.
            where: The table, for messages.
            n: The robot's joints (None while the scenario is read, before the robot is).
            seed: The run's seed.

        Returns:
            The disturbance.

        Raises:
            ScenarioError: For an unknown key or a bad value.
        """
        return build_table(cls, table, where)

    def evaluate(self, t: float) -> np.ndarray:
        """The torque on each joint at time ``t``, an RK4 stage's as well as a tick's.

        Args:
            t: Time [s].

        Returns:
            ``d(t)`` (n) [N m].
        """
        raise NotImplementedError

    def evaluate_many(self, t: np.ndarray) -> np.ndarray:
        """:meth:`evaluate` at each time in turn; a subclass may replace it by its closed form.

        Args:
            t: Times (N) [s].

        Returns:
            ``d`` (N, n) [N m].
        """
        return np.array([self.evaluate(float(tk)) for tk in t])
