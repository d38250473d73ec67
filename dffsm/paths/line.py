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
        """Check the start point and the velocity."""
        same_dim(("start", "velocity"), self.start, self.velocity)
        super().__post_init__()

    @property
    def dim(self) -> int:  # type: ignore[override]
        """Dimension of the start point."""
        return len(self.start)

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """See :meth:`Path.evaluate`."""
        vel = vector(self.velocity)
        return vector(self.start) + vel * t, vel, np.zeros(self.dim)

    def evaluate_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """See :meth:`Path.evaluate_many`."""
        t = np.asarray(t, dtype=float)[:, None]
        vel = vector(self.velocity)
        return (
            vector(self.start) + vel * t,
            np.repeat(vel[None], len(t), 0),
            np.zeros((len(t), self.dim)),
        )
