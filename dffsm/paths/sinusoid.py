"""A sinusoid per axis about a mean position."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..params import MAX_LENGTH, MAX_RATE, param
from .base import Path, vector

__all__ = ["SinusoidPath"]


@dataclass(frozen=True)
class SinusoidPath(Path):
    """Per axis ``x_i = center_i + amplitude_i sin(omega_i t + phase_i)``.

    Attributes:
        center: Mean position [m].
        amplitude: One per axis of ``center`` [m].
        omega: Angular rate per axis [rad/s].
        phase: Phase per axis [rad] (empty: all zero).
    """

    center: tuple[float, ...] = param(unit="m", bound=MAX_LENGTH)
    amplitude: tuple[float, ...] = param(unit="m", bound=MAX_LENGTH)
    omega: tuple[float, ...] = param(unit="rad/s", bound=MAX_RATE)
    phase: tuple[float, ...] = param((), unit="rad", bound=MAX_RATE)

    @property
    def dim(self) -> int:  # type: ignore[override]
        """2 (planar) or 3 (spatial): as many coordinates as ``center`` has."""
        return len(self.center)

    def __post_init__(self) -> None:
        """Every axis needs its amplitude and rate (and phase, if phases are given)."""
        d = self.dim
        if d not in (2, 3):
            raise ValueError(f"center has {d} coordinates; give 2 (planar) or 3 (spatial) [m]")
        for name in ("amplitude", "omega") + (("phase",) if self.phase else ()):
            if len(getattr(self, name)) != d:
                raise ValueError(
                    f"{name} has {len(getattr(self, name))} values; give one per axis of the "
                    f"center ({d})"
                )
        super().__post_init__()

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each axis on its own sinusoid; without ``phase`` every phase is zero."""
        A, w = vector(self.amplitude), vector(self.omega)
        ph = vector(self.phase) if self.phase else np.zeros(self.dim)
        a = w * t + ph
        return vector(self.center) + A * np.sin(a), A * w * np.cos(a), -A * w * w * np.sin(a)

    def evaluate_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The closed form on the whole array, not the base class's loop of :meth:`evaluate`."""
        A, w = vector(self.amplitude), vector(self.omega)
        ph = vector(self.phase) if self.phase else np.zeros(self.dim)
        a = np.asarray(t, dtype=float)[:, None] * w + ph
        return vector(self.center) + A * np.sin(a), A * w * np.cos(a), -A * w * w * np.sin(a)
