"""Minimum-jerk point-to-point motion, at rest at both ends."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidParameterError
from ..params import MAX_LENGTH, MAX_TIME, MIN_DURATION, check_bounded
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

    start: tuple[float, ...]
    goal: tuple[float, ...]
    duration: float
    t0: float = 0.0

    def __post_init__(self) -> None:
        """Check the points and the times (the closed form divides by the duration squared)."""
        same_dim(("start", "goal"), self.start, self.goal)
        check_bounded("start", self.start, MAX_LENGTH, "m")
        check_bounded("goal", self.goal, MAX_LENGTH, "m")
        check_bounded("t0", self.t0, MAX_TIME, "s")
        check_bounded("duration", self.duration, MAX_TIME, "s")
        if not self.duration >= MIN_DURATION:
            raise InvalidParameterError(
                "duration",
                self.duration,
                f"give a motion time in [{MIN_DURATION:g}, {MAX_TIME:g}] s",
            )

    @property
    def dim(self) -> int:  # type: ignore[override]
        """Dimension of the start point."""
        return len(self.start)

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """See :meth:`Path.evaluate`."""
        T = self.duration
        s = min(max((t - self.t0) / T, 0.0), 1.0)
        p = 10 * s**3 - 15 * s**4 + 6 * s**5
        dp = (30 * s**2 - 60 * s**3 + 30 * s**4) / T if 0.0 < s < 1.0 else 0.0
        ddp = (60 * s - 180 * s**2 + 120 * s**3) / T**2 if 0.0 < s < 1.0 else 0.0
        a, b = vector(self.start), vector(self.goal)
        return a + p * (b - a), dp * (b - a), ddp * (b - a)
