"""Holding one orientation."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..params import MAX_RATE, param
from .base import Orientation, rotation

__all__ = ["FixedOrientation"]


@dataclass(frozen=True)
class FixedOrientation(Orientation):
    """The tool held at one orientation: zero desired angular velocity and acceleration.

    Give exactly one of the three.

    Attributes:
        rpy: Roll, pitch, yaw [rad] (``R = Rz(yaw) Ry(pitch) Rx(roll)``, world axes).
        quaternion: Unit quaternion ``(w, x, y, z)`` [-].
        yaw: The yaw [rad], for a planar robot.
    """

    rpy: tuple[float, ...] | None = param(None, unit="rad", bound=MAX_RATE)
    quaternion: tuple[float, ...] | None = param(None, unit="-", bound=2.0)
    yaw: float | None = param(None, unit="rad", bound=MAX_RATE)

    def __post_init__(self) -> None:
        """Check the bounds and that one well-formed rotation is given; keep it."""
        super().__post_init__()
        r = rotation(("rpy", "quaternion", "yaw"), self.rpy, self.quaternion, self.yaw)
        object.__setattr__(self, "_o", _as_coordinates(r))

    @property
    def rows(self) -> int:
        """3 (spatial) or 1 (a yaw)."""
        return 1 if self.yaw is not None else 3

    def evaluate_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The constant orientation at every time, zero rates."""
        z = np.zeros((len(t), self.rows))
        return np.repeat(self._o[None], len(t), 0), z, z.copy()  # type: ignore[attr-defined]


def _as_coordinates(r: np.ndarray | float) -> np.ndarray:
    """A rotation as its task coordinates: the yaw, or the rotation vector ``log(R)``."""
    if isinstance(r, float):
        return np.array([r])
    from ..numerics.so3 import rotation_vectors

    return np.asarray(rotation_vectors(np.ascontiguousarray(r).reshape(1, 9))[0])
