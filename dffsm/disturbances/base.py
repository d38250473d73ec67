"""What every joint disturbance is: a torque ``d(t)`` [N m] in closed form.

A disturbance is added to the plant's joint torques; it is evaluated at the
RK4 stage times, not only at control ticks. The scenario's ``[disturbance]``
table names its type (:data:`dffsm.registry.DISTURBANCES`) and gives its fields.
"""

from __future__ import annotations

import numpy as np

__all__ = ["Disturbance"]


class Disturbance:
    """A joint torque disturbance ``d(t)`` [N m]."""

    def evaluate(self, t: float) -> np.ndarray:
        """Disturbance at time ``t``.

        Args:
            t: Time [s].

        Returns:
            ``d(t)`` (n) [N m].
        """
        raise NotImplementedError

    def evaluate_many(self, t: np.ndarray) -> np.ndarray:
        """:meth:`evaluate` at many times at once.

        Args:
            t: Times (N) [s].

        Returns:
            ``d`` (N, n) [N m].
        """
        return np.array([self.evaluate(float(tk)) for tk in t])
