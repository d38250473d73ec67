"""A compiled plug-in for the tests: damps the joints, and may write into the tick it is given.

A file of its own, under tests/, so its compiled code is cached between runs.
``Scribbler(..., scribble=1.0)`` makes its step overwrite the desired positions
``tick.x_d`` (and their velocities) with 99: what the run logs must not change.
"""

from __future__ import annotations

from typing import NamedTuple

from numba import njit

from dffsm.control.compiled import CompiledController, CompiledForm


class Gains(NamedTuple):
    gain: float
    scribble: float


@njit(cache=True)
def step(tick, gains, tables, state, work, tau):
    for i in range(tau.shape[0]):
        tau[i] = -gains.gain * tick.dq[i]
    if gains.scribble != 0.0:
        tick.x_d[:] = 99.0
        tick.xd_d[:] = 99.0
    return 0


class Scribbler(CompiledController):
    """``tau = -gain dq``; with ``scribble`` nonzero the step writes into ``tick.x_d``."""

    def __init__(self, robot, reference, period, gain=1.0, scribble=0.0):
        super().__init__(robot, reference, period)
        self.gains = Gains(float(gain), float(scribble))

    def compiled(self):
        return CompiledForm(step=step, gains=self.gains)
