"""A sinusoidal torque per joint: the paper's disturbance."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..params import MAX_RATE, MAX_TORQUE, param
from .base import Disturbance

__all__ = ["SinusoidalDisturbance"]


@dataclass(frozen=True)
class SinusoidalDisturbance(Disturbance):
    """Per joint ``d_i = amplitude_i sin(omega_i t + phase_i)``.

    The paper's disturbance is ``amplitude = (0.05, 0.06, 0.04)`` per arm,
    ``omega = 0.05 rad/s``, ``phase = (0, pi/2, 0)`` (the cosine row).

    Attributes:
        amplitude: One per joint [N m].
        omega: Angular rates [rad/s] (one value, or one per joint).
        phase: Phases [rad] (empty: all zero).
    """

    #: The field ``disturbance.scale`` multiplies in a sweep.
    amplitude_field: ClassVar[str] = "amplitude"

    amplitude: tuple[float, ...] = param(unit="N m", bound=MAX_TORQUE)
    omega: tuple[float, ...] = param(unit="rad/s", bound=MAX_RATE)
    phase: tuple[float, ...] = param((), unit="rad", bound=MAX_RATE)

    def __post_init__(self) -> None:
        """Check the values, cache the arrays (evaluated at every RK4 stage)."""
        super().__post_init__()
        A = np.asarray(self.amplitude, dtype=float)
        ph = np.asarray(self.phase, dtype=float) if self.phase else np.zeros_like(A)
        w = np.broadcast_to(np.asarray(self.omega, dtype=float), A.shape).copy()
        if ph.shape != A.shape:
            raise ValueError("sinusoid phase must have one entry per amplitude")
        object.__setattr__(self, "_arrays", (A, w, ph))

    def evaluate(self, t: float) -> np.ndarray:
        """From the arrays cached at construction (``omega`` broadcast to every joint)."""
        A, w, ph = self._arrays  # type: ignore[attr-defined]
        return np.asarray(A * np.sin(w * t + ph))

    def evaluate_many(self, t: np.ndarray) -> np.ndarray:
        """The closed form on the whole array, not the base class's loop of :meth:`evaluate`."""
        A, w, ph = self._arrays  # type: ignore[attr-defined]
        return np.asarray(A * np.sin(np.asarray(t)[:, None] * w + ph))
