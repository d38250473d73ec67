"""Holding a point."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..params import MAX_LENGTH, param
from .base import Path, same_dim, vector

__all__ = ["ConstantPath"]


@dataclass(frozen=True)
class ConstantPath(Path):
    """Hold a point.

    Attributes:
        point: The point [m].
    """

    point: tuple[float, ...] = param(unit="m", bound=MAX_LENGTH)

    def __post_init__(self) -> None:
        """Check the point."""
        same_dim(("point",), self.point)
        super().__post_init__()

    @property
    def dim(self) -> int:  # type: ignore[override]
        """Dimension of the point."""
        return len(self.point)

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """See :meth:`Path.evaluate`."""
        z = np.zeros(self.dim)
        return vector(self.point), z, z.copy()

    def evaluate_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """See :meth:`Path.evaluate_many`."""
        z = np.zeros((len(t), self.dim))
        return np.repeat(vector(self.point)[None], len(t), 0), z, z.copy()
