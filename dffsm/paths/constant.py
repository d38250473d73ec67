"""Holding a point."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..params import MAX_LENGTH, param
from .base import Path, same_dim, vector

__all__ = ["ConstantPath"]


@dataclass(frozen=True)
class ConstantPath(Path):
    """The end effector held at one point: zero desired velocity and acceleration throughout.

    Attributes:
        point: Where the end effector is held [m], 2 (planar) or 3 (spatial) coordinates.
    """

    point: tuple[float, ...] = param(unit="m", bound=MAX_LENGTH)

    def __post_init__(self) -> None:
        """Refuse a point of other than 2 or 3 coordinates, or one past its bound [m]."""
        same_dim(("point",), self.point)
        super().__post_init__()

    @property
    def dim(self) -> int:  # type: ignore[override]
        """2 (planar) or 3 (spatial): as many coordinates as ``point`` has."""
        return len(self.point)

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The point at any ``t``, with zero velocity and acceleration (new arrays each call)."""
        z = np.zeros(self.dim)
        return vector(self.point), z, z.copy()

    def evaluate_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The closed form on the whole array, not the base class's loop of :meth:`evaluate`."""
        z = np.zeros((len(t), self.dim))
        return np.repeat(vector(self.point)[None], len(t), 0), z, z.copy()
