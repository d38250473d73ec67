"""A straight line at a constant velocity."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..params import MAX_LENGTH, param
from .base import Path, same_dim, vector

__all__ = ["LinePath"]


@dataclass(frozen=True)
class LinePath(Path):
    """Constant velocity from a start point: ``x = start + velocity t``.

    Attributes:
        start: Start point [m].
        velocity: Velocity [m/s].
    """

    start: tuple[float, ...] = param(unit="m", bound=MAX_LENGTH)
    velocity: tuple[float, ...] = param(unit="m/s", bound=MAX_LENGTH)

    def __post_init__(self) -> None:
        """Refuse a start point of other than 2 or 3 coordinates, or a velocity of another size."""
        same_dim(("start", "velocity"), self.start, self.velocity)
        super().__post_init__()

    @property
    def dim(self) -> int:  # type: ignore[override]
        """2 (planar) or 3 (spatial): as many coordinates as ``start`` has."""
        return len(self.start)

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``start + velocity t``, no acceleration; before ``t = 0`` the line runs backwards."""
        vel = vector(self.velocity)
        return vector(self.start) + vel * t, vel, np.zeros(self.dim)

    def evaluate_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The closed form on the whole array, not the base class's loop of :meth:`evaluate`."""
        t = np.asarray(t, dtype=float)[:, None]
        vel = vector(self.velocity)
        return (
            vector(self.start) + vel * t,
            np.repeat(vel[None], len(t), 0),
            np.zeros((len(t), self.dim)),
        )
