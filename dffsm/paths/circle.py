"""A circle at a constant angular rate: the paper's path."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..params import MAX_LENGTH, MAX_RATE, param
from .base import Path, vector

__all__ = ["CirclePath"]


@dataclass(frozen=True)
class CirclePath(Path):
    """``x = center + radius (sin(w t + phase) u + cos(w t + phase) v)``.

    With the default axes this is the paper's form
    ``x = r sin(w t) + c_x, y = r cos(w t) + c_y``.

    Attributes:
        center: Circle centre [m].
        radius: Radius [m].
        omega: Angular rate w [rad/s].
        phase: Phase [rad].
        u: First in-plane unit axis (multiplies the sine).
        v: Second in-plane unit axis (multiplies the cosine).
    """

    center: tuple[float, ...] = param(unit="m", bound=MAX_LENGTH)
    radius: float = param(unit="m", bound=MAX_LENGTH)
    omega: float = param(unit="rad/s", bound=MAX_RATE)
    phase: float = param(0.0, unit="rad", bound=MAX_RATE)
    u: tuple[float, ...] | None = param(None, bound=MAX_LENGTH)
    v: tuple[float, ...] | None = param(None, bound=MAX_LENGTH)

    @property
    def dim(self) -> int:  # type: ignore[override]
        """2 (planar) or 3 (spatial): as many coordinates as ``center`` has."""
        return len(self.center)

    def __post_init__(self) -> None:
        """Check the sizes, cache the centre and axes as arrays (evaluated every tick)."""
        d = self.dim
        if d not in (2, 3):
            raise ValueError(f"center has {d} coordinates; give 2 (planar) or 3 (spatial) [m]")
        u = vector(self.u) if self.u is not None else np.eye(d)[0]
        v = vector(self.v) if self.v is not None else np.eye(d)[1]
        if u.shape != (d,) or v.shape != (d,):
            raise ValueError(f"circle axes u, v must have {d} components like the centre")
        super().__post_init__()
        object.__setattr__(self, "_arrays", (vector(self.center), u, v))

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The point at angle ``omega t + phase``: velocity tangent, acceleration centripetal."""
        center, u, v = self._arrays  # type: ignore[attr-defined]
        a = self.omega * t + self.phase
        s, c = math.sin(a), math.cos(a)
        r, w = self.radius, self.omega
        x = center + r * (s * u + c * v)
        xd = r * w * (c * u - s * v)
        xdd = -r * w * w * (s * u + c * v)
        return x, xd, xdd

    def evaluate_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The closed form on the whole array, not the base class's loop of :meth:`evaluate`."""
        center, u, v = self._arrays  # type: ignore[attr-defined]
        a = self.omega * np.asarray(t, dtype=float) + self.phase
        s, c = np.sin(a)[:, None], np.cos(a)[:, None]
        r, w = self.radius, self.omega
        return (
            center + r * (s * u + c * v),
            r * w * (c * u - s * v),
            -r * w * w * (s * u + c * v),
        )
