"""A constant angular velocity about a world axis."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidParameterError
from ..params import MAX_RATE, param
from .base import Orientation, rotation, unit_vector

__all__ = ["SpinOrientation"]


@dataclass(frozen=True)
class SpinOrientation(Orientation):
    """``R_d(t) = exp(rate t [axis]^) R_0``: a turn at a constant rate about a fixed world axis.

    Give the start in one of the three forms; a planar robot gives ``start_yaw``
    and no axis (it turns about z).

    Attributes:
        rate: The angular rate about the axis [rad/s].
        start_rpy: ``R_0`` as roll, pitch, yaw [rad].
        start_quaternion: ``R_0`` as a unit quaternion ``(w, x, y, z)`` [-].
        start_yaw: The yaw at t = 0 [rad], planar.
        axis: The world axis of the turn (a unit vector, 3 numbers) [-]; spatial only.
    """

    rate: float = param(unit="rad/s", bound=MAX_RATE)
    start_rpy: tuple[float, ...] | None = param(None, unit="rad", bound=MAX_RATE)
    start_quaternion: tuple[float, ...] | None = param(None, unit="-", bound=2.0)
    start_yaw: float | None = param(None, unit="rad", bound=MAX_RATE)
    axis: tuple[float, ...] | None = param(None, unit="-", bound=2.0)

    def __post_init__(self) -> None:
        """Check the start and the axis (unit, world; none when planar)."""
        super().__post_init__()
        forms = ("start_rpy", "start_quaternion", "start_yaw")
        r0 = rotation(forms, self.start_rpy, self.start_quaternion, self.start_yaw)
        if isinstance(r0, float):
            if self.axis is not None:
                raise InvalidParameterError(
                    "axis", self.axis, "a planar yaw turns about z: leave the axis out"
                )
            object.__setattr__(self, "_start", (r0, None))
            return
        if self.axis is None:
            raise InvalidParameterError("axis", None, "give the world axis of the turn (3 numbers)")
        axis = unit_vector("axis", self.axis, 3, "axis vector")
        object.__setattr__(self, "_start", (r0, axis))

    @property
    def rows(self) -> int:
        """3 (spatial) or 1 (a yaw)."""
        return 1 if self.start_yaw is not None else 3

    def evaluate_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``log(exp(rate t a^) R_0)``; the angular velocity ``rate a``, no acceleration."""
        from ..numerics.so3 import rotation_matrices, rotation_vectors

        r0, axis = self._start  # type: ignore[attr-defined]
        t = np.asarray(t, dtype=float)
        z = np.zeros((len(t), self.rows))
        if axis is None:
            return (r0 + self.rate * t)[:, None], z + self.rate, z
        turn = rotation_matrices(np.ascontiguousarray((self.rate * t)[:, None] * axis))
        R = turn.reshape(-1, 3, 3) @ r0
        w = np.repeat((self.rate * axis)[None], len(t), 0)
        return rotation_vectors(np.ascontiguousarray(R.reshape(-1, 9))), w, z
