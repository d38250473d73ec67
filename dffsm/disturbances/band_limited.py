"""A seeded band-limited random torque: a sum of sinusoids below a cutoff."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..exceptions import InvalidParameterError
from ..params import MAX_COMPONENTS, MAX_JOINTS, MAX_RATE, MAX_TORQUE, check_bounded
from .base import Disturbance

__all__ = ["BandLimitedDisturbance"]


@dataclass(frozen=True)
class BandLimitedDisturbance(Disturbance):
    """Seeded band-limited random torque: a sum of sinusoids below a cutoff.

    Each joint gets ``components`` sinusoids with frequencies uniform in
    ``(0, cutoff]``, random phases, and amplitudes scaled so the RMS is ``rms``.
    Smooth and defined at every time, so it can be evaluated at RK4 stages.

    Attributes:
        rms: RMS torque per joint [N m].
        cutoff: Highest frequency [Hz].
        n: Number of joints, 1 to 1000 (MAX_JOINTS).
        seed: Random seed.
        components: Sinusoids per joint, 1 to 10000 (MAX_COMPONENTS).
    """

    rms: tuple[float, ...]
    cutoff: float
    n: int
    seed: int = 0
    components: int = 16
    _table: tuple[np.ndarray, np.ndarray, np.ndarray] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        """Check the sizes (before allocating them), draw the frequencies, phases and amplitudes."""
        for name, high in (("components", MAX_COMPONENTS), ("n", MAX_JOINTS)):
            value = getattr(self, name)
            if not (isinstance(value, int) and not isinstance(value, bool) and 1 <= value <= high):
                raise InvalidParameterError(name, value, f"give an integer in [1, {high}]")
        check_bounded("rms", self.rms, MAX_TORQUE, "N m")
        if np.any(np.asarray(self.rms, dtype=float) < 0):
            raise InvalidParameterError("rms", self.rms, "an RMS torque is >= 0 [N m]")
        check_bounded("cutoff", self.cutoff, MAX_RATE / (2 * np.pi), "Hz")
        if not self.cutoff > 0:
            raise InvalidParameterError("cutoff", self.cutoff, "give a cutoff > 0 [Hz]")
        rng = np.random.default_rng(self.seed)
        k = self.components
        w = 2 * np.pi * self.cutoff * rng.uniform(0.0, 1.0, (self.n, k))
        ph = rng.uniform(0.0, 2 * np.pi, (self.n, k))
        rms = np.broadcast_to(np.asarray(self.rms, dtype=float), (self.n,))
        amp = np.repeat((rms * np.sqrt(2.0 / k))[:, None], k, axis=1)
        object.__setattr__(self, "_table", (w, ph, amp))

    def evaluate(self, t: float) -> np.ndarray:
        """See :meth:`Disturbance.evaluate`."""
        w, ph, amp = self._table
        return np.asarray((amp * np.sin(w * t + ph)).sum(axis=1))

    def evaluate_many(self, t: np.ndarray) -> np.ndarray:
        """See :meth:`Disturbance.evaluate_many`."""
        w, ph, amp = self._table
        tt = np.asarray(t, dtype=float)
        out = np.zeros((len(tt), self.n))
        for k in range(w.shape[1]):  # a loop over components keeps the memory at N x n
            out += amp[:, k] * np.sin(np.outer(tt, w[:, k]) + ph[:, k])
        return out
