"""Minimum-jerk point-to-point motion, at rest at both ends."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..params import MAX_LENGTH, MAX_TIME, MIN_DURATION, param
from .base import Path, same_dim, vector

__all__ = ["MinimumJerkPath"]


@dataclass(frozen=True)
class MinimumJerkPath(Path):
    """Minimum-jerk point-to-point motion, at rest at both ends.

    Attributes:
        start: Start point [m].
        goal: Goal point [m].
        duration: Motion time [s]; the goal is held afterwards.
        t0: Start time [s].
    """

    start: tuple[float, ...] = param(unit="m", bound=MAX_LENGTH)
    goal: tuple[float, ...] = param(unit="m", bound=MAX_LENGTH)
    duration: float = param(unit="s", low=MIN_DURATION, high=MAX_TIME,
                            rule=f"give a motion time in [{MIN_DURATION:g}, {MAX_TIME:g}] s")
    t0: float = param(0.0, unit="s", bound=MAX_TIME)

    def __post_init__(self) -> None:
        """Check the points and the times (the closed form divides by the duration squared)."""
        same_dim(("start", "goal"), self.start, self.goal)
        super().__post_init__()

    @property
    def dim(self) -> int:  # type: ignore[override]
        """2 (planar) or 3 (spatial): as many coordinates as ``start`` has."""
        return len(self.start)

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The quintic ``10 s^3 - 15 s^4 + 6 s^5`` in ``s = (t - t0) / duration``, clipped to 0..1.

        Before ``t0`` the path rests at ``start``, after ``t0 + duration`` at ``goal``.
        """
        T = self.duration
        s = min(max((t - self.t0) / T, 0.0), 1.0)
        p = 10 * s**3 - 15 * s**4 + 6 * s**5
        dp = (30 * s**2 - 60 * s**3 + 30 * s**4) / T if 0.0 < s < 1.0 else 0.0
        ddp = (60 * s - 180 * s**2 + 120 * s**3) / T**2 if 0.0 < s < 1.0 else 0.0
        a, b = vector(self.start), vector(self.goal)
        return a + p * (b - a), dp * (b - a), ddp * (b - a)
