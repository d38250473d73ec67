"""A seeded band-limited random torque: a sum of sinusoids below a cutoff."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from ..exceptions import InvalidParameterError
from ..params import (
    MAX_COMPONENTS,
    MAX_JOINTS,
    MAX_RATE,
    MAX_TORQUE,
    build_table,
    param,
)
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
        seed: Seed of the drawn frequencies, phases and amplitudes (a seed, one torque history).
        components: Sinusoids per joint, 1 to 10000 (MAX_COMPONENTS).
    """

    #: The field ``disturbance.scale`` multiplies in a sweep.
    amplitude_field: ClassVar[str] = "rms"
    #: Where the keys the table may leave out come from (:meth:`from_table`).
    scenario_defaults: ClassVar[dict[str, str]] = {"n": "the robot's joint count",
                                                   "seed": "control.seed"}  # fmt: skip

    rms: tuple[float, ...] = param(unit="N m", low=0.0, high=MAX_TORQUE,
                                   rule=f"an RMS torque is >= 0 and <= {MAX_TORQUE:g} [N m]")
    cutoff: float = param(unit="Hz", low=0.0, above=True, high=MAX_RATE / (2 * math.pi),
                          rule=f"give a cutoff > 0 [Hz], at most {MAX_RATE / (2 * math.pi):g} Hz")
    n: int = param(unit="-", low=1, high=MAX_JOINTS, rule=f"give an integer in [1, {MAX_JOINTS}]")
    seed: int = 0
    components: int = param(16, unit="-", low=1, high=MAX_COMPONENTS,
                            rule=f"give an integer in [1, {MAX_COMPONENTS}]")
    _table: tuple[np.ndarray, np.ndarray, np.ndarray] = field(init=False, repr=False, compare=False)

    @classmethod
    def from_table(
        cls, table: Mapping[str, Any], where: str, n: int | None, seed: int
    ) -> Disturbance:
        """The robot's joint count and the run's seed where the table gives none.

        Before the robot is known, the joint count is the number of RMS values (or 1).

        Args:
            table: The table's keys, without ``type``.
            where: The table, for messages.
            n: The robot's joints, or None.
            seed: The run's seed.

        Returns:
            The disturbance.
        """
        table = dict(table)
        if n is None:
            rms = table.get("rms")
            n = len(rms) if isinstance(rms, (list, tuple)) and rms else 1
        table.setdefault("n", n)
        table.setdefault("seed", seed)
        return build_table(cls, table, where)

    def __post_init__(self) -> None:
        """Check the sizes (before allocating them), draw the frequencies, phases and amplitudes."""
        for name, high in (("components", MAX_COMPONENTS), ("n", MAX_JOINTS)):
            value = getattr(self, name)
            if not (isinstance(value, int) and not isinstance(value, bool) and 1 <= value <= high):
                raise InvalidParameterError(name, value, f"give an integer in [1, {high}]")
        super().__post_init__()  # the bounds, before anything of that size is allocated
        rng = np.random.default_rng(self.seed)
        k = self.components
        w = 2 * np.pi * self.cutoff * rng.uniform(0.0, 1.0, (self.n, k))
        ph = rng.uniform(0.0, 2 * np.pi, (self.n, k))
        rms = np.broadcast_to(np.asarray(self.rms, dtype=float), (self.n,))
        amp = np.repeat((rms * np.sqrt(2.0 / k))[:, None], k, axis=1)
        object.__setattr__(self, "_table", (w, ph, amp))

    def evaluate(self, t: float) -> np.ndarray:
        """The sinusoids drawn at construction summed per joint: one seed, one torque history."""
        w, ph, amp = self._table
        return np.asarray((amp * np.sin(w * t + ph)).sum(axis=1))

    def evaluate_many(self, t: np.ndarray) -> np.ndarray:
        """Summed a component at a time, so memory stays (N, n) however many components."""
        w, ph, amp = self._table
        tt = np.asarray(t, dtype=float)
        out = np.zeros((len(tt), self.n))
        for k in range(w.shape[1]):  # a loop over components keeps the memory at N x n
            out += amp[:, k] * np.sin(np.outer(tt, w[:, k]) + ph[:, k])
        return out
