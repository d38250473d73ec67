"""The desired task: one path per end effector, stacked in task order.

For a pose task each end effector's rows are its position, then its
orientation (a rotation vector, or a yaw when planar: docs/math.md section 11),
whose rates are the world angular velocity and acceleration.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .base import Path

__all__ = ["TaskReference"]


@dataclass(frozen=True)
class TaskReference:
    """The desired task: one path per end effector, stacked in task order.

    Attributes:
        paths: One path per end effector.
        orientations: One :class:`~dffsm.orientations.Orientation` per end effector
            for a pose task; empty for a position task.
    """

    paths: tuple[Path, ...]
    orientations: tuple[Any, ...] = ()

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Stacked ``(x_d, x_d_dot, x_d_ddot)`` at time ``t`` [m, m/s, m/s^2].

        Args:
            t: Time [s].

        Returns:
            Three arrays of length m (shared with the next call at the same ``t``:
            do not modify them).
        """
        table = self.__dict__.get("_table")
        if table is not None:
            k = table[0].get(t)
            if k is not None:
                return table[1][k], table[2][k], table[3][k]
        cached = self.__dict__.get("_cache")
        if cached is not None and cached[0] == t:
            return cached[1]
        parts = [p.evaluate(t) for p in self.paths]
        if self.orientations:
            turns = [o.evaluate(t) for o in self.orientations]
            parts = [_joined(a, b, 0) for a, b in zip(parts, turns, strict=True)]
        out = (
            np.concatenate([p[0] for p in parts]),
            np.concatenate([p[1] for p in parts]),
            np.concatenate([p[2] for p in parts]),
        )
        # the controller and the logger both ask for the same tick
        object.__setattr__(self, "_cache", (t, out))
        return out

    def evaluate_many(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Stacked ``(x_d, x_d_dot, x_d_ddot)`` at many times, one row per time.

        Args:
            times: Times [s].

        Returns:
            Three arrays of shape (len(times), m) [m, m/s, m/s^2; rad, rad/s, rad/s^2].
        """
        parts = [p.evaluate_many(times) for p in self.paths]
        if self.orientations:
            turns = [o.evaluate_many(times) for o in self.orientations]
            parts = [_joined(a, b, 1) for a, b in zip(parts, turns, strict=True)]
        x, xd, xdd = (np.concatenate([p[i] for p in parts], axis=1) for i in range(3))
        return x, xd, xdd

    def tabulate(self, times: np.ndarray) -> None:
        """Evaluate at all ``times`` at once, for later :meth:`evaluate` calls.

        Calls at exactly those times read the table: a closed-loop run knows its
        ticks in advance.

        Args:
            times: Tick times [s].
        """
        x, xd, xdd = self.evaluate_many(times)
        index = {float(tk): k for k, tk in enumerate(times)}
        object.__setattr__(self, "_table", (index, x, xd, xdd))


def _joined(position: Any, orientation: Any, axis: int) -> tuple[Any, Any, Any]:
    """One end effector's rows: its position's, then its orientation's, for each of the three."""
    x, xd, xdd = (np.concatenate((position[i], orientation[i]), axis=axis) for i in range(3))
    return x, xd, xdd
