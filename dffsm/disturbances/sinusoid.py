"""A sinusoidal torque per joint: the paper's disturbance."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..params import MAX_RATE, MAX_TORQUE, check_bounded
from .base import Disturbance

__all__ = ["SinusoidalDisturbance"]


@dataclass(frozen=True)
class SinusoidalDisturbance(Disturbance):
    """Per joint ``d_i = amplitude_i sin(omega_i t + phase_i)``.

    The paper's disturbance is ``amplitude = (0.05, 0.06, 0.04)`` per arm,
    ``omega = 0.05 rad/s``, ``phase = (0, pi/2, 0)`` (the cosine row).

    Attributes:
        amplitude: Amplitudes [N m].
        omega: Angular rates [rad/s] (one value, or one per joint).
        phase: Phases [rad] (empty: all zero).
    """

    amplitude: tuple[float, ...]
    omega: tuple[float, ...]
    phase: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        """Check the values, cache the arrays (evaluated at every RK4 stage)."""
        check_bounded("amplitude", self.amplitude, MAX_TORQUE, "N m")
        check_bounded("omega", self.omega, MAX_RATE, "rad/s")
        check_bounded("phase", self.phase, MAX_RATE, "rad")
        A = np.asarray(self.amplitude, dtype=float)
        ph = np.asarray(self.phase, dtype=float) if self.phase else np.zeros_like(A)
        w = np.broadcast_to(np.asarray(self.omega, dtype=float), A.shape).copy()
        if ph.shape != A.shape:
            raise ValueError("sinusoid phase must have one entry per amplitude")
        object.__setattr__(self, "_arrays", (A, w, ph))

    def evaluate(self, t: float) -> np.ndarray:
        """See :meth:`Disturbance.evaluate`."""
        A, w, ph = self._arrays  # type: ignore[attr-defined]
        return np.asarray(A * np.sin(w * t + ph))

    def evaluate_many(self, t: np.ndarray) -> np.ndarray:
        """See :meth:`Disturbance.evaluate_many`."""
        A, w, ph = self._arrays  # type: ignore[attr-defined]
        return np.asarray(A * np.sin(np.asarray(t)[:, None] * w + ph))
