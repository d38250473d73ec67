"""What every desired path is: positions, velocities and accelerations in closed form.

A path gives one end effector's desired position [m], velocity [m/s] and
acceleration [m/s^2] at any time, as a frozen dataclass of its parameters; the
scenario's ``[[paths]]`` table names its type (:data:`dffsm.registry.PATHS`)
and gives its fields. The bounds of the fields are those of :mod:`dffsm.params`.
"""

from __future__ import annotations

import numpy as np

from ..params import Params

__all__ = ["Path", "same_dim", "vector"]


class Path(Params):
    """A desired end-effector path ``x_d(t)``."""

    dim: int

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position [m], velocity [m/s] and acceleration [m/s^2] at time ``t`` [s].

        Args:
            t: Time [s].

        Returns:
            ``(x, x_dot, x_ddot)``, each of length :attr:`dim`.
        """
        raise NotImplementedError

    def evaluate_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`evaluate` at each time in turn; a subclass may replace it by its closed form.

        Args:
            t: Times (N) [s].

        Returns:
            ``(x, x_dot, x_ddot)``, each (N, :attr:`dim`).
        """
        rows = [self.evaluate(float(tk)) for tk in t]
        return tuple(np.array([r[i] for r in rows]).reshape(len(t), self.dim) for i in range(3))  # type: ignore[return-value]


def vector(values: tuple[float, ...]) -> np.ndarray:
    """A field as an array: fields are tuples, so that a path stays frozen and hashable."""
    return np.asarray(values, dtype=float)


def same_dim(names: tuple[str, ...], *values: tuple[float, ...]) -> None:
    """Points and vectors of one path: 2 (planar) or 3 (spatial) coordinates, all alike."""
    d = len(values[0])
    if d not in (2, 3):
        raise ValueError(f"{names[0]} has {d} coordinates; give 2 (planar) or 3 (spatial) [m]")
    for name, v in zip(names[1:], values[1:], strict=True):
        if len(v) != d:
            raise ValueError(f"{name} has {len(v)} coordinates, {names[0]} {d}; give {d}")
