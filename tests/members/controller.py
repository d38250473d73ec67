"""A compiled joint damper with a table of its own: ``[hold] kp``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

from dffsm._jit import njit
from dffsm.control.compiled import CompiledController, CompiledForm
from dffsm.params import Params, param


@dataclass(frozen=True)
class HoldGains(Params):
    """Gains of the damper (``[hold]``).

    Attributes:
        kp: Joint damping [N m s/rad].
    """

    table = "hold"

    kp: float = param(2.0, unit="N m s/rad", low=0.0)


class Gains(NamedTuple):
    kp: float


@njit(cache=True, inline="always")
def hold_step(tick: Any, gains: Gains, tables: Any, state: Any, work: Any, tau: Any) -> int:
    for i in range(tick.sizes.n):
        tau[i] = -gains.kp * tick.dq[i]
    return 0


class HoldController(CompiledController):
    """Damps the joints: ``tau = -kp dq``."""

    params_table = "hold"
    Params = HoldGains

    def __init__(self, robot: Any, reference: Any, period: float, **gains: Any) -> None:
        super().__init__(robot, reference, period)
        self.gains = HoldGains(**gains)

    def compiled(self) -> CompiledForm:
        return CompiledForm(step=hold_step, gains=Gains(self.gains.kp))
