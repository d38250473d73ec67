"""A figure-eight path (a Lissajous curve of ratio 1:2) in the plane of its first two axes."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dffsm.params import MAX_LENGTH, MAX_RATE, Params, param
from dffsm.paths.base import Path


@dataclass(frozen=True)
class EightPath(Path, Params):
    """``x = c + r (sin(w t), sin(2 w t) / 2)``.

    Attributes:
        center: Centre [m].
        radius: Half-width [m].
        omega: Rate [rad/s].
    """

    center: tuple[float, ...] = param(unit="m", bound=MAX_LENGTH)
    radius: float = param(0.05, unit="m", low=0.0, high=MAX_LENGTH)
    omega: float = param(0.5, unit="rad/s", bound=MAX_RATE)

    @property
    def dim(self) -> int:  # type: ignore[override]
        return len(self.center)

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        w, r = self.omega, self.radius
        s1, c1, s2, c2 = math.sin(w * t), math.cos(w * t), math.sin(2 * w * t), math.cos(2 * w * t)
        x, xd, xdd = np.array(self.center, dtype=float), np.zeros(self.dim), np.zeros(self.dim)
        x[:2] += r * np.array([s1, 0.5 * s2])
        xd[:2] = r * w * np.array([c1, c2])
        xdd[:2] = -r * w * w * np.array([s1, 2.0 * s2])
        return x, xd, xdd
