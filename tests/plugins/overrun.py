"""A compiled plug-in whose scratch is declared one entry too small: its step writes past it.

Without bounds checking the write lands in the next field (or beyond); with
``DFFSM_BOUNDSCHECK=1`` the run stops, naming the step.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from numba import njit

from dffsm.control.compiled import CompiledController, CompiledForm


class Work(NamedTuple):
    acc: Any  # declared (n - 1,), written for n entries


@njit(cache=True, inline="always")
def step(tick, gains, tables, state, work: Work, tau):
    for i in range(tick.sizes.n):
        work.acc[i] = -tick.dq[i]
        tau[i] = work.acc[i]
    return 0


class Overrun(CompiledController):
    """``tau = -dq``, through a scratch vector declared too short."""

    def compiled(self):
        return CompiledForm(step=step, work=Work((self.robot.n - 1,)))
